#include "objrec/scansim/dataset.hpp"

#include "objrec/datagen/mesh_io.hpp"
#include "objrec/datagen/pcd_writer.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "objrec/scansim/primitives.hpp"
#include "objrec/scansim/sensor.hpp"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>

namespace objrec::scansim {
namespace {

namespace fs = std::filesystem;
constexpr const char* kFetchHint = "tests/datagen/fetch-meshes.sh";

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// A float as the short decimal one would write (0.3, not 0.30000001192092896).
nlohmann::json num(double x) {
  if (!std::isfinite(x)) return nullptr;
  return std::stod(fmt("%.6g", x));
}

bool isObjectName(const std::string& s) {
  return !s.empty() && s.size() <= 64 && s[0] >= 'a' && s[0] <= 'z' &&
         std::all_of(s.begin(), s.end(), [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; });
}

struct Object {
  std::string name, path;
  bool enrolled = true;
  std::unique_ptr<Shape> shape;
  Aabb box;
};

enum class OccluderKind { None, Box, Cylinder, Sphere };
const char* occluderName(OccluderKind k) {
  switch (k) {
    case OccluderKind::None: return "none";
    case OccluderKind::Box: return "box";
    case OccluderKind::Cylinder: return "cylinder";
    case OccluderKind::Sphere: return "sphere";
  }
  return "none";
}

struct Task {
  bool model_view = false;
  std::string id;  ///< view name or query id
  int object = 0;
  bool occluded = false;
  Eigen::Isometry3f T_object_camera = Eigen::Isometry3f::Identity();  ///< model views
  std::uint64_t seed = 0;
};

struct Result {
  Eigen::Isometry3f T_camera_object = Eigen::Isometry3f::Identity();
  OccluderKind occluder = OccluderKind::None;
  float hidden_share = 0;
  std::size_t points = 0;
  int attempts = 0;
};

Aabb boxInCamera(const Aabb& b, const Eigen::Isometry3f& T) {
  Aabb r;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f c(i & 1 ? b.max.x() : b.min.x(), i & 2 ? b.max.y() : b.min.y(), i & 4 ? b.max.z() : b.min.z());
    const Eigen::Vector3f p = T * c;
    r.min = r.min.cwiseMin(p);
    r.max = r.max.cwiseMax(p);
  }
  return r;
}

nlohmann::json boxJson(const Aabb& b, float margin) {
  auto r = [](float x) { return std::round(double(x) * 1e4) / 1e4; };
  return {r(b.min.x() - margin), r(b.min.y() - margin), r(b.min.z() - margin),
          r(b.max.x() + margin), r(b.max.y() + margin), r(b.max.z() + margin)};
}

void writeText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw Error(ErrorCode::Io, "cannot write '" + path.string() + "'");
}

void prepareOutput(const fs::path& dir, bool overwrite) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw Error(ErrorCode::Io, "output path '" + dir.string() + "' exists and is not a folder");
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec)) {
    if (!overwrite)
      throw Error(ErrorCode::InvalidInput, "output folder '" + dir.string() + "' is not empty (--force replaces the dataset in it)");
    for (const char* entry : {"models", "queries", "reference", "queries.csv", "meta.csv", "dataset.json"}) {
      fs::remove_all(dir / entry, ec);
      if (ec) throw Error(ErrorCode::Io, "cannot remove '" + (dir / entry).string() + "': " + ec.message());
    }
  }
  for (const fs::path& sub : {dir / "models", dir / "queries", dir / "reference"}) {
    fs::create_directories(sub, ec);
    if (ec) throw Error(ErrorCode::Io, "cannot create output folder '" + sub.string() + "': " + ec.message());
  }
  const fs::path probe = dir / ".objrec-scansim-probe";
  if (!std::ofstream(probe)) throw Error(ErrorCode::Io, "output folder '" + dir.string() + "' is not writable");
  fs::remove(probe, ec);
}

