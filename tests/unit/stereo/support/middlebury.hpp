// Scoring disparities and clouds against Middlebury 2014 ground truth (../shared/data/middlebury2014), shared by
// the real-data tests and the benchmarks so that both report the same figures.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/params.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace objrec::stereo::testing {

/// One scene: the rectified pair, its calib.txt, the ground-truth left disparity (+inf unknown) and the
/// non-occluded mask (true where the GT is known and visible in both images).
struct MiddleburyScene {
  std::string name;
  cv::Mat left, right;  ///< BGR 8-bit as stored
  StereoCalibration calib;
  cv::Mat1f gt;
  cv::Mat1b nonocc;
};

/// The ../shared/data/middlebury2014 scene folder names present (empty when the data is absent).
std::vector<std::string> middleburyScenes(const std::string& data_dir);
/// Loads one scene folder (Error from the readers when a file is missing).
MiddleburyScene loadMiddlebury(const std::string& scene_dir);

/// Figures of one disparity map on the non-occluded pixels of its scene.
struct DisparityScore {
  std::size_t scored = 0;   ///< non-occluded pixels with a known GT
  double missing = 0;       ///< share of those without a disparity
  double bad1 = 0;          ///< share with |d - gt| > 1 px or missing (Middlebury's bad-pixel rate, holes counted)
  double bad2 = 0;          ///< the same with 2 px
  double bad1_matched = 0;  ///< among matched pixels only: share with |d - gt| > 1 px
  double depth_median_mm = 0;  ///< median |Z - Z_gt| [mm] over matched pixels
  double depth_median_rel = 0; ///< median |Z - Z_gt| / Z_gt over matched pixels
};

/// Scores a disparity map (pixels, +inf = none) against the scene's GT. Depth errors use the calibration's Z =
/// f * baseline / (d + doffs) for both, over every matched scored pixel.
DisparityScore scoreDisparity(const MiddleburyScene& scene, const cv::Mat1f& disparity);

/// Scores a cloud in the left rectified frame (organized, the image's size) by its Z against the GT depth; only
/// the depth fields are filled, and missing is the share of scored pixels with a NaN point.
DisparityScore scoreCloudDepth(const MiddleburyScene& scene, const PointCloud& cloud);

/// The Table I matcher parameters with the search range of the scene (calib.txt's ndisp rounded up to 16).
MatcherParams middleburyMatcher(const MiddleburyScene& scene, MatcherKind kind);

/// OpenCV's own matcher (cv::StereoBM / cv::StereoSGBM with the same parameters, grey images) as float
/// pixels with +inf where OpenCV marks no disparity.
cv::Mat1f openCvDisparity(const MiddleburyScene& scene, const MatcherParams& p);

/// A pair of either Middlebury family for disparity-only evaluation (issue 14): the 2014 quarter-size scenes
/// (scored on mask0nocc's non-occluded pixels) and the 2001-2006 pairs (GT divided as their README says; scored
/// where the GT is known, and on nonocc.png's pixels where a mask exists, i.e. Tsukuba).
struct EvalPair {
  std::string family;   ///< "2014" or "2001-2006"
  std::string name;
  cv::Mat left, right;  ///< BGR 8-bit
  cv::Mat1f gt;         ///< left disparity [px], +inf unknown
  cv::Mat1b scored;     ///< 255 where bad-pixel rates count
  int ndisp = 0;        ///< search range from 0, a multiple of 16: calib.txt's ndisp (2014) or the GT's maximum
};

/// Every pair under data_dir/middlebury2014 and data_dir/middlebury_2001_2006 (2014 first, names sorted).
std::vector<EvalPair> evaluationPairs(const std::string& data_dir);
/// One 2001-2006 pair folder (Error when its files are not one of the known layouts).
EvalPair loadMiddlebury2001(const std::string& pair_dir);

/// Bad-pixel rates over the scored pixels, holes counted as bad, and the density over the whole image.
struct BadPixels {
  double bad1 = 0, bad2 = 0, bad4 = 0;
  double density = 0;  ///< share of the image's pixels with a disparity
};
BadPixels scoreBadPixels(const EvalPair& pair, const cv::Mat1f& disparity);

/// The plain OpenCV StereoSGBM call of issue 14 (blockSize 5, P1 = 8 * 25, P2 = 32 * 25, uniquenessRatio 10,
/// speckle window 90 and range 2, MODE_SGBM_3WAY, everything else OpenCV's default) over [0, ndisp).
cv::Mat1f plainSgbmDisparity(const cv::Mat& left_bgr, const cv::Mat& right_bgr, int ndisp);
/// cv::StereoBM with Table I's parameters over [0, ndisp).
cv::Mat1f tableIBmDisparity(const cv::Mat& left_bgr, const cv::Mat& right_bgr, int ndisp);

}  // namespace objrec::stereo::testing
