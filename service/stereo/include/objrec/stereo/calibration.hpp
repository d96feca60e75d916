// Stereo calibration from chessboard image pairs (objrec-calibrate): corners in every pair, a mono calibration
// of each camera, cv::stereoCalibrate for the extrinsics (intrinsics refined from the mono guesses), and
// cv::stereoRectify for the rectified projections. The result is the two camera_info files ROS
// stereo_image_proc (and objrec-stereo) read.
#pragma once

#include "objrec/stereo/camera_info.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace objrec::stereo {

struct ChessboardParams {
  cv::Size pattern{9, 6};      ///< inner corners per row (columns) and per column (rows), each >= 2
  double square_size = 0.025;  ///< [m] side of one square, > 0
  bool fix_k3 = true;          ///< estimate k1 k2 p1 p2 only (ROS camera_calibration's default)
  double alpha = 0.0;          ///< stereoRectify: 0 = only valid pixels in the rectified image, 1 = all source pixels, -1 = OpenCV default
  int min_pairs = 3;           ///< fewer usable pairs is an error
  std::string left_name = "left", right_name = "right";  ///< camera_name and frame_id prefixes of the output
};

/// One image pair of the calibration set.
struct CalibrationPair {
  std::string name;  ///< shown in messages (file names)
  cv::Mat left;      ///< 8-bit grey or BGR
  cv::Mat right;
};

struct SkippedPair {
  std::string name;
  std::string reason;  ///< "board not found in the left image", ...
};

struct StereoCalibrationResult {
  StereoCalibration calibration;    ///< both camera_infos (K, D, R, P) of the rectified pair
  double rms_px = 0;                ///< stereoCalibrate's RMS reprojection error over both cameras [px]
  double left_rms_px = 0, right_rms_px = 0;  ///< mono calibrations' RMS [px]
  cv::Matx33d R_right_left = cv::Matx33d::eye();  ///< rotation of the left camera frame into the right one
  cv::Vec3d t_right_left;           ///< [m] p_right = R p_left + t
  double baseline_m = 0;            ///< |t|
  std::vector<std::string> used;    ///< pairs that went into the calibration
  std::vector<SkippedPair> skipped; ///< pairs left out, and why
};

/// Calibrates from in-memory pairs. Pairs whose board is not found in either image, or whose two images differ in
/// size from the first pair, are skipped and listed. Error(InvalidInput) when fewer than min_pairs remain or the
/// parameters are bad.
StereoCalibrationResult calibrateStereo(const std::vector<CalibrationPair>& pairs, const ChessboardParams& params);

/// Loads the named image files (Error(NotFound)/Error(Io) for a missing or unreadable file; list lengths must
/// match) and calibrates.
StereoCalibrationResult calibrateStereoFiles(const std::vector<std::string>& left_files,
                                             const std::vector<std::string>& right_files, const ChessboardParams& params);

/// The chessboard's inner-corner positions in the board frame [m] (x along a row, y down the columns, z = 0).
std::vector<cv::Point3f> chessboardObjectPoints(const ChessboardParams& params);

}  // namespace objrec::stereo
