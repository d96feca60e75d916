// Scoring an aligned model: the seed's one-sided fitness (paper 003 eq. 1) and the other direction, the share of
// the model surface that the sensor should see and that the cluster explains.
#include "model_index.hpp"
#include "pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace objrec::pipeline {

DepthBuffer::DepthBuffer(const Eigen::Isometry3f& T_sensor_work, float cell)
    : T_sensor_work_(T_sensor_work), inv_cell_(1.f / cell) {}

bool DepthBuffer::locate(const Eigen::Vector3f& p_work, Cell& cell, float& range) const {
  const Eigen::Vector3f p = T_sensor_work_ * p_work;
  if (p.z() <= 1e-4f) return false;
  cell.u = std::int64_t(std::floor(p.x() / p.z() * inv_cell_));
  cell.v = std::int64_t(std::floor(p.y() / p.z() * inv_cell_));
  range = p.norm();
  return true;
}

bool DepthBuffer::locate(const Eigen::Vector3f& p_work, std::int64_t& cell, float& range) const {
  Cell c;
  if (!locate(p_work, c, range)) return false;
  cell = key(c.u, c.v);
  return true;
}

void DepthBuffer::insert(const Eigen::Vector3f& p_work) {
  std::int64_t cell;
  float range;
  if (!locate(p_work, cell, range)) return;
  auto [it, added] = cells_.emplace(cell, range);
  if (!added && range < it->second) it->second = range;
}

void DepthBuffer::assign(const std::vector<Cell>& cells, const std::vector<float>& ranges) {
  cells_.clear();
  dense_.clear();
  width_ = height_ = 0;
  filled_ = false;
  if (cells.empty()) return;
  std::int64_t u1 = cells[0].u, v1 = cells[0].v;
  u0_ = u1;
  v0_ = v1;
  for (const Cell& c : cells) {
    u0_ = std::min(u0_, c.u);
    u1 = std::max(u1, c.u);
    v0_ = std::min(v0_, c.v);
    v1 = std::max(v1, c.v);
  }
  // Dense when the window costs at most 64 bytes per point (a hash map costs about as much per occupied cell).
  const std::uint64_t w = std::uint64_t(u1 - u0_) + 1, h = std::uint64_t(v1 - v0_) + 1;
  const std::uint64_t max_cells = 16 * std::uint64_t(cells.size()) + 65536;
  if (w > max_cells || h > max_cells || w * h > max_cells) {
    for (std::size_t k = 0; k < cells.size(); ++k) {
      auto [it, added] = cells_.emplace(key(cells[k].u, cells[k].v), ranges[k]);
      if (!added && ranges[k] < it->second) it->second = ranges[k];
    }
    return;
  }
  width_ = std::int64_t(w);
  height_ = std::int64_t(h);
  dense_.assign(w * h, std::numeric_limits<float>::infinity());
  for (std::size_t k = 0; k < cells.size(); ++k) {
    float& d = dense_[std::size_t((cells[k].u - u0_) * height_ + (cells[k].v - v0_))];
    d = std::min(d, ranges[k]);
  }
  filled_ = true;
}

DepthBuffer DepthBuffer::emptyLike() const { return DepthBuffer(T_sensor_work_, 1.f / inv_cell_); }

float DepthBuffer::depth(const Cell& cell) const {
  float d = std::numeric_limits<float>::infinity();
  const std::int64_t du = cell.u - u0_, dv = cell.v - v0_;
  if (du >= 0 && du < width_ && dv >= 0 && dv < height_) d = dense_[std::size_t(du * height_ + dv)];
  if (!cells_.empty()) {
    const auto it = cells_.find(key(cell.u, cell.v));
    if (it != cells_.end()) d = std::min(d, it->second);
  }
  return d;
}

