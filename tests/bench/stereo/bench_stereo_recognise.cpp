// objrec-bench-stereo-recognise: from a stereo pair to an answer, against the same scene as a clean cloud (issue 14).
//
// Generated table-top scenes (tests/unit/stereo's renderer: textured table, marker, two catalogue objects on it,
// a seeded camera around the table) are recognised three ways: from the rendered depth image as a clean cloud,
// and from the stereo pair with objrec's `fast` and `accurate` matchers, with hole filling on and off and with
// the recogniser dropping points of stereo confidence below `recognition.preprocess.min_point_confidence`.
// The world frame is the scene's (a fixed extrinsic, as a robot sends it) and the crop box is the table's,
// unless --no-crop (then the table is removed as a plane). Two disjoint sets of scenes: `tune` (choose the
// threshold) and `report` (seeds never looked at while choosing).
//
// For each placed object the cluster whose centroid is nearest its true centre (within 8 cm) is its answer:
// - identity: that cluster's best candidate is the object (closed set);
// - accepted as right: the cluster is valid and names the object;
// - pose correct: accepted as right with symmetry-aware ADD < 10 % of the diameter (objrec-eval's rule);
// - an unknown object (not enrolled) is rejected when no valid cluster lies within 8 cm of it.
//
//   objrec-bench-stereo-recognise [--set tune|report|both] [--scenes N] [--views V] [--frames F]
//                                 [--conf 0,0.05,...] [--no-crop] [--crop-zmin 0.005] [--only clean,fast,accurate] [--csv] [--verbose]
//                                 [--library views|datagen]
//   objrec-bench-stereo-recognise --drill [--grid 4,2,8,2,12,4] [--conf 0,0.1] [--yaws 8]
#include "support/scene.hpp"

#include "objrec/config.hpp"
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/mesh.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/datagen/noise.hpp"
#include "objrec/datagen/random.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/views.hpp"
#include "objrec/eval/geometry.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "objrec/view_builder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace st = objrec::stereo;
namespace tst = objrec::stereo::testing;
namespace dg = objrec::datagen;
namespace ev = objrec::eval;
using namespace objrec;

namespace {

const std::vector<std::string> kEnrolled{"drill", "cereal_box", "hammer", "mug", "bottle", "wrench"};
const std::vector<std::string> kUnknown{"mallet", "detergent_bottle", "cone", "l_bracket"};

// Model views of a shape as enrolment builds them (tests/unit/core/synthetic.hpp's renderViews, with the number of
// frames a view merges as a parameter).
std::vector<ModelViewData> views(const std::string& shape, int n, int frames, const Config& c, std::int64_t first_id) {
  const dg::Mesh mesh = dg::makeShape(shape);
  dg::Rng rng(7);
  const auto poses = dg::sampleViewSphere(n, dg::ViewSphereParams{}, rng);
  dg::ModelViewParams mp;
  mp.noise = dg::noiseLevel("stereo");
  mp.frames = frames;
  std::vector<ModelViewData> out;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    PointCloud frame;
    frame.points = dg::captureModelView(mesh, poses[i], mp, rng);
    ModelViewData v = buildView({frame}, poses[i].translation(), c.enrolment, c.recognition.features);
    v.object = shape;
    v.name = "view_" + std::to_string(i);
    v.id = first_id + std::int64_t(i);
    out.push_back(std::move(v));
  }
  return out;
}

