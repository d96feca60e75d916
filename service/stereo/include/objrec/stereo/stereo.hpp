// The stereo stages, each usable on its own: rectification from camera_info, dense matching (BM / SGBM with
// the optional left-right check, WLS filter and sub-pixel re-fit), and reprojection of a disparity map to an
// organized cloud through Q. StereoPipeline (pipeline.hpp) chains them.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/params.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <memory>

namespace objrec::stereo {

/// Rectification maps of a stereo pair, computed once from its calibration (cv::initUndistortRectifyMap with
/// K, D, R and P's intrinsics, as stereo_image_proc's image_proc does). A pair that is already rectified
/// (D = 0, R = I, P's intrinsics == K: e.g. Middlebury) is passed through untouched, so nothing is lost.
class Rectifier {
 public:
  /// Validates `calib` (Error(Config)).
  explicit Rectifier(const StereoCalibration& calib);

  /// True when the calibration needs no remapping.
  bool identity() const { return identity_; }
  /// Remaps one image of the pair (`right` selects the camera). Error(InvalidInput) when its size is not the
  /// calibration's.
  cv::Mat rectify(const cv::Mat& image, bool right) const;
  const StereoCalibration& calibration() const { return calib_; }
  /// Disparity-to-depth matrix of the rectified pair (disparityToDepthQ).
  const cv::Matx44d& Q() const { return Q_; }
  /// Intrinsics of the rectified left image (P_left's 3x3 part).
  cv::Matx33d leftK() const { return calib_.left.rectifiedK(); }

 private:
  StereoCalibration calib_;
  bool identity_ = false;
  cv::Mat map_[2][2];  // [camera][x/y], CV_16SC2 + CV_16UC1 fixed-point maps
  cv::Matx44d Q_;
};

/// A disparity map of the left image: `value` in pixels (d = x_left - x_right in rectified coordinates),
/// +inf where there is none. `confidence` is in [0, 1] when the WLS filter ran or with the accurate / fast
/// matchers (their cost peak ratio after the left-right check, 0 at filled-in pixels), else empty.
struct Disparity {
  cv::Mat1f value;
  cv::Mat1f confidence;
  cv::Rect roi;               ///< the rectangle that was matched (the whole image without an ROI)
  std::size_t valid = 0;      ///< finite pixels
  double match_ms = 0;        ///< matcher (both directions when the LR check or WLS needs them)
  double post_ms = 0;         ///< LR check, WLS, sub-pixel re-fit
};

/// Dense matcher of rectified pairs with the post-filters of PostFilterParams. Not thread-safe: one per thread.
class DisparityMatcher {
 public:
  /// Validates the parameters (Error(Config) naming the field).
  DisparityMatcher(const MatcherParams& matcher, const PostFilterParams& post = {});
  /// The same with the settings of objrec's census + SGM matcher (used when matcher.algorithm is accurate or
  /// fast; the two-argument form takes that mode's defaults).
  DisparityMatcher(const MatcherParams& matcher, const PostFilterParams& post, const CensusSgmParams& census);
  ~DisparityMatcher();
  DisparityMatcher(DisparityMatcher&&) noexcept;
  DisparityMatcher& operator=(DisparityMatcher&&) noexcept;

  /// Disparity of the rectified pair (grey or BGR, 8 or 16 bit; converted to grey 8-bit for matching, the BGR
  /// left image guides WLS). `roi` (empty = whole image) restricts matching: the images are cropped to the ROI
  /// plus the search range and window margins, and pixels outside the ROI are invalid.
  /// Error(InvalidInput) when the images are empty or of different sizes, or the ROI lies outside the image.
  Disparity compute(const cv::Mat& left, const cv::Mat& right, cv::Rect roi = {});

  const MatcherParams& matcherParams() const { return matcher_; }
  const PostFilterParams& postParams() const { return post_; }

 private:
  struct Impl;
  MatcherParams matcher_;
  PostFilterParams post_;
  std::unique_ptr<Impl> impl_;
};

/// The OpenCV matcher exactly as stereo_image_proc configures it from `p` (cv::StereoBM or cv::StereoSGBM).
/// Exposed so that tests and benchmarks can compare against the bare OpenCV call.
cv::Ptr<cv::StereoMatcher> createOpenCvMatcher(const MatcherParams& p);

/// Reprojects a disparity map through Q (cv::reprojectImageTo3D semantics: [X Y Z W] = Q [u v d 1],
/// point = (X, Y, Z) / W) into an organized cloud of disparity's size in metres, in the left rectified camera
/// frame `frame_id`. Non-finite disparities, W <= 0, and depths outside [min_depth, max_depth] become NaN points.
/// `colour` (optional, same size, grey or BGR 8-bit) fills rgb when params.colour.
/// Error(InvalidInput) for a non-float disparity or a colour image of another size.
PointCloud disparityToCloud(const cv::Mat1f& disparity, const cv::Matx44d& Q, const cv::Mat& colour,
                            const ReprojectParams& params, const std::string& frame_id = "left_rectified");

/// Carries a per-pixel confidence map (Disparity::confidence, same size as the organized `cloud`) into
/// `cloud.confidence`, one value per point in [0, 1] (0 where it is not finite); an empty map clears it. The
/// recogniser drops points below `recognition.preprocess.min_point_confidence`. StereoPipeline::process calls it.
/// Error(InvalidInput) when the sizes differ.
void attachConfidence(PointCloud& cloud, const cv::Mat1f& confidence);

/// Share of `valid`-marked pixels of a disparity map (0..1).
double density(const cv::Mat1f& disparity);

}  // namespace objrec::stereo