float DepthBuffer::depth(std::int64_t cell) const {
  // key() inverted: v lies in [-2^31, 2^31), so u is the key rounded to the nearest multiple of kRow.
  Cell c;
  c.u = (cell + (kRow >> 1)) >> 32;
  c.v = cell - c.u * kRow;
  return depth(c);
}

// Whether the cluster's surface nearest to `p_work` had turned away from the sensor: `p_work` is then beyond the
// object's silhouette, where a sensor that saw the cluster would have seen a surface that was there.
// `hint` is the answer for the previous point (updated; -1 for none): consecutive model points lie close together.
bool beyondSilhouette(const ClusterFeatures& cluster, const Eigen::Vector3f& p_work, float silhouette_cos,
                      std::uint32_t& hint) {
  std::uint32_t k;
  float d2;
  if (!cluster.index ||
      !cluster.index->nearestWithin(p_work, std::numeric_limits<float>::infinity(), hint, k, d2))
    return true;
  hint = k;
  const Eigen::Vector3f& q = cluster.cloud.points[k];
  const Eigen::Vector3f ray = (q - cluster.sensor_origin).normalized();
  return std::abs(cluster.cloud.normals[k].dot(ray)) < silhouette_cos;
}

// Whether a view of the object could have seen a surface at `x` facing `n` (object frame): the point faces that
// view's sensor, and the view either has a return behind it (it saw past the point) or no return near its
// direction (it saw past the object's outline). An empty cell among returns is a dropout, which says nothing.
// When no view could have seen it, the model never saw that surface, and a cluster point there is no evidence
// against it. A NaN normal faces every view.
bool seenByAView(const ObjectModel& object, const Eigen::Vector3f& x, const Eigen::Vector3f& n, float facing_cos,
                 float hidden_by) {
  constexpr int kDropout = 2;  // cells around an empty one that tell a dropout from the outline
  if (object.index->sights.empty()) return true;
  for (const ViewSight& sight : object.index->sights) {
    const Eigen::Vector3f to_sensor = sight.viewpoint - x;
    if (n.dot(to_sensor) < facing_cos * to_sensor.norm()) continue;
    DepthBuffer::Cell c;
    float r;
    if (!sight.depth->locate(x, c, r)) continue;
    const float d = sight.depth->depth(c);
    if (std::isfinite(d)) {
      if (d > r - hidden_by) return true;
      continue;
    }
    bool near_return = false;
    for (std::int64_t du = -kDropout; du <= kDropout && !near_return; ++du)
      for (std::int64_t dv = -kDropout; dv <= kDropout && !near_return; ++dv)
        near_return = std::isfinite(sight.depth->depth(DepthBuffer::Cell{c.u + du, c.v + dv}));
    if (!near_return) return true;
  }
  return false;
}

double noiseInlierDistance(float cluster_noise, float model_noise, const ScoringParams& params) {
  const double sigma = std::hypot(double(cluster_noise), double(model_noise));
  return std::clamp(params.noise_inlier_factor * sigma, double(params.min_inlier_distance), double(params.max_inlier_distance));
}

