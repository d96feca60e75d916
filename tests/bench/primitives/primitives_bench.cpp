// objrec-bench-primitives: what the enrolled primitives cost. The database's library is built twice, with its
// primitives and without them (the same views), and every cloud is recognised by both in turn, `--repeat` times,
// one thread, so that both see the same machine load. Prints per cloud the median request time of each, their
// difference, the median primitives_ms (0 without primitives: that path does not run), and the answers.
#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/model_db.hpp"
#include "objrec/recognizer.hpp"

#include <CLI/CLI.hpp>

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Latency that enrolled primitives add to cloud recognition (one thread)"};
  std::string db, config_path, crop;
  std::vector<std::string> clouds;
  int repeat = 15;
  app.add_option("--db", db, "model database with primitives (and views)")->required();
  app.add_option("--config", config_path, "config file (default: built-in defaults)");
  app.add_option("--crop", crop, "crop box x0,y0,z0,x1,y1,z1 [m]");
  app.add_option("--repeat", repeat, "runs per cloud and library")->check(CLI::Range(1, 1000));
  app.add_option("clouds", clouds, "PCD or PLY files")->required();
  CLI11_PARSE(app, argc, argv);
  try {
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
