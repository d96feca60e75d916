// The world frame of paper 003 section III: a fiducial marker on the table gives T_world_camera, and the crop
// box of the recogniser is then given in that frame. Here the marker is an OpenCV ArUco marker (the paper used
// ARToolKit); a fixed extrinsic from the config is the alternative.
#pragma once

#include "objrec/stereo/params.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <string>

namespace objrec::stereo {

/// One marker found in an image. The marker frame: origin at the square's centre, x to the right and y up as
/// the marker is printed, z out of the marker towards the viewer (OpenCV's convention).
struct MarkerDetection {
  bool found = false;
  int id = -1;
  std::array<cv::Point2f, 4> corners{};  ///< [px] top-left, top-right, bottom-right, bottom-left (as printed)
  Eigen::Isometry3d T_camera_marker = Eigen::Isometry3d::Identity();
  double reprojection_error_px = 0;  ///< RMS of the 4 corners under the pose
  std::string reason;                ///< why not found ("marker 3 not among the detected ids 1, 7")
};

/// Finds the marker `params.marker_id` of `params.dictionary` in an 8-bit grey or BGR image and solves its pose
/// (solvePnP IPPE_SQUARE on the 4 corners, then Levenberg-Marquardt refinement) with intrinsics K and
/// distortion D (empty = none; pass the rectified K and no D for a rectified image).
/// Error(Config) for an unknown dictionary or a non-positive side length; not finding the marker is not an
/// error (found = false, reason says why).
MarkerDetection detectMarker(const cv::Mat& image, const cv::Matx33d& K, const cv::Mat& D, const MarkerParams& params);

/// The predefined cv::aruco dictionary id of a name such as "DICT_4X4_50"; Error(Config) listing the names.
int arucoDictionaryId(const std::string& name);

/// T_world_camera and where it came from.
struct WorldFrame {
  bool valid = false;  ///< false: no world frame (source none, or the marker was not found and not required)
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  WorldSource source = WorldSource::None;
  MarkerDetection marker;  ///< source marker: the detection
  std::string reason;      ///< why not valid
};

/// Resolves the world frame for one image: none -> invalid (the caller keeps the camera frame), fixed ->
/// params.T_world_camera, marker -> T_world_marker * inverse(T_camera_marker). A missing marker is
/// Error(InvalidInput) when params.required, else an invalid WorldFrame with the reason.
WorldFrame resolveWorldFrame(const cv::Mat& image, const cv::Matx33d& K, const cv::Mat& D, const WorldFrameParams& params);

/// The bounding rectangle, clipped to the image, of the 8 corners of the world box [box_min, box_max]
/// projected through the pinhole K (no distortion) from T_world_camera, grown by `margin` pixels. Corners behind
/// the camera make the whole image the answer (the box surrounds the camera). Empty when the box is entirely
/// outside the view.
cv::Rect projectBoxToImage(const Eigen::Vector3f& box_min, const Eigen::Vector3f& box_max,
                           const Eigen::Isometry3d& T_world_camera, const cv::Matx33d& K, cv::Size image_size, int margin);

}  // namespace objrec::stereo
