// Enrolment on top of the store: building views (view_builder.hpp), registering them to an object's enrolled
// views with the recogniser, importing dataset folders, re-indexing and checking descriptors.
#include "objrec/enrolment.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/model.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/search.hpp"
#include "objrec/view_builder.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <utility>

namespace objrec {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

std::string label(const std::string& object, const std::string& view) { return "'" + object + "/" + view + "'"; }

int resolveJobs(int jobs, std::size_t work) {
  std::size_t n = jobs > 0 ? std::size_t(jobs) : std::max<std::size_t>(1, std::thread::hardware_concurrency());
  return int(std::max<std::size_t>(1, std::min(n, work)));
}

// Runs build(i) for i in [0, n) on `jobs` worker threads and consume(i, result) on the calling thread in index
// order, as results become ready; consume returns false to stop early. Workers take indices in increasing order
// and stay at most a few items ahead of the consumer, so memory stays bounded. An exception thrown by build(i)
// is rethrown on the calling thread when item i is consumed; an exception from consume stops the workers and
// propagates. (Plain threads rather than tbb::parallel_for: the consumer needs items in order, and the range
// splitting of parallel_for would build far-apart items first.)
template <class T, class Build, class Consume>
void orderedParallel(std::size_t n, int jobs, Build build, Consume consume) {
  if (n == 0) return;
  jobs = resolveJobs(jobs, n);
  if (jobs <= 1) {
    for (std::size_t i = 0; i < n; ++i)
      if (!consume(i, build(i))) return;
    return;
  }
  struct Slot {
    std::optional<T> value;
    std::exception_ptr error;
    bool ready = false;
  };
  std::vector<Slot> slots(n);
  std::mutex mutex;
  std::condition_variable cv;
  std::size_t next = 0, consumed = 0;
  bool stop = false;
  const std::size_t window = std::size_t(jobs) * 4;

  auto worker = [&] {
    for (;;) {
      std::size_t i;
      {
        std::unique_lock<std::mutex> lock(mutex);
        cv.wait(lock, [&] { return stop || next >= n || next < consumed + window; });
        if (stop || next >= n) return;
        i = next++;
      }
      Slot s;
      try {
        s.value.emplace(build(i));
      } catch (...) {
        s.error = std::current_exception();
      }
      s.ready = true;
      {
        std::lock_guard<std::mutex> lock(mutex);
        slots[i] = std::move(s);
      }
      cv.notify_all();
    }
  };

  std::vector<std::thread> threads;
  auto finish = [&] {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stop = true;
    }
    cv.notify_all();
    for (auto& t : threads) t.join();
  };
  try {
    for (int k = 0; k < jobs; ++k) threads.emplace_back(worker);
    for (std::size_t i = 0; i < n; ++i) {
      Slot s;
      {
        std::unique_lock<std::mutex> lock(mutex);
        cv.wait(lock, [&] { return slots[i].ready; });
        s = std::move(slots[i]);
        slots[i] = Slot{};
        consumed = i + 1;
      }
      cv.notify_all();
      if (s.error) std::rethrow_exception(s.error);
      if (!consume(i, std::move(*s.value))) break;
    }
  } catch (...) {
    finish();
    throw;
  }
  finish();
}

// The first plausible PCD VIEWPOINT among the frames, else unknown (NaN).
Eigen::Vector3f viewpointOfFrames(const std::vector<PointCloud>& frames) {
  for (const auto& f : frames) {
    const Eigen::Vector3f v = viewpointOf(f);
    if (v.allFinite()) return v;
  }
  return Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
}