class Generator {
 public:
  Generator(const ScanSpec& spec, const std::vector<Object>& objects, fs::path out)
      : spec_(spec), objects_(objects), out_(std::move(out)), sensor_(sensorModel(spec.sensor)),
        clear_(waterLevel("none")), water_(waterLevel(spec.water)) {
    occluders_[0] = std::make_unique<Shape>(unitBox());
    occluders_[1] = std::make_unique<Shape>(unitCylinder());
    occluders_[2] = std::make_unique<Shape>(unitSphere());
  }

  std::vector<Task> plan() const {
    std::vector<Task> tasks;
    std::vector<int> known, unknown;
    for (int i = 0; i < int(objects_.size()); ++i) (objects_[i].enrolled ? known : unknown).push_back(i);
    // Model views: a spiral over the whole sphere, turned by a rotation of the object's own, 0.5-0.7 m away.
    const std::vector<Eigen::Vector3f> dirs = spiralDirections(spec_.views);
    const int digits = spec_.views > 100 ? 4 : 2;
    for (int o : known) {
      Random rng(streamSeed(spec_.seed, "views/" + objects_[o].name));
      const Eigen::Quaternionf turn = uniformRotation(rng);
      for (int v = 0; v < spec_.views; ++v) {
        Task t;
        t.model_view = true;
        char name[32];
        std::snprintf(name, sizeof name, "view_%0*d", digits, v);
        t.id = name;
        t.object = o;
        const float distance = float(rng.uniform(spec_.view_distance_min_m, spec_.view_distance_max_m));
        const float roll = float(rng.uniform(0.0, 2 * M_PI));
        t.T_object_camera = cameraAt(distance * (turn * dirs[std::size_t(v)]), Eigen::Vector3f::Zero(), roll);
        t.seed = streamSeed(spec_.seed, "view/" + objects_[o].name + "/" + t.id);
        tasks.push_back(t);
      }
    }
    // Queries: balanced over the objects, shuffled; exactly round(F N) of them with an occluder.
    const int n = spec_.queries;
    const int n_unknown = unknown.empty() ? 0 : known.empty() ? n : int(std::lround(n * spec_.unknown_fraction));
    const int n_known = known.empty() ? 0 : n - n_unknown;
    std::vector<int> picks;
    for (int k = 0; k < n_known; ++k) picks.push_back(known[std::size_t(k) % known.size()]);
    for (int k = 0; k < n_unknown; ++k) picks.push_back(unknown[std::size_t(k) % unknown.size()]);
    Random rng(streamSeed(spec_.seed, "queries"));
    shuffle(picks, rng);
    std::vector<char> occluded(picks.size(), 0);
    const std::size_t n_occluded = std::size_t(std::lround(double(picks.size()) * spec_.occluder_fraction));
    for (std::size_t k = 0; k < n_occluded && k < occluded.size(); ++k) occluded[k] = 1;
    shuffle(occluded, rng);
    for (std::size_t k = 0; k < picks.size(); ++k) {
      Task t;
      char id[32];
      std::snprintf(id, sizeof id, "q%04zu", k + 1);
      t.id = id;
      t.object = picks[k];
      t.occluded = occluded[k];
      t.seed = streamSeed(spec_.seed, std::uint64_t(k + 1));  // query k's stream: (seed, index)
      tasks.push_back(t);
    }
    return tasks;
  }

  Result run(const Task& t) const { return t.model_view ? modelView(t) : query(t); }

  const SensorModel& sensor() const { return sensor_; }
  const WaterLevel& water() const { return water_; }

