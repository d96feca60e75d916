// Enrolled primitives tested against each cluster (issue 11 section 2). A cylinder is fitted to the cluster by seed
// 000's RANSAC (eq. 6-8 with the scene's normals, the search narrowed to the enrolled radius, then least squares:
// cylinder_fit.cpp) and the fit is verified as a view's pose is (verification.cpp): the share of the cluster on
// its surface, and what the sensor saw of its visible half over the visible segment.
#include "primitives.hpp"

#include "objrec/cylinder_fit.hpp"
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/search.hpp"
#include "stages/stages.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace objrec {

const char* toString(PrimitiveShape shape) { return shape == PrimitiveShape::Box ? "box" : "cylinder"; }

Primitive Primitive::cylinder(double radius, double length) {
  Primitive p;
  p.shape = PrimitiveShape::Cylinder;
  p.radius = radius;
  p.length = length;
  return p;
}

Primitive Primitive::box(double a, double b, double c) {
  Primitive p;
  p.shape = PrimitiveShape::Box;
  p.sides = Eigen::Vector3d(a, b, c);
  return p;
}

namespace pipeline {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// The q-quantile (0..1) of `v` (reordered).
double quantile(std::vector<double>& v, double q) {
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

// A unit vector perpendicular to the unit vector `z`.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& z) {
  const Eigen::Vector3d a = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return z.cross(a).normalized();
}

// What the sensor saw of the cylinder's visible half between t0 and t1 along its axis (work frame), as
// Evidence's shares weighted by the cosine of the viewing angle (verification.cpp's classification).
void cylinderEvidence(const Cylinder& c, double t0, double t1, const Eigen::Vector3f& sensor_origin,
                      const PointIndex& scene_index, const DepthBuffer& scene_depth, float near, float tolerance,
                      float spacing, Evidence& e) {
  const Eigen::Vector3d z = c.direction.normalized();
  const Eigen::Vector3d u = perpendicular(z), w = z.cross(u);
  const int n_around = std::clamp(int(std::ceil(2 * M_PI * c.radius / spacing)), 12, 720);
  const int n_along = std::clamp(int(std::ceil((t1 - t0) / spacing)) + 1, 2, 2000);
  double ex = 0, occ = 0, con = 0, unobs = 0;
  std::uint32_t hint = std::uint32_t(-1);
  for (int j = 0; j < n_along; ++j) {
    const Eigen::Vector3d on_axis = c.point + (t0 + (t1 - t0) * j / double(n_along - 1)) * z;
    for (int i = 0; i < n_around; ++i) {
      const double a = 2 * M_PI * i / n_around;
      const Eigen::Vector3d n = std::cos(a) * u + std::sin(a) * w;
      const Eigen::Vector3f p = (on_axis + c.radius * n).cast<float>();
      const Eigen::Vector3f ray = p - sensor_origin;
      const float cos_view = -n.cast<float>().dot(ray.normalized());
      if (cos_view <= 0) continue;  // the far half: hidden by the cylinder itself
      DepthBuffer::Cell cell;
      float r;
      if (!scene_depth.locate(p, cell, r)) continue;
      const float scene_range = scene_depth.depth(cell);
      if (scene_index.anyWithin(p, near, hint))
        ex += cos_view;
      else if (scene_range < r - tolerance)
        occ += cos_view;
      else if (std::isfinite(scene_range) && scene_range > r + tolerance)
        con += cos_view;
      else if (std::isfinite(scene_range))
        ex += cos_view;  // a return at this depth, within the cell: the surface is there, sampled a little aside
      else
        unobs += cos_view;
    }
  }
  const double total = ex + occ + con + unobs;
  if (total > 0) {
    e.explained = ex / total;
    e.occluded = occ / total;
    e.contradicted = con / total;
    e.unobserved = unobs / total;
  }
  e.free_space = ex + con > 0 ? ex / (ex + con) : 0.0;
}

// One enrolled cylinder against the cluster: fit, pose, verification, decision.
std::optional<PrimitiveAnswer> matchCylinder(const NamedPrimitive& enrolled, const Cloud3f& points, const Cloud3f& normals,
                                             std::size_t cluster_index, const Scene& scene, const PointIndex& scene_index,
                                             const DepthBuffer& scene_depth, const Eigen::Vector3f& sensor_origin,
                                             float inlier_distance, const RecognitionParams& params) {
  const PrimitiveParams& pp = params.primitives;
  const double r0 = enrolled.primitive.radius;
  // Seed 000 3.4: RANSAC over pairs of oriented points, the radius searched within the enrolled one +- tolerance;
  // least squares may move it within [r0 / 2, 2 r0], and the check below decides.
  CylinderFitConfig fc;
  fc.common.weight = pp.fit_weight;
  fc.common.threshold = pp.fit_threshold;
  fc.common.radius_tolerance = pp.radius_tolerance;
  fc.common.radius_min = std::max(1e-4, 0.5 * r0);
  fc.common.radius_max = std::max(2 * r0, r0 + 2 * double(pp.radius_tolerance));
  fc.common.score_points = pp.fit_score_points;
  fc.common.min_points = std::max(20, std::min(pp.min_points, int(points.size())));
  fc.common.normal_radius = params.features.normal_radius;
  fc.common.seed = int(mix(std::uint64_t(pp.seed) * 1000003u + cluster_index) & 0x7fffffff);
  fc.ransac.max_iterations = pp.fit_iterations;
  fc.ransac.min_iterations = std::min(50, pp.fit_iterations);
  validateCylinderFitConfig(fc);  // within recognition.primitives' ranges it always passes; never hidden below
  CylinderFit fit;
  try {
    fit = fitCylinder(points, normals, CylinderMethod::Ransac, fc, r0);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::InvalidInput) throw;
    return std::nullopt;  // too few points with a normal
  }
  if (fit.inliers == 0) return std::nullopt;  // no cylinder in the radius window
  Cylinder c = fit.cylinder;
  c.direction.normalize();

