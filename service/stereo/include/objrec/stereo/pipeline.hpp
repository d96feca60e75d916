// Stereo pair or depth image in -> organized cloud (+ world frame) out: the one call the service, the CLI
// tools and the tests make. Adapters convert their messages to Image / CameraInfo, call process(), and hand the
// cloud and T_world_camera to the Recognizer (recognition.preprocess.T_world_sensor).
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/stereo/params.hpp"
#include "objrec/stereo/stereo.hpp"
#include "objrec/stereo/world_frame.hpp"

#include <Eigen/Geometry>

#include <optional>
#include <string>

namespace objrec::stereo {

/// Milliseconds per stage.
struct StageTimes {
  double rectify_ms = 0, world_ms = 0, match_ms = 0, post_ms = 0, reproject_ms = 0, total_ms = 0;
};

/// What one stereo pair gave.
struct StereoFrame {
  PointCloud cloud;         ///< organized, left rectified camera frame, metres, NaN where no disparity
  Disparity disparity;      ///< of the rectified left image
  cv::Mat left_rectified;   ///< the rectified left image (as given: grey or BGR)
  WorldFrame world;         ///< valid when a world frame was resolved
  StageTimes times;
};

/// A box in the world frame (the recogniser's crop box) that the ROI can be derived from.
struct WorldBox {
  Eigen::Vector3f min{-1.f, -1.f, -1.f};  ///< [m]
  Eigen::Vector3f max{1.f, 1.f, 1.f};     ///< [m]
};

/// Rectify -> world frame -> (ROI) -> match -> post-filter -> reproject (paper 003 section III's stereo_image_proc
/// step, then its marker-based world frame). Not thread-safe (owns its matcher): one per thread.
class StereoPipeline {
 public:
  /// Validates calibration and parameters (Error(Config)). `crop_box` is needed for roi.from_crop_box.
  StereoPipeline(const StereoCalibration& calib, const StereoParams& params, std::optional<WorldBox> crop_box = {});
  ~StereoPipeline();

  /// One pair. Error(InvalidInput) naming the problem when an image is empty, the two sizes differ, or differ
  /// from the calibration's image size, or an encoding is not an intensity/colour one; Error(InvalidInput)
  /// when the marker is required and not found.
  StereoFrame process(const Image& left, const Image& right);

  const Rectifier& rectifier() const { return rectifier_; }
  const StereoParams& params() const { return params_; }

 private:
  StereoParams params_;
  Rectifier rectifier_;
  DisparityMatcher matcher_;
  std::optional<WorldBox> crop_box_;
};

/// What one depth image gave.
struct DepthFrame {
  PointCloud cloud;  ///< organized, camera frame, metres
  WorldFrame world;  ///< from the intensity/colour image (or fixed)
  StageTimes times;
};

/// Depth image (+ optional intensity/colour) -> cloud and world frame. A marker is looked for in `image`
/// (Error(InvalidInput) when the marker source is configured and there is no image).
DepthFrame processDepth(const Image& depth, const Image& image, const CameraInfo& info, const StereoParams& params);

// ---- Files (objrec-stereo, objrec-recognize's image input) ----

/// Loads a stereo calibration from one file (Middlebury calib.txt or left/right camera_info YAML) or two
/// camera_info YAML files (`right_calib` non-empty).
StereoCalibration loadCalibrationFiles(const std::string& calib, const std::string& right_calib = "");

/// Image files + calibration file(s) -> StereoFrame, the offline path of a stereo request. Error(NotFound) /
/// Error(Io) for missing or unreadable images, and the errors of StereoPipeline::process.
StereoFrame processStereoFiles(const std::string& left_path, const std::string& right_path,
                               const StereoCalibration& calib, const StereoParams& params,
                               std::optional<WorldBox> crop_box = {});

/// Depth image file (16-bit PNG/TIFF in mm, or float TIFF/PFM in m) + optional intensity/colour file + a
/// camera_info YAML -> DepthFrame.
DepthFrame processDepthFiles(const std::string& depth_path, const std::string& image_path,
                             const std::string& camera_info_path, const StereoParams& params);

/// The image inputs of one offline request, as command-line options name them: a stereo pair (`left`, `right`,
/// `calib` [+ `right_calib`]) or a depth image (`depth`, `camera_info` [+ `image`: intensity or colour]).
struct ImageFiles {
  std::string left, right, calib, right_calib;  ///< --left L --right R --calib C [--right-calib C2]
  std::string depth, camera_info, image;        ///< --depth D --camera-info CI [--image IMG]
  bool stereo() const { return !left.empty() || !right.empty(); }
};

/// What an image request gives the recogniser: the organized cloud (camera frame) and, when resolved, the world
/// frame to pass on as RequestOptions::T_world_sensor.
struct ImageCloud {
  PointCloud cloud;
  WorldFrame world;
  StageTimes times;
  bool stereo = false;
};

/// Image files -> cloud (+ world frame), the one call objrec-recognize's image modes make: processStereoFiles or
/// processDepthFiles. Error(InvalidInput) naming the missing or conflicting option (a pair without --calib, a
/// depth image without --camera-info, both a pair and a depth image, neither), then the errors of those calls.
ImageCloud cloudFromFiles(const ImageFiles& files, const StereoParams& params, std::optional<WorldBox> crop_box = {});

}  // namespace objrec::stereo
