// The internal point cloud type: what every input (file, PointCloud2 buffer, stereo, depth image) is converted
// to once, and what the pipeline works on. Plain Eigen + std so that this header stays cheap to include;
// PCL types appear only inside the core's .cpp files.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

using Points3f = std::vector<Eigen::Vector3f>;

/// A point cloud in metres, in the frame named by `frame_id`.
/// Organized clouds (height > 1) keep one entry per pixel, row-major, with NaN coordinates for invalid pixels;
/// unorganized clouds have height == 1. `rgb`, `intensity` and `confidence` are either empty or the same size as
/// `points`.
struct PointCloud {
  Points3f points;
  std::vector<std::array<std::uint8_t, 3>> rgb;
  std::vector<float> intensity;
  /// Per-point confidence in [0, 1] from the sensor (objrec's census matcher: the cost peak ratio after the
  /// left-right check, 0 where the disparity was filled in). Empty when the source has none; the recogniser then
  /// keeps every point (`recognition.preprocess.min_point_confidence`).
  std::vector<float> confidence;
  std::uint32_t width = 0;   ///< points per row (== points.size() when unorganized)
  std::uint32_t height = 1;  ///< rows; > 1 means organized
  std::string frame_id;
  /// Where the sensor was, in the cloud's frame, when the file says so (a PCD VIEWPOINT other than the default).
  std::optional<Eigen::Vector3f> sensor_origin;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool organized() const { return height > 1; }
  bool hasRgb() const { return !rgb.empty(); }
  bool hasIntensity() const { return !intensity.empty(); }
  bool hasConfidence() const { return !confidence.empty(); }
};

/// Points with unit normals, e.g. a model view in its object's frame. `normals` is empty or matches `points`.
struct OrientedPoints {
  Points3f points;
  Points3f normals;
  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

/// Number of points whose three coordinates are finite.
std::size_t countFinite(const Points3f& points);

/// Returns an unorganized copy of `cloud` without non-finite points (colour and intensity kept aligned).
PointCloud removeNonFinite(const PointCloud& cloud);

/// Applies `T` (a rigid transform) to every point in place; NaN points stay NaN.
void transformInPlace(Points3f& points, const Eigen::Isometry3f& T);
/// Applies the rotation of `T` to every normal in place.
void rotateInPlace(Points3f& normals, const Eigen::Isometry3f& T);

/// Centroid of the finite points (zero when there are none).
Eigen::Vector3f centroid(const Points3f& points);

/// Axis-aligned bounds of the finite points; min > max when there are none.
struct Aabb {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f max = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());
  bool valid() const { return (min.array() <= max.array()).all(); }
  Eigen::Vector3f size() const { return valid() ? Eigen::Vector3f(max - min) : Eigen::Vector3f::Zero(); }
  Eigen::Vector3f center() const { return valid() ? Eigen::Vector3f((max + min) / 2) : Eigen::Vector3f::Zero(); }
};
Aabb bounds(const Points3f& points);

}  // namespace objrec
