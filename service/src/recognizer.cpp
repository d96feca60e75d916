// The recogniser's top level, step by step as in paper 003: cluster extraction (section III), then per cluster
// registration against candidate model views (Algorithm 1) and the choice of the best model (Algorithm 2),
// with a shortlist in front and a two-sided verification behind.
#include "objrec/recognizer.hpp"

#include "model_index.hpp"
#include "objrec/acceptance.hpp"
#include "objrec/error.hpp"
#include "pipeline.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace objrec {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// splitmix64: independent, reproducible random streams per (cluster, view, radius).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Runs fn(i) for i in [0, n) on up to `threads` threads; each i writes only its own output slot, so the
// result does not depend on the thread count.
template <class Fn>
void parallelFor(std::size_t n, int threads, Fn&& fn) {
  if (threads <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute([&] { tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) { fn(i); }); });
}

std::string format(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

// One refined and verified hypothesis: a scored pose of one view's object.
struct Hypothesis : pipeline::ScoredPose {
  const ObjectModel* object = nullptr;
  const ModelView* view = nullptr;
};

// Higher score first; ties by fitness, then names and ids, so the winner never depends on evaluation order.
bool better(const Hypothesis& a, const Hypothesis& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.verification.fitness != b.verification.fitness) return a.verification.fitness > b.verification.fitness;
  if (a.object->name != b.object->name) return a.object->name < b.object->name;
  return a.view->data.id < b.view->data.id;
}

// Objects compete by the identity score of their best pose, and each object's poses by the decision score
// (see ScoringParams::unobserved_weight). Afterwards front() is the winner and each object's hypotheses
// are together, best pose first.
void rank(std::vector<Hypothesis>& hypotheses) {
  std::sort(hypotheses.begin(), hypotheses.end(), better);
  std::map<const ObjectModel*, double> identity;  // of each object's best pose (the first one seen)
  for (const Hypothesis& h : hypotheses) identity.emplace(h.object, h.identity_score);
  std::stable_sort(hypotheses.begin(), hypotheses.end(), [&](const Hypothesis& a, const Hypothesis& b) {
    const double ia = identity.at(a.object), ib = identity.at(b.object);
    if (ia != ib) return ia > ib;
    return a.object->name < b.object->name;
  });
}

// A cluster's answer plus what the grouping step needs: the winning object and its alignment.
struct ClusterOutcome {
  ClusterResult result;
  const ObjectModel* object = nullptr;
  Eigen::Isometry3f T_object_work = Eigen::Isometry3f::Identity();
};

