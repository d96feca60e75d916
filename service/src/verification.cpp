// Scoring an aligned model: the seed's one-sided fitness (paper 003 eq. 1) and the other direction, the share of
// the model surface that the sensor should see and that the cluster explains.
#include "model_index.hpp"
#include "pipeline.hpp"

#include <cmath>
#include <limits>

namespace objrec::pipeline {

DepthBuffer::DepthBuffer(const Eigen::Isometry3f& T_sensor_work, float cell)
    : T_sensor_work_(T_sensor_work), inv_cell_(1.f / cell) {}

bool DepthBuffer::locate(const Eigen::Vector3f& p_work, std::int64_t& cell, float& range) const {
  const Eigen::Vector3f p = T_sensor_work_ * p_work;
  if (p.z() <= 1e-4f) return false;
  const auto iu = std::int64_t(std::floor(p.x() / p.z() * inv_cell_));
  const auto iv = std::int64_t(std::floor(p.y() / p.z() * inv_cell_));
  cell = key(iu, iv);
  range = p.norm();
  return true;
}

void DepthBuffer::insert(const Eigen::Vector3f& p_work) {
  std::int64_t cell;
  float range;
  if (!locate(p_work, cell, range)) return;
  auto [it, added] = cells_.emplace(cell, range);
  if (!added && range < it->second) it->second = range;
}

DepthBuffer DepthBuffer::emptyLike() const { return DepthBuffer(T_sensor_work_, 1.f / inv_cell_); }

float DepthBuffer::depth(std::int64_t cell) const {
  const auto it = cells_.find(cell);
  return it == cells_.end() ? std::numeric_limits<float>::infinity() : it->second;
}

Verification verify(const ClusterFeatures& cluster, const PointIndex& scene_index, const ObjectModel& object,
                    const Eigen::Isometry3f& T_object_work, const DepthBuffer& scene_depth, const ScoringParams& params,
                    float voxel_size) {
  Verification v;
  const PointIndex& model = *object.index->fused;
  const float delta = params.inlier_distance;
  const float delta2 = delta * delta;

  // Eq. 1: share of cluster points with a model point within delta_th.
  double sum_d2 = 0;
  for (const auto& c : cluster.cloud.points) {
    std::uint32_t m;
    float d2;
    if (model.nearest(T_object_work * c, m, d2) && d2 <= delta2) {
      ++v.inliers;
      sum_d2 += d2;
    }
  }
  v.fitness = cluster.cloud.empty() ? 0.0 : double(v.inliers) / double(cluster.cloud.size());
  v.rmse = v.inliers ? std::sqrt(sum_d2 / v.inliers) : 0.0;

  // The other direction: model points facing the sensor, not hidden by the model itself nor by the scene.
  const Eigen::Isometry3f T_work_object = T_object_work.inverse();
  const Eigen::Matrix3f R = T_work_object.linear();
  const float tolerance = std::max(2.f * voxel_size, 2.f * delta);
  DepthBuffer model_depth = scene_depth.emptyLike();
  std::vector<std::uint32_t> facing;
  Points3f model_work(object.fused.size());
  for (std::uint32_t i = 0; i < object.fused.size(); ++i) {
    const Eigen::Vector3f p = T_work_object * object.fused.points[i];
    model_work[i] = p;
    if ((R * object.fused.normals[i]).dot(p - cluster.sensor_origin) >= 0) continue;
    facing.push_back(i);
    model_depth.insert(p);
  }
  // Each visible point counts with the cosine of its viewing angle: a sensor samples a surface in proportion
  // to it, and drops grazing surfaces first, so a missing grazing patch is weak evidence against the model.
  double explained = 0, seen = 0, seen_past = 0;
  for (std::uint32_t i : facing) {
    std::int64_t c;
    float r;
    if (!model_depth.locate(model_work[i], c, r)) continue;
    if (r > model_depth.depth(c) + tolerance) continue;  // behind the model's own front surface
    if (scene_depth.depth(c) < r - tolerance) continue;  // something in the scene is in front of it
    const Eigen::Vector3f ray = (model_work[i] - cluster.sensor_origin) / r;
    const double w = std::max(0.f, -(R * object.fused.normals[i]).dot(ray));
    ++v.visible;
    seen += w;
    if (scene_index.anyWithin(model_work[i], delta))
      explained += w;
    else if (std::isfinite(scene_depth.depth(c)))
      seen_past += w;  // the sensor has a return behind this point: the surface is not there
  }
  v.coverage = seen > 0 ? explained / seen : 0.0;
  const double unobserved = seen - explained - seen_past;
  const double against = explained + seen_past + double(params.unobserved_weight) * unobserved;
  v.identity_coverage = against > 0 ? explained / against : 0.0;
  return v;
}

double decisionScore(const Verification& v, const ScoringParams& params) {
  switch (params.decide_by) {
    case ScoreKind::Fitness: return v.fitness;
    case ScoreKind::Coverage: return v.coverage;
    case ScoreKind::Combined: {
      const double w = params.coverage_weight;
      return std::pow(v.fitness, 1.0 - w) * std::pow(v.coverage, w);
    }
  }
  return v.fitness;
}

double identityScore(const Verification& v, const ScoringParams& params) {
  Verification tolerant = v;
  tolerant.coverage = v.identity_coverage;
  return decisionScore(tolerant, params);
}

}  // namespace objrec::pipeline

namespace objrec::pipeline {

DepthBuffer sceneDepthFor(const Scene& scene, const ClusterFeatures& cluster, const ScoringParams& params, float voxel_size) {
  const float range = (cluster.centroid - cluster.sensor_origin).norm();
  DepthBuffer buffer(scene.T_sensor_work, params.visibility_cell_voxels * voxel_size / std::max(range, 0.05f));
  for (const auto& p : scene.occluders) buffer.insert(p);
  return buffer;
}

}  // namespace objrec::pipeline
