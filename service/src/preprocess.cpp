// Scene -> object clusters (paper 003 section III): world frame, crop box, voxel grid, statistical outlier
// removal, optional dominant-plane removal, Euclidean clustering.
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/search.hpp"
#include "pcl_quiet.hpp"
#include "pipeline.hpp"

#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace objrec::pipeline {

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const Points3f& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*pc)[i].getVector3fMap() = points[i];
  pc->is_dense = true;
  return pc;
}

// Marks (1) the largest plane when it holds enough of the scene and is wide enough to be a table under the
// objects rather than the face of one; all 0 when there is none.
std::vector<char> dominantPlane(const Points3f& points, float distance, float min_share, float min_extent) {
  std::vector<char> is_plane(points.size(), 0);
  if (points.size() < 100) return is_plane;
  silencePcl();
  pcl::SACSegmentation<pcl::PointXYZ> seg;  // PCL seeds its RANSAC generator with a constant: deterministic
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(distance);
  seg.setMaxIterations(200);
  seg.setInputCloud(toPcl(points));
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  seg.segment(inliers, coefficients);
  if (inliers.indices.size() < min_share * float(points.size())) return is_plane;
  Points3f plane;
  for (auto i : inliers.indices) plane.push_back(points[std::size_t(i)]);
  if (principalExtents(plane)[1] < min_extent) return is_plane;
  for (auto i : inliers.indices) is_plane[std::size_t(i)] = 1;
  return is_plane;
}

}  // namespace

void checkDeadline(const Deadline& deadline, const char* stage) {
  if (deadline && std::chrono::steady_clock::now() > *deadline)
    throw Error(ErrorCode::Timeout, std::string("deadline passed during ") + stage);
}

Scene prepareScene(const PointCloud& cloud, const PreprocessParams& params, const InputLimits& limits) {
  Scene scene;
  scene.input_points = cloud.size();
  if (cloud.empty()) throw Error(ErrorCode::InvalidInput, "cloud is empty (0 points)");
  if (cloud.size() > limits.max_points)
    throw Error(ErrorCode::InvalidInput, "cloud has " + std::to_string(cloud.size()) + " points, more than the limit of " +
                                             std::to_string(limits.max_points));

  // World frame: p_work = T_world_sensor p_sensor.
  const Eigen::Isometry3f T_work_sensor =
      params.use_world_transform ? params.T_world_sensor.cast<float>() : Eigen::Isometry3f::Identity();
  scene.T_sensor_work = T_work_sensor.inverse();
  Points3f points;
  points.reserve(cloud.size());
  const bool by_confidence = params.min_point_confidence > 0 && cloud.hasConfidence();
  if (cloud.hasConfidence() && cloud.confidence.size() != cloud.size())
    throw Error(ErrorCode::InvalidInput, "cloud has " + std::to_string(cloud.size()) + " points but " +
                                             std::to_string(cloud.confidence.size()) + " confidences");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > limits.max_abs_coordinate) continue;
    if (by_confidence && !(cloud.confidence[i] >= params.min_point_confidence)) {
      ++scene.doubtful_points;
      continue;
    }
    points.push_back(T_work_sensor * p);
  }
  scene.finite_points = points.size() + scene.doubtful_points;
  if (points.empty() && scene.doubtful_points > 0)
    throw Error(ErrorCode::InvalidInput, "cloud has no point of confidence >= " + std::to_string(params.min_point_confidence) +
                                             " (recognition.preprocess.min_point_confidence); all " +
                                             std::to_string(scene.doubtful_points) + " finite points are below it");
  if (points.empty())
    throw Error(ErrorCode::InvalidInput, "cloud has no finite points (all " + std::to_string(cloud.size()) +
                                             " points are NaN, infinite or beyond " +
                                             std::to_string(int(limits.max_abs_coordinate)) + " m)");
  if (points.size() < std::size_t(params.cluster_min_points))
    throw Error(ErrorCode::InvalidInput, "cloud has only " + std::to_string(points.size()) +
                                             " finite points; at least " + std::to_string(params.cluster_min_points) +
                                             " are needed to recognise an object");

  // Crop box (in the work frame).
  if (params.crop_enabled) {
    Points3f kept;
    for (const auto& p : points)
      if ((p.array() >= params.crop_min.array()).all() && (p.array() <= params.crop_max.array()).all()) kept.push_back(p);
    points.swap(kept);
  }

  // Uniform density first, so that outlier removal and clustering cost the same whatever the sensor resolution.
  points = voxelFilter(points, params.voxel_size);
  scene.voxel_size = params.voxel_size;
  // The table is found first (RANSAC does not mind outliers), and only the other points are tested for outliers,
  // against the statistic of at most 10,000 evenly spaced scene points: the table is most of a table-top scene,
  // and no outlier, so a k-NN search for each of its points would be wasted.
  constexpr std::size_t kOutlierStatisticPoints = 10000;
  std::vector<char> is_plane(points.size(), 0);
  if (params.remove_plane)
    is_plane = dominantPlane(points, params.plane_distance, params.plane_min_share, params.plane_min_extent);
  std::vector<char> tested(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) tested[i] = !is_plane[i];
  const std::vector<char> outlier = markStatisticalOutliers(points, params.outlier_mean_k, params.outlier_stddev,
                                                            tested, kOutlierStatisticPoints, params.outlier_median_ratio);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (is_plane[i]) scene.plane.push_back(points[i]);
    else if (!outlier[i]) scene.points.push_back(points[i]);
  }
  return scene;
}

