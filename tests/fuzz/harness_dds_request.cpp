// Fuzz target: objrec's RecognitionRequest as the service receives it: CDR bytes -> Cyclone's deserialiser ->
// what Server::processRequest does before recognising: the options (dds::fromWire), then the cloud
// (fromPointCloud2) or the images (ImageInput: stereo pair or depth image -> cloud, with default stereo params).
#include "cdr.hpp"
#include "fuzz.hpp"

#include "image_input.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/error.hpp"

#include <chrono>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace objrec;
  static const service::ImageInput images{stereo::StereoParams{}};
  fuzz::CdrSample<dds::RecognitionRequestMsg> s(objrec_msg_dds__RecognitionRequest__desc, data, size);
  if (!s.get()) return 0;
  const dds::RecognitionRequestMsg& req = *s.get();
  try {
    const RequestOptions options = dds::fromWire(req.options, std::chrono::steady_clock::now());
    (void)options;
    if (req.input_kind == objrec_msg_dds__InputKind_Constants_POINT_CLOUD)
      fuzz::requireConsistent(fromPointCloud2(dds::viewOf(req.cloud)));
    else
      images.toCloud(req);
  } catch (const Error&) {
    // Refused with a message naming the problem: the service answers INVALID_INPUT.
  }
  return 0;
}
