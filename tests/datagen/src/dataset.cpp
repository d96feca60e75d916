#include "objrec/datagen/dataset.hpp"

#include "objrec/datagen/mesh_io.hpp"
#include "objrec/datagen/pcd_writer.hpp"
#include "objrec/datagen/random.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

namespace objrec::datagen {
namespace {

namespace fs = std::filesystem;

bool isSnakeName(const std::string& s) {
  return !s.empty() && s.size() <= 64 && std::islower(static_cast<unsigned char>(s[0])) &&
         std::all_of(s.begin(), s.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; });
}

/// Point clouds need depth, object and normal only.
const RenderOptions kGeometryOnly{false, false};

int textureIdFor(const std::string& name) { return static_cast<int>(hashName(name) & 0x7fffffff); }

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// Axis-aligned box, in frame a, of the box `b` (in frame b) moved by T_a_b.
Aabb transformBox(const Aabb& b, const Eigen::Isometry3f& T_a_b) {
  Points3f corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back(i & 1 ? b.max.x() : b.min.x(), i & 2 ? b.max.y() : b.min.y(), i & 4 ? b.max.z() : b.min.z());
  for (auto& c : corners) c = T_a_b * c;
  return bounds(corners);
}

Aabb merge(const Aabb& a, const Aabb& b) {
  Aabb r;
  r.min = a.min.cwiseMin(b.min);
  r.max = a.max.cwiseMax(b.max);
  return r;
}

nlohmann::json boxJson(const Aabb& b, float margin) {
  auto r = [](float x) { return std::round(double(x) * 1e4) / 1e4; };
  return {r(b.min.x() - margin), r(b.min.y() - margin), r(b.min.z() - margin),
          r(b.max.x() + margin), r(b.max.y() + margin), r(b.max.z() + margin)};
}

/// One row of queries.csv (and the matching row of meta.csv).
struct QueryRow {
  std::string id, kind, object, source, noise;
  Eigen::Isometry3f T_sensor_object = Eigen::Isometry3f::Identity();
  std::uint64_t seed = 0;
  std::size_t points = 0;
  float visible_fraction = 1.f;
  int attempts = 1;
};

/// What a task has to do; exactly one of the three kinds.
struct Task {
  enum Kind { ModelView, Isolated, Scene } kind = ModelView;
  std::string id;            ///< view name or query id
  std::vector<int> objects;  ///< indices into the resolved objects
  Eigen::Isometry3f T_object_camera = Eigen::Isometry3f::Identity();  ///< model views only
  std::string noise;
  std::uint64_t seed = 0;
};

struct TaskResult {
  std::vector<QueryRow> rows;  ///< queries only
  Aabb crop;                   ///< queries only: the objects' boxes in the camera frame
  std::size_t points = 0;
};

void prepareOutputDir(const fs::path& dir, bool overwrite) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw Error(ErrorCode::Io, "output path '" + dir.string() + "' exists and is not a directory");
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec)) {
    if (!overwrite)
      throw Error(ErrorCode::InvalidInput, "output directory '" + dir.string() +
                                               "' is not empty (use --force to replace the dataset in it)");
    for (const char* entry : {"models", "queries", "queries.csv", "meta.csv", "dataset.json"}) {
      fs::remove_all(dir / entry, ec);
      if (ec) throw Error(ErrorCode::Io, "cannot remove '" + (dir / entry).string() + "': " + ec.message());
    }
  }
  for (const fs::path& sub : {dir / "models", dir / "queries"}) {
    fs::create_directories(sub, ec);
    if (ec) throw Error(ErrorCode::Io, "cannot create output directory '" + sub.string() + "': " + ec.message());
  }
  // queries.csv is written last, so a run that fails half-way leaves no table that looks complete.
  const fs::path probe = dir / ".objrec-datagen-probe";
  if (!std::ofstream(probe)) throw Error(ErrorCode::Io, "output directory '" + dir.string() + "' is not writable");
  fs::remove(probe, ec);
}

void writeText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw Error(ErrorCode::Io, "cannot write '" + path.string() + "'");
}

class Generator {
 public:
  Generator(const DatasetSpec& spec, std::vector<ResolvedObject> objects, fs::path out)
      : spec_(spec), objects_(std::move(objects)), out_(std::move(out)) {
    for (const auto& o : objects_) bounds_.push_back(meshBounds(o.mesh));
  }

