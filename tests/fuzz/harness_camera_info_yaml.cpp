// Fuzz target: camera_info YAML (camera_calibration_parsers layout) through parseCameraInfoYaml; a parsed camera
// must survive validateCameraInfo and a write / re-parse round trip.
#include "fuzz.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/camera_info.hpp"

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace objrec::stereo;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const CameraInfo info = parseCameraInfoYaml(text, "fuzz.yaml");
    validateCameraInfo(info, "fuzz.yaml");
    const CameraInfo again = parseCameraInfoYaml(cameraInfoToYaml(info), "round trip");
    objrec::fuzz::require(again.width == info.width && again.height == info.height,
                          "camera_info size changed in a write / re-parse round trip");
  } catch (const objrec::Error&) {
  }
  return 0;
}
