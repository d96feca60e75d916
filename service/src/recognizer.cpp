// The recogniser's top level, step by step as in paper 003: cluster extraction (section III), then per cluster
// registration against candidate model views (Algorithm 1) and the choice of the best model (Algorithm 2),
// with a shortlist in front and a two-sided verification behind.
#include "objrec/recognizer.hpp"

#include "model_index.hpp"
#include "objrec/error.hpp"
#include "pipeline.hpp"
#include "primitives.hpp"
#include "stages/stages.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <sstream>
#include <thread>

namespace objrec {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// A cluster's answer plus what the grouping step needs: the best object and its alignment (accepted or not).
struct ClusterOutcome {
  ClusterResult result;
  const ObjectModel* object = nullptr;
  Eigen::Isometry3f T_object_work = Eigen::Isometry3f::Identity();
  pipeline::ClusterIndices points;  ///< scene points of the cluster
  std::size_t cluster_index = 0;    ///< seeds its random streams
};

// What one request matches a cluster against: the views' objects (unless the request named only primitives) and
// the enrolled primitives it allows.
struct Targets {
  bool views = true;                              ///< run the view pipeline (the library has views the request allows)
  std::vector<const ObjectModel*> objects;        ///< objects the request allows (empty: all)
  std::vector<const NamedPrimitive*> primitives;  ///< primitives to test (empty: none)
};

// Section IV for one cluster: the stages of stages/stages.hpp, in order, until one ends the cluster; then the
// enrolled primitives, which compete with the view-based answer (primitives.hpp).
ClusterOutcome recognizeCluster(const pipeline::ClusterIndices& points, std::size_t cluster_index, const pipeline::Scene& scene,
                                const PointIndex& scene_index, const ModelLibrary& library,
                                const RecognitionParams& params, const Targets& targets,
                                const pipeline::Deadline& deadline) {
  ClusterOutcome outcome;
  if (targets.views) {
    const auto run = [&](const RecognitionParams& p, ClusterOutcome& o) {
      pipeline::ClusterJob job(points, cluster_index, scene, scene_index, library, p, targets.objects, deadline);
      const bool described = pipeline::describe(job);
      if (described && pipeline::shortlist(job)) {
        pipeline::align(job);
        if (pipeline::selectPoses(job)) {
          pipeline::refine(job);
          pipeline::resolveAmbiguity(job);
          pipeline::decide(job);
          o.object = job.hypotheses.front().object;
          o.T_object_work = job.hypotheses.front().alignment.T_object_work;
        }
      }
      o.result = std::move(job.result);
      return described;
    };
    const bool described = run(params, outcome);
    // A rejected cluster is aligned once more against more views of each shortlisted object, with other random
    // streams; the second answer replaces the first only when it is accepted, so the cost falls on hard clusters.
    if (described && !outcome.result.valid && params.shortlist.retry_views_per_object > 0) {
      RecognitionParams again = params;
      again.shortlist.views_per_object = params.shortlist.retry_views_per_object;
      if (params.ransac.retry_iterations > 0) again.ransac.max_iterations = params.ransac.retry_iterations;
      again.ransac.seed = pipeline::mix(params.ransac.seed ^ 0x5265747279ull);
      ClusterOutcome second;
      run(again, second);
      StageTimings both = second.result.timings;
      both += outcome.result.timings;
      if (second.result.valid) outcome = std::move(second);
      outcome.result.timings = both;
    }
  } else {
    Points3f work;
    for (std::uint32_t i : points) work.push_back(scene.points[i]);
    outcome.result.cluster_size = points.size();
    outcome.result.cluster_centroid = scene.T_sensor_work * centroid(work);
    transformInPlace(work, scene.T_sensor_work);
    outcome.result.cluster_box = bounds(work);
    outcome.result.reason = library.views().empty() ? "the model database holds no views" : "the request allows no view-based object";
  }
  if (!targets.primitives.empty()) {
    pipeline::checkDeadline(deadline, "primitives");
    if (auto answer = pipeline::matchPrimitives(points, cluster_index, scene, scene_index, targets.primitives, params,
                                                outcome.result.timings))
      if (pipeline::competeWithViews(outcome.result, std::move(*answer), params.primitives)) outcome.object = nullptr;
  }
  outcome.points = points;
  outcome.cluster_index = cluster_index;
  return outcome;
}

// Share of `points` (work frame) within `distance` of `object` placed at T_object_work.
double explainedShare(const Points3f& points, const ObjectModel& object, const Eigen::Isometry3f& T_object_work, float distance) {
  if (points.empty()) return 0;
  std::size_t hit = 0;
  for (const auto& p : points) hit += object.index->fused->anyWithin(T_object_work * p, distance) ? 1 : 0;
  return double(hit) / double(points.size());
}

// Indices of the outcomes that `take` selects, best score first (ties keep cluster order).
template <typename Take>
std::vector<std::size_t> byScore(const std::vector<ClusterOutcome>& outcomes, const Take& take) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < outcomes.size(); ++i)
    if (take(outcomes[i])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return outcomes[a].result.score > outcomes[b].result.score;
  });
  return order;
}

