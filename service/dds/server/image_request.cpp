#include "image_request.hpp"

#include "objrec/dds/image_convert.hpp"
#include "objrec/error.hpp"
#include "objrec/model.hpp"

#include <algorithm>

namespace objrec::service {

void checkImageRequest(const dds::RecognitionRequestMsg& req) {
  const std::size_t n_images = req.images._buffer ? req.images._length : 0;
  const std::size_t n_infos = req.camera_infos._buffer ? req.camera_infos._length : 0;
  if (n_images != 1)
    throw Error(ErrorCode::InvalidInput, "an IMAGE request needs images = [colour image], got " +
                                             std::to_string(n_images) + " images");
  if (n_infos > 1)
    throw Error(ErrorCode::InvalidInput, "an IMAGE request takes camera_infos = [] or [its camera], got " +
                                             std::to_string(n_infos));
}

ColourImageInput decodeColourImage(const dds::ImageMsg& image, const dds::CameraInfoMsg* info, const ModelLibrary& library,
                                   const std::vector<std::string>& candidates) {
  ColourImageInput in;
  // 1. The image, and the camera matrix of its camera_info (same size), both checked.
  in.bgr = dds::colourImageOf(image, "image");
  if (info) in.K = dds::cameraMatrixOf(*info, in.bgr.size(), "camera_infos[0]", "images[0]");
  // 2. The primitives to pose: the library's, or those the request names (each must be a primitive).
  if (candidates.empty()) {
    in.primitives = library.primitives();
  } else {
    for (const auto& name : candidates) {
      if (const NamedPrimitive* p = library.findPrimitive(name)) in.primitives.push_back(*p);
      else if (library.findObject(name))
        throw Error(ErrorCode::InvalidInput, "candidate_objects: '" + name +
                                                 "' is view-based, not a primitive: a pose from one image needs a cylinder or a box");
      else throw Error(ErrorCode::NotFound, "candidate_objects: unknown object '" + name + "'");
    }
  }
  in.poses_note = !in.K ? "no camera_info: a pose from one image needs the camera matrix"
                  : in.primitives.empty() ? "the service's model database holds no primitive (objrec-enroll add-primitive)"
                                          : "";
  return in;
}

}  // namespace objrec::service