  /// Plans every model view, isolated query and scene, drawing all choices from the dataset seed.
  std::vector<Task> plan() {
    std::vector<Task> tasks;
    std::vector<int> known, unknown;
    for (int i = 0; i < static_cast<int>(objects_.size()); ++i) (objects_[i].enrolled ? known : unknown).push_back(i);
    const std::string model_noise = spec_.model_noise.empty() ? spec_.noise.front() : spec_.model_noise;
    // Model views: viewpoints per object from a stream keyed by the object's name, so adding an object leaves the
    // views of the others unchanged.
    const int width = spec_.views > 100 ? 4 : 2;
    for (int o : known) {
      Rng rng(seedFor(spec_.seed, hashName("views/" + objects_[o].name)));
      const auto poses = sampleViewSphere(spec_.views, spec_.view_sphere, rng);
      for (int v = 0; v < spec_.views; ++v) {
        Task t;
        t.kind = Task::ModelView;
        char name[32];
        std::snprintf(name, sizeof name, "view_%0*d", width, v);
        t.id = name;
        t.objects = {o};
        t.T_object_camera = poses[v];
        t.noise = model_noise;
        t.seed = seedFor(spec_.seed, hashName("view/" + objects_[o].name + "/" + t.id));
        tasks.push_back(t);
      }
    }
    // Isolated queries: balanced over the objects, in shuffled order.
    Rng rng(seedFor(spec_.seed, hashName("queries")));
    const int n_unknown = unknown.empty() ? 0
                          : known.empty() ? spec_.queries
                                          : static_cast<int>(std::lround(spec_.queries * spec_.unknown_fraction));
    const int n_known = known.empty() ? 0 : spec_.queries - n_unknown;
    std::vector<int> picks;
    for (int k = 0; k < n_known; ++k) picks.push_back(known[k % known.size()]);
    for (int k = 0; k < n_unknown; ++k) picks.push_back(unknown[k % unknown.size()]);
    std::shuffle(picks.begin(), picks.end(), rng);
    std::size_t noise_index = 0;
    for (std::size_t k = 0; k < picks.size(); ++k) {
      Task t;
      t.kind = Task::Isolated;
      char id[32];
      std::snprintf(id, sizeof id, "q%04zu", k + 1);
      t.id = id;
      t.objects = {picks[k]};
      t.noise = spec_.noise[noise_index++ % spec_.noise.size()];
      t.seed = seedFor(spec_.seed, hashName("query/" + t.id));
      tasks.push_back(t);
    }
    // Scenes: distinct objects; with unknown objects, each slot is unknown with probability unknown_fraction.
    for (int s = 0; s < spec_.scenes && !objects_.empty(); ++s) {
      Task t;
      t.kind = Task::Scene;
      char id[32];
      std::snprintf(id, sizeof id, "s%04d", s + 1);
      t.id = id;
      const int n = std::uniform_int_distribution<int>(spec_.scene.objects_min, spec_.scene.objects_max)(rng);
      std::vector<int> pool_k = known, pool_u = unknown;
      std::shuffle(pool_k.begin(), pool_k.end(), rng);
      std::shuffle(pool_u.begin(), pool_u.end(), rng);
      for (int k = 0; k < n; ++k) {
        const bool take_unknown = !pool_u.empty() && (pool_k.empty() || uniform(rng, 0.f, 1.f) < spec_.unknown_fraction);
        auto& pool = take_unknown ? pool_u : pool_k;
        if (pool.empty()) break;
        t.objects.push_back(pool.back());
        pool.pop_back();
      }
      t.noise = spec_.noise[noise_index++ % spec_.noise.size()];
      t.seed = seedFor(spec_.seed, hashName("scene/" + t.id));
      tasks.push_back(t);
    }
    return tasks;
  }

  TaskResult run(const Task& t) const {
    switch (t.kind) {
      case Task::ModelView: return runModelView(t);
      case Task::Isolated: return runIsolated(t);
      case Task::Scene: return runScene(t);
    }
    throw Error(ErrorCode::Internal, "unknown task kind");
  }

  const ResolvedObject& object(int i) const { return objects_[static_cast<std::size_t>(i)]; }
  const std::vector<ResolvedObject>& objects() const { return objects_; }

