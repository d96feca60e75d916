// Rectification maps from camera_info (image_proc's rectify step for both cameras of the pair).
#include "objrec/stereo/stereo.hpp"

#include "objrec/error.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace objrec::stereo {

namespace {
// D = 0, R = I and P's intrinsics == K: remapping would only resample.
bool needsNoRemap(const CameraInfo& c) {
  if (!c.undistorted()) return false;
  if (cv::norm(c.Rmat() - cv::Matx33d::eye()) > 1e-12) return false;
  return cv::norm(c.rectifiedK() - c.Kmat()) <= 1e-9;
}
}  // namespace

Rectifier::Rectifier(const StereoCalibration& calib) : calib_(calib) {
  validateStereoCalibration(calib_);
  Q_ = disparityToDepthQ(calib_);
  identity_ = needsNoRemap(calib_.left) && needsNoRemap(calib_.right);
  if (identity_) return;
  const CameraInfo* cams[2] = {&calib_.left, &calib_.right};
  for (int i = 0; i < 2; ++i) {
    const CameraInfo& c = *cams[i];
    cv::initUndistortRectifyMap(cv::Mat(c.Kmat()), c.Dmat(), cv::Mat(c.Rmat()), cv::Mat(c.rectifiedK()), c.size(), CV_16SC2,
                                map_[i][0], map_[i][1]);
  }
}

cv::Mat Rectifier::rectify(const cv::Mat& image, bool right) const {
  const CameraInfo& c = right ? calib_.right : calib_.left;
  if (image.empty()) throw Error(ErrorCode::InvalidInput, std::string(right ? "right" : "left") + " image is empty");
  if (image.cols != int(c.width) || image.rows != int(c.height))
    throw Error(ErrorCode::InvalidInput, std::string(right ? "right" : "left") + " image is " + std::to_string(image.cols) + "x" +
                                             std::to_string(image.rows) + " but the calibration (" + calib_.source + ") is for " +
                                             std::to_string(c.width) + "x" + std::to_string(c.height));
  if (identity_) return image;
  cv::Mat out;
  cv::remap(image, out, map_[right ? 1 : 0][0], map_[right ? 1 : 0][1], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

}  // namespace objrec::stereo