// A stand-in sensor position for a view whose viewpoint is unknown: in front of the surface, along the mean of
// the normals oriented away from the centroid (for a partial view, roughly towards the sensor that saw it).
Eigen::Vector3f guessViewpoint(const Points3f& points, const FeatureParams& features) {
  const Points3f sampled = voxelFilter(points, features.voxel_size);
  const Eigen::Vector3f unknown = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  const Points3f normals = estimateNormals(sampled, features.normal_radius, unknown);
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& n : normals)
    if (n.allFinite()) mean += n;
  const Eigen::Vector3f c = centroid(sampled);
  const Eigen::Vector3f dir = mean.norm() > 1e-6f ? Eigen::Vector3f(mean.normalized()) : Eigen::Vector3f::UnitZ();
  const float distance = std::max(0.5f, 3.f * bounds(sampled).size().maxCoeff());
  return c + distance * dir;
}

// Registers the finite points of `frames` (any frame) to the enrolled views `reference` of one object with the
// recogniser, and returns where they lie in the object frame.
//
// The points are put in a pseudo-sensor frame looking from the viewpoint at the view and recognised with the
// object as the only candidate: once against the whole object, and once against each enrolled view alone.
// The recogniser refines only its best RANSAC alignment per object (icp.refine_candidates counts objects), and
// for a partial view that alignment is often the near-symmetric twin on the opposite view (a hammer turned
// over, a mug turned about its axis: measured fitness ~0.9, where the true pose explains 0.99 of the points
// but overlaps each single neighbour less). So every run's answer is scored here against all enrolled views
// together (paper 003 eq. 1 with scoring.inlier_distance) and the best one is kept.
ViewRegistration registerView(const std::string& object, const std::string& view, const std::vector<PointCloud>& frames,
                              const Eigen::Vector3f& viewpoint, const std::vector<ModelViewData>& reference,
                              const Config& config) {
  ViewRegistration reg;
  reg.reference_views = reference.size();
  Points3f points;
  for (const auto& f : frames)
    for (const auto& p : f.points)
      if (p.allFinite()) points.push_back(p);
  if (points.empty()) throw Error(ErrorCode::InvalidInput, "view " + label(object, view) + ": the frames hold no finite points");

  // The request is the view alone: no world transform, crop or plane removal from the service's config, and
  // every enrolled view of the object is a candidate (a new view may well exceed the object's enrolled extent).
  RecognitionParams params = config.recognition;
  params.preprocess.use_world_transform = false;
  params.preprocess.crop_enabled = false;
  params.preprocess.remove_plane = false;
  params.shortlist.enabled = false;
  const float voxel = params.features.voxel_size;
  const float delta = params.scoring.inlier_distance;

  // Pseudo-sensor frame S: origin at the viewpoint, z towards the view's centroid (the recogniser's visibility
  // test projects on z = 1 of the sensor frame).
  const Eigen::Vector3f c = centroid(points);
  Eigen::Vector3f eye = viewpoint.allFinite() ? viewpoint : guessViewpoint(points, params.features);
  if ((c - eye).norm() < 1e-3f) eye = guessViewpoint(points, params.features);
  const Eigen::Vector3f z = (c - eye).normalized();
  const Eigen::Vector3f x = z.unitOrthogonal();
  Eigen::Isometry3f T_input_sensor = Eigen::Isometry3f::Identity();
  T_input_sensor.linear().col(0) = x;
  T_input_sensor.linear().col(1) = z.cross(x);
  T_input_sensor.linear().col(2) = z;
  T_input_sensor.translation() = eye;
  PointCloud cloud;
  cloud.points = std::move(points);
  transformInPlace(cloud.points, T_input_sensor.inverse());
  cloud.width = std::uint32_t(cloud.points.size());

  // What every answer is scored against: all enrolled views together, and the view at the same resolution.
  Points3f merged;
  for (const auto& v : reference) merged.insert(merged.end(), v.cloud.points.begin(), v.cloud.points.end());
  const PointIndex enrolled(voxelFilter(merged, voxel));
  const Points3f probe = voxelFilter(cloud.points, voxel);
  if (probe.empty()) throw Error(ErrorCode::InvalidInput, "view " + label(object, view) + ": the frames hold no finite points");

  const std::string what = "registration of view " + label(object, view) + " to the " +
                           std::to_string(reg.reference_views) + " enrolled view(s) of '" + object + "'";
  RequestOptions options;
  options.candidate_objects = {object};
  options.accept_threshold = 0.f;  // the decision below is register_min_fitness, not the recogniser's threshold
  std::vector<std::vector<ModelViewData>> runs{reference};
  if (reference.size() > 1)
    for (const auto& v : reference) runs.push_back({v});
  std::string failure;
  bool found = false;
  std::size_t best_inliers = 0;
  for (auto& run : runs) {
    const Recognizer recognizer(params, ModelLibrary::build(std::move(run), params, 0));
    RecognitionOutput out;
    try {
      out = recognizer.recognize(cloud, options);
    } catch (const Error& e) {
      throw Error(e.code(), "registering view " + label(object, view) + ": " + e.what());
    }
    if (out.clusters.empty()) {
      failure = "no cluster of at least " + std::to_string(params.preprocess.cluster_min_points) + " points in the view";
      continue;
    }
    const ClusterResult& r = out.clusters.front();  // the largest cluster is the view
    if (r.best_candidate.empty()) {
      failure = r.reason;
      continue;
    }
    const Eigen::Isometry3f T_object_sensor = r.T_sensor_object.inverse().cast<float>();
    std::size_t inliers = 0;
    for (const auto& p : probe)
      if (enrolled.anyWithin(T_object_sensor * p, delta)) ++inliers;
    if (!found || inliers > best_inliers) {
      found = true;
      best_inliers = inliers;
      reg.fitness = double(inliers) / double(probe.size());
      reg.coverage = r.coverage;
      reg.T_object_input = (T_input_sensor.cast<double>() * r.T_sensor_object).inverse();
    }
  }
  if (!found) throw Error(ErrorCode::InvalidInput, what + " failed: " + failure + "; nothing was stored");
  if (reg.fitness < config.enrolment.register_min_fitness)
    throw Error(ErrorCode::InvalidInput,
                what + fmt(" reached fitness %.3f, below enrolment.register_min_fitness %.3f", reg.fitness,
                           config.enrolment.register_min_fitness) +
                    ": the view overlaps the enrolled views too little, or is not this object; nothing was stored");
  reg.performed = true;
  return reg;
}