 private:
  template <class T>
  static void shuffle(std::vector<T>& v, Random& rng) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.below(i)]);
  }

  Result modelView(const Task& t) const {
    const Object& o = objects_[std::size_t(t.object)];
    Aabb crop = o.box;
    crop.min.array() -= spec_.model_crop_margin_m;
    crop.max.array() += spec_.model_crop_margin_m;
    // A thin part seen edge-on can give a sensor no return at all (structured light's incidence and projector
    // shadows): then the camera is tilted about the object, 20 degrees more each time, until the view holds surface.
    Eigen::Isometry3f T_object_camera = t.T_object_camera;
    Points3f points;
    for (int tilt = 0; tilt < 9; ++tilt) {
      if (tilt > 0) {  // about the camera's x axis, then its y axis (a sheet edge-on along one stays so about it)
        const Eigen::Vector3f axis = t.T_object_camera.linear().col(tilt % 2 ? 0 : 1);
        const float angle = float((tilt + 1) / 2) * float(20.0 * M_PI / 180.0);
        T_object_camera = Eigen::Isometry3f(Eigen::AngleAxisf(angle, axis)) * t.T_object_camera;
      }
      const Eigen::Isometry3f T_camera_object = T_object_camera.inverse();
      const Scene scene(std::vector<Placement>{{o.shape.get(), Eigen::Affine3f(T_camera_object.matrix()), 0}});
      const RangeImage image = castImage(scene, sensor_.camera);
      const std::vector<std::uint8_t> lit = projectorVisibility(scene, image, sensor_);
      Random rng(t.seed);
      points.clear();
      for (int f = 0; f < spec_.frames; ++f)
        for (const SensorReturn& r : filtered(captureFrame(image, lit, sensor_, clear_, 0, rng))) {
          const Eigen::Vector3f p = T_object_camera * r.point;
          if ((p.array() >= crop.min.array()).all() && (p.array() <= crop.max.array()).all()) points.push_back(p);
        }
      if (points.size() >= kMinViewPoints) break;
    }
    datagen::writePcdBinary((out_ / "models" / o.name / (t.id + ".pcd")).string(), points, T_object_camera);
    Result res;
    res.points = points.size();
    return res;
  }

  static constexpr std::size_t kMinViewPoints = 100;  // a view with fewer is cast again from a tilted camera

  std::vector<SensorReturn> filtered(std::vector<SensorReturn> frame) const {
    return spec_.model_filter == "edges" ? dropDepthEdges(frame, sensor_.camera) : frame;
  }

  /// Places an occluder between the camera and the object so that it hides a share in [hidden_min, hidden_max]
  /// of the object's pixels in `alone`; false when no such placement was found.
  bool placeOccluder(const RangeImage& alone, const Eigen::Isometry3f& T_camera_object, Random& rng, Placement& out,
                     OccluderKind& kind) const {
    std::vector<std::uint32_t> object_pixels;
    float r_min = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < alone.label.size(); ++i)
      if (alone.label[i] == 0) object_pixels.push_back(std::uint32_t(i)), r_min = std::min(r_min, alone.range[i]);
    if (object_pixels.size() < 50) return false;
    const Camera& cam = sensor_.camera;
    const Eigen::Vector3f los = T_camera_object.translation().normalized();
    float max_angle = 0;
    for (const std::uint32_t i : object_pixels) {
      const Eigen::Vector3f d = cam.rayDirection(int(i % std::uint32_t(cam.width)), int(i / std::uint32_t(cam.width)));
      max_angle = std::max(max_angle, std::acos(std::clamp(d.dot(los), -1.f, 1.f)));
    }
    // The search measures on a subset of the object's pixels; the final share on all of them.
    std::vector<std::uint32_t> sample;
    const std::size_t stride = std::max<std::size_t>(1, object_pixels.size() / 3000);
    for (std::size_t k = 0; k < object_pixels.size(); k += stride) sample.push_back(object_pixels[k]);
    auto hidden = [&](const Placement& p, const std::vector<std::uint32_t>& pixels) {
      const Scene scene(std::vector<Placement>{p});
      const RangeImage hit = castPixels(scene, cam, pixels);
      std::size_t n = 0;
      for (const std::uint32_t i : pixels) n += hit.label[i] >= 0 && hit.range[i] < alone.range[i];
      return float(n) / float(pixels.size());
    };
    const Eigen::Vector3f e1 = los.unitOrthogonal(), e2 = los.cross(e1);
    for (int attempt = 0; attempt < 30; ++attempt) {
      const int k = int(rng.below(3));
      const float lo_s = spec_.occluder_size_min_m, hi_s = spec_.occluder_size_max_m;
      Eigen::Vector3f dims;
      float radius;  // of the occluder's bounding sphere
      if (k == 0) {
        dims = Eigen::Vector3f(float(rng.uniform(lo_s, hi_s)), float(rng.uniform(lo_s, hi_s)), float(rng.uniform(lo_s, hi_s)));
        radius = 0.5f * dims.norm();
      } else if (k == 1) {
        const float d = float(rng.uniform(lo_s, hi_s)), h = float(rng.uniform(lo_s, hi_s));
        dims = Eigen::Vector3f(d, d, h);
        radius = 0.5f * std::hypot(d, h);
      } else {
        const float d = float(rng.uniform(lo_s, hi_s));
        dims = Eigen::Vector3f::Constant(d);
        radius = 0.5f * d;
      }
      const Eigen::Matrix3f R = uniformRotation(rng).toRotationMatrix();
      const float gap_max = std::min(spec_.occluder_gap_max_m, r_min - 2 * radius - 0.1f);  // its near side >= 0.1 m away
      const float target = float(rng.uniform(spec_.hidden_min, spec_.hidden_max));
      const float phi = float(rng.uniform(0.0, 2 * M_PI));
      if (gap_max < spec_.occluder_gap_min_m) continue;
      const float gap = float(rng.uniform(spec_.occluder_gap_min_m, gap_max));
      const float centre_range = r_min - gap - radius;
      const Eigen::Vector3f side = std::cos(phi) * e1 + std::sin(phi) * e2;
      auto placed = [&](float offset) {
        Placement p;
        p.shape = occluders_[std::size_t(k)].get();
        p.label = 1;
        p.T_camera_shape = Eigen::Translation3f(centre_range * los + offset * side) * Eigen::Affine3f(R) * Eigen::Scaling(dims);
        return p;
      };
      // Sideways offset by bisection: the hidden share falls as the occluder moves off the line of sight.
      float lo = 0, hi = centre_range * std::tan(std::min(max_angle, 1.2f)) + radius;
      float best_offset = -1, best_err = 1e9f;
      for (int it = 0; it < 12; ++it) {
        const float mid = it == 0 ? 0.f : 0.5f * (lo + hi);
        const float h = hidden(placed(mid), sample);
        if (h >= spec_.hidden_min && h <= spec_.hidden_max && std::abs(h - target) < best_err)
          best_err = std::abs(h - target), best_offset = mid;
        if (it == 0 && h < spec_.hidden_min) break;  // too small to hide enough even in the middle
        if (it > 0) (h > target ? lo : hi) = mid;
      }
      if (best_offset < 0) continue;
      const Placement p = placed(best_offset);
      const float exact = hidden(p, object_pixels);
      if (exact < spec_.hidden_min || exact > spec_.hidden_max) continue;
      out = p;
      kind = k == 0 ? OccluderKind::Box : k == 1 ? OccluderKind::Cylinder : OccluderKind::Sphere;
      return true;
    }
    return false;
  }

  Result query(const Task& t) const {
    const Object& o = objects_[std::size_t(t.object)];
    const Camera& cam = sensor_.camera;
    Random rng(t.seed);
    Result res;
    std::vector<SensorReturn> returns;
    for (res.attempts = 1; res.attempts <= spec_.max_pose_attempts; ++res.attempts) {
      const Eigen::Isometry3f T = sampleQueryPose(spec_.query_pose, cam, rng);
      const Placement object{o.shape.get(), Eigen::Affine3f(T.matrix()), 0};
      const Scene alone(std::vector<Placement>{object});
      const RangeImage image_alone = castImage(alone, cam);
      const std::size_t object_pixels = image_alone.count(0);
      if (object_pixels == 0) continue;
      std::vector<Placement> placements{object};
      OccluderKind kind = OccluderKind::None;
      if (t.occluded) {
        Placement occluder;
        if (!placeOccluder(image_alone, T, rng, occluder, kind)) continue;
        placements.push_back(occluder);
      }
      const Scene scene(placements);
      const RangeImage image = t.occluded ? castImage(scene, cam) : image_alone;
      const std::vector<std::uint8_t> lit = projectorVisibility(scene, image, sensor_);
      returns = captureFrame(image, lit, sensor_, water_, 0, rng);
      if (returns.size() < std::size_t(spec_.min_query_points)) continue;
      res.T_camera_object = T;
      res.occluder = kind;
      res.hidden_share = 1.f - float(image.count(0)) / float(object_pixels);  // with and without the occluder
      break;
    }
    if (res.attempts > spec_.max_pose_attempts)
      throw Error(ErrorCode::Internal, "query " + t.id + ": no pose of '" + o.name + "' in " + std::to_string(spec_.max_pose_attempts) +
                                           " attempts gave " + std::to_string(spec_.min_query_points) + " points");
    Points3f points;
    points.reserve(returns.size());
    for (const SensorReturn& r : returns) points.push_back(r.point);  // the object, its artefacts, the occluder
    datagen::writePcdBinary((out_ / "queries" / (t.id + ".pcd")).string(), points);
    res.points = points.size();
    return res;
  }

  const ScanSpec& spec_;
  const std::vector<Object>& objects_;
  fs::path out_;
  SensorModel sensor_;
  WaterLevel clear_, water_;
  std::unique_ptr<Shape> occluders_[3];
};

