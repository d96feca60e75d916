// objrec-bench-primitives: what the enrolled primitives cost. The database's library is built twice, with its
// primitives and without them (the same views), and every cloud is recognised by both in turn, `--repeat` times,
// one thread, so that both see the same machine load. Prints per cloud the median request time of each, their
// difference, the median primitives_ms (0 without primitives: that path does not run), and the answers.
//
// `--scan` prints what the acceptance thresholds were chosen on (training figures): rendered objects (stereo noise,
// 0.8 m, 6 views) against cylinders of 30 / 33 / 41 / 50 mm, and 20 generated stereo pipes against their own radius;
// per shape the highest (non-cylinders) or lowest (cylinders) fitness and score among the fits whose radius matched,
// and how many of the fits matched (clusters too wide for a cylinder are not fitted: max_width_radii).
#include "objrec/cloud_io.hpp"
#include "objrec/cylinder_fit.hpp"
#include "objrec/config.hpp"
#include "objrec/model_db.hpp"
#include "objrec/recognizer.hpp"

#include <CLI/CLI.hpp>

#include "synthetic.hpp"  // tests/unit/core: rendered objects as the core tests render them

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <vector>

using namespace objrec;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::string answers(const RecognitionOutput& out) {
  std::string s;
  for (const auto& c : out.clusters)
    if (c.valid) s += (s.empty() ? "" : ",") + c.object;
  return s.empty() ? "unknown" : s;
}

// Fitness and score of the fits of `out` whose radius matched: the extreme of each (max or min), or none.
struct Extreme {
  double fitness = -1, score = -1;
  int matched = 0, fits = 0;
  void add(const RecognitionOutput& out, double tolerance, bool keep_max) {
    for (const auto& c : out.clusters) {
      const CandidateScore* k = nullptr;
      for (const auto& cand : c.candidates)
        if (!cand.primitive.shape.empty()) k = &cand;
      if (!k) continue;
      ++fits;
      if (std::abs(k->primitive.radius - k->primitive.enrolled_radius) > tolerance) continue;
      ++matched;
      const bool first = fitness < 0;
      fitness = first ? k->fitness : keep_max ? std::max(fitness, k->fitness) : std::min(fitness, k->fitness);
      score = first ? k->score : keep_max ? std::max(score, k->score) : std::min(score, k->score);
    }
  }
};