bool sameDescriptors(const std::vector<FpfhSet>& a, const std::vector<FpfhSet>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].radius != b[i].radius || a[i].keypoints != b[i].keypoints || a[i].values != b[i].values) return false;
  return true;
}

bool voxelDiffers(float stored, float configured) { return std::abs(stored - configured) > 0.01f * configured; }

std::string voxelWarning(const std::string& object, const std::string& view, float stored, float configured) {
  return "view " + label(object, view) + fmt(" was filtered at %.4g m voxels but the config uses %.4g m", stored, configured) +
         "; re-enrol it from its frames for best results";
}

// One model file of a dataset.
struct ModelFile {
  std::string object, view;
  std::vector<fs::path> paths;  // more than one: the same view as .pcd and .ply
};

std::vector<ModelFile> findModelFiles(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw Error(ErrorCode::NotFound, "dataset folder '" + dir + "' does not exist");
  if (!fs::is_directory(dir, ec)) throw Error(ErrorCode::InvalidInput, "dataset '" + dir + "' is not a folder");
  const fs::path models = fs::path(dir) / "models";
  if (!fs::is_directory(models, ec))
    throw Error(ErrorCode::NotFound, "dataset folder '" + dir +
                                         "' has no models/ folder (expected models/<object>/<view>.pcd|.ply, see "
                                         "docs/dataset-format.md)");
  std::map<std::pair<std::string, std::string>, std::vector<fs::path>> found;
  try {
    for (const auto& obj : fs::directory_iterator(models)) {
      if (!obj.is_directory()) continue;
      const std::string object = obj.path().filename().string();
      for (const auto& f : fs::directory_iterator(obj.path())) {
        if (!f.is_regular_file()) continue;
        std::string ext = f.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
        if (ext != ".pcd" && ext != ".ply") continue;  // other files in a dataset are ignored by contract
        found[{object, f.path().stem().string()}].push_back(f.path());
      }
    }
  } catch (const fs::filesystem_error& e) {
    throw Error(ErrorCode::Io, "cannot list '" + models.string() + "': " + e.code().message());
  }
  if (found.empty())
    throw Error(ErrorCode::InvalidInput, "no model views found under '" + models.string() +
                                             "' (expected models/<object>/<view>.pcd|.ply)");
  std::vector<ModelFile> files;
  for (auto& [key, paths] : found) {
    std::sort(paths.begin(), paths.end());
    files.push_back({key.first, key.second, std::move(paths)});
  }
  return files;  // std::map order: sorted by (object, view) byte-wise
}

}  // namespace