void addSceneNormals(Scene& scene, const FeatureParams& features) {
  scene.normals = estimateNormals(scene.points, features.normal_radius, scene.T_sensor_work.inverse().translation());
}

void removeVeils(Scene& scene, const PreprocessParams& params) {
  if (params.veil_cos <= 0 || scene.points.empty()) return;
  const std::vector<char> veil =
      markVeilPoints(scene.points, scene.normals, scene.T_sensor_work.inverse().translation(), params.veil_cos);
  OrientedPoints kept = dropMarked(scene.points, scene.normals, veil);
  scene.points.swap(kept.points);
  scene.normals.swap(kept.normals);
}

void smoothNoisySurfaces(Scene& scene, const PreprocessParams& params) {
  if (scene.points.size() < 10) return;
  const float sigma = depthNoise(scene.points, scene.T_sensor_work);
  scene.depth_noise = sigma;
  if (params.smooth_min_noise <= 0 || sigma <= params.smooth_min_noise) return;
  scene.smoothed = true;
  // The slab a noisy surface was collapses onto the surface: filter again, so that its density is uniform.
  scene.points = voxelFilter(
      smoothAlongRays(scene.points, scene.T_sensor_work, params.smooth_neighbours, params.smooth_max_radius, sigma),
      scene.voxel_size);
}

namespace {

// Union-find with path halving; the smaller index is the root, so the result never depends on visit order.
struct DisjointSets {
  std::vector<std::uint32_t> parent;
  explicit DisjointSets(std::size_t n) : parent(n) {
    for (std::size_t i = 0; i < n; ++i) parent[i] = std::uint32_t(i);
  }
  std::uint32_t find(std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

std::vector<ClusterIndices> extractClusters(const Scene& scene, const PreprocessParams& params, std::size_t* dropped) {
  if (dropped) *dropped = 0;
  const Points3f& pts = scene.points;
  if (pts.size() < std::size_t(params.cluster_min_points)) return {};
  // Connected components on a grid of cells one tolerance wide: two points can only be connected when their
  // cells touch, so each cell is compared with itself and its 13 "forward" neighbours.
  const float tol = params.cluster_tolerance, tol2 = tol * tol;
  const float inv = 1.f / tol;
  const auto cellOf = [&](const Eigen::Vector3f& p) {
    return Eigen::Vector3i(int(std::floor(p.x() * inv)), int(std::floor(p.y() * inv)), int(std::floor(p.z() * inv)));
  };
  const auto key = [](const Eigen::Vector3i& c) {
    return (std::uint64_t(std::uint32_t(c.x() + (1 << 20)) & 0x1fffff) << 42) |
           (std::uint64_t(std::uint32_t(c.y() + (1 << 20)) & 0x1fffff) << 21) | (std::uint32_t(c.z() + (1 << 20)) & 0x1fffff);
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(pts.size());
  for (std::uint32_t i = 0; i < pts.size(); ++i) keyed[i] = {key(cellOf(pts[i])), i};
  std::sort(keyed.begin(), keyed.end());
  std::unordered_map<std::uint64_t, std::pair<std::size_t, std::size_t>> cells;  // key -> [begin, end) in keyed
  for (std::size_t a = 0; a < keyed.size();) {
    std::size_t b = a;
    while (b < keyed.size() && keyed[b].first == keyed[a].first) ++b;
    cells.emplace(keyed[a].first, std::make_pair(a, b));
    a = b;
  }
  DisjointSets sets(pts.size());
  static const int kForward[14][3] = {{0, 0, 0},  {1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},
                                      {-1, -1, 1}, {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},
                                      {1, 0, 1},  {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
  for (const auto& [k, range] : cells) {
    const Eigen::Vector3i c = cellOf(pts[keyed[range.first].second]);
    for (const auto& d : kForward) {
      const auto it = cells.find(key(c + Eigen::Vector3i(d[0], d[1], d[2])));
      if (it == cells.end()) continue;
      const bool same = d[0] == 0 && d[1] == 0 && d[2] == 0;
      for (std::size_t a = range.first; a < range.second; ++a) {
        const std::uint32_t i = keyed[a].second;
        for (std::size_t b = same ? a + 1 : it->second.first; b < it->second.second; ++b) {
          const std::uint32_t j = keyed[b].second;
          if ((pts[i] - pts[j]).squaredNorm() <= tol2) sets.unite(i, j);
        }
      }
    }
  }
  std::map<std::uint32_t, ClusterIndices> by_root;
  for (std::uint32_t i = 0; i < pts.size(); ++i) by_root[sets.find(i)].push_back(i);
  std::vector<ClusterIndices> clusters;
  for (auto& [root, members] : by_root)
    if (members.size() >= std::size_t(params.cluster_min_points) && members.size() <= std::size_t(params.cluster_max_points))
      clusters.push_back(std::move(members));
  // Largest first; equal sizes by their first point (clusters are disjoint, so this is a total order).
  std::sort(clusters.begin(), clusters.end(), [](const ClusterIndices& a, const ClusterIndices& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  if (clusters.size() > std::size_t(params.max_clusters)) {
    if (dropped) *dropped = clusters.size() - std::size_t(params.max_clusters);
    clusters.resize(std::size_t(params.max_clusters));
  }
  return clusters;
}

}  // namespace objrec::pipeline
