// Fuzz target: a Middlebury 2014 calib.txt through parseMiddleburyCalib, then validateStereoCalibration and the
// disparity-to-depth matrix the stereo pipeline builds from it.
#include "fuzz.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/camera_info.hpp"

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace objrec::stereo;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const StereoCalibration calib = parseMiddleburyCalib(text, "fuzz calib.txt");
    validateStereoCalibration(calib);
    volatile double q = disparityToDepthQ(calib)(2, 3);
    (void)q;
  } catch (const objrec::Error&) {
  }
  return 0;
}
