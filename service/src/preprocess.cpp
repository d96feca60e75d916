// Scene -> object clusters (paper 003 section III): world frame, crop box, voxel grid, statistical outlier
// removal, optional dominant-plane removal, Euclidean clustering.
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "pipeline.hpp"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>

namespace objrec::pipeline {

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const Points3f& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*pc)[i].getVector3fMap() = points[i];
  pc->is_dense = true;
  return pc;
}

Points3f removeOutliers(const Points3f& points, int mean_k, float stddev) {
  if (mean_k <= 0 || points.size() <= std::size_t(mean_k)) return points;
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(toPcl(points));
  sor.setMeanK(mean_k);
  sor.setStddevMulThresh(stddev);
  pcl::Indices kept;
  sor.filter(kept);
  Points3f out;
  out.reserve(kept.size());
  for (auto i : kept) out.push_back(points[std::size_t(i)]);
  return out;
}

// Removes the largest plane when it holds enough of the scene (a table under the objects).
Points3f removeDominantPlane(const Points3f& points, float distance, float min_share) {
  if (points.size() < 100) return points;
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
  if (inliers.indices.size() < min_share * float(points.size())) return points;
  std::vector<char> is_plane(points.size(), 0);
  for (auto i : inliers.indices) is_plane[std::size_t(i)] = 1;
  Points3f out;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!is_plane[i]) out.push_back(points[i]);
  return out;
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
  for (const auto& p : cloud.points)
    if (p.allFinite() && p.cwiseAbs().maxCoeff() <= limits.max_abs_coordinate) points.push_back(T_work_sensor * p);
  scene.finite_points = points.size();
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
  points = removeOutliers(points, params.outlier_mean_k, params.outlier_stddev);
  scene.occluders = points;
  if (params.remove_plane) points = removeDominantPlane(points, params.plane_distance, params.plane_min_share);
  scene.points = std::move(points);
  return scene;
}

std::vector<Points3f> extractClusters(const Scene& scene, const PreprocessParams& params, std::size_t* dropped) {
  std::vector<Points3f> clusters;
  if (dropped) *dropped = 0;
  if (scene.points.size() < std::size_t(params.cluster_min_points)) return clusters;
  auto pc = toPcl(scene.points);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(pc);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(params.cluster_tolerance);
  ec.setMinClusterSize(params.cluster_min_points);
  ec.setMaxClusterSize(params.cluster_max_points);
  ec.setSearchMethod(tree);
  ec.setInputCloud(pc);
  std::vector<pcl::PointIndices> found;
  ec.extract(found);
  for (const auto& indices : found) {
    Points3f c;
    c.reserve(indices.indices.size());
    for (auto i : indices.indices) c.push_back(scene.points[std::size_t(i)]);
    clusters.push_back(std::move(c));
  }
  // Largest first; equal sizes ordered by centroid so that the order never depends on the search structure.
  std::vector<Eigen::Vector3f> centres;
  for (const auto& c : clusters) centres.push_back(centroid(c));
  std::vector<std::size_t> order(clusters.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (clusters[a].size() != clusters[b].size()) return clusters[a].size() > clusters[b].size();
    return std::lexicographical_compare(centres[a].data(), centres[a].data() + 3, centres[b].data(), centres[b].data() + 3);
  });
  std::vector<Points3f> sorted;
  for (std::size_t i : order) sorted.push_back(std::move(clusters[i]));
  if (sorted.size() > std::size_t(params.max_clusters)) {
    if (dropped) *dropped = sorted.size() - std::size_t(params.max_clusters);
    sorted.resize(std::size_t(params.max_clusters));
  }
  return sorted;
}

}  // namespace objrec::pipeline