PointCloud loadCloudChecked(const std::string& path, const InputLimits& limits) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  std::error_code ec;
  if (ext == ".pcd" && fs::is_regular_file(path, ec)) {
    // The header is text up to the DATA line; PCL 1.13 dereferences the first field without checking there is one.
    std::ifstream in(path, std::ios::binary);
    bool fields = false;
    std::string line;
    for (int n = 0; n < 64 && std::getline(in, line); ++n) {
      std::istringstream words(line);
      std::string key, first;
      words >> key;
      if (key == "FIELDS" && (words >> first)) fields = true;
      if (key == "DATA") break;
    }
    if (!fields)
      throw Error(ErrorCode::InvalidInput, "cloud file '" + path + "' is not a PCD file (no FIELDS line in its header)");
  }
  return loadCloud(path, limits);
}

Enroller::Enroller(ModelDatabase& db, Config config) : db_(db), config_(std::move(config)) { validateConfig(config_); }

AddViewResult Enroller::addView(const std::string& object, const std::string& view, const std::vector<PointCloud>& frames,
                                const std::string& source, const std::optional<Eigen::Vector3f>& viewpoint,
                                IfViewExists if_exists) {
  if (object.empty()) throw Error(ErrorCode::InvalidInput, "the object name is empty");
  if (view.empty()) throw Error(ErrorCode::InvalidInput, "the view name is empty");
  if (frames.empty()) throw Error(ErrorCode::InvalidInput, "view " + label(object, view) + ": no frames given");
  if (viewpoint && !viewpoint->allFinite())
    throw Error(ErrorCode::InvalidInput, "view " + label(object, view) + ": the viewpoint is not finite");

  // The object's views: does this one exist already, and what would a registration align to?
  std::vector<ViewInfo> existing;
  try {
    existing = db_.listViews(object);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::NotFound) throw;
  }
  AddViewResult result;
  for (const auto& v : existing)
    if (v.name == view) result.replaced = true;
  if (result.replaced && if_exists == IfViewExists::Fail)
    throw Error(ErrorCode::InvalidInput, "view " + label(object, view) + " already exists; replace it or choose another name");

  Eigen::Vector3f eye = viewpoint ? *viewpoint : viewpointOfFrames(frames);
  std::vector<PointCloud> in_object;
  const std::vector<PointCloud>* use = &frames;
  if (config_.enrolment.register_to_object) {
    std::vector<ModelViewData> reference;
    for (const auto& v : existing)
      if (v.name != view) reference.push_back(db_.getView(v.id));  // a view being replaced is no reference
    if (!reference.empty()) {
      result.registration = registerView(object, view, frames, eye, reference, config_);
      const Eigen::Isometry3f T = result.registration.T_object_input.cast<float>();
      in_object = frames;
      for (auto& f : in_object) {
        transformInPlace(f.points, T);
        if (f.sensor_origin) f.sensor_origin = T * *f.sensor_origin;
      }
      if (eye.allFinite()) eye = T * eye;
      use = &in_object;
    }
  }

  ModelViewData data;
  try {
    data = buildView(*use, eye, config_.enrolment, config_.recognition.features);
  } catch (const Error& e) {
    throw Error(e.code(), "view " + label(object, view) + ": " + e.what());
  }
  data.object = object;
  data.name = view;
  data.source = source;
  result.points = data.cloud.size();
  result.view_id = db_.addView(data, if_exists);
  return result;
}