ClusterOutcome recognizeCluster(const pipeline::ClusterIndices& points, std::size_t cluster_index, const pipeline::Scene& scene,
                                const PointIndex& scene_index, const ModelLibrary& library,
                                const RecognitionParams& params, const std::vector<const ObjectModel*>& allowed,
                                const pipeline::Deadline& deadline) {
  ClusterOutcome outcome;
  ClusterResult& result = outcome.result;
  const Eigen::Isometry3f T_sensor_work = scene.T_sensor_work;

  // Cluster features (Algorithm 1, line 5): voxel grid, normals towards the sensor, FPFH at each radius.
  // The seed's centroid shift (lines 1-2) is implicit: the rigid fits below centre both point sets.
  auto t = Clock::now();
  float context = 0;
  for (const auto& o : library.objects()) context = std::max(context, o->diameter);
  const pipeline::ClusterFeatures cluster =
      pipeline::describeCluster(points, scene, params.features, params.ransac, std::min(context, 0.5f),
                                params.scoring.noise_radius, params.shortlist.extent_trim);
  result.timings.features_ms = msSince(t);
  result.cluster_size = cluster.cloud.size();
  result.cluster_centroid = T_sensor_work * cluster.centroid;
  {
    Points3f in_sensor = cluster.cloud.points;
    transformInPlace(in_sensor, T_sensor_work);
    result.cluster_box = bounds(in_sensor);
  }
  if (cluster.cloud.size() < 3) {
    result.reason = "cluster has too few points with normals";
    return outcome;
  }
  pipeline::checkDeadline(deadline, "feature extraction");

  // Shortlist: global descriptor search plus size checks, instead of every view of the database.
  t = Clock::now();
  const std::vector<const ModelView*> candidates = pipeline::shortlistViews(cluster, library, params.shortlist, allowed);
  result.timings.shortlist_ms = msSince(t);
  result.shortlist_size = int(candidates.size());
  for (const ModelView* v : candidates) result.shortlist_objects.push_back(v->data.object);
  std::sort(result.shortlist_objects.begin(), result.shortlist_objects.end());
  result.shortlist_objects.erase(std::unique(result.shortlist_objects.begin(), result.shortlist_objects.end()),
                                 result.shortlist_objects.end());
  if (candidates.empty()) {
    result.reason = "no enrolled view is compatible with this cluster (size or descriptor)";
    return outcome;
  }

  // Algorithm 1, lines 4-11: for each candidate view and radius, a RANSAC initial alignment. (The seed keeps
  // the radius with the best one-sided fitness per view; here every alignment competes below on its two-sided
  // score, which picks poses better.)
  t = Clock::now();
  const std::size_t radii = params.features.fpfh_radii.size();
  std::vector<pipeline::Alignment> per_task(candidates.size() * radii);
  parallelFor(per_task.size(), params.threads, [&](std::size_t task) {
    pipeline::checkDeadline(deadline, "RANSAC alignment");
    const ModelView& view = *candidates[task / radii];
    const std::size_t r = task % radii;
    const std::uint64_t seed = mix(params.ransac.seed ^ mix(cluster_index * 1000003ull + std::uint64_t(view.data.id)) ^ mix(r));
    per_task[task] = pipeline::ransacAlign(cluster, r, view, *library.findObject(view.data.object), params.ransac,
                                           params.scoring.inlier_distance, seed);
  });
  result.timings.ransac_ms = msSince(t);
  pipeline::checkDeadline(deadline, "RANSAC alignment");

  // Algorithm 2: objects compete with their best alignments. The best few objects are refined by ICP
  // (Algorithm 1, line 12) against the object's fused model and verified in both directions, each with up to
  // `hypotheses_per_object` distinct poses: a flipped twin of the right pose often scores as well in RANSAC.
  struct Seedling {
    const ModelView* view;
    pipeline::Alignment alignment;
  };
  std::map<const ObjectModel*, std::vector<Seedling>> by_object;
  for (std::size_t task = 0; task < per_task.size(); ++task)
    if (per_task[task].valid) {
      const ModelView* view = candidates[task / radii];
      by_object[library.findObject(view->data.object)].push_back({view, per_task[task]});
    }
  const auto stronger = [](const Seedling& a, const Seedling& b) {
    if (a.alignment.score != b.alignment.score) return a.alignment.score > b.alignment.score;
    if (a.view->data.id != b.view->data.id) return a.view->data.id < b.view->data.id;
    return a.alignment.radius < b.alignment.radius;
  };
  std::vector<std::vector<Seedling>> objects_ranked;
  for (auto& [object, seeds] : by_object) {
    std::sort(seeds.begin(), seeds.end(), stronger);
    std::vector<Seedling> distinct;
    for (const Seedling& s : seeds) {
      bool same = false;
      for (const Seedling& d : distinct) {
        const Eigen::Isometry3f delta = s.alignment.T_object_work * d.alignment.T_object_work.inverse();
        same = same || (Eigen::AngleAxisf(delta.linear()).angle() < 0.17f && delta.translation().norm() < 0.01f);
      }
      if (!same) distinct.push_back(s);
      if (int(distinct.size()) >= std::max(1, params.icp.hypotheses_per_object)) break;
    }
    objects_ranked.push_back(std::move(distinct));
  }
  std::sort(objects_ranked.begin(), objects_ranked.end(),
            [&](const auto& a, const auto& b) { return stronger(a.front(), b.front()); });
  if (objects_ranked.size() > std::size_t(std::max(1, params.icp.refine_candidates)))
    objects_ranked.resize(std::size_t(params.icp.refine_candidates));
  std::vector<Seedling> ranked;
  for (const auto& seeds : objects_ranked) ranked.insert(ranked.end(), seeds.begin(), seeds.end());
  if (ranked.empty()) {
    result.reason = "RANSAC found no alignment with any candidate view";
    return outcome;
  }

  const pipeline::DepthBuffer scene_depth =
      pipeline::sceneDepthFor(scene, cluster, params.scoring, params.features.voxel_size);
  std::vector<Hypothesis> hypotheses(ranked.size());
  std::vector<double> icp_ms(ranked.size()), verify_ms(ranked.size());
  parallelFor(ranked.size(), params.threads, [&](std::size_t h) {
    pipeline::checkDeadline(deadline, "ICP refinement");
    Hypothesis& hyp = hypotheses[h];
    hyp.view = ranked[h].view;
    hyp.object = library.findObject(hyp.view->data.object);
    static_cast<pipeline::ScoredPose&>(hyp) =
        pipeline::refineAndScore(cluster, scene_index, scene_depth, *hyp.object, ranked[h].alignment, params,
                                 params.icp.screening_points, params.icp.screening_iterations, &icp_ms[h], &verify_ms[h]);
  });
  for (std::size_t h = 0; h < ranked.size(); ++h) {
    result.timings.icp_ms += icp_ms[h];
    result.timings.verify_ms += verify_ms[h];
  }
  rank(hypotheses);
  {
    // The winner of the screening gets the full ICP and is verified again.
    Hypothesis& best = hypotheses.front();
    static_cast<pipeline::ScoredPose&>(best) =
        pipeline::refineAndScore(cluster, scene_index, scene_depth, *best.object, best.alignment, params, params.icp.max_points,
                                 params.icp.max_iterations, &result.timings.icp_ms, &result.timings.verify_ms);
    rank(hypotheses);
  }
  if (params.alternatives.enabled) {
    // The winner's near-symmetric twins (a mug with its handle hidden, a spanner end for end): RANSAC may have
    // found the wrong one of two poses that fit this view almost equally.
    pipeline::checkDeadline(deadline, "near-symmetric twins");
    Hypothesis& best = hypotheses.front();
    if (auto twin = pipeline::bestTwin(cluster, scene_index, scene_depth, *best.object, best, params,
                                       &result.timings.icp_ms, &result.timings.verify_ms))
      static_cast<pipeline::ScoredPose&>(best) = *twin;
    // A mug whose handle is hidden fits a whole arc of turns about its body's axis equally: answer the middle.
    pipeline::checkDeadline(deadline, "turns about a near-revolution axis");
    if (auto middle = pipeline::middleOfEqualTurns(cluster, scene_index, scene_depth, *best.object, best, params,
                                                    &result.timings.icp_ms, &result.timings.verify_ms)) {
      static_cast<pipeline::ScoredPose&>(best) = *middle;
      // The middle may score a little below the object's other poses, which were only screened: it stays the
      // object's answer, so they go.
      const ObjectModel* object = best.object;
      hypotheses.erase(std::remove_if(hypotheses.begin() + 1, hypotheses.end(),
                                      [&](const Hypothesis& h) { return h.object == object; }),
                       hypotheses.end());
    }
    rank(hypotheses);
  }

  // Decision: the best hypothesis, if its score clears the threshold; else the cluster is unknown.
  std::set<const ObjectModel*> listed;
  for (const Hypothesis& h : hypotheses) {
    if (!listed.insert(h.object).second) continue;  // one candidate per object: its best pose
    CandidateScore c;
    c.object = h.object->name;
    c.view_id = h.view->data.id;
    c.view_name = h.view->data.name;
    c.radius = h.alignment.radius;
    c.fitness = h.verification.fitness;
    c.coverage = h.verification.coverage;
    c.score = h.score;
    c.identity_score = h.identity_score;
    c.evidence = h.verification.evidence;
    c.T_sensor_object = (T_sensor_work * h.alignment.T_object_work.inverse()).cast<double>();
    result.candidates.push_back(c);
  }
  const Hypothesis& best = hypotheses.front();
  result.best_candidate = best.object->name;
  result.view_id = best.view->data.id;
  result.view_name = best.view->data.name;
  result.T_sensor_object = result.candidates.front().T_sensor_object;
  result.fitness = best.verification.fitness;
  result.coverage = best.verification.coverage;
  result.score = best.score;
  result.identity_score = best.identity_score;
  {
    ScoringParams combined = params.scoring;
    combined.decide_by = ScoreKind::Combined;
    result.combined_score = pipeline::decisionScore(best.verification, combined);
  }
  result.evidence = best.verification.evidence;
  // The winner's lead over the next object, by the score that chose it.
  result.evidence.margin = result.candidates.size() > 1 ? best.identity_score - result.candidates[1].identity_score
                                                        : best.identity_score;
  // Every candidate's lead over the best other object (negative but for the winner), and its calibrated acceptance.
  for (std::size_t k = 0; k < result.candidates.size(); ++k) {
    CandidateScore& c = result.candidates[k];
    c.evidence.margin = k == 0 ? result.evidence.margin : c.identity_score - best.identity_score;
    c.evidence.acceptance = acceptanceProbability(params.acceptance, acceptanceFeatures(c.evidence, cluster.cloud.size()));
    if (params.scoring.decide_by == ScoreKind::Calibrated) c.score = c.evidence.acceptance;
  }
  result.evidence.acceptance = result.candidates.front().evidence.acceptance;
  if (params.scoring.decide_by == ScoreKind::Calibrated) result.score = result.evidence.acceptance;
  result.inliers = best.verification.inliers;
  result.rmse = best.verification.rmse;
  result.radius = best.alignment.radius;
  if (result.score >= params.scoring.accept_threshold) {
    result.valid = true;
    result.object = best.object->name;
    outcome.object = best.object;
    outcome.T_object_work = best.alignment.T_object_work;
  } else {
    result.reason = format("score %.3f is below the acceptance threshold %.3f", result.score, params.scoring.accept_threshold);
  }
  return outcome;
}

