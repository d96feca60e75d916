// PCL's SACMODEL_CYLINDER and the tutorial's plane removal, behind an Eigen-only header (pcl_cylinder.hpp).
#include "objrec/underwater/pcl_cylinder.hpp"

#include "objrec/error.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <chrono>
#include <cmath>

namespace objrec::underwater {

namespace {

struct PclInput {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::Normal>::Ptr normals{new pcl::PointCloud<pcl::Normal>};
  std::vector<std::size_t> index;  // input index of each PCL point
};

PclInput toPcl(const Cloud3f& points, const Cloud3f& normals, const char* who) {
  if (points.empty()) throw Error(ErrorCode::InvalidInput, std::string(who) + ": the cloud is empty");
  if (normals.size() != points.size())
    throw Error(ErrorCode::InvalidInput, std::string(who) + ": " + std::to_string(normals.size()) + " normals for " +
                                             std::to_string(points.size()) + " points");
  PclInput in;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite() || !normals[i].allFinite()) continue;
    in.cloud->push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
    pcl::Normal n;
    n.normal_x = normals[i].x();
    n.normal_y = normals[i].y();
    n.normal_z = normals[i].z();
    in.normals->push_back(n);
    in.index.push_back(i);
  }
  return in;
}

}  // namespace

CylinderFit fitCylinderPcl(const Cloud3f& points, const Cloud3f& normals, const CylinderFitConfig& config,
                           std::optional<double> known_radius) {
  validateCylinderFitConfig(config);
  const auto& cp = config.common;
  PclInput in = toPcl(points, normals, "PCL cylinder fit");
  if (in.cloud->size() < std::size_t(cp.min_points))
    throw Error(ErrorCode::InvalidInput, "PCL cylinder fit: only " + std::to_string(in.cloud->size()) +
                                             " finite points with a normal; a fit needs at least " + std::to_string(cp.min_points));
  double rmin = cp.radius_min, rmax = cp.radius_max;
  if (known_radius) {
    rmin = std::max(0.0, *known_radius - cp.radius_tolerance);
    rmax = *known_radius + cp.radius_tolerance;
  }
  pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_CYLINDER);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setNormalDistanceWeight(1.0 - cp.weight);
  seg.setMaxIterations(config.ransac.max_iterations);
  seg.setProbability(config.ransac.confidence);
  seg.setDistanceThreshold(cp.threshold);
  seg.setRadiusLimits(rmin, rmax);
  seg.setInputCloud(in.cloud);
  seg.setInputNormals(in.normals);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeff;
  const auto t0 = std::chrono::steady_clock::now();
  seg.segment(inliers, coeff);
  CylinderFit fit;
  fit.ms_fit = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  fit.known_radius = known_radius;
  fit.points = in.cloud->size();
  fit.dropped = points.size() - in.cloud->size();
  if (coeff.values.size() != 7) {
    fit.reason = "PCL found no cylinder";
    return fit;
  }
  Cylinder c;
  c.point = Eigen::Vector3d(coeff.values[0], coeff.values[1], coeff.values[2]);
  c.direction = Eigen::Vector3d(coeff.values[3], coeff.values[4], coeff.values[5]).normalized();
  c.radius = coeff.values[6];
  // Reported as fitCylinder reports, with the inliers by eq. 8.
  std::vector<Eigen::Vector3d> inlier_points;
  for (const std::size_t i : in.index)
    if (weightedDistance(c, points[i].cast<double>(), normals[i].cast<double>(), cp.weight) < cp.threshold)
      inlier_points.push_back(points[i].cast<double>());
  reportCylinderFit(c, inlier_points, fit.points, cp, fit);
  return fit;
}

std::vector<std::size_t> removeDominantPlane(const Cloud3f& points, const Cloud3f& normals, double threshold, double normal_weight,
                                             int iterations, Eigen::Vector4d* plane) {
  PclInput in = toPcl(points, normals, "plane removal");
  if (in.cloud->size() < 3) throw Error(ErrorCode::InvalidInput, "plane removal: fewer than 3 finite points with a normal");
  pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_NORMAL_PLANE);
  seg.setNormalDistanceWeight(normal_weight);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setMaxIterations(iterations);
  seg.setDistanceThreshold(threshold);
  seg.setInputCloud(in.cloud);
  seg.setInputNormals(in.normals);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeff;
  seg.segment(inliers, coeff);
  if (plane && coeff.values.size() == 4) *plane = Eigen::Vector4d(coeff.values[0], coeff.values[1], coeff.values[2], coeff.values[3]);
  std::vector<char> on(in.cloud->size(), 0);
  for (int i : inliers.indices) on[std::size_t(i)] = 1;
  std::vector<std::size_t> keep;
  for (std::size_t k = 0; k < on.size(); ++k)
    if (!on[k]) keep.push_back(in.index[k]);
  return keep;
}

}  // namespace objrec::underwater