// Removes the items whose flag is set, keeping the order of the others.
template <typename T>
void eraseMarked(std::vector<T>& items, const std::vector<char>& marked) {
  std::vector<T> kept;
  kept.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i)
    if (!marked[i]) kept.push_back(std::move(items[i]));
  items.swap(kept);
}

// An occluder in front of an object can split its visible surface into clusters that are each too small to be
// accepted. A rejected cluster whose best pose explains other rejected clusters is recognised again with them,
// and the joined answer replaces the parts only when it is accepted. Clusters are taken in decreasing score order.
template <typename Recognize>
void joinFragments(std::vector<ClusterOutcome>& outcomes, std::vector<Points3f>& clusters, const Recognize& recognize,
                   float distance, float min_share, std::size_t& merged) {
  const std::vector<std::size_t> order =
      byScore(outcomes, [](const ClusterOutcome& o) { return !o.result.valid && o.object != nullptr; });
  std::vector<char> joined(outcomes.size(), 0);
  for (std::size_t i : order) {
    if (joined[i]) continue;
    const ClusterOutcome& part = outcomes[i];
    std::vector<std::size_t> partners;
    for (std::size_t j = 0; j < outcomes.size(); ++j)
      if (j != i && !joined[j] && !outcomes[j].result.valid &&
          explainedShare(clusters[j], *part.object, part.T_object_work, distance) >= min_share)
        partners.push_back(j);
    if (partners.empty()) continue;
    pipeline::ClusterIndices points = part.points;
    Points3f work = clusters[i];
    for (std::size_t j : partners) {
      points.insert(points.end(), outcomes[j].points.begin(), outcomes[j].points.end());
      work.insert(work.end(), clusters[j].begin(), clusters[j].end());
    }
    ClusterOutcome whole = recognize(points, part.cluster_index);
    if (!whole.result.valid) continue;
    outcomes[i] = std::move(whole);
    clusters[i] = std::move(work);
    for (std::size_t j : partners) joined[j] = 1;
    merged += partners.size();
  }
  eraseMarked(outcomes, joined);
  eraseMarked(clusters, joined);
}

// Euclidean clustering splits an object whose visible parts are apart in depth (a drill's grip behind its
// body). A cluster that a better detection's model already explains is a part of that object: it is merged into
// it instead of being reported on its own. Detections are taken in decreasing score order.
void groupExplainedClusters(std::vector<ClusterOutcome>& outcomes, const std::vector<Points3f>& clusters,
                            const Eigen::Isometry3f& T_sensor_work, float distance, float min_share, std::size_t& merged) {
  const std::vector<std::size_t> order = byScore(outcomes, [](const ClusterOutcome&) { return true; });
  std::vector<char> absorbed(outcomes.size(), 0);
  for (std::size_t i : order) {
    ClusterOutcome& host = outcomes[i];
    if (absorbed[i] || !host.result.valid || !host.object) continue;  // a primitive's answer absorbs nothing
    for (std::size_t j = 0; j < outcomes.size(); ++j) {
      if (j == i || absorbed[j]) continue;
      if (explainedShare(clusters[j], *host.object, host.T_object_work, distance) < min_share) continue;
      absorbed[j] = 1;
      ++merged;
      Points3f part = clusters[j];
      transformInPlace(part, T_sensor_work);
      const Aabb box = bounds(part);
      const double n0 = double(host.result.cluster_size), n1 = double(part.size());
      host.result.cluster_centroid = ((host.result.cluster_centroid.cast<double>() * n0 + centroid(part).cast<double>() * n1) / (n0 + n1)).cast<float>();
      host.result.cluster_size += part.size();
      host.result.cluster_box.min = host.result.cluster_box.min.cwiseMin(box.min);
      host.result.cluster_box.max = host.result.cluster_box.max.cwiseMax(box.max);
    }
  }
  eraseMarked(outcomes, absorbed);
}

}  // namespace

Recognizer::Recognizer(RecognitionParams params, std::shared_ptr<const ModelLibrary> library)
    : params_(std::move(params)), library_(std::move(library)) {
  if (!library_) throw Error(ErrorCode::Internal, "Recognizer needs a model library");
  if (params_.threads <= 0) params_.threads = int(std::max(1u, std::thread::hardware_concurrency()));
}

void Recognizer::setLibrary(std::shared_ptr<const ModelLibrary> library) {
  if (!library) throw Error(ErrorCode::Internal, "Recognizer::setLibrary: null library");
  std::atomic_store(&library_, std::move(library));
}