 private:
  TaskResult runModelView(const Task& t) const {
    const ResolvedObject& o = object(t.objects[0]);
    ModelViewParams p;
    p.camera = spec_.camera;
    p.noise = noiseFor(spec_, t.noise);
    p.frames = spec_.frames;
    p.voxel_m = spec_.voxel_m;
    Rng rng(t.seed);
    const Points3f points = captureModelView(o.mesh, t.T_object_camera, p, rng);
    writePcdBinary((out_ / "models" / o.name / (t.id + ".pcd")).string(), points, t.T_object_camera);
    TaskResult r;
    r.points = points.size();
    return r;
  }

  QueryRow row(const Task& t, int object_index, const Eigen::Isometry3f& T, std::size_t points) const {
    const ResolvedObject& o = object(object_index);
    QueryRow r;
    r.id = t.id;
    r.kind = t.kind == Task::Scene ? "scene" : "isolated";
    r.object = o.enrolled ? o.name : "unknown";
    r.source = o.name;
    r.noise = t.noise;
    r.T_sensor_object = T;
    r.seed = t.seed;
    r.points = points;
    return r;
  }

  TaskResult runIsolated(const Task& t) const {
    const int oi = t.objects[0];
    const NoiseParams noise = noiseFor(spec_, t.noise);
    Rng rng(t.seed);
    Points3f points;
    Eigen::Isometry3f T;
    int attempt = 0;
    for (; attempt < 20; ++attempt) {
      T = sampleQueryPose(spec_.query_pose, spec_.camera, rng);
      thread_local RenderResult frame;
      renderInto(spec_.camera, {{&object(oi).mesh, T, textureIdFor(object(oi).name)}}, frame, kGeometryOnly);
      const NoisyCloud noisy = applyNoise(frame, spec_.camera, noise, rng);
      points.clear();
      for (std::size_t i = 0; i < noisy.size(); ++i)
        if (noisy.label[i] == 0) points.push_back(noisy.points[i]);  // the ROI: only this object's pixels
      if (points.size() >= static_cast<std::size_t>(spec_.min_query_points)) break;
    }
    if (points.empty())
      throw Error(ErrorCode::Internal, "query " + t.id + ": object '" + object(oi).name + "' is never visible");
    writePcdBinary((out_ / "queries" / (t.id + ".pcd")).string(), points);
    TaskResult r;
    r.rows.push_back(row(t, oi, T, points.size()));
    r.rows.back().attempts = std::min(attempt + 1, 20);
    r.crop = transformBox(bounds_[oi], T);
    r.points = points.size();
    return r;
  }

  TaskResult runScene(const Task& t) const {
    const NoiseParams noise = noiseFor(spec_, t.noise);
    Rng rng(t.seed);
    std::vector<Aabb> boxes;
    for (int oi : t.objects) boxes.push_back(bounds_[oi]);
    const float table_x = spec_.scene.table_x_m, table_y = spec_.scene.table_y_m;
    const Mesh table = makeTablePlane(table_x, table_y);
    SceneLayout layout;
    thread_local RenderResult frame, alone;
    std::vector<RenderItem> items;
    std::vector<float> visible;
    int attempt = 0;
    for (; attempt < 20; ++attempt) {
      layout = sampleSceneLayout(boxes, spec_.scene, rng);
      items = {{&table, layout.T_camera_table, 7}};
      for (std::size_t k = 0; k < layout.placed.size(); ++k) {
        const ResolvedObject& o = object(t.objects[layout.placed[k]]);
        items.push_back({&o.mesh, layout.T_camera_object[k], textureIdFor(o.name)});
      }
      renderInto(spec_.camera, items, frame, kGeometryOnly);
      // Occlusion: visible pixels in the scene over pixels when the object is drawn alone.
      visible.clear();
      bool ok = static_cast<int>(layout.placed.size()) >= std::min<int>(spec_.scene.objects_min, int(t.objects.size()));
      for (std::size_t k = 0; k < layout.placed.size(); ++k) {
        renderInto(spec_.camera, {items[k + 1]}, alone, kGeometryOnly);
        const std::size_t all = alone.countObject(0);
        visible.push_back(all ? float(frame.countObject(int(k) + 1)) / float(all) : 0.f);
        ok = ok && all > 0 && visible.back() >= spec_.scene.min_visible_fraction;
      }
      if (ok) break;
    }
    const NoisyCloud noisy = applyNoise(frame, spec_.camera, noise, rng);  // the whole scene, table included
    writePcdBinary((out_ / "queries" / (t.id + ".pcd")).string(), noisy.points);
    TaskResult r;
    for (std::size_t k = 0; k < layout.placed.size(); ++k) {
      const int oi = t.objects[layout.placed[k]];
      r.rows.push_back(row(t, oi, layout.T_camera_object[k], noisy.size()));
      r.rows.back().visible_fraction = visible[k];
      r.rows.back().attempts = std::min(attempt + 1, 20);
      const Aabb box = transformBox(bounds_[oi], layout.T_camera_object[k]);
      r.crop = k == 0 ? box : merge(r.crop, box);
    }
    r.points = noisy.size();
    return r;
  }

