#include "objrec/cloud.hpp"

namespace objrec {

namespace {
bool finite(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }
}  // namespace

std::size_t countFinite(const Points3f& points) {
  std::size_t n = 0;
  for (const auto& p : points) n += finite(p) ? 1 : 0;
  return n;
}

PointCloud removeNonFinite(const PointCloud& cloud) {
  PointCloud out;
  out.frame_id = cloud.frame_id;
  out.points.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!finite(cloud.points[i])) continue;
    out.points.push_back(cloud.points[i]);
    if (cloud.hasRgb()) out.rgb.push_back(cloud.rgb[i]);
    if (cloud.hasIntensity()) out.intensity.push_back(cloud.intensity[i]);
    if (cloud.hasConfidence()) out.confidence.push_back(cloud.confidence[i]);
  }
  out.width = static_cast<std::uint32_t>(out.points.size());
  out.height = 1;
  return out;
}

void transformInPlace(Points3f& points, const Eigen::Isometry3f& T) {
  for (auto& p : points) p = T * p;
}

void rotateInPlace(Points3f& normals, const Eigen::Isometry3f& T) {
  const Eigen::Matrix3f R = T.linear();
  for (auto& n : normals) n = R * n;
}

Eigen::Vector3f centroid(const Points3f& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& p : points) {
    if (!finite(p)) continue;
    sum += p.cast<double>();
    ++n;
  }
  return n ? Eigen::Vector3f((sum / double(n)).cast<float>()) : Eigen::Vector3f::Zero();
}

Aabb bounds(const Points3f& points) {
  Aabb box;
  for (const auto& p : points) {
    if (!finite(p)) continue;
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

}  // namespace objrec