// Share of `points` (work frame) within `distance` of `object` placed at T_object_work.
double explainedShare(const Points3f& points, const ObjectModel& object, const Eigen::Isometry3f& T_object_work, float distance) {
  if (points.empty()) return 0;
  std::size_t hit = 0;
  for (const auto& p : points) hit += object.index->fused->anyWithin(T_object_work * p, distance) ? 1 : 0;
  return double(hit) / double(points.size());
}

// Euclidean clustering splits an object whose visible parts are apart in depth (a drill's grip behind its
// body). A cluster that a better detection's model already explains is a part of that object: it is merged into
// it instead of being reported on its own. Detections are taken in decreasing score order.
void groupExplainedClusters(std::vector<ClusterOutcome>& outcomes, const std::vector<Points3f>& clusters,
                            const Eigen::Isometry3f& T_sensor_work, float distance, std::size_t& merged) {
  std::vector<std::size_t> order(outcomes.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return outcomes[a].result.score > outcomes[b].result.score;
  });
  std::vector<char> absorbed(outcomes.size(), 0);
  for (std::size_t i : order) {
    ClusterOutcome& host = outcomes[i];
    if (absorbed[i] || !host.result.valid) continue;
    for (std::size_t j = 0; j < outcomes.size(); ++j) {
      if (j == i || absorbed[j]) continue;
      if (explainedShare(clusters[j], *host.object, host.T_object_work, distance) < 0.8) continue;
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
  std::vector<ClusterOutcome> kept;
  for (std::size_t i = 0; i < outcomes.size(); ++i)
    if (!absorbed[i]) kept.push_back(std::move(outcomes[i]));
  outcomes.swap(kept);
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
  std::vector<const ObjectModel*> allowed;
  for (const std::string& name : options.candidate_objects) {
    const ObjectModel* o = library->findObject(name);
    if (!o) {
      std::string known;
      for (const auto& obj : library->objects()) known += (known.empty() ? "" : ", ") + obj->name;
      throw Error(ErrorCode::NotFound, "unknown object '" + name + "'; enrolled objects: " + (known.empty() ? "(none)" : known));
    }
    allowed.push_back(o);
  }

  RecognitionOutput out;
  out.catalogue_version = library->catalogueVersion();
  out.frame_id = cloud.frame_id;

  // Section III: object cluster extraction.
  auto t = Clock::now();
  pipeline::Scene scene = pipeline::prepareScene(cloud, params.preprocess, params.input);
  out.input_points = scene.input_points;
  out.finite_points = scene.finite_points;
  pipeline::addSceneNormals(scene, params.features);  // once for all clusters
  pipeline::smoothNoisySurfaces(scene, params.preprocess, params.features);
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
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    if (library->views().empty()) {
      ClusterOutcome o;
      o.result.cluster_size = clusters[c].size();
      o.result.cluster_centroid = scene.T_sensor_work * centroid(cluster_points[c]);
      o.result.reason = "the model database holds no views";
      outcomes.push_back(std::move(o));
      continue;
    }
    outcomes.push_back(recognizeCluster(clusters[c], c, scene, scene_index, *library, params, allowed, options.deadline));
  }
  groupExplainedClusters(outcomes, cluster_points, scene.T_sensor_work, params.scoring.inlier_distance, out.merged_clusters);
  for (ClusterOutcome& o : outcomes) {
    ClusterResult& r = o.result;
    r.timings.preprocess_ms = out.timings.preprocess_ms / double(clusters.size());
    r.timings.total_ms = r.timings.preprocess_ms + r.timings.features_ms + r.timings.shortlist_ms + r.timings.ransac_ms +
                         r.timings.icp_ms + r.timings.verify_ms;
    out.timings.features_ms += r.timings.features_ms;
    out.timings.shortlist_ms += r.timings.shortlist_ms;
    out.timings.ransac_ms += r.timings.ransac_ms;
    out.timings.icp_ms += r.timings.icp_ms;
    out.timings.verify_ms += r.timings.verify_ms;
    out.clusters.push_back(std::move(r));
  }
  out.timings.total_ms = msSince(t_start);
  return out;
}

}  // namespace objrec