ImportReport Enroller::importDataset(const std::string& dir, const ImportOptions& options,
                                     const ImportProgressFn& progress) {
  const auto t0 = Clock::now();
  const std::vector<ModelFile> files = findModelFiles(dir);
  ImportReport report;
  report.files = files.size();

  std::set<std::pair<std::string, std::string>> stored;
  for (const auto& o : db_.listObjects())
    for (const auto& v : db_.listViews(o.name)) stored.insert({o.name, v.name});

  ImportProgress p;
  p.total = files.size();
  auto tick = [&](const std::string& file) {
    ++p.done;
    p.imported = report.imported;
    p.skipped = report.skipped;
    p.failed = report.errors.size();
    p.file = file;
    p.elapsed_s = secondsSince(t0);
    if (progress) progress(p);
  };

  // Skipped views are decided up front (cheap); the others are built in parallel and stored in file order.
  std::vector<const ModelFile*> work;
  for (const auto& f : files) {
    if (!options.replace && stored.count({f.object, f.view})) {
      ++report.skipped;
      tick(f.paths.front().string());
    } else {
      work.push_back(&f);
    }
  }

  struct Built {
    std::optional<ModelViewData> view;
    std::optional<ImportIssue> issue;
  };
  auto build = [&](std::size_t i) {
    const ModelFile& f = *work[i];
    Built b;
    ImportIssue issue{f.paths.front().string(), f.object, f.view, ErrorCode::InvalidInput, ""};
    if (f.paths.size() > 1) {
      issue.message = "view " + label(f.object, f.view) + " is given twice: '" + f.paths[0].string() + "' and '" +
                      f.paths[1].string() + "'; keep one of them";
      b.issue = issue;
      return b;
    }
    try {
      const PointCloud cloud = loadCloudChecked(issue.file, config_.recognition.input);
      ModelViewData v = buildView({cloud}, viewpointOf(cloud), config_.enrolment, config_.recognition.features);
      v.object = f.object;
      v.name = f.view;
      std::error_code ec;
      const fs::path abs = fs::absolute(f.paths.front(), ec);
      v.source = (ec ? f.paths.front() : abs.lexically_normal()).string();
      b.view = std::move(v);
    } catch (const Error& e) {
      issue.code = e.code();
      issue.message = e.what();
      // loadCloud's messages name the file; buildView's do not.
      if (issue.message.find(issue.file) == std::string::npos) issue.message = "'" + issue.file + "': " + issue.message;
      b.issue = issue;
    } catch (const std::exception& e) {
      issue.code = ErrorCode::Internal;
      issue.message = "'" + issue.file + "': " + e.what();
      b.issue = issue;
    }
    return b;
  };
  auto consume = [&](std::size_t i, Built b) {
    const ModelFile& f = *work[i];
    if (b.view) {
      try {
        db_.addView(*b.view, options.replace ? IfViewExists::Replace : IfViewExists::Fail);
        ++report.imported;
        if (stored.count({f.object, f.view})) ++report.replaced;
      } catch (const Error& e) {
        // Unusable data (or a view added meanwhile by another process) is this file's problem; anything about
        // the database file itself would fail for every other view too, so it ends the import.
        if (e.code() != ErrorCode::InvalidInput) throw;
        b.issue = ImportIssue{f.paths.front().string(), f.object, f.view, e.code(),
                              "'" + f.paths.front().string() + "': " + e.what()};
      }
    }
    if (b.issue) report.errors.push_back(*b.issue);
    tick(f.paths.front().string());
    if (b.issue && options.stop_on_error) {
      report.stopped = true;
      return false;
    }
    return true;
  };
  orderedParallel<Built>(work.size(), options.jobs, build, consume);
  report.seconds = secondsSince(t0);
  return report;
}

