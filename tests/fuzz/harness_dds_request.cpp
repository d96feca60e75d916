// Fuzz target: objrec's RecognitionRequest as the service receives it: CDR bytes -> Cyclone's deserialiser ->
// what RecognitionHandler::serve does before recognising: the options (dds::fromWire), then the cloud
// (fromPointCloud2), the images (ImageInput: stereo pair or depth image -> cloud, with default stereo params), or an
// IMAGE request's colour image, optional camera_info and candidates (checkImageRequest + decodeColourImage, against
// a library holding one cylinder, as the handler does before detecting).
#include "cdr.hpp"
#include "fuzz.hpp"

#include "image_input.hpp"
#include "image_request.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/error.hpp"
#include "objrec/model.hpp"

#include <chrono>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace objrec;
  static const service::ImageInput images{stereo::StereoParams{}};
  static const std::shared_ptr<const ModelLibrary> library =
      ModelLibrary::build({}, RecognitionParams{}, 1, nullptr, {NamedPrimitive{"pipe", Primitive::cylinder(0.05)}});
  fuzz::CdrSample<dds::RecognitionRequestMsg> s(objrec_msg_dds__RecognitionRequest__desc, data, size);
  if (!s.get()) return 0;
  const dds::RecognitionRequestMsg& req = *s.get();
  try {
    const RequestOptions options = dds::fromWire(req.options, std::chrono::steady_clock::now());
    if (req.input_kind == objrec_msg_dds__InputKind_Constants_POINT_CLOUD) {
      fuzz::requireConsistent(fromPointCloud2(dds::viewOf(req.cloud)));
    } else if (req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE) {
      service::checkImageRequest(req);
      const service::ColourImageInput in =
          service::decodeColourImage(req.images._buffer[0], req.camera_infos._length ? &req.camera_infos._buffer[0] : nullptr,
                                     *library, options.candidate_objects);
      // What the detector is handed: a non-empty 8-bit BGR image, a finite camera matrix.
      fuzz::require(!in.bgr.empty() && in.bgr.type() == CV_8UC3, "decodeColourImage gave an empty or non-BGR image");
      fuzz::require(!in.K || in.K->allFinite(), "decodeColourImage gave a camera matrix that is not finite");
    } else {
      images.toCloud(req);
    }
  } catch (const Error&) {
    // Refused with a message naming the problem: the service answers INVALID_INPUT (NOT_FOUND for an unknown
    // candidate).
  }
  return 0;
}