// The same objects enrolled the way the service's tests enrol them (support/service_fixture.hpp's makeDatabase):
// objrec-datagen's test-small preset with `n` views of `frames` frames, imported into a SQLite file and loaded.
std::shared_ptr<const ModelLibrary> datagenLibrary(const std::vector<std::string>& objects, int n, int frames, const Config& c) {
  namespace fs = std::filesystem;
  char tmpl[] = "/tmp/objrec-bench-recognise-XXXXXX";
  if (!mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
  const fs::path dir(tmpl);
  dg::DatasetSpec spec = dg::presetSpec("test-small");
  spec.objects = objects;
  spec.unknown.clear();
  spec.unknown_fraction = 0.f;
  spec.queries = 0;
  spec.scenes = 0;
  spec.views = n;
  spec.frames = frames;
  dg::generateDataset(spec, (dir / "dataset").string());
  {
    auto db = ModelDatabase::open((dir / "models.db").string(), OpenMode::ReadWrite, true);
    Enroller enroller(db, c);
    const ImportReport report = enroller.importDataset((dir / "dataset").string());
    if (!report.errors.empty()) throw std::runtime_error("import failed: " + report.errors.front().message);
  }
  auto lib = loadModelLibrary((dir / "models.db").string(), c.recognition);
  fs::remove_all(dir);
  return lib;
}

struct Scene {
  tst::SceneSpec spec;
  tst::StereoScene s;
};

// Scene i of a set: two slots behind the marker, each an enrolled object (or, one time in four, an unknown one),
// at a random yaw and a jittered place; the camera's azimuth and elevation vary around the table.
tst::SceneSpec sceneSpec(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  tst::SceneSpec spec;
  const double slots[2][2] = {{0.24, 0.13}, {0.26, -0.13}};
  std::string first;
  for (int k = 0; k < 2; ++k) {
    std::string shape;
    do {
      shape = u(rng) < 0.25 ? kUnknown[std::size_t(u(rng) * kUnknown.size()) % kUnknown.size()]
                            : kEnrolled[std::size_t(u(rng) * kEnrolled.size()) % kEnrolled.size()];
    } while (shape == first);
    first = shape;
    spec.objects.push_back({shape, slots[k][0] + 0.04 * (u(rng) - 0.5), slots[k][1] + 0.04 * (u(rng) - 0.5), 2 * M_PI * u(rng)});
  }
  spec.azimuth_deg = 200 + 30 * (u(rng) - 0.5);
  spec.elevation_deg = 50 + 16 * (u(rng) - 0.5);
  return spec;
}

struct Tally {
  int enrolled = 0, identity = 0, accepted = 0, pose = 0, unknown = 0, rejected = 0, false_pos = 0;
  std::vector<double> rte_mm, rre_deg;
  double points = 0, recog_ms = 0;
  int runs = 0;
  void add(const Tally& o) {
    enrolled += o.enrolled; identity += o.identity; accepted += o.accepted; pose += o.pose; unknown += o.unknown;
    rejected += o.rejected; false_pos += o.false_pos; points += o.points; recog_ms += o.recog_ms; runs += o.runs;
    rte_mm.insert(rte_mm.end(), o.rte_mm.begin(), o.rte_mm.end());
    rre_deg.insert(rre_deg.end(), o.rre_deg.begin(), o.rre_deg.end());
  }
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

const ev::ObjectGeometry& geometry(const std::string& shape) {
  static std::map<std::string, ev::ObjectGeometry> cache;
  auto it = cache.find(shape);
  if (it != cache.end()) return it->second;
  const dg::Mesh mesh = dg::makeShape(shape);
  ev::ObjectGeometry g = ev::buildObjectGeometry(shape, dg::sampleMeshSurface(mesh, 3000, 1));
  if (const dg::ShapeInfo* info = dg::findShape(shape))
    if (auto sym = ev::symmetryFromName(info->symmetry)) g.symmetry = *sym;
  return cache.emplace(shape, std::move(g)).first->second;
}

bool verbose = false;

Tally score(const Scene& sc, const RecognitionOutput& out, double ms, const std::string& what) {
  Tally t;
  t.runs = 1;
  t.recog_ms = ms;
  std::vector<char> used(out.clusters.size(), 0);
  for (std::size_t k = 0; k < sc.spec.objects.size(); ++k) {
    const std::string& shape = sc.spec.objects[k].shape;
    const bool known = std::find(kEnrolled.begin(), kEnrolled.end(), shape) != kEnrolled.end();
    const Eigen::Isometry3d& T = sc.s.T_camera_object[k];
    const Eigen::Vector3f centre = (T * geometry(shape).centroid).cast<float>();
    int best = -1;
    float best_d = 0.08f;
    for (std::size_t c = 0; c < out.clusters.size(); ++c) {
      const float d = (out.clusters[c].cluster_centroid - centre).norm();
      if (d < best_d) best_d = d, best = int(c);
    }
    if (!known) {
      ++t.unknown;
      bool any_valid = false;
      for (std::size_t c = 0; c < out.clusters.size(); ++c)
        if ((out.clusters[c].cluster_centroid - centre).norm() < 0.08f) {
          used[c] = 1;
          any_valid |= out.clusters[c].valid;
        }
      t.rejected += !any_valid;
      continue;
    }
    ++t.enrolled;
    if (verbose) {
      std::fprintf(stderr, "  %-36s %-12s ", what.c_str(), shape.c_str());
      if (best < 0) {
        float nearest = 1e9f;
        std::size_t size = 0;
        for (const auto& r : out.clusters)
          if ((r.cluster_centroid - centre).norm() < nearest) nearest = (r.cluster_centroid - centre).norm(), size = r.cluster_size;
        std::fprintf(stderr, "no cluster within 8 cm (nearest %.0f mm, %zu pts; %zu clusters)\n", 1000 * nearest, size, out.clusters.size());
      }
      else {
        const ClusterResult& r = out.clusters[std::size_t(best)];
        std::fprintf(stderr, "%s %s/%s %zu pts score %.3f %s\n", r.valid ? "valid" : "rejected", r.object.c_str(), r.best_candidate.c_str(),
                     r.cluster_size, r.score, r.reason.c_str());
      }
    }
    if (best < 0) continue;
    used[std::size_t(best)] = 1;
    const ClusterResult& r = out.clusters[std::size_t(best)];
    t.identity += (r.valid ? r.object : r.best_candidate) == shape;
    if (!(r.valid && r.object == shape)) continue;
    ++t.accepted;
    const ev::PoseError e = ev::poseError(geometry(shape), r.T_sensor_object, T);
    t.pose += e.correct;
    t.rte_mm.push_back(1000 * e.rte_m);
    t.rre_deg.push_back(e.rre_deg);
  }
  for (std::size_t c = 0; c < out.clusters.size(); ++c) t.false_pos += out.clusters[c].valid && !used[c];
  return t;
}

struct Variant {
  std::string input;  // clean, fast, accurate
  bool fill = true;
  float conf = 0;
  std::string name() const {
    if (input == "clean") return "clean cloud (depth image)";
    char b[96];
    std::snprintf(b, sizeof b, "%s, fill %s, min conf %.2f", input.c_str(), fill ? "on" : "off", conf);
    return b;
  }
};

// The scene of stereo.StereoScene.* and stereo.StereoOverDds.* (a drill and a cereal box, tests/integration/support/
// table_scene.hpp), recognised from each input with libraries of `views x frames` enrolled as that test enrols
// them; "pass" is StereoOverDds's check: both objects valid within 15 mm, the drill within 5 degrees. With
// yaws > 1 the drill is also turned in place (yaw 0.6 rad + k * 2 pi / yaws, the test's scene being k = 0) and
// the passes are counted.
int drillMode(const std::vector<std::pair<int, int>>& grid, std::vector<float> confs, int yaws) {
  Config c;
  c.recognition.threads = 1;
  struct Input { std::string name; std::vector<PointCloud> clouds; };
  std::vector<Input> inputs{{"clean cloud", {}}, {"bm (Table I, the service's default)", {}}, {"fast", {}}, {"accurate", {}}};
  std::vector<tst::SceneSpec> specs;
  std::vector<tst::StereoScene> scenes;
  for (int k = 0; k < yaws; ++k) {
    tst::SceneSpec spec;
    spec.objects = {{"drill", 0.24, 0.12, 0.6 + 2 * M_PI * k / yaws}, {"cereal_box", 0.26, -0.13, -0.3}};
    const tst::StereoScene s = tst::renderStereoScene(spec);
    st::StereoParams p;
    p.reproject.max_depth = 2.0f;
    inputs[0].clouds.push_back(st::processDepth(s.depth, s.left, s.calib.left, p).cloud);
    inputs[1].clouds.push_back(st::StereoPipeline(s.calib, p).process(s.left, s.right).cloud);
    p.matcher.algorithm = st::MatcherKind::Fast;
    inputs[2].clouds.push_back(st::StereoPipeline(s.calib, p).process(s.left, s.right).cloud);
    p.matcher.algorithm = st::MatcherKind::Accurate;
    inputs[3].clouds.push_back(st::StereoPipeline(s.calib, p).process(s.left, s.right).cloud);
    specs.push_back(spec);
    scenes.push_back(s);
  }
  std::printf("# drill + cereal box (StereoOverDds's scene%s); pass = both valid within 15 mm, the drill within 5 deg\n",
              yaws > 1 ? (", the drill at " + std::to_string(yaws) + " yaws").c_str() : "");
  std::printf("%-7s %-44s %-9s %s\n", "library", "input", "request", yaws > 1 ? "passes (drill accepted as drill)" : "result (rotation / translation error)");
  for (const auto& [nv, nf] : grid) {
    const auto lib = datagenLibrary({"drill", "cereal_box"}, nv, nf, c);
    for (const Input& in : inputs)
      for (const bool world : {false, true})
        for (const float cf : confs) {
          if (cf > 0 && !in.clouds[0].hasConfidence()) continue;
          RecognitionParams rp = c.recognition;
          rp.preprocess.min_point_confidence = cf;
          const Recognizer rec(rp, lib);
          int passes = 0, drills = 0;
          std::string detail;
          for (int y = 0; y < yaws; ++y) {
            const tst::StereoScene& s = scenes[std::size_t(y)];
            RequestOptions opt;
            if (world) {
              opt.T_world_sensor = s.T_camera_world.inverse();
              Aabb box;
              box.min = Eigen::Vector3f(0.1f, -0.35f, 0.005f);
              box.max = Eigen::Vector3f(0.5f, 0.35f, 0.4f);
              opt.crop_box = box;
            }
            const RecognitionOutput out = rec.recognize(in.clouds[std::size_t(y)], opt);
            bool pass = true;
            for (std::size_t k = 0; k < specs[std::size_t(y)].objects.size(); ++k) {
              const std::string& shape = specs[std::size_t(y)].objects[k].shape;
              const ClusterResult* hit = nullptr;
              for (const auto& r : out.clusters)
                if (r.valid && r.object == shape) hit = &r;
              if (!hit) {
                pass = false;
                detail += shape + " not found; ";
                continue;
              }
              drills += k == 0;
              const double te = translationError(hit->T_sensor_object.translation(), s.T_camera_object[k].translation());
              const double re = rotationErrorDeg(hit->T_sensor_object.rotation(), s.T_camera_object[k].rotation());
              pass &= te < 0.015 && (k > 0 || re < 5.0);
              char b[96];
              std::snprintf(b, sizeof b, "%s %.1f deg / %.1f mm; ", shape.c_str(), re, 1000 * te);
              detail += b;
            }
            passes += pass;
          }
          char name[96];
          std::snprintf(name, sizeof name, "%s%s", in.name.c_str(), cf > 0 ? (", min conf " + std::to_string(cf).substr(0, 4)).c_str() : "");
          if (yaws > 1)
            std::printf("%2dx%-4d %-44s %-9s %2d / %d  (%d)\n", nv, nf, name, world ? "crop box" : "bare", passes, yaws, drills);
          else
            std::printf("%2dx%-4d %-44s %-9s %s  %s\n", nv, nf, name, world ? "crop box" : "bare", passes ? "PASS" : "fail", detail.c_str());
          std::fflush(stdout);
        }
  }
  return 0;
}

std::vector<float> parseList(const std::string& s) {
  std::vector<float> v;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, ',')) v.push_back(std::stof(x));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::string set = "both", only = "clean,fast,accurate";
  int n_scenes = 24, n_views = 8, n_frames = 2, yaws = 1;
  bool crop = true, csv = false, drill = false, datagen_lib = false;
  float crop_zmin = 0.005f;
  std::vector<float> grid;
  std::vector<float> confs{0.f, 0.02f, 0.05f, 0.1f, 0.2f, 0.3f};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); std::exit(2); }
      return argv[++i];
    };
    if (a == "--set") set = next();
    else if (a == "--scenes") n_scenes = std::max(1, std::atoi(next().c_str()));
    else if (a == "--views") n_views = std::max(1, std::atoi(next().c_str()));
    else if (a == "--frames") n_frames = std::max(1, std::atoi(next().c_str()));
    else if (a == "--conf") confs = parseList(next());
    else if (a == "--only") only = next();
    else if (a == "--no-crop") crop = false;
    else if (a == "--crop-zmin") crop_zmin = std::stof(next());
    else if (a == "--csv") csv = true;
    else if (a == "--verbose") verbose = true;
    else if (a == "--drill") drill = true;
    else if (a == "--yaws") yaws = std::max(1, std::atoi(next().c_str()));
    else if (a == "--grid") grid = parseList(next());
    else if (a == "--library") datagen_lib = next() == "datagen";
    else { std::fprintf(stderr, "unknown option %s (see the header of bench_stereo_recognise.cpp)\n", a.c_str()); return 2; }
  }
  if (set != "tune" && set != "report" && set != "both") { std::fprintf(stderr, "--set is tune, report or both\n"); return 2; }
  auto wanted = [&](const std::string& what) { return ("," + only + ",").find("," + what + ",") != std::string::npos; };

  if (drill) {
    // --grid v1,f1,v2,f2,...: the libraries to try (views, frames); --conf: the thresholds to try.
    std::vector<std::pair<int, int>> g;
    for (std::size_t i = 0; i + 1 < grid.size(); i += 2) g.emplace_back(int(grid[i]), int(grid[i + 1]));
    if (g.empty()) g = {{4, 2}, {6, 2}, {8, 2}, {8, 4}, {12, 2}, {12, 4}};
    return drillMode(g, confs, yaws);
  }
  Config c;
  c.recognition.threads = 1;
  std::vector<ModelViewData> all;
  for (const auto& shape : kEnrolled) {
    if (datagen_lib) break;
    auto v = views(shape, n_views, n_frames, c, std::int64_t(all.size()) + 1);
    all.insert(all.end(), v.begin(), v.end());
  }
  const auto library = datagen_lib ? datagenLibrary(kEnrolled, n_views, n_frames, c) : ModelLibrary::build(all, c.recognition, 1);
  std::printf("# %zu objects x %d views (%d frames each, %s); %d scenes a set; crop box %s (z from %.3f m)\n", kEnrolled.size(),
              n_views, n_frames, datagen_lib ? "objrec-datagen test-small, enrolled" : "model views as tests/unit/core renders them",
              n_scenes, crop ? "on" : "off (plane removal)", crop ? crop_zmin : 0.f);

  std::vector<Variant> variants;
  if (wanted("clean")) variants.push_back({"clean", true, 0});
  for (const char* m : {"fast", "accurate"}) {
    if (!wanted(m)) continue;
    for (float cf : confs) variants.push_back({m, true, cf});
    variants.push_back({m, false, 0});
  }

  std::vector<std::string> sets;
  if (set != "report") sets.push_back("tune");
  if (set != "tune") sets.push_back("report");
  if (csv) std::printf("set,variant,enrolled,identity,accepted,pose_correct,unknown,unknown_rejected,false_positives,rte_mm,rre_deg,points,recognise_ms\n");
  for (const std::string& which : sets) {
    const std::uint64_t base = which == "tune" ? 1000 : 2000;
    std::vector<Tally> tallies(variants.size());
    for (int i = 0; i < n_scenes; ++i) {
      Scene sc;
      sc.spec = sceneSpec(base + std::uint64_t(i));
      sc.s = tst::renderStereoScene(sc.spec);
      RequestOptions opt;
      opt.T_world_sensor = sc.s.T_camera_world.inverse();
      if (crop) {
        Aabb box;
        box.min = Eigen::Vector3f(0.1f, -0.35f, crop_zmin);
        box.max = Eigen::Vector3f(0.5f, 0.35f, 0.4f);
        opt.crop_box = box;
      }
      std::map<std::string, PointCloud> clouds;
      for (std::size_t v = 0; v < variants.size(); ++v) {
        const Variant& var = variants[v];
        const std::string key = var.input + (var.fill ? "+" : "-");
        if (!clouds.count(key)) {
          st::StereoParams p;
          p.reproject.max_depth = 2.0f;
          if (var.input == "clean") {
            clouds[key] = st::processDepth(sc.s.depth, sc.s.left, sc.s.calib.left, p).cloud;
          } else {
            p.matcher.algorithm = var.input == "fast" ? st::MatcherKind::Fast : st::MatcherKind::Accurate;
            p.accurate.fill_holes = p.fast.fill_holes = var.fill;
            st::StereoPipeline pipe(sc.s.calib, p);
            clouds[key] = pipe.process(sc.s.left, sc.s.right).cloud;
          }
        }
        RecognitionParams rp = c.recognition;
        rp.preprocess.min_point_confidence = var.conf;
        const Recognizer rec(rp, library);
        const auto t0 = std::chrono::steady_clock::now();
        RecognitionOutput out;
        try {
          out = rec.recognize(clouds[key], opt);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "scene %d, %s: %s\n", i, var.name().c_str(), e.what());
        }
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        Tally t = score(sc, out, ms, var.name());
        t.points = double(out.finite_points - out.low_confidence_points);
        tallies[v].add(t);
      }
      std::fprintf(stderr, "%s scene %d/%d done\n", which.c_str(), i + 1, n_scenes);
    }
    if (!csv) {
      std::printf("\n%s set (%d scenes, seeds %llu..%llu): %d enrolled and %d unknown objects placed\n", which.c_str(), n_scenes,
                  (unsigned long long)base, (unsigned long long)(base + std::uint64_t(n_scenes) - 1), tallies[0].enrolled, tallies[0].unknown);
      std::printf("%-34s %9s %9s %9s %9s %8s %8s %8s %9s %9s\n", "input", "identity", "accepted", "pose ok", "unk rej", "false+",
                  "RTE mm", "RRE deg", "points", "recog ms");
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const Tally& t = tallies[v];
      const double ne = std::max(1, t.enrolled), nu = std::max(1, t.unknown);
      if (csv)
        std::printf("%s,%s,%d,%d,%d,%d,%d,%d,%d,%.2f,%.2f,%.0f,%.1f\n", which.c_str(), variants[v].name().c_str(), t.enrolled, t.identity,
                    t.accepted, t.pose, t.unknown, t.rejected, t.false_pos, median(t.rte_mm), median(t.rre_deg), t.points / t.runs,
                    t.recog_ms / t.runs);
      else
        std::printf("%-34s %8.1f%% %8.1f%% %8.1f%% %8.1f%% %8d %8.2f %8.2f %9.0f %9.1f\n", variants[v].name().c_str(), 100 * t.identity / ne,
                    100 * t.accepted / ne, 100 * t.pose / ne, 100 * t.rejected / nu, t.false_pos, median(t.rte_mm), median(t.rre_deg),
                    t.points / t.runs, t.recog_ms / t.runs);
    }
  }
  std::printf("# pose ok: accepted as right with symmetry-aware ADD < 10 %% of the diameter, as a share of the enrolled objects\n");
  return 0;
}
