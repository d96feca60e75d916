// Images as the stereo and depth code takes them: an OpenCV matrix plus the ROS sensor_msgs/Image encoding that
// says what its channels mean. ImageView is the plain, non-owning sensor_msgs/Image layout a DDS adapter fills
// from the wire; toImage() turns it into an Image without copying where the layout allows.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace objrec::stereo {

/// The sensor_msgs/image_encodings this code accepts.
enum class Encoding {
  Mono8,    ///< "mono8" / "8UC1": grey 0..255
  Mono16,   ///< "mono16": grey 0..65535 (range-gated intensity)
  Rgb8,     ///< "rgb8"
  Bgr8,     ///< "bgr8" (OpenCV's order)
  Rgba8,    ///< "rgba8"
  Bgra8,    ///< "bgra8"
  Depth16U, ///< "16UC1": depth in millimetres, 0 = no measurement
  Depth32F, ///< "32FC1": depth in metres, 0 / NaN / inf = no measurement
};

/// "mono8" -> Encoding::Mono8 ...; Error(InvalidInput) for an encoding this code does not take.
Encoding parseEncoding(const std::string& name);
const char* toString(Encoding e);
/// OpenCV type of an encoding (CV_8UC1, CV_16UC1, CV_8UC3, ...).
int cvType(Encoding e);

/// An image with its encoding. `mat` may share memory with the caller's buffer.
struct Image {
  cv::Mat mat;
  Encoding encoding = Encoding::Mono8;
  bool empty() const { return mat.empty(); }
  cv::Size size() const { return mat.size(); }
};

/// Non-owning sensor_msgs/Image layout.
struct ImageView {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::string encoding;      ///< sensor_msgs/image_encodings name
  bool is_bigendian = false;
  std::uint32_t step = 0;    ///< bytes per row
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
};

/// Wraps a view as an Image (no copy; the view's buffer must outlive the result; big-endian 16-bit data is
/// byte-swapped into a copy). Error(InvalidInput) naming `what` for an unknown encoding, step < width * pixel
/// size, data shorter than height * step, or zero size.
Image toImage(const ImageView& view, const std::string& what = "image");

/// Reads an image file (PNG, TIFF, PPM, ...) unchanged (16-bit stays 16-bit). Three-channel files become Bgr8,
/// four-channel Bgra8, 8-bit grey Mono8, 16-bit grey Mono16 (or Depth16U with `as_depth`), float Depth32F.
/// Error(NotFound) for a missing file, Error(Io) for one OpenCV cannot decode.
Image readImage(const std::string& path, bool as_depth = false);

/// 8-bit grey version of an intensity/colour image (mono16 is scaled by 1/256), for matching and markers.
cv::Mat toGray8(const Image& image);
/// 8-bit BGR version of an intensity/colour image (grey replicated), for colouring clouds.
cv::Mat toBgr8(const Image& image);

}  // namespace objrec::stereo