std::shared_ptr<const ModelLibrary> Recognizer::library() const { return std::atomic_load(&library_); }

RecognitionOutput Recognizer::recognize(const PointCloud& cloud, const RequestOptions& options) const {
  const auto t_start = Clock::now();
  const std::shared_ptr<const ModelLibrary> library = this->library();  // one snapshot for the whole request

  // Per-request overrides.
  RecognitionParams params = params_;
  if (options.T_world_sensor) {
    params.preprocess.use_world_transform = true;
    params.preprocess.T_world_sensor = *options.T_world_sensor;
  }
  if (options.crop_box) {
    if (!options.crop_box->valid()) throw Error(ErrorCode::InvalidInput, "crop box has min > max");
    params.preprocess.crop_enabled = true;
    params.preprocess.crop_min = options.crop_box->min;
    params.preprocess.crop_max = options.crop_box->max;
  }
  if (options.accept_threshold) params.scoring.accept_threshold = *options.accept_threshold;
  if (options.remove_plane) params.preprocess.remove_plane = *options.remove_plane;
  Targets targets;
  for (const std::string& name : options.candidate_objects) {
    if (const ObjectModel* o = library->findObject(name)) {
      targets.objects.push_back(o);
    } else if (const NamedPrimitive* p = library->findPrimitive(name)) {
      targets.primitives.push_back(p);
    } else {
      std::string known;
      for (const auto& obj : library->objects()) known += (known.empty() ? "" : ", ") + obj->name;
      for (const auto& prim : library->primitives()) known += (known.empty() ? "" : ", ") + prim.object;
      throw Error(ErrorCode::NotFound, "unknown object '" + name + "'; enrolled objects: " + (known.empty() ? "(none)" : known));
    }
  }
  // No candidate list: every object and primitive. A list naming only primitives: no view pipeline.
  targets.views = !library->views().empty() && (options.candidate_objects.empty() || !targets.objects.empty());
  if (options.candidate_objects.empty())
    for (const NamedPrimitive& p : library->primitives()) targets.primitives.push_back(&p);
  if (!params.primitives.enabled) targets.primitives.clear();

  RecognitionOutput out;
  out.catalogue_version = library->catalogueVersion();
  out.frame_id = cloud.frame_id;

  // Section III: object cluster extraction.
  auto t = Clock::now();
  pipeline::Scene scene = pipeline::prepareScene(cloud, params.preprocess, params.input);
  out.input_points = scene.input_points;
  out.finite_points = scene.finite_points;
  out.low_confidence_points = scene.doubtful_points;
  pipeline::smoothNoisySurfaces(scene, params.preprocess);
  pipeline::addSceneNormals(scene, params.features);  // once for all clusters
  pipeline::removeVeils(scene, params.preprocess);
  out.depth_noise_m = scene.depth_noise;
  out.smoothed = scene.smoothed;
  const std::vector<pipeline::ClusterIndices> clusters = pipeline::extractClusters(scene, params.preprocess, &out.dropped_clusters);
  std::vector<Points3f> cluster_points;
  for (const auto& c : clusters) {
    cluster_points.emplace_back();
    for (std::uint32_t i : c) cluster_points.back().push_back(scene.points[i]);
  }
  out.timings.preprocess_ms = msSince(t);
  pipeline::checkDeadline(options.deadline, "cluster extraction");

  // Section IV: recognition of each cluster. Coverage is judged against the whole scene, so that a model
  // whose parts fell into separate clusters is credited with them.
  const PointIndex scene_index(scene.points);
  std::vector<ClusterOutcome> outcomes;
  for (std::size_t c = 0; c < clusters.size(); ++c)
    outcomes.push_back(recognizeCluster(clusters[c], c, scene, scene_index, *library, params, targets, options.deadline));
  if (params.grouping.join_fragments && clusters.size() > 1 && targets.views) {
    const auto recognize = [&](const pipeline::ClusterIndices& points, std::size_t index) {
      return recognizeCluster(points, index, scene, scene_index, *library, params, targets, options.deadline);
    };
    joinFragments(outcomes, cluster_points, recognize, params.scoring.inlier_distance,
                  params.grouping.min_explained_share, out.merged_clusters);
  }
  groupExplainedClusters(outcomes, cluster_points, scene.T_sensor_work, params.scoring.inlier_distance,
                         params.grouping.min_explained_share, out.merged_clusters);
  for (ClusterOutcome& o : outcomes) {
    ClusterResult& r = o.result;
    r.timings.preprocess_ms = out.timings.preprocess_ms / double(clusters.size());
    r.timings.total_ms = r.timings.stagesMs();
    StageTimings stages = r.timings;
    stages.preprocess_ms = stages.total_ms = 0;  // the request's own
    out.timings += stages;
    out.clusters.push_back(std::move(r));
  }
  out.timings.total_ms = msSince(t_start);
  return out;
}

}  // namespace objrec
