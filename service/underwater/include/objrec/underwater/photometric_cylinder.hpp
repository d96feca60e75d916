// Photometric refinement of a stereo cylinder (not in seed 000): the cylinder itself predicts the disparity of
// every masked pixel of a rectified pair, and is moved until the two images agree there. A window matcher
// assumes a fronto-parallel patch: on a pipe's curved surface it averages the disparity over its window, and at
// the pipe's edges it takes the farther seabed's (README "Generated underwater image sets"). Here no window is
// matched: each pixel's ray is intersected with the cylinder, d = f b / z, and the right image is sampled at
// (u - d, v). OpenCV and Eigen only (objrec_underwater).
#pragma once

#include "objrec/underwater/cylinder_fit.hpp"
#include "objrec/underwater/params.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace objrec::underwater {

/// A rectified pair's geometry: left camera frame, right camera at +x by `baseline`, disparity d = f b / z
/// with x_right = x_left - d (cv::reprojectImageTo3D's Q: f = Q(2,3), c = -Q(0,3), -Q(1,3), b = 1 / |Q(3,2)|).
struct RectifiedRig {
  double f = 0;         ///< [px] focal length of both rectified cameras
  double cx = 0, cy = 0;  ///< [px] principal point of the left one
  double baseline = 0;  ///< [m] > 0
};
/// The rig of a Q matrix (stereo::Rectifier::Q()); Error(InvalidInput) when Q has no finite f and baseline.
RectifiedRig rigFromQ(const cv::Matx44d& Q);

/// What the refinement did, and how good the result is.
struct PhotometricRefinement {
  Cylinder cylinder;           ///< the refined cylinder (the initial one when not valid)
  bool valid = false;          ///< refined and accepted
  std::string reason;          ///< why not
  std::size_t pixels = 0;      ///< masked pixels compared
  double cost_before = 0;      ///< mean robust cost at the initial cylinder (0 = the images agree everywhere)
  double cost_after = 0;       ///< the same at the result
  double hit_share = 0;        ///< share of the compared pixels whose ray meets the result
  int evaluations = 0;         ///< cost evaluations
  double ms = 0;               ///< [ms] one thread
};

/// Refines `initial` (left camera frame [m]) against the rectified pair `left`, `right` (8-bit grey or BGR, the
/// same size) over the pixels of `mask` (CV_8UC1 of their size, non-zero = the cylinder) that the right camera
/// sees. A masked pixel's cost is log(1 + (e / s)^2) of the difference e of the band-passed images (Gaussian
/// blur, minus the box mean over refine_highpass_px) at (u, v) and (u - d, v), s 1.4826 x the median |e| at the
/// start; a ray that misses the cylinder costs as e = refine_miss_cost s. A boundary pixel of the mask adds
/// refine_silhouette_weight x log(1 + (e_s / refine_silhouette_px)^2), e_s its ray's distance to the surface [px]
/// (+ 0.5 px: a boundary pixel's centre lies half a pixel inside the silhouette on average). Levenberg-Marquardt
/// (Cauchy weights) over the axis direction (2 angles), the axis offset normal to it (2) and the radius, a pass at
/// blur 2 sigma then at sigma, from `initial` and from `initial` grown by refine_start_offset; the lower cost
/// wins. The result is not valid, and `initial` is kept, when the mask has under 100 usable pixels, the radius
/// leaves [radius_min, radius_max] of `fit`, the radius or the axis (at initial.point) moves more than
/// refine_max_change, or the cost did not fall. Error(InvalidInput) for images or a mask of other sizes, or a rig
/// without a positive f and baseline. Deterministic (no random draw).
PhotometricRefinement refineCylinderPhotometric(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const RectifiedRig& rig,
                                                const Cylinder& initial, const StereoCylinderParams& params,
                                                const CylinderFitParams& fit);

}  // namespace objrec::underwater
