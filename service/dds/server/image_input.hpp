// Stereo and depth requests (input_kind STEREO / DEPTH): the request's sensor_msgs Images and CameraInfos ->
// objrec_stereo (rectify, match, reproject; or depth -> cloud) -> the cloud the recogniser takes, and, when the
// stereo config resolves one (marker or fixed extrinsic), T_world_sensor for the request's options.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/stereo/params.hpp"
#include "objrec/stereo/pipeline.hpp"

#include <Eigen/Geometry>

#include <optional>

namespace objrec::service {

struct ImageCloud {
  PointCloud cloud;                                ///< organized, left rectified (stereo) or depth camera frame
  std::optional<Eigen::Isometry3d> T_world_sensor; ///< from the marker / fixed extrinsic, when resolved
  double ms = 0;                                   ///< images -> cloud
};

/// Thread-safe: each worker thread keeps its own pipeline for the last calibration it saw, so a stream from one
/// rig computes its rectification maps once per thread.
class ImageInput {
 public:
  /// `crop_box`: the recogniser's world crop box, for stereo.roi.from_crop_box. Error(Config) for bad params.
  explicit ImageInput(stereo::StereoParams params, std::optional<stereo::WorldBox> crop_box = std::nullopt);

  /// STEREO: images = [left, right], camera_infos = [left, right]. DEPTH: images = [depth (, intensity or
  /// colour)], camera_infos = [depth (, colour: ignored, the image must be registered to the depth)].
  /// Error(InvalidInput) naming the problem: wrong number of images or camera_infos, bad encoding or size,
  /// mismatched pair, bad calibration, required marker not found.
  ImageCloud toCloud(const dds::RecognitionRequestMsg& request) const;

  const stereo::StereoParams& params() const { return params_; }

 private:
  ImageCloud toCloudImpl(const dds::RecognitionRequestMsg& request) const;
  stereo::StereoParams params_;
  std::optional<stereo::WorldBox> crop_box_;
};

}  // namespace objrec::service