std::vector<Object> loadObjects(const ScanSpec& spec) {
  if (spec.meshes_dir.empty())
    throw Error(ErrorCode::InvalidInput, std::string("--meshes DIR is required (fetch the meshes with ") + kFetchHint + " DIR)");
  std::error_code ec;
  if (!fs::is_directory(spec.meshes_dir, ec))
    throw Error(ErrorCode::NotFound, "meshes folder '" + spec.meshes_dir + "' does not exist (fetch the meshes with " +
                                         kFetchHint + " " + spec.meshes_dir + ")");
  std::vector<Object> out;
  for (const auto* list : {&spec.objects, &spec.unknown})
    for (const std::string& name : *list) {
      Object o;
      o.name = name;
      o.enrolled = list == &spec.objects;
      o.path = datagen::findMeshFile(spec.meshes_dir, name);
      if (o.path.empty())
        throw Error(ErrorCode::NotFound, "unknown object '" + name + "': no " + name + ".off or " + name + ".stl in '" +
                                             spec.meshes_dir + "' (fetch the meshes with " + kFetchHint + " " + spec.meshes_dir + ")");
      Mesh mesh;
      try {
        mesh = datagen::loadMeshNormalized(o.path, meshSize(spec, name));
      } catch (const Error& e) {
        throw Error(e.code(), "mesh '" + o.path + "': " + e.what());
      }
      o.box = meshBounds(mesh);
      o.shape = std::make_unique<Shape>(std::move(mesh));
      out.push_back(std::move(o));
    }
  return out;
}