Verification verify(const ClusterFeatures& cluster, const PointIndex& scene_index, const ObjectModel& object,
                    const Eigen::Isometry3f& T_object_work, const DepthBuffer& scene_depth, const ScoringParams& params,
                    float voxel_size) {
  Verification v;
  Evidence& e = v.evidence;
  const PointIndex& model = *object.index->fused;
  const float delta = params.inlier_distance;
  const float delta2 = delta * delta;
  // The evidence's inlier distance follows the measured noise; a point explains a surface when it lies on its
  // tangent plane within that, no farther from a sample than the sampling allows, its normal agreeing.
  e.noise_m = std::hypot(double(cluster.noise), double(object.noise));
  e.inlier_distance_m = noiseInlierDistance(cluster.noise, object.noise, params);
  const float on_plane = float(e.inlier_distance_m);
  const float lateral = voxel_size + on_plane;
  const Eigen::Matrix3f R_object_work = T_object_work.linear();

  // Eq. 1: share of cluster points with a model point within delta_th.
  double sum_d2 = 0, sum_plane2 = 0;
  int on_surface = 0, never_seen = 0;
  // How far behind a surface a point counts as hidden by it: for the views' sights here and the sensor's below.
  const float tolerance = std::max(2.f * voxel_size, 2.f * delta);
  // Consecutive cluster points lie close together: each search starts from the model point the last one found.
  std::uint32_t hint = std::uint32_t(-1);
  for (std::size_t k = 0; k < cluster.cloud.size(); ++k) {
    const Eigen::Vector3f x = T_object_work * cluster.cloud.points[k];
    std::uint32_t m;
    float d2;
    const bool near = model.nearestWithin(x, std::max(delta, lateral), hint, m, d2);
    if (near) hint = m;
    if (near && d2 <= delta2) {
      ++v.inliers;
      sum_d2 += d2;
    } else if (!seenByAView(object, x, R_object_work * cluster.cloud.normals[k], params.seen_facing_cos, tolerance)) {
      ++never_seen;
    }
    if (!near || d2 > lateral * lateral) continue;
    const Eigen::Vector3f& nm = object.fused.normals[m];
    const float off = std::abs(nm.dot(x - object.fused.points[m]));
    const float agreement = nm.dot(R_object_work * cluster.cloud.normals[k]);
    if (off <= on_plane && (params.normal_agreement_unsigned ? std::abs(agreement) : agreement) > params.normal_agreement_cos) {
      ++on_surface;
      sum_plane2 += double(off) * off;
    }
  }
  v.fitness = cluster.cloud.empty() ? 0.0 : double(v.inliers) / double(cluster.cloud.size());
  v.rmse = v.inliers ? std::sqrt(sum_d2 / v.inliers) : 0.0;
  const std::size_t could_see = cluster.cloud.size() - std::size_t(never_seen);
  e.seen_fitness = could_see > 0 ? double(v.inliers) / double(could_see) : 0.0;
  e.cluster_explained = cluster.cloud.empty() ? 0.0 : double(on_surface) / double(cluster.cloud.size());
  e.residual_m = on_surface ? std::sqrt(sum_plane2 / on_surface) : 0.0;

  // The other direction: model points facing the sensor, not hidden by the model itself nor by the scene.
  const Eigen::Isometry3f T_work_object = T_object_work.inverse();
  const Eigen::Matrix3f R = T_work_object.linear();
  const float e_tolerance = std::max(2.f * voxel_size, 2.f * on_plane);
  const float e_near = std::hypot(0.75f * voxel_size, on_plane);
  // Facing points with their cells and ranges, located once for the model's z-buffer and the lookups below
  // (points behind the sensor enter neither).
  DepthBuffer model_depth = scene_depth.emptyLike();
  struct Facing {
    Eigen::Vector3f p, n;  // work frame
    float r;
  };
  thread_local std::vector<Facing> facing;
  thread_local std::vector<DepthBuffer::Cell> cells;
  thread_local std::vector<float> ranges;
  facing.clear();
  cells.clear();
  ranges.clear();
  for (std::uint32_t i = 0; i < object.fused.size(); ++i) {
    const Eigen::Vector3f p = T_work_object * object.fused.points[i];
    const Eigen::Vector3f n = R * object.fused.normals[i];
    if (n.dot(p - cluster.sensor_origin) >= 0) continue;
    DepthBuffer::Cell c;
    float r;
    if (!model_depth.locate(p, c, r)) continue;
    facing.push_back({p, n, r});
    cells.push_back(c);
    ranges.push_back(r);
  }
  model_depth.assign(cells, ranges);
  // One search answers both radii below (the evidence's and delta_th); it may stop at the first scene point
  // within the smaller one, which then answers both.
  const float near2 = e_near * e_near;
  const float stop2 = std::min(near2, delta2);
  // Each visible point counts with the cosine of its viewing angle: a sensor samples a surface in proportion
  // to it, and drops grazing surfaces first, so a missing grazing patch is weak evidence against the model.
  double explained = 0, seen = 0, seen_past = 0;
  double ex = 0, occ = 0, con = 0, unobs = 0, unobs_silhouette = 0;
  // Consecutive model points lie close together: the scene point found for one is where the next search starts.
  std::uint32_t silhouette_hint = std::uint32_t(-1), scene_hint = std::uint32_t(-1);
  for (std::size_t k = 0; k < facing.size(); ++k) {
    const Eigen::Vector3f& p = facing[k].p;
    const DepthBuffer::Cell& c = cells[k];
    const float r = facing[k].r;
    if (r > model_depth.depth(c) + tolerance) continue;  // behind the model's own front surface
    const Eigen::Vector3f ray = (p - cluster.sensor_origin) / r;
    const double w = std::max(0.f, -facing[k].n.dot(ray));
    const float scene_range = scene_depth.depth(c);
    std::uint32_t nearest_scene;
    float d2_scene;
    const bool any_scene =
        scene_index.nearestWithinUntil(p, std::max(e_near, delta), stop2, scene_hint, nearest_scene, d2_scene);
    if (any_scene) scene_hint = nearest_scene;
    // The evidence: explained, occluded, contradicted or unobserved (Evidence).
    if (any_scene && d2_scene <= near2)
      ex += w;
    else if (scene_range < r - e_tolerance)
      occ += w;
    else if (scene_range > r + e_tolerance && std::isfinite(scene_range))
      con += w;
    else if (std::isfinite(scene_range))
      ex += w;  // a return at this depth, within the cell: the surface is there, sampled a little aside
    else {
      unobs += w;
      if (beyondSilhouette(cluster, p, params.silhouette_cos, silhouette_hint)) unobs_silhouette += w;
    }
    // Today's coverage and identity coverage, at the fixed inlier distance.
    if (scene_range < r - tolerance) continue;  // something in the scene is in front of it
    ++v.visible;
    seen += w;
    if (any_scene && d2_scene <= delta2)
      explained += w;
    else if (std::isfinite(scene_range))
      seen_past += w;  // the sensor has a return behind this point: the surface is not there
  }
  v.coverage = seen > 0 ? explained / seen : 0.0;
  const double unobserved = seen - explained - seen_past;
  const double against = explained + seen_past + double(params.unobserved_weight) * unobserved;
  v.identity_coverage = against > 0 ? explained / against : 0.0;
  const double total = ex + occ + con + unobs;
  if (total > 0) {
    e.explained = ex / total;
    e.occluded = occ / total;
    e.contradicted = con / total;
    e.unobserved = unobs / total;
    e.unobserved_silhouette = unobs_silhouette / total;
  }
  e.free_space = ex + con > 0 ? ex / (ex + con) : 0.0;
  return v;
}

double decisionScore(const Verification& v, const ScoringParams& params) {
  switch (params.decide_by) {
    case ScoreKind::Fitness: return v.fitness;
    case ScoreKind::Coverage: return v.coverage;
    case ScoreKind::Calibrated:  // poses compete by the combined score; the winner is then calibrated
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
  // What hides parts of a model from the sensor: the objects and the table.
  std::vector<DepthBuffer::Cell> cells;
  std::vector<float> ranges;
  cells.reserve(scene.points.size() + scene.plane.size());
  ranges.reserve(cells.capacity());
  for (const Points3f* points : {&scene.points, &scene.plane})
    for (const auto& p : *points) {
      DepthBuffer::Cell c;
      float r;
      if (!buffer.locate(p, c, r)) continue;
      cells.push_back(c);
      ranges.push_back(r);
    }
  buffer.assign(cells, ranges);
  return buffer;
}

}  // namespace objrec::pipeline
