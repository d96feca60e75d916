#include "objrec/dds/image_convert.hpp"

#include "objrec/error.hpp"

#include <algorithm>

namespace objrec::dds {

stereo::ImageView viewOf(const ImageMsg& msg) {
  stereo::ImageView v;
  v.width = msg.width;
  v.height = msg.height;
  v.encoding = str(msg.encoding);
  v.is_bigendian = msg.is_bigendian != 0;
  v.step = msg.step;
  v.data = msg.data._buffer;
  v.data_size = msg.data._buffer ? msg.data._length : 0;
  return v;
}

stereo::CameraInfo fromWire(const CameraInfoMsg& msg) {
  stereo::CameraInfo c;
  c.frame_id = str(msg.header.frame_id);
  c.width = msg.width;
  c.height = msg.height;
  c.distortion_model = str(msg.distortion_model);
  if (msg.d._buffer) c.D.assign(msg.d._buffer, msg.d._buffer + msg.d._length);
  std::copy(msg.k, msg.k + 9, c.K.begin());
  std::copy(msg.r, msg.r + 9, c.R.begin());
  std::copy(msg.p, msg.p + 12, c.P.begin());
  return c;
}

void fillImage(ImageMsg& out, const stereo::Image& image, const HeaderMsg& header, Arena& arena) {
  if (image.empty()) throw Error(ErrorCode::InvalidInput, "cannot send an empty image");
  out.header = copyHeader(header, arena);
  out.width = std::uint32_t(image.mat.cols);
  out.height = std::uint32_t(image.mat.rows);
  out.encoding = arena.str(stereo::toString(image.encoding));
  out.is_bigendian = 0;
  const std::size_t row = std::size_t(image.mat.cols) * image.mat.elemSize();
  out.step = std::uint32_t(row);
  const std::size_t n = row * std::size_t(image.mat.rows);
  if (image.mat.isContinuous()) {
    // The wire type's buffer is non-const, but a borrowed sequence is only read by dds_write.
    setSequence(out.data, const_cast<std::uint8_t*>(image.mat.ptr<std::uint8_t>()), n);
  } else {
    auto* buf = arena.array<std::uint8_t>(n);
    for (int r = 0; r < image.mat.rows; ++r) std::copy(image.mat.ptr<std::uint8_t>(r), image.mat.ptr<std::uint8_t>(r) + row, buf + std::size_t(r) * row);
    setSequence(out.data, buf, n);
  }
}

void fillCameraInfo(CameraInfoMsg& out, const stereo::CameraInfo& info, const HeaderMsg& header, Arena& arena) {
  out = CameraInfoMsg{};
  out.header = copyHeader(header, arena);
  out.width = info.width;
  out.height = info.height;
  out.distortion_model = arena.str(info.distortion_model);
  auto* d = arena.array<double>(info.D.size());
  std::copy(info.D.begin(), info.D.end(), d);
  setSequence(out.d, d, info.D.size());
  std::copy(info.K.begin(), info.K.end(), out.k);
  std::copy(info.R.begin(), info.R.end(), out.r);
  std::copy(info.P.begin(), info.P.end(), out.p);
}

}  // namespace objrec::dds