  const DatasetSpec& spec_;
  std::vector<ResolvedObject> objects_;
  std::vector<Aabb> bounds_;
  fs::path out_;
};

std::string queriesCsv(const std::vector<QueryRow>& rows) {
  std::string s = "id,object,tx,ty,tz,qx,qy,qz,qw\n";
  for (const auto& r : rows) {
    const PoseTQ pose = toPoseTQ(r.T_sensor_object.cast<double>());
    s += r.id + "," + r.object;
    for (int k = 0; k < 3; ++k) s += "," + fmt("%.6f", pose.t[k]);
    s += "," + fmt("%.8f", pose.q.x()) + "," + fmt("%.8f", pose.q.y()) + "," + fmt("%.8f", pose.q.z()) + "," +
         fmt("%.8f", pose.q.w()) + "\n";
  }
  return s;
}

std::string metaCsv(const std::vector<QueryRow>& rows) {
  std::string s = "id,kind,object,source,noise,distance_m,seed,points,visible_fraction,attempts\n";
  for (const auto& r : rows)
    s += r.id + "," + r.kind + "," + r.object + "," + r.source + "," + r.noise + "," +
         fmt("%.4f", r.T_sensor_object.translation().norm()) + "," + std::to_string(r.seed) + "," +
         std::to_string(r.points) + "," + fmt("%.3f", r.visible_fraction) + "," + std::to_string(r.attempts) + "\n";
  return s;
}

/// A float as the short decimal a person wrote (0.3, not 0.30000001192092896).
nlohmann::json num(float x) {
  if (!std::isfinite(x)) return nullptr;
  return std::stod(fmt("%.6g", double(x)));
}

nlohmann::json noiseJson(const NoiseParams& n) {
  return {{"name", n.name},
          {"depth_sigma_k", num(n.depth_sigma_k)},
          {"attenuation_length_m", num(n.attenuation_length_m)},
          {"grazing_start_deg", num(n.grazing_start_deg)},
          {"grazing_exponent", num(n.grazing_exponent)},
          {"grazing_max_prob", num(n.grazing_max_prob)},
          {"random_dropout", num(n.random_dropout)},
          {"flying_pixel_prob", num(n.flying_pixel_prob)},
          {"discontinuity_m", num(n.discontinuity_m)},
          {"empty_background_m", num(n.empty_background_m)},
          {"outlier_fraction", num(n.outlier_fraction)},
          {"outlier_range_m", {num(n.outlier_min_m), num(n.outlier_max_m)}},
          {"backscatter_fraction", num(n.backscatter_fraction)},
          {"backscatter_mean_m", num(n.backscatter_mean_m)}};
}

}  // namespace

NoiseParams noiseFor(const DatasetSpec& spec, const std::string& name) {
  NoiseParams p = noiseLevel(name);
  for (const auto& [field, value] : spec.noise_overrides) setNoiseField(p, field, value);
  validateNoise(p);
  return p;
}