  // Fitness (seed 003 eq. 1 with the cylinder as the model): cluster points within the inlier distance of the surface.
  std::vector<double> along;
  double ss = 0;
  for (const auto& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    const double d = euclideanDistance(c, p);
    if (d > inlier_distance) continue;
    along.push_back((p - c.point).dot(c.direction));
    ss += d * d;
  }
  PrimitiveAnswer a;
  a.inliers = int(along.size());
  a.rmse = along.empty() ? 0 : std::sqrt(ss / double(along.size()));
  if (along.size() < 10) return std::nullopt;
  // The visible segment: the inliers' extent along the axis, trimmed like the cluster's extent (ShortlistParams).
  const double trim = params.shortlist.extent_trim;
  const double t0 = quantile(along, trim), t1 = quantile(along, 1 - trim);

  // The pose: z along the axis (pointing away from the sensor), origin on the axis in the middle of the segment,
  // x from the sensor towards the axis.
  const Eigen::Isometry3d T_sensor_work = scene.T_sensor_work.cast<double>();
  Eigen::Vector3d z = c.direction;
  const Eigen::Vector3d origin = c.point + 0.5 * (t0 + t1) * z;
  if ((T_sensor_work.linear() * z).dot(T_sensor_work * origin) < 0) z = -z;
  const Eigen::Vector3d v = origin - sensor_origin.cast<double>();
  Eigen::Vector3d x = v - v.dot(z) * z;
  x = x.norm() > 1e-9 ? x.normalized() : perpendicular(z);
  Eigen::Isometry3d T_work_object = Eigen::Isometry3d::Identity();
  T_work_object.linear().col(0) = x;
  T_work_object.linear().col(1) = z.cross(x);
  T_work_object.linear().col(2) = z;
  T_work_object.translation() = origin;

  CandidateScore& k = a.candidate;
  k.object = enrolled.object;
  k.T_sensor_object = T_sensor_work * T_work_object;
  k.fitness = double(along.size()) / double(points.size());
  const float voxel = std::max(scene.voxel_size, params.features.voxel_size);
  Evidence& e = k.evidence;
  e.noise_m = a.rmse;
  e.inlier_distance_m = inlier_distance;
  e.cluster_explained = k.fitness;
  e.residual_m = a.rmse;
  cylinderEvidence(c, t0, t1, sensor_origin, scene_index, scene_depth, std::max(inlier_distance, voxel),
                   std::max(2 * voxel, 2 * inlier_distance), voxel, e);
  // Coverage: the visible half's share explained, of what is not hidden by the scene in front of it.
  const double seen = e.explained + e.contradicted + e.unobserved;
  k.coverage = seen > 0 ? e.explained / seen : 0.0;
  const double w = params.scoring.coverage_weight;
  k.score = std::pow(k.fitness, 1 - w) * std::pow(k.coverage, w);
  k.identity_score = k.score;
  e.acceptance = k.score;  // no calibrated model for primitives: the decision score (README "Primitives")
  k.primitive.shape = toString(PrimitiveShape::Cylinder);
  k.primitive.radius = fit.cylinder.radius;
  k.primitive.enrolled_radius = r0;
  k.primitive.visible_length = t1 - t0;
  k.primitive.fit_inlier_share = fit.inlier_share;
  k.primitive.fit_ms = fit.ms_fit + fit.ms_normals;

