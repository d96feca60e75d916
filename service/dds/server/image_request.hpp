// One colour image in (IMAGE requests, a STEREO request's left image, ROS 2 /objrec/image): what the service
// decodes and checks before it detects -- the image, the camera matrix of its optional camera_info, the primitives
// to pose. Apart from recognition_handler so that the fuzz harness (tests/fuzz/harness_dds_request.cpp) runs the
// service's own decoding.
#pragma once

#include "objrec/dds/image_convert.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/primitive.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace objrec {
class ModelLibrary;
}

namespace objrec::service {

/// A colour image decoded and checked, ready for enhancement + ROI_shape + the mono poses.
struct ColourImageInput {
  cv::Mat bgr;                              ///< 8-bit BGR copy of the image
  std::optional<Eigen::Matrix3d> K;         ///< [px] from the camera_info, when one came
  std::vector<NamedPrimitive> primitives;   ///< to pose: the library's, or the candidates (each a primitive)
  std::string poses_note;                   ///< why no pose will be tried ("" when they will)
};

/// IMAGE requests: images = [colour image], camera_infos = [] or [its camera]. Error(InvalidInput) otherwise.
void checkImageRequest(const dds::RecognitionRequestMsg& req);

/// The image (mono8, mono16, rgb8, bgr8, rgba8, bgra8), the camera matrix of `info` (null: none; same size as the
/// image), and the primitives of `library` to pose (all when `candidates` is empty). Error(InvalidInput) naming
/// the problem for a bad image or camera_info or a view-based candidate, Error(NotFound) for an unknown one.
ColourImageInput decodeColourImage(const dds::ImageMsg& image, const dds::CameraInfoMsg* info, const ModelLibrary& library,
                                   const std::vector<std::string>& candidates);

}  // namespace objrec::service
