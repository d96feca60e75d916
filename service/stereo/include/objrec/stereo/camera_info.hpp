// Camera calibrations as ROS sensor_msgs/CameraInfo holds them, and the files they come in: the camera_info
// YAML of camera_calibration_parsers (what ROS camera drivers and stereo_image_proc read, and what
// objrec-calibrate writes) and the Middlebury 2014 calib.txt. Everything a stereo pair needs (rectification
// maps, the Q matrix, the baseline) is derived from K, D, R and P exactly as ROS image_geometry does.
//
// Units: pixels for K and P's intrinsic part, metres for P's translation column (P_right(0,3) = -fx * baseline).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace objrec::stereo {

/// One camera's calibration, field for field sensor_msgs/CameraInfo (binning and roi are not used).
struct CameraInfo {
  std::string camera_name;                 ///< e.g. "left"; free text
  std::string frame_id;                    ///< optical frame of the camera (x right, y down, z forward)
  std::uint32_t width = 0;                 ///< [px] image size the calibration belongs to
  std::uint32_t height = 0;                ///< [px]
  std::string distortion_model = "plumb_bob";  ///< "plumb_bob" / "rational_polynomial" (OpenCV's k1 k2 p1 p2 k3 [k4 k5 k6])
                                               ///< or "equidistant" (fisheye k1..k4: not supported by the stereo code)
  std::vector<double> D;                   ///< distortion coefficients, empty = none
  std::array<double, 9> K{};               ///< intrinsics of the raw image, row-major 3x3
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< rectification rotation (rectified <- raw camera frame)
  std::array<double, 12> P{};              ///< projection of the rectified image, row-major 3x4

  cv::Matx33d Kmat() const { return cv::Matx33d(K.data()); }
  cv::Matx33d Rmat() const { return cv::Matx33d(R.data()); }
  cv::Matx34d Pmat() const { return cv::Matx34d(P.data()); }
  /// Distortion as an OpenCV row vector (empty Mat when D is empty).
  cv::Mat Dmat() const;
  /// True when D is empty or all zero.
  bool undistorted() const;
  /// The rectified intrinsics P(0:3, 0:3), or K when P is all zero (an uncalibrated P, as some drivers send).
  cv::Matx33d rectifiedK() const;
  cv::Size size() const { return cv::Size(int(width), int(height)); }
};

/// Checks one camera: positive size, fx, fy > 0, a known distortion model with a usable number of
/// coefficients, R a rotation. Throws Error(Config) naming `what` and the problem.
void validateCameraInfo(const CameraInfo& info, const std::string& what);

/// A calibrated stereo pair. `left` is the reference camera: disparities and clouds are in its rectified frame.
struct StereoCalibration {
  CameraInfo left;
  CameraInfo right;
  std::string source;  ///< where it was read from, for messages
  /// Middlebury calib.txt extras (0 when unknown): the scene's disparity search range and doffs [px].
  int ndisp = 0;
  double doffs = 0;
};

/// Both cameras valid, the same image size, the same rectified fx/fy/cy (a rectified pair), a non-zero
/// baseline (P_right(0,3) != 0). Throws Error(Config) naming the problem.
void validateStereoCalibration(const StereoCalibration& calib);

/// Baseline [m] = -P_right(0,3) / P_right(0,0) (positive when the right camera is to the right).
double baselineMetres(const StereoCalibration& calib);

/// The 4x4 disparity-to-depth matrix (OpenCV stereoRectify's Q, with fx != fy handled as ROS image_geometry does):
/// [X Y Z W]^T = Q [u v d 1]^T, point = (X, Y, Z) / W in metres, in the left rectified frame. It accounts for
/// different principal points (Middlebury's doffs = cx_right - cx_left): Z = fx * baseline / (d + cx_r - cx_l).
cv::Matx44d disparityToDepthQ(const StereoCalibration& calib);

// ---- camera_info YAML (camera_calibration_parsers) ----
//   image_width, image_height, camera_name, camera_matrix {rows: 3, cols: 3, data: [9]},
//   distortion_model, distortion_coefficients {rows: 1, cols: n, data: [n]},
//   rectification_matrix {rows: 3, cols: 3, data: [9]}, projection_matrix {rows: 3, cols: 4, data: [12]}
// A stereo file holds two such mappings under the top-level keys `left:` and `right:`.

/// Parses one camera_info YAML document. Throws Error(Config) naming `source` and the key at fault.
CameraInfo parseCameraInfoYaml(const std::string& yaml, const std::string& source = "camera_info");
/// The camera_info YAML of `info` (camera_calibration_parsers layout, parseable by parseCameraInfoYaml).
std::string cameraInfoToYaml(const CameraInfo& info);
/// Both cameras in one file: `left:` and `right:` mappings.
std::string stereoCalibrationToYaml(const StereoCalibration& calib);

/// Loads a camera_info YAML file. Error(NotFound) for a missing file, Error(Io) unreadable, Error(Config) bad.
CameraInfo loadCameraInfo(const std::string& path);
/// Writes a camera_info YAML file; Error(Io) when it cannot be written.
void saveCameraInfo(const std::string& path, const CameraInfo& info);

// ---- Middlebury 2014 calib.txt ----
//   cam0=[f 0 cx0; 0 f cy; 0 0 1]  cam1=[f 0 cx1; 0 f cy; 0 0 1]  doffs=cx1-cx0  baseline=<mm>
//   width=  height=  ndisp=  (isint, vmin, vmax, dyavg, dymax are read and ignored)
// Whitespace anywhere (around '=', inside the brackets, at line ends) and CR line endings are accepted.

/// Parses a calib.txt into an already-rectified pair: D = 0, R = I, P_left = [K0 | 0],
/// P_right = [K1 | (-f * baseline_m, 0, 0)]. Throws Error(Config) naming the key that is missing or malformed.
StereoCalibration parseMiddleburyCalib(const std::string& text, const std::string& source = "calib.txt");

/// Loads a stereo calibration from one file: a Middlebury calib.txt (recognised by its `cam0=` line) or a
/// camera_info YAML with `left:` and `right:`. Validated (validateStereoCalibration).
StereoCalibration loadStereoCalibration(const std::string& path);
/// Loads a stereo calibration from two camera_info YAML files. Validated.
StereoCalibration loadStereoCalibration(const std::string& left_path, const std::string& right_path);

}  // namespace objrec::stereo