nlohmann::json sensorJson(const SensorModel& s) {
  nlohmann::json j{{"name", s.name},
                   {"camera", {{"width", s.camera.width}, {"height", s.camera.height}, {"fx", num(s.camera.fx)},
                               {"fy", num(s.camera.fy)}, {"cx", num(s.camera.cx)}, {"cy", num(s.camera.cy)}}},
                   {"max_incidence_deg", num(s.max_incidence_deg)}};
  if (s.kind == SensorKind::TimeOfFlight) {
    j["range_sigma"] = "(sigma_base_m + sigma_z2_per_m z^2) / sqrt(max(cos(incidence), min_cos))";
    j["sigma_base_m"] = num(s.sigma_base_m);
    j["sigma_z2_per_m"] = num(s.sigma_z2_per_m);
    j["min_cos"] = num(s.min_cos);
    j["range_step_m"] = num(s.range_step_m);
    j["random_dropout"] = num(s.random_dropout);
    j["mixed_span_m"] = num(s.mixed_span_m);
    j["mixed_prob"] = num(s.mixed_prob);
    j["mixed_empty_m"] = num(s.mixed_empty_m);
  } else {
    j["baseline_m"] = num(s.baseline_m);
    j["disparity_sigma_px"] = num(s.disparity_sigma_px);
    j["disparity_step_px"] = num(s.disparity_step_px);
    j["speckle_window"] = s.speckle_window;
    j["speckle_min_valid"] = num(s.speckle_min_valid);
  }
  return j;
}

