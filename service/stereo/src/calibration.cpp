// Chessboard stereo calibration (what ROS camera_calibration's cameracalibrator does for a stereo pair).
#include "objrec/stereo/calibration.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/image.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace objrec::stereo {

namespace {

cv::Mat gray(const cv::Mat& m) {
  cv::Mat g = m;
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 256);
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4) cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  return g;
}

bool findCorners(const cv::Mat& image, cv::Size pattern, std::vector<cv::Point2f>& corners) {
  const cv::Mat g = gray(image);
  const bool ok = cv::findChessboardCorners(g, pattern, corners,
                                            cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!ok) return false;
  cv::cornerSubPix(g, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
  return true;
}

CameraInfo toCameraInfo(const std::string& name, cv::Size size, const cv::Mat& K, const cv::Mat& D, const cv::Mat& R, const cv::Mat& P) {
  CameraInfo c;
  c.camera_name = name;
  c.frame_id = name + "_optical";
  c.width = std::uint32_t(size.width);
  c.height = std::uint32_t(size.height);
  c.distortion_model = "plumb_bob";
  cv::Mat d;
  D.convertTo(d, CV_64F);
  c.D.assign(d.ptr<double>(), d.ptr<double>() + d.total());
  for (int i = 0; i < 9; ++i) c.K[std::size_t(i)] = K.at<double>(i / 3, i % 3);
  for (int i = 0; i < 9; ++i) c.R[std::size_t(i)] = R.at<double>(i / 3, i % 3);
  for (int i = 0; i < 12; ++i) c.P[std::size_t(i)] = P.at<double>(i / 4, i % 4);
  return c;
}

}  // namespace

std::vector<cv::Point3f> chessboardObjectPoints(const ChessboardParams& p) {
  std::vector<cv::Point3f> pts;
  for (int r = 0; r < p.pattern.height; ++r)
    for (int c = 0; c < p.pattern.width; ++c) pts.emplace_back(float(c * p.square_size), float(r * p.square_size), 0.f);
  return pts;
}

StereoCalibrationResult calibrateStereo(const std::vector<CalibrationPair>& pairs, const ChessboardParams& p) {
  if (p.pattern.width < 2 || p.pattern.height < 2)
    throw Error(ErrorCode::InvalidInput, "chessboard pattern must have at least 2x2 inner corners");
  if (p.pattern.width == p.pattern.height)
    throw Error(ErrorCode::InvalidInput, "a square chessboard pattern (" + std::to_string(p.pattern.width) + "x" +
                                             std::to_string(p.pattern.height) +
                                             " inner corners) is ambiguous under rotation; use one with different sides");
  if (!(p.square_size > 0)) throw Error(ErrorCode::InvalidInput, "chessboard square size must be positive");
  StereoCalibrationResult res;
  std::vector<std::vector<cv::Point2f>> left_pts, right_pts;
  cv::Size size;
  // Step 1: corners in both images of every pair; a pair counts only when both views see the whole board.
  for (const auto& pair : pairs) {
    if (pair.left.empty() || pair.right.empty()) {
      res.skipped.push_back({pair.name, "an image is empty"});
      continue;
    }
    if (pair.left.size() != pair.right.size()) {
      res.skipped.push_back({pair.name, "left and right images differ in size"});
      continue;
    }
    if (size.empty()) size = pair.left.size();
    if (pair.left.size() != size) {
      res.skipped.push_back({pair.name, "image size " + std::to_string(pair.left.cols) + "x" + std::to_string(pair.left.rows) +
                                            " differs from the first pair's " + std::to_string(size.width) + "x" + std::to_string(size.height)});
      continue;
    }
    std::vector<cv::Point2f> cl, cr;
    const bool fl = findCorners(pair.left, p.pattern, cl);
    const bool fr = findCorners(pair.right, p.pattern, cr);
    if (!fl || !fr) {
      res.skipped.push_back({pair.name, !fl && !fr ? "board not found in either image"
                                                   : (!fl ? "board not found in the left image" : "board not found in the right image")});
      continue;
    }
    left_pts.push_back(cl);
    right_pts.push_back(cr);
    res.used.push_back(pair.name);
  }
  if (int(left_pts.size()) < p.min_pairs)
    throw Error(ErrorCode::InvalidInput, "only " + std::to_string(left_pts.size()) + " of " + std::to_string(pairs.size()) +
                                             " pairs show the " + std::to_string(p.pattern.width) + "x" + std::to_string(p.pattern.height) +
                                             " board in both images; at least " + std::to_string(p.min_pairs) + " are needed");
  const std::vector<std::vector<cv::Point3f>> obj(left_pts.size(), chessboardObjectPoints(p));

  // Step 2: each camera on its own (initial intrinsics and distortion).
  const int mono_flags = p.fix_k3 ? cv::CALIB_FIX_K3 : 0;
  cv::Mat K1, D1, K2, D2;
  std::vector<cv::Mat> rv, tv;
  res.left_rms_px = cv::calibrateCamera(obj, left_pts, size, K1, D1, rv, tv, mono_flags);
  res.right_rms_px = cv::calibrateCamera(obj, right_pts, size, K2, D2, rv, tv, mono_flags);

  // Step 3: the pair jointly: extrinsics R, T, intrinsics refined from the mono guesses.
  cv::Mat R, T, E, F;
  const int stereo_flags = cv::CALIB_USE_INTRINSIC_GUESS | (p.fix_k3 ? cv::CALIB_FIX_K3 : 0);
  res.rms_px = cv::stereoCalibrate(obj, left_pts, right_pts, K1, D1, K2, D2, size, R, T, E, F, stereo_flags,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-9));

  // Step 4: rectification (horizontal epipolar lines, the same principal point: CALIB_ZERO_DISPARITY).
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, p.alpha);
  if (std::abs(P2.at<double>(1, 3)) > 1e-6 * std::abs(P2.at<double>(0, 3)))
    throw Error(ErrorCode::InvalidInput, "the cameras are stacked vertically; objrec's stereo needs a horizontal rig (left, right)");
  res.calibration.left = toCameraInfo(p.left_name, size, K1, D1, R1, P1);
  res.calibration.right = toCameraInfo(p.right_name, size, K2, D2, R2, P2);
  res.calibration.source = "objrec-calibrate";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) res.R_right_left(i, j) = R.at<double>(i, j);
  res.t_right_left = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  res.baseline_m = cv::norm(res.t_right_left);
  if (P2.at<double>(0, 3) > 0)
    throw Error(ErrorCode::InvalidInput, "the 'right' camera is to the left of the 'left' camera: swap the two image lists");
  validateStereoCalibration(res.calibration);
  return res;
}

StereoCalibrationResult calibrateStereoFiles(const std::vector<std::string>& left_files, const std::vector<std::string>& right_files,
                                             const ChessboardParams& params) {
  if (left_files.size() != right_files.size())
    throw Error(ErrorCode::InvalidInput, std::to_string(left_files.size()) + " left images but " + std::to_string(right_files.size()) +
                                             " right images: the lists must pair up");
  std::vector<CalibrationPair> pairs;
  for (std::size_t i = 0; i < left_files.size(); ++i) {
    CalibrationPair pr;
    pr.name = left_files[i] + " + " + right_files[i];
    pr.left = readImage(left_files[i]).mat;
    pr.right = readImage(right_files[i]).mat;
    pairs.push_back(std::move(pr));
  }
  return calibrateStereo(pairs, params);
}

}  // namespace objrec::stereo