int scan() {
  Config c;
  c.recognition.threads = 1;
  c.recognition.primitives.accept_threshold = 0;  // measure, do not decide
  c.recognition.primitives.min_fitness = 0;
  const double tol = c.recognition.primitives.radius_tolerance;
  auto library = [&](double r) {
    return ModelLibrary::build({}, c.recognition, 1, nullptr, {{"p", Primitive::cylinder(r)}});
  };
  std::printf("rendered objects (stereo noise, 0.8 m, azimuth 20/100/200, elevation 15/45) against cylinders of 30, 33, 41, 50 mm\n");
  std::printf("%-18s %-12s %8s %8s %10s\n", "shape", "kind", "fitness", "score", "matched");
  const std::vector<std::string> cylinders{"can", "mug", "bottle", "cup"};
  for (const std::string shape : {"cereal_box", "book", "cube", "tea_box", "drill", "hammer", "spray_bottle", "ball",
                                  "bowl", "detergent_bottle", "l_bracket", "can", "mug", "bottle", "cup"}) {
    const bool is_cylinder = std::find(cylinders.begin(), cylinders.end(), shape) != cylinders.end();
    Extreme e;
    for (double r : {0.03, 0.033, 0.041, 0.05}) {
      const Recognizer rec(c.recognition, library(r));
      for (float az : {20.f, 100.f, 200.f})
        for (float el : {15.f, 45.f})
          e.add(rec.recognize(testing::renderQuery(shape, testing::cameraAt(az, el, 0.8f), "stereo", 3)), tol, !is_cylinder);
    }
    if (e.matched == 0)
      std::printf("%-18s %-12s %8s %8s %5d / %d\n", shape.c_str(), is_cylinder ? "cylinder min" : "other max", "-", "-",
                  e.matched, e.fits);
    else
      std::printf("%-18s %-12s %8.3f %8.3f %5d / %d\n", shape.c_str(), is_cylinder ? "cylinder min" : "other max",
                  e.fitness, e.score, e.matched, e.fits);
  }
  SyntheticCylinderParams sp;
  sp.outlier_share = 0;
  Extreme pipes;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const SyntheticCylinderCloud pipe = makeSyntheticCylinder(sp, seed);
    PointCloud scene;
    scene.points = pipe.points;
    scene.width = std::uint32_t(scene.points.size());
    const Recognizer rec(c.recognition, library(pipe.truth.radius));
    pipes.add(rec.recognize(scene), tol, false);
  }
  std::printf("%-18s %-12s %8.3f %8.3f %5d / %d\n", "pipes 1-20", "cylinder min", pipes.fitness, pipes.score,
              pipes.matched, pipes.fits);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Latency that enrolled primitives add to cloud recognition (one thread)"};
  std::string db, config_path, crop;
  std::vector<std::string> clouds;
  int repeat = 15;
  bool do_scan = false;
  app.add_flag("--scan", do_scan, "print the fitness and score of rendered objects against cylinders (training set of the thresholds)");
  app.add_option("--db", db, "model database with primitives (and views)");
  app.add_option("--config", config_path, "config file (default: built-in defaults)");
  app.add_option("--crop", crop, "crop box x0,y0,z0,x1,y1,z1 [m]");
  app.add_option("--repeat", repeat, "runs per cloud and library")->check(CLI::Range(1, 1000));
  app.add_option("clouds", clouds, "PCD or PLY files");
  CLI11_PARSE(app, argc, argv);
  try {
    if (do_scan) return scan();
    if (db.empty() || clouds.empty()) throw Error(ErrorCode::InvalidInput, "--db and at least one cloud are needed (or --scan)");
    Config config = config_path.empty() ? Config{} : loadConfig(config_path);
    config.recognition.threads = 1;
    RequestOptions options;
    if (!crop.empty()) {
      std::vector<float> v;
      std::stringstream ss(crop);
      for (std::string item; std::getline(ss, item, ',');) v.push_back(std::stof(item));
      if (v.size() != 6) throw Error(ErrorCode::InvalidInput, "--crop needs six numbers");
      options.crop_box = Aabb{Eigen::Vector3f(v[0], v[1], v[2]), Eigen::Vector3f(v[3], v[4], v[5])};
    }
    std::uint64_t version = 0;
    std::vector<NamedPrimitive> primitives;
    std::vector<ModelViewData> views;
    {
      ModelDatabase store = ModelDatabase::open(db, OpenMode::ReadOnly);
      views = store.loadAllViews(&version, &primitives);
    }
    const std::size_t n_prim = primitives.size(), n_views = views.size();
    const Recognizer with(config.recognition, ModelLibrary::build(views, config.recognition, version, nullptr, primitives));
    const Recognizer without(config.recognition, ModelLibrary::build(std::move(views), config.recognition, version));
    std::printf("database %s: %zu views, %zu primitives; %d runs per cloud and library, interleaved, one thread\n",
                db.c_str(), n_views, n_prim, repeat);
    std::printf("%-40s %12s %12s %10s %14s %14s  %s | %s\n", "cloud", "with p50 ms", "without ms", "added ms",
                "prim_ms p50", "prim_ms none", "answer with", "without");
    for (const std::string& file : clouds) {
      const PointCloud cloud = loadCloud(file);
      std::vector<double> t_with, t_without, p_with, p_without;
      RecognitionOutput a, b;
      for (int i = 0; i < repeat; ++i) {
        a = with.recognize(cloud, options);
        b = without.recognize(cloud, options);
        t_with.push_back(a.timings.total_ms);
        t_without.push_back(b.timings.total_ms);
        p_with.push_back(a.timings.primitives_ms);
        p_without.push_back(b.timings.primitives_ms);
      }
      const std::string name = file.size() > 40 ? "..." + file.substr(file.size() - 37) : file;
      std::printf("%-40s %12.2f %12.2f %10.2f %14.2f %14.2f  %s | %s\n", name.c_str(), median(t_with),
                  median(t_without), median(t_with) - median(t_without), median(p_with), median(p_without),
                  answers(a).c_str(), answers(b).c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "objrec-bench-primitives: %s\n", e.what());
    return 2;
  }
  return 0;
}