  // The decision.
  char why[200] = "";
  const double length = enrolled.primitive.length;
  if (std::abs(fit.cylinder.radius - r0) > pp.radius_tolerance)
    std::snprintf(why, sizeof why, "cylinder '%s': fitted radius %.4f m is not within %.4f m of the enrolled %.4f m",
                  enrolled.object.c_str(), fit.cylinder.radius, double(pp.radius_tolerance), r0);
  else if (length > 0 && t1 - t0 > length + pp.length_tolerance)
    std::snprintf(why, sizeof why, "cylinder '%s': the visible segment %.3f m is longer than the enrolled %.3f m",
                  enrolled.object.c_str(), t1 - t0, length);
  else if (k.fitness < pp.min_fitness)
    std::snprintf(why, sizeof why, "cylinder '%s': fitness %.3f is below %.3f", enrolled.object.c_str(), k.fitness,
                  double(pp.min_fitness));
  else if (k.score < pp.accept_threshold)
    std::snprintf(why, sizeof why, "cylinder '%s': score %.3f is below the acceptance threshold %.3f",
                  enrolled.object.c_str(), k.score, double(pp.accept_threshold));
  a.reason = why;
  a.accepted = a.reason.empty();
  return a;
}

}  // namespace

std::optional<PrimitiveAnswer> matchPrimitives(const ClusterIndices& indices, std::size_t cluster_index, const Scene& scene,
                                               const PointIndex& scene_index,
                                               const std::vector<const NamedPrimitive*>& primitives,
                                               const RecognitionParams& params, StageTimings& timings) {
  const PrimitiveParams& pp = params.primitives;
  if (!pp.enabled || primitives.empty() || indices.size() < std::size_t(std::max(pp.min_points, 20))) return std::nullopt;
  const auto t_start = Clock::now();
  Cloud3f points, normals;
  points.reserve(indices.size());
  const bool with_normals = scene.normals.size() == scene.points.size();
  for (std::uint32_t i : indices) {
    points.push_back(scene.points[i]);
    if (with_normals) normals.push_back(scene.normals[i]);
  }
  // The inlier distance the scene's depth noise calls for (as the evidence of a view's pose).
  const ScoringParams& sc = params.scoring;
  const float inlier = std::max(pp.inlier_distance, std::min(sc.noise_inlier_factor * scene.depth_noise, sc.max_inlier_distance));
  // The scene's z-buffer, at the cell the cluster's range calls for (sceneDepthFor).
  ClusterFeatures where;
  where.centroid = centroid(points);
  where.sensor_origin = scene.T_sensor_work.inverse().translation();
  const DepthBuffer depth = sceneDepthFor(scene, where, sc, params.features.voxel_size);

  // How wide the cluster is: a cylinder's cluster is two radii across (PrimitiveParams::max_width_radii).
  const float width = principalExtents(points, params.shortlist.extent_trim)[1];
  std::vector<PrimitiveAnswer> answers;
  for (const NamedPrimitive* p : primitives) {
    if (p->primitive.shape != PrimitiveShape::Cylinder) continue;  // boxes: not matched yet
    if (pp.max_width_radii > 0 && width > pp.max_width_radii * p->primitive.radius + 0.02) continue;
    if (auto a = matchCylinder(*p, points, normals, cluster_index, scene, scene_index, depth, where.sensor_origin, inlier, params))
      answers.push_back(std::move(*a));
  }
  timings.primitives_ms += msSince(t_start);
  if (answers.empty()) return std::nullopt;
  // Accepted first, then by score; ties by name, so the answer never depends on the enrolment order.
  std::sort(answers.begin(), answers.end(), [](const PrimitiveAnswer& a, const PrimitiveAnswer& b) {
    if (a.accepted != b.accepted) return a.accepted;
    if (a.candidate.score != b.candidate.score) return a.candidate.score > b.candidate.score;
    return a.candidate.object < b.candidate.object;
  });
  PrimitiveAnswer best = std::move(answers.front());
  best.candidate.evidence.margin = answers.size() > 1 ? best.candidate.score - answers[1].candidate.score : 0.0;
  return best;
}

bool competeWithViews(ClusterResult& result, PrimitiveAnswer answer, const PrimitiveParams& params) {
  const CandidateScore& k = answer.candidate;
  const bool wins = answer.accepted && (!result.valid || k.fitness >= result.fitness + params.view_margin);
  if (!wins && !result.best_candidate.empty()) {
    result.candidates.push_back(k);  // a view-based candidate stays the best
    return false;
  }
  result.valid = wins;
  result.object = wins ? k.object : kUnknownObject;
  result.reason = wins ? "" : answer.reason;
  result.best_candidate = k.object;
  result.view_id = 0;
  result.view_name.clear();
  result.T_sensor_object = k.T_sensor_object;
  result.fitness = k.fitness;
  result.coverage = k.coverage;
  result.score = k.score;
  result.combined_score = k.score;
  result.identity_score = k.identity_score;
  result.evidence = k.evidence;
  result.inliers = answer.inliers;
  result.rmse = answer.rmse;
  result.radius = 0;
  result.primitive = k.primitive;
  result.candidates.insert(result.candidates.begin(), k);
  return wins;
}

}  // namespace pipeline
}  // namespace objrec
