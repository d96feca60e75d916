// Image encodings, sensor_msgs/Image views and image files.
#include "objrec/stereo/image.hpp"

#include "objrec/error.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <filesystem>

namespace objrec::stereo {

namespace {
struct EncodingName {
  const char* name;
  Encoding encoding;
};
constexpr EncodingName kNames[] = {
    {"mono8", Encoding::Mono8}, {"8UC1", Encoding::Mono8},   {"mono16", Encoding::Mono16}, {"rgb8", Encoding::Rgb8},
    {"bgr8", Encoding::Bgr8},   {"8UC3", Encoding::Bgr8},    {"rgba8", Encoding::Rgba8},   {"bgra8", Encoding::Bgra8},
    {"16UC1", Encoding::Depth16U}, {"32FC1", Encoding::Depth32F},
};
}  // namespace

Encoding parseEncoding(const std::string& name) {
  for (const auto& n : kNames)
    if (name == n.name) return n.encoding;
  throw Error(ErrorCode::InvalidInput, "image encoding '" + name +
                                           "' is not supported (mono8, mono16, rgb8, bgr8, rgba8, bgra8, 16UC1, 32FC1)");
}

const char* toString(Encoding e) {
  switch (e) {
    case Encoding::Mono8: return "mono8";
    case Encoding::Mono16: return "mono16";
    case Encoding::Rgb8: return "rgb8";
    case Encoding::Bgr8: return "bgr8";
    case Encoding::Rgba8: return "rgba8";
    case Encoding::Bgra8: return "bgra8";
    case Encoding::Depth16U: return "16UC1";
    case Encoding::Depth32F: return "32FC1";
  }
  return "?";
}

int cvType(Encoding e) {
  switch (e) {
    case Encoding::Mono8: return CV_8UC1;
    case Encoding::Mono16: return CV_16UC1;
    case Encoding::Rgb8: case Encoding::Bgr8: return CV_8UC3;
    case Encoding::Rgba8: case Encoding::Bgra8: return CV_8UC4;
    case Encoding::Depth16U: return CV_16UC1;
    case Encoding::Depth32F: return CV_32FC1;
  }
  return CV_8UC1;
}

Image toImage(const ImageView& v, const std::string& what) {
  const Encoding e = parseEncoding(v.encoding);
  const int type = cvType(e);
  const std::size_t pixel = CV_ELEM_SIZE(type);
  if (v.width == 0 || v.height == 0) throw Error(ErrorCode::InvalidInput, what + ": image size is 0");
  if (v.step < std::size_t(v.width) * pixel)
    throw Error(ErrorCode::InvalidInput, what + ": step " + std::to_string(v.step) + " is smaller than width * " +
                                             std::to_string(pixel) + " bytes");
  if (!v.data || v.data_size < std::size_t(v.height) * v.step)
    throw Error(ErrorCode::InvalidInput, what + ": data holds " + std::to_string(v.data_size) + " bytes, " +
                                             std::to_string(std::size_t(v.height) * v.step) + " expected");
  Image img;
  img.encoding = e;
  if (v.step % CV_ELEM_SIZE1(type) == 0) {
    img.mat = cv::Mat(int(v.height), int(v.width), type, const_cast<std::uint8_t*>(v.data), v.step);
  } else {
    // A message may pad its rows by any number of bytes; cv::Mat needs a step that is a multiple of the channel
    // size (found by the fuzzer: an uncaught cv::Exception), so such rows are copied into a packed image.
    img.mat = cv::Mat(int(v.height), int(v.width), type);
    for (int r = 0; r < img.mat.rows; ++r)
      std::memcpy(img.mat.ptr<std::uint8_t>(r), v.data + std::size_t(r) * v.step, std::size_t(v.width) * pixel);
  }
  const bool multibyte = CV_ELEM_SIZE1(type) > 1;
  if (v.is_bigendian && multibyte) {  // the host is little-endian (x86/ARM): swap into a copy
    cv::Mat copy = img.mat.clone();
    const std::size_t esz = CV_ELEM_SIZE1(type);
    for (int r = 0; r < copy.rows; ++r) {
      std::uint8_t* p = copy.ptr<std::uint8_t>(r);
      for (std::size_t i = 0; i + esz <= std::size_t(copy.cols) * pixel; i += esz) std::reverse(p + i, p + i + esz);
    }
    img.mat = copy;
  }
  return img;
}

Image readImage(const std::string& path, bool as_depth) {
  if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "image file '" + path + "' does not exist");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::Io, "image file '" + path + "' cannot be decoded: " + e.what());
  }
  if (m.empty()) throw Error(ErrorCode::Io, "image file '" + path + "' cannot be read or decoded (not an image?)");
  Image img;
  if (m.depth() == CV_16U && m.channels() == 3) {  // 16-bit colour: keep 8 bits
    m.convertTo(m, CV_8U, 1.0 / 256);
  }
  switch (m.type()) {
    case CV_8UC1: img.encoding = Encoding::Mono8; break;
    case CV_8UC3: img.encoding = Encoding::Bgr8; break;
    case CV_8UC4: img.encoding = Encoding::Bgra8; break;
    case CV_16UC1: img.encoding = as_depth ? Encoding::Depth16U : Encoding::Mono16; break;
    case CV_32FC1: img.encoding = Encoding::Depth32F; break;
    default:
      throw Error(ErrorCode::InvalidInput, "image file '" + path + "' has " + std::to_string(m.channels()) +
                                               " channels of an unsupported depth");
  }
  img.mat = m;
  return img;
}

cv::Mat toGray8(const Image& image) {
  cv::Mat out;
  switch (image.encoding) {
    case Encoding::Mono8: return image.mat;
    case Encoding::Mono16: image.mat.convertTo(out, CV_8U, 1.0 / 256); return out;
    case Encoding::Rgb8: cv::cvtColor(image.mat, out, cv::COLOR_RGB2GRAY); return out;
    case Encoding::Bgr8: cv::cvtColor(image.mat, out, cv::COLOR_BGR2GRAY); return out;
    case Encoding::Rgba8: cv::cvtColor(image.mat, out, cv::COLOR_RGBA2GRAY); return out;
    case Encoding::Bgra8: cv::cvtColor(image.mat, out, cv::COLOR_BGRA2GRAY); return out;
    case Encoding::Depth16U:
    case Encoding::Depth32F: break;
  }
  throw Error(ErrorCode::InvalidInput, std::string("a ") + toString(image.encoding) + " depth image is not an intensity image");
}

cv::Mat toBgr8(const Image& image) {
  cv::Mat out;
  switch (image.encoding) {
    case Encoding::Mono8: cv::cvtColor(image.mat, out, cv::COLOR_GRAY2BGR); return out;
    case Encoding::Mono16: {
      cv::Mat g;
      image.mat.convertTo(g, CV_8U, 1.0 / 256);
      cv::cvtColor(g, out, cv::COLOR_GRAY2BGR);
      return out;
    }
    case Encoding::Rgb8: cv::cvtColor(image.mat, out, cv::COLOR_RGB2BGR); return out;
    case Encoding::Bgr8: return image.mat;
    case Encoding::Rgba8: cv::cvtColor(image.mat, out, cv::COLOR_RGBA2BGR); return out;
    case Encoding::Bgra8: cv::cvtColor(image.mat, out, cv::COLOR_BGRA2BGR); return out;
    case Encoding::Depth16U:
    case Encoding::Depth32F: break;
  }
  throw Error(ErrorCode::InvalidInput, std::string("a ") + toString(image.encoding) + " depth image is not a colour image");
}

}  // namespace objrec::stereo