nlohmann::json waterJson(const WaterLevel& w) {
  return {{"name", w.name},
          {"attenuation_m", num(w.attenuation_m)},
          {"reference_depth_m", num(w.reference_depth_m)},
          {"sigma_factor", num(w.sigma_factor)},
          {"backscatter_share", num(w.backscatter_share)},
          {"backscatter_margin_px", w.backscatter_margin_px},
          {"backscatter_start_m", num(w.backscatter_start_m)},
          {"backscatter_mean_m", num(w.backscatter_mean_m)}};
}

}  // namespace

void validateSpec(const ScanSpec& s) {
  auto fail = [](const std::string& m) { throw Error(ErrorCode::InvalidInput, m); };
  if (s.objects.empty() && s.unknown.empty()) fail("no objects given");
  std::set<std::string> seen;
  for (const auto* list : {&s.objects, &s.unknown})
    for (const auto& n : *list) {
      if (!isObjectName(n)) fail("object name '" + n + "' is not lower_snake_case ([a-z][a-z0-9_]*)");
      if (n == "unknown") fail("'unknown' is reserved for objects that are not enrolled");
      if (!seen.insert(n).second) fail("object '" + n + "' is listed twice");
    }
  sensorModel(s.sensor);
  waterLevel(s.water);
  if (s.views < 1 || s.views > 1000) fail("views must be in 1..1000");
  if (s.frames < 1 || s.frames > 100) fail("frames must be in 1..100");
  if (s.queries < 0 || s.queries > 100000) fail("queries must be in 0..100000");
  if (!(s.unknown_fraction >= 0 && s.unknown_fraction <= 1)) fail("unknown fraction must be in [0, 1]");
  if (!(s.occluder_fraction >= 0 && s.occluder_fraction <= 1)) fail("occluder fraction must be in [0, 1]");
  if (!(s.size_min_m > 0 && s.size_max_m >= s.size_min_m && s.size_max_m <= 2)) fail("mesh size range must satisfy 0 < min <= max <= 2 m");
  if (!(s.query_pose.distance_min_m >= 0.1f && s.query_pose.distance_max_m >= s.query_pose.distance_min_m && s.query_pose.distance_max_m <= 20))
    fail("query distance range must satisfy 0.1 <= min <= max <= 20 m");
  if (!(s.query_pose.off_axis_fov >= 0 && s.query_pose.off_axis_fov < 0.5f)) fail("off-axis share must be in [0, 0.5)");
  if (!(s.view_distance_min_m >= 0.1f && s.view_distance_max_m >= s.view_distance_min_m && s.view_distance_max_m <= 20))
    fail("view distance range must satisfy 0.1 <= min <= max <= 20 m");
  if (s.min_query_points < 1) fail("min query points must be >= 1");
  if (s.max_pose_attempts < 1) fail("max pose attempts must be >= 1");
  if (!(s.occluder_size_min_m > 0 && s.occluder_size_max_m >= s.occluder_size_min_m)) fail("occluder size range must satisfy 0 < min <= max");
  if (!(s.occluder_gap_min_m >= 0 && s.occluder_gap_max_m >= s.occluder_gap_min_m)) fail("occluder gap range must satisfy 0 <= min <= max");
  if (!(s.hidden_min >= 0 && s.hidden_max >= s.hidden_min && s.hidden_max < 1)) fail("hidden share range must satisfy 0 <= min <= max < 1");
  if (!(s.model_crop_margin_m >= 0)) fail("model crop margin must be >= 0");
  if (s.model_filter != "none" && s.model_filter != "edges") fail("unknown model filter '" + s.model_filter + "' (none or edges)");
}

