#include "objrec/result_json.hpp"

#include "objrec/pose.hpp"

#include <cmath>

namespace objrec {

namespace {

using ojson = nlohmann::ordered_json;

constexpr int kPoseDecimals = 6;
constexpr int kScoreDecimals = 4;
constexpr int kTimeDecimals = 2;
constexpr int kMetreDecimals = 6;

ojson num(double v, int decimals) {
  if (!std::isfinite(v)) return nullptr;
  return roundTo(v, decimals);
}

template <class Vec>
ojson vec3(const Vec& v, int decimals) {
  return ojson::array({num(double(v.x()), decimals), num(double(v.y()), decimals), num(double(v.z()), decimals)});
}

ojson pose(const Eigen::Isometry3d& T) {
  const PoseTQ p = toPoseTQ(T);
  ojson j;
  j["t"] = vec3(p.t, kPoseDecimals);
  j["q"] = ojson::array({num(p.q.x(), kPoseDecimals), num(p.q.y(), kPoseDecimals), num(p.q.z(), kPoseDecimals),
                         num(p.q.w(), kPoseDecimals)});
  return j;
}

ojson evidence(const Evidence& e) {
  ojson j;
  j["noise_m"] = num(e.noise_m, kMetreDecimals);
  j["inlier_distance_m"] = num(e.inlier_distance_m, kMetreDecimals);
  j["cluster_explained"] = num(e.cluster_explained, kScoreDecimals);
  j["residual_m"] = num(e.residual_m, kMetreDecimals);
  j["explained"] = num(e.explained, kScoreDecimals);
  j["occluded"] = num(e.occluded, kScoreDecimals);
  j["contradicted"] = num(e.contradicted, kScoreDecimals);
  j["unobserved"] = num(e.unobserved, kScoreDecimals);
  j["free_space"] = num(e.free_space, kScoreDecimals);
  j["margin"] = num(e.margin, kScoreDecimals);
  j["acceptance"] = num(e.acceptance, kScoreDecimals);
  return j;
}

// A primitive's measures, null for a view-based answer.
ojson primitive(const PrimitiveMeasure& m) {
  if (m.shape.empty()) return nullptr;
  ojson j;
  j["shape"] = m.shape;
  j["radius"] = num(m.radius, kMetreDecimals);
  j["enrolled_radius"] = num(m.enrolled_radius, kMetreDecimals);
  j["visible_length"] = num(m.visible_length, kMetreDecimals);
  j["fit_inlier_share"] = num(m.fit_inlier_share, kScoreDecimals);
  j["fit_ms"] = num(m.fit_ms, kTimeDecimals);
  return j;
}

ojson candidate(const CandidateScore& c) {
  ojson j;
  j["object"] = c.object;
  j["view_id"] = c.view_id;
  j["view_name"] = c.view_name;
  j["radius"] = num(c.radius, kMetreDecimals);
  j["fitness"] = num(c.fitness, kScoreDecimals);
  j["coverage"] = num(c.coverage, kScoreDecimals);
  j["score"] = num(c.score, kScoreDecimals);
  j["identity_score"] = num(c.identity_score, kScoreDecimals);
  j["evidence"] = evidence(c.evidence);
  j["pose"] = pose(c.T_sensor_object);
  j["primitive"] = primitive(c.primitive);
  return j;
}

}  // namespace

double roundTo(double value, int decimals) {
  if (!std::isfinite(value)) return value;
  const double f = std::pow(10.0, decimals);
  const double r = std::round(value * f) / f;
  return r == 0 ? 0.0 : r;
}

ojson toJson(const StageTimings& t) {
  ojson j;
  j["preprocess_ms"] = num(t.preprocess_ms, kTimeDecimals);
  j["features_ms"] = num(t.features_ms, kTimeDecimals);
  j["shortlist_ms"] = num(t.shortlist_ms, kTimeDecimals);
  j["ransac_ms"] = num(t.ransac_ms, kTimeDecimals);
  j["icp_ms"] = num(t.icp_ms, kTimeDecimals);
  j["verify_ms"] = num(t.verify_ms, kTimeDecimals);
  j["primitives_ms"] = num(t.primitives_ms, kTimeDecimals);
  j["total_ms"] = num(t.total_ms, kTimeDecimals);
  return j;
}

ojson toJson(const ClusterResult& c) {
  ojson j;
  j["valid"] = c.valid;
  j["reason"] = c.reason;
  j["object"] = c.object;
  j["best_candidate"] = c.best_candidate;
  j["view_id"] = c.view_id;
  j["view_name"] = c.view_name;
  j["pose"] = pose(c.T_sensor_object);
  j["fitness"] = num(c.fitness, kScoreDecimals);
  j["coverage"] = num(c.coverage, kScoreDecimals);
  j["score"] = num(c.score, kScoreDecimals);
  j["combined_score"] = num(c.combined_score, kScoreDecimals);
  j["identity_score"] = num(c.identity_score, kScoreDecimals);
  j["evidence"] = evidence(c.evidence);
  j["inliers"] = c.inliers;
  j["rmse"] = num(c.rmse, kMetreDecimals);
  j["radius"] = num(c.radius, kMetreDecimals);
  j["cluster_size"] = c.cluster_size;
  j["cluster_centroid"] = vec3(c.cluster_centroid, kMetreDecimals);
  if (c.cluster_box.valid()) {
    ojson box;
    box["min"] = vec3(c.cluster_box.min, kMetreDecimals);
    box["max"] = vec3(c.cluster_box.max, kMetreDecimals);
    j["cluster_box"] = std::move(box);
  } else {
    j["cluster_box"] = nullptr;
  }
  j["shortlist_size"] = c.shortlist_size;
  j["shortlist_objects"] = c.shortlist_objects;
  j["primitive"] = primitive(c.primitive);
  j["timings"] = toJson(c.timings);
  ojson candidates = ojson::array();
  for (const auto& cand : c.candidates) candidates.push_back(candidate(cand));
  j["candidates"] = std::move(candidates);
  return j;
}

ojson toJson(const RecognitionOutput& out) {
  ojson j;
  j["frame_id"] = out.frame_id;
  j["catalogue_version"] = out.catalogue_version;
  j["input_points"] = out.input_points;
  j["finite_points"] = out.finite_points;
  if (out.low_confidence_points) j["low_confidence_points"] = out.low_confidence_points;
  j["dropped_clusters"] = out.dropped_clusters;
  j["merged_clusters"] = out.merged_clusters;
  j["depth_noise_m"] = num(out.depth_noise_m, kMetreDecimals);
  j["smoothed"] = out.smoothed;
  j["timings"] = toJson(out.timings);
  ojson clusters = ojson::array();
  for (const auto& c : out.clusters) clusters.push_back(toJson(c));
  j["clusters"] = std::move(clusters);
  return j;
}

}  // namespace objrec