void validateSpec(const DatasetSpec& s) {
  auto fail = [](const std::string& m) { throw Error(ErrorCode::InvalidInput, m); };
  if (s.objects.empty() && s.unknown.empty()) fail("no objects given");
  std::set<std::string> seen;
  for (const auto* list : {&s.objects, &s.unknown})
    for (const auto& n : *list) {
      if (!isSnakeName(n)) fail("object name '" + n + "' is not lower_snake_case ([a-z][a-z0-9_]*)");
      if (n == "unknown") fail("'unknown' is reserved for objects that are not enrolled");
      if (!seen.insert(n).second) fail("object '" + n + "' is listed twice");
    }
  if (s.views < 1 || s.views > 1000) fail("views must be in 1..1000");
  if (s.frames < 1 || s.frames > 100) fail("frames must be in 1..100");
  if (s.queries < 0 || s.queries > 100000) fail("queries must be in 0..100000");
  if (s.scenes < 0 || s.scenes > 10000) fail("scenes must be in 0..10000");
  if (!(s.unknown_fraction >= 0 && s.unknown_fraction <= 1)) fail("unknown fraction must be in [0, 1]");
  if (!(s.voxel_m >= 0 && s.voxel_m < 0.05f)) fail("voxel size must be in [0, 0.05) m");
  if (!(s.shape_variation >= 0 && s.shape_variation <= 0.5f)) fail("shape variation must be in [0, 0.5]");
  if (!(s.mesh_size_min_m > 0 && s.mesh_size_max_m >= s.mesh_size_min_m && s.mesh_size_max_m <= 2))
    fail("mesh size range must satisfy 0 < min <= max <= 2 m");
  if (s.noise.empty()) fail("no noise level given");
  for (const auto& n : s.noise) noiseFor(s, n);
  if (!s.model_noise.empty()) noiseFor(s, s.model_noise);
  if (!(s.view_sphere.jitter >= 0 && s.view_sphere.jitter <= 1)) fail("view jitter must be in [0, 1]");
  if (!(s.scene.min_visible_fraction >= 0 && s.scene.min_visible_fraction <= 1)) fail("scene min visible fraction must be in [0, 1]");
  if (!(s.scene.camera_distance_min_m > s.camera.near_m && s.scene.camera_distance_max_m >= s.scene.camera_distance_min_m))
    fail("scene camera distance range must satisfy near < min <= max");
  if (!(s.scene.camera_elevation_min_deg > 0 && s.scene.camera_elevation_max_deg >= s.scene.camera_elevation_min_deg &&
        s.scene.camera_elevation_max_deg <= 90))
    fail("scene camera elevation range must satisfy 0 < min <= max <= 90 deg");
  if (!(s.scene.area_x_m > 0 && s.scene.area_y_m > 0 && s.scene.table_x_m >= s.scene.area_x_m && s.scene.table_y_m >= s.scene.area_y_m))
    fail("scene placement area must be positive and fit on the table");
  if (s.scene.objects_min < 1 || s.scene.objects_max < s.scene.objects_min || s.scene.objects_max > 8)
    fail("scene objects must satisfy 1 <= min <= max <= 8");
  if (s.min_query_points < 1) fail("min query points must be >= 1");
  if (s.camera.width < 16 || s.camera.height < 16 || s.camera.width > 8192 || s.camera.height > 8192)
    fail("image size must be in 16..8192 pixels");
}

std::vector<ResolvedObject> resolveObjects(const DatasetSpec& spec) {
  std::vector<ResolvedObject> out;
  for (const auto* list : {&spec.objects, &spec.unknown})
    for (const auto& name : *list) {
      ResolvedObject o;
      o.name = name;
      o.enrolled = list == &spec.objects;
      if (isCatalogueShape(name)) {
        o.source = "catalogue";
        o.symmetry = findShape(name)->symmetry;
        o.mesh = makeShape(name, spec.shape_variation);
      } else {
        const auto [base, variant] = splitVariantName(name);
        const std::string path = spec.meshes_dir.empty() ? "" : findMeshFile(spec.meshes_dir, base);
        if (path.empty())
          throw Error(ErrorCode::NotFound, "unknown object '" + name + "': not a catalogue shape (see --list-shapes)" +
                                               (spec.meshes_dir.empty() ? std::string(" and no --meshes folder given")
                                                                        : " and no " + base + ".off/.stl in '" + spec.meshes_dir + "'"));
        o.source = path;
        o.mesh = loadMesh(path);
        Rng rng(seedFor(hashName(name), 17));
        if (variant > 0) {  // a variant of a real mesh: anisotropic stretch
          const float v = spec.shape_variation;
          transformMesh(o.mesh, Eigen::Affine3f(Eigen::Scaling(uniform(rng, 1 - v, 1 + v), uniform(rng, 1 - v, 1 + v),
                                                               uniform(rng, 1 - v, 1 + v))));
        }
        const float size = spec.mesh_size_min_m + (spec.mesh_size_max_m - spec.mesh_size_min_m) * uniform(rng, 0.f, 1.f);
        try {
          normalizeMesh(o.mesh, size);
        } catch (const Error& e) {
          throw Error(e.code(), "mesh '" + path + "': " + e.what());
        }
      }
      out.push_back(std::move(o));
    }
  return out;
}

