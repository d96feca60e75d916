// Fuzz target: ROS 2 sensor_msgs PointCloud2, Image and CameraInfo samples as they arrive on the service's ROS 2
// topics: CDR bytes -> Cyclone's deserialiser -> objrec's conversion and validation (fromPointCloud2,
// stereo::toImage, stereo::validateCameraInfo). The first byte picks the type; the rest is the serialised sample.
#include "cdr.hpp"
#include "fuzz.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/error.hpp"

namespace {

using namespace objrec;

void cloud(const std::uint8_t* data, std::size_t size) {
  fuzz::CdrSample<dds::PointCloud2Msg> s(sensor_msgs_msg_dds__PointCloud2__desc, data, size);
  if (!s.get()) return;
  fuzz::requireConsistent(fromPointCloud2(dds::viewOf(*s.get())));
}

void image(const std::uint8_t* data, std::size_t size) {
  fuzz::CdrSample<dds::ImageMsg> s(sensor_msgs_msg_dds__Image__desc, data, size);
  if (!s.get()) return;
  const stereo::ImageView view = dds::viewOf(*s.get());
  const stereo::Image im = stereo::toImage(view, "image");
  fuzz::require(!im.empty() && im.mat.cols == int(view.width) && im.mat.rows == int(view.height),
                "a decoded image does not have the message's size");
  // Every pixel of the Mat must lie in the sample's buffer (or in toImage's own copy): touch them all.
  volatile double sum = cv::sum(im.mat)[0];
  (void)sum;
}

void cameraInfo(const std::uint8_t* data, std::size_t size) {
  fuzz::CdrSample<dds::CameraInfoMsg> s(sensor_msgs_msg_dds__CameraInfo__desc, data, size);
  if (!s.get()) return;
  stereo::validateCameraInfo(dds::fromWire(*s.get()), "camera_info");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  try {
    switch (data[0] % 3) {
      case 0: cloud(data + 1, size - 1); break;
      case 1: image(data + 1, size - 1); break;
      case 2: cameraInfo(data + 1, size - 1); break;
    }
  } catch (const objrec::Error&) {
    // Refused with a message naming the problem.
  }
  return 0;
}