void Enroller::exportView(const std::string& object, const std::string& view, const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (ext != ".pcd" && ext != ".ply")
    throw Error(ErrorCode::InvalidInput, "cannot export to '" + path + "': the file name must end in .pcd or .ply");
  const ModelViewData data = db_.getView(object, view);
  std::error_code ec;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw Error(ErrorCode::Io, "cannot export to '" + path + "': folder '" + parent.string() + "' does not exist");
  try {
    saveCloud(path, data.cloud.points, data.cloud.normals);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(ErrorCode::Io, "cannot write '" + path + "': " + e.what());
  }
}

ReindexReport Enroller::reindex(int jobs, const std::function<void(std::size_t, std::size_t)>& progress) {
  const auto t0 = Clock::now();
  ReindexReport report;
  std::vector<ModelViewData> views = db_.loadAllViews();
  const FeatureParams& features = config_.recognition.features;
  for (const auto& v : views)
    if (voxelDiffers(v.voxel_size, config_.enrolment.voxel_size))
      report.warnings.push_back(voxelWarning(v.object, v.name, v.voxel_size, config_.enrolment.voxel_size));

  // Each worker touches only views[i]; the calling thread reads it after the hand-over through the queue.
  auto build = [&](std::size_t i) {
    ModelViewData& v = views[i];
    const std::vector<FpfhSet> old_fpfh = std::move(v.fpfh);
    const std::vector<float> old_global = std::move(v.global_descriptor);
    computeViewDescriptors(v, features);
    return !(sameDescriptors(old_fpfh, v.fpfh) && old_global == v.global_descriptor);
  };
  auto consume = [&](std::size_t i, bool changed) {
    db_.replaceDescriptors(views[i].id, views[i].fpfh, views[i].global_descriptor, views[i].descriptor_signature);
    ++report.views;
    if (changed) ++report.changed;
    views[i] = ModelViewData{};  // free it
    if (progress) progress(i + 1, views.size());
    return true;
  };
  orderedParallel<bool>(views.size(), jobs, build, consume);
  report.seconds = secondsSince(t0);
  return report;
}

CheckReport Enroller::check() {
  CheckReport report;
  report.problems = db_.integrityCheck();
  const FeatureParams& features = config_.recognition.features;
  const int global_dim = globalDescriptorSize(features.fpfh_radii.size());
  for (const auto& o : db_.listObjects()) {
    if (o.primitive) continue;  // no views by design; integrityCheck validated its shape
    if (o.view_count == 0) report.warnings.push_back("object '" + o.name + "' has no views (remove it or add one)");
    for (const auto& v : db_.listViews(o.name)) {
      std::vector<std::string> missing;
      for (float r : features.fpfh_radii) {
        const bool has = std::any_of(v.descriptors.begin(), v.descriptors.end(), [&](const DescriptorInfo& d) {
          return d.kind == "fpfh" && std::abs(d.radius - r) <= 1e-6f;
        });
        if (!has) missing.push_back(fmt("FPFH at %.4g m", r));
      }
      const bool global = std::any_of(v.descriptors.begin(), v.descriptors.end(), [&](const DescriptorInfo& d) {
        return d.kind == "global" && d.dim == global_dim;
      });
      if (!global) missing.push_back("the global descriptor for " + std::to_string(features.fpfh_radii.size()) + " radii");
      if (!missing.empty()) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        report.warnings.push_back("view " + label(o.name, v.name) + " lacks " + list +
                                  " for the current config (recognition recomputes them at every start; run reindex)");
      }
      if (voxelDiffers(v.voxel_size, config_.enrolment.voxel_size))
        report.warnings.push_back(voxelWarning(o.name, v.name, v.voxel_size, config_.enrolment.voxel_size));
    }
  }
  return report;
}

}  // namespace objrec