DatasetSummary generateDataset(const DatasetSpec& spec, const std::string& out_dir, bool overwrite, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  validateSpec(spec);
  std::vector<ResolvedObject> objects = resolveObjects(spec);  // before touching the output: bad names fail early
  const fs::path out(out_dir);
  prepareOutputDir(out, overwrite);
  for (const auto& o : objects) {
    if (!o.enrolled) continue;
    std::error_code ec;
    fs::create_directories(out / "models" / o.name, ec);
    if (ec) throw Error(ErrorCode::Io, "cannot create '" + (out / "models" / o.name).string() + "': " + ec.message());
  }

  // 1. Plan every item from the seed (sequential), 2. render and write them (parallel), 3. write the tables.
  Generator gen(spec, std::move(objects), out);
  const std::vector<Task> tasks = gen.plan();
  std::vector<TaskResult> results(tasks.size());
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  std::exception_ptr failure;
  std::mutex failure_mutex;
  tbb::parallel_for(std::size_t(0), tasks.size(), [&](std::size_t i) {
    try {
      results[i] = gen.run(tasks[i]);
    } catch (...) {
      std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
    const std::size_t n = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(n, tasks.size());
    }
  });
  if (failure) std::rethrow_exception(failure);

  DatasetSummary summary;
  std::vector<QueryRow> rows;
  Aabb crop;
  nlohmann::json query_boxes = nlohmann::json::object();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const Task& t = tasks[i];
    summary.points_written += results[i].points;
    if (t.kind == Task::ModelView) {
      ++summary.model_views;
      continue;
    }
    if (t.kind == Task::Isolated) {
      ++summary.isolated_queries;
      if (!gen.object(t.objects[0]).enrolled) ++summary.unknown_queries;
    } else {
      ++summary.scenes;
    }
    rows.insert(rows.end(), results[i].rows.begin(), results[i].rows.end());
    crop = merge(crop, results[i].crop);
    query_boxes[t.id] = boxJson(results[i].crop, 0.02f);
  }
  summary.query_rows = rows.size();
  summary.model_objects = spec.objects.size();

  writeText(out / "queries.csv", queriesCsv(rows));
  writeText(out / "meta.csv", metaCsv(rows));
  nlohmann::json j;
  if (crop.valid()) j["crop_box"] = boxJson(crop, 0.03f);
  j["query_crop_boxes"] = query_boxes;
  nlohmann::json objects_json = nlohmann::json::object();
  for (const auto& o : gen.objects()) {
    const Eigen::Vector3f e = meshBounds(o.mesh).size();
    objects_json[o.name] = {{"enrolled", o.enrolled}, {"source", o.source}, {"symmetry", o.symmetry},
                            {"extent_m", {num(e.x()), num(e.y()), num(e.z())}}};
  }
  j["objects"] = objects_json;
  nlohmann::json gen_info;
  gen_info["tool"] = "objrec-datagen";
  gen_info["preset"] = spec.preset;
  gen_info["seed"] = spec.seed;
  gen_info["views"] = spec.views;
  gen_info["frames"] = spec.frames;
  gen_info["voxel_m"] = num(spec.voxel_m);
  gen_info["unknown_fraction"] = num(spec.unknown_fraction);
  gen_info["meshes_dir"] = spec.meshes_dir;
  gen_info["objects"] = spec.objects;
  gen_info["unknown_objects"] = spec.unknown;
  gen_info["model_noise"] = noiseJson(noiseFor(spec, spec.model_noise.empty() ? spec.noise.front() : spec.model_noise));
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& n : spec.noise) levels.push_back(noiseJson(noiseFor(spec, n)));
  gen_info["query_noise"] = levels;
  gen_info["camera"] = {{"width", spec.camera.width}, {"height", spec.camera.height}, {"fx", num(spec.camera.fx)},
                        {"fy", num(spec.camera.fy)},  {"cx", num(spec.camera.cx)},    {"cy", num(spec.camera.cy)}};
  j["generator"] = gen_info;
  writeText(out / "dataset.json", j.dump(2) + "\n");
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace objrec::datagen
