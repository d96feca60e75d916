// All conversions between the outside world's cloud formats and objrec::PointCloud live here:
// PCD and PLY files, and buffers in ROS 2 sensor_msgs/PointCloud2 layout (the DDS adapters call the same parser).
#pragma once

#include "objrec/cloud.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace objrec {

/// sensor_msgs/PointField datatypes.
enum class PointFieldType : std::uint8_t {
  Int8 = 1, Uint8 = 2, Int16 = 3, Uint16 = 4, Int32 = 5, Uint32 = 6, Float32 = 7, Float64 = 8
};

struct PointFieldDesc {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;  ///< a PointFieldType value
  std::uint32_t count = 1;
};

/// A non-owning view of a cloud in PointCloud2 layout.
struct PointCloud2View {
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::vector<PointFieldDesc> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0;
  std::uint32_t row_step = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
  std::string frame_id;
};

/// An owning PointCloud2-layout buffer (x, y, z float32, then rgb packed as float32 when present).
struct PointCloud2Buffer {
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::vector<PointFieldDesc> fields;
  std::uint32_t point_step = 0;
  std::uint32_t row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
  std::string frame_id;
  PointCloud2View view() const;
};

/// Sanity limits applied to every input cloud.
struct InputLimits {
  std::size_t max_points = 5'000'000;  ///< larger clouds are refused (a 1280x960 organized cloud has 1.2 M)
  float max_abs_coordinate = 1.0e4f;   ///< [m] finite points farther than this are treated as corrupt input
};

/// Parses a PointCloud2-layout buffer with fields x, y, z (float32 or float64) and optionally rgb/rgba
/// (packed float32/uint32) and intensity (any numeric type).
/// Throws Error(InvalidInput) naming the problem: missing x/y/z, wrong point_step or row_step, data shorter than
/// height*row_step, big-endian data, absurd dimensions, unknown field layout.
PointCloud fromPointCloud2(const PointCloud2View& msg, const InputLimits& limits = {});

/// Packs `cloud` as x, y, z float32 (+ rgb float32 when present), keeping its organization.
PointCloud2Buffer toPointCloud2(const PointCloud& cloud);

/// Loads a .pcd or .ply file (ASCII or binary; XYZ, XYZRGB(A), XYZI; organized or not).
/// Throws Error(NotFound) for a missing file, Error(Io) for an unreadable one, Error(InvalidInput) for a file
/// without usable x/y/z fields.
PointCloud loadCloud(const std::string& path, const InputLimits& limits = {});

/// Writes points (and normals, when given) as binary PCD or binary PLY, chosen by the file's extension.
void saveCloud(const std::string& path, const Points3f& points, const Points3f& normals = {});
void saveCloud(const std::string& path, const PointCloud& cloud);

}  // namespace objrec