float meshSize(const ScanSpec& spec, const std::string& name) {
  const double u = double(streamSeed(spec.seed, "size/" + name) >> 11) * (1.0 / 9007199254740992.0);
  return float(spec.size_min_m + (spec.size_max_m - spec.size_min_m) * u);
}

/// Points of each enrolled object's reference surface (reference/<object>.pcd).
constexpr std::size_t kReferencePoints = 20000;

ScanSummary generateScanDataset(const ScanSpec& spec, const std::string& out_dir, bool overwrite, const ProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  validateSpec(spec);
  std::vector<Object> objects = loadObjects(spec);  // before touching the output: a missing mesh fails early
  const fs::path out(out_dir);
  prepareOutput(out, overwrite);
  for (const Object& o : objects) {
    if (!o.enrolled) continue;
    std::error_code ec;
    fs::create_directories(out / "models" / o.name, ec);
    if (ec) throw Error(ErrorCode::Io, "cannot create '" + (out / "models" / o.name).string() + "': " + ec.message());
    // The object's true surface in its frame, for the evaluator's diameter and symmetries: the model views hold
    // the sensor's mixed pixels, which stretch the one and break the others.
    datagen::writePcdBinary((out / "reference" / (o.name + ".pcd")).string(),
                            datagen::sampleMeshSurface(o.shape->mesh(), kReferencePoints));
  }

  const Generator gen(spec, objects, out);
  const std::vector<Task> tasks = gen.plan();
  std::vector<Result> results(tasks.size());
  std::atomic<std::size_t> done{0};
  std::mutex mutex;
  std::exception_ptr failure;
  tbb::parallel_for(std::size_t(0), tasks.size(), [&](std::size_t i) {
    try {
      results[i] = gen.run(tasks[i]);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
    }
    const std::size_t n = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(mutex);
      progress(n, tasks.size());
    }
  });
  if (failure) std::rethrow_exception(failure);

  ScanSummary summary;
  std::string truth = "id,object,tx,ty,tz,qx,qy,qz,qw\n";
  std::string meta = "id,object,shape,sensor,water,distance_m,occluder,hidden_share,points\n";
  Aabb crop;
  nlohmann::json query_boxes = nlohmann::json::object();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const Task& t = tasks[i];
    const Result& r = results[i];
    summary.points_written += r.points;
    if (t.model_view) {
      ++summary.model_views;
      continue;
    }
    const Object& o = objects[std::size_t(t.object)];
    ++summary.queries;
    summary.unknown_queries += !o.enrolled;
    summary.occluded_queries += t.occluded;
    const std::string label = o.enrolled ? o.name : "unknown";
    const PoseTQ pose = toPoseTQ(r.T_camera_object.cast<double>());  // canonical sign: qw >= 0
    truth += t.id + "," + label;
    for (int k = 0; k < 3; ++k) truth += "," + fmt("%.6f", pose.t[k]);
    truth += "," + fmt("%.8f", pose.q.x()) + "," + fmt("%.8f", pose.q.y()) + "," + fmt("%.8f", pose.q.z()) + "," + fmt("%.8f", pose.q.w()) + "\n";
    meta += t.id + "," + label + "," + o.name + "," + spec.sensor + "," + spec.water + "," +
            fmt("%.4f", r.T_camera_object.translation().norm()) + "," + occluderName(r.occluder) + "," +
            fmt("%.3f", r.hidden_share) + "," + std::to_string(r.points) + "\n";
    const Aabb box = boxInCamera(o.box, r.T_camera_object);
    crop.min = crop.min.cwiseMin(box.min);
    crop.max = crop.max.cwiseMax(box.max);
    query_boxes[t.id] = boxJson(box, 0.02f);
  }
  summary.model_objects = std::size_t(std::count_if(objects.begin(), objects.end(), [](const Object& o) { return o.enrolled; }));

  writeText(out / "queries.csv", truth);
  writeText(out / "meta.csv", meta);
  nlohmann::json j;
  if (crop.valid()) j["crop_box"] = boxJson(crop, 0.03f);
  j["query_crop_boxes"] = query_boxes;
  nlohmann::json objects_json = nlohmann::json::object();
  for (const Object& o : objects) {
    const Eigen::Vector3f e = o.box.size();
    objects_json[o.name] = {{"enrolled", o.enrolled}, {"source", o.path}, {"symmetry", "unknown"},
                            {"extent_m", {num(e.x()), num(e.y()), num(e.z())}}};
  }
  j["objects"] = objects_json;
  nlohmann::json g;
  g["tool"] = "objrec-scansim";
  g["preset"] = spec.preset;
  g["seed"] = spec.seed;
  g["meshes_dir"] = spec.meshes_dir;
  g["objects"] = spec.objects;
  g["unknown_objects"] = spec.unknown;
  g["views"] = spec.views;
  g["frames"] = spec.frames;
  g["queries"] = spec.queries;
  g["unknown_fraction"] = num(spec.unknown_fraction);
  g["occluder_fraction"] = num(spec.occluder_fraction);
  g["mesh_size_m"] = {num(spec.size_min_m), num(spec.size_max_m)};
  g["query_distance_m"] = {num(spec.query_pose.distance_min_m), num(spec.query_pose.distance_max_m)};
  g["query_off_axis_fov"] = num(spec.query_pose.off_axis_fov);
  g["view_distance_m"] = {num(spec.view_distance_min_m), num(spec.view_distance_max_m)};
  g["min_query_points"] = spec.min_query_points;
  g["occluder_size_m"] = {num(spec.occluder_size_min_m), num(spec.occluder_size_max_m)};
  g["occluder_gap_m"] = {num(spec.occluder_gap_min_m), num(spec.occluder_gap_max_m)};
  g["hidden_share"] = {num(spec.hidden_min), num(spec.hidden_max)};
  g["model_crop_margin_m"] = num(spec.model_crop_margin_m);
  g["model_filter"] = spec.model_filter;
  g["sensor"] = sensorJson(gen.sensor());
  g["query_water"] = waterJson(gen.water());
  g["model_water"] = "none";
  j["generator"] = g;
  writeText(out / "dataset.json", j.dump(2) + "\n");
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

std::vector<std::string> presetNames() {
  return {"heldout", "heldout-structured", "heldout-water1", "heldout-water2", "heldout-water3", "tiny"};
}

ScanSpec presetSpec(const std::string& name) {
  ScanSpec s;
  s.preset = name;
  if (name == "heldout") return s;
  if (name == "heldout-structured") {
    s.sensor = "structured";
  } else if (name == "heldout-water1" || name == "heldout-water2" || name == "heldout-water3") {
    s.water = name.substr(std::string("heldout-").size());
  } else if (name == "tiny") {
    s.objects = {"bull", "mushroom", "pig"};
    s.unknown = {"blobby"};
    s.views = 2;
    s.queries = 12;
  } else {
    std::string list;
    for (const auto& n : presetNames()) list += (list.empty() ? "" : ", ") + n;
    throw Error(ErrorCode::InvalidInput, "unknown preset '" + name + "' (" + list + ")");
  }
  return s;
}

}  // namespace objrec::scansim
