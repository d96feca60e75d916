// A cylinder from a rectified stereo pair and a detection's mask (seed 000 sections 3.3-3.4, issue 11): the mask
// restricts the matching (its box) and the cloud (the mask eroded by erode_px), a seed 3.4 method fits the cloud
// (RANSAC, PSO, DE, or PCL's SACMODEL_CYLINDER as the reference), and the photometric refinement
// (photometric_cylinder.hpp) moves that cylinder until the two images agree on it. Library
// objrec_underwater_stereo (service/stereo's matcher, PCL inside pcl_cylinder.cpp only); the parameters are
// `underwater.stereo_cylinder` and `underwater.cylinder_fit`.
#pragma once

#include "objrec/underwater/cylinder_fit.hpp"
#include "objrec/underwater/params.hpp"
#include "objrec/underwater/photometric_cylinder.hpp"

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace objrec::stereo {
class DisparityMatcher;
}

namespace objrec::underwater {

/// The seed's three fits and PCL's, as Table 4 lists them.
enum class StereoFitMethod { Ransac, Pso, De, Pcl };
/// "ransac", "pso", "de", "pcl".
const char* toString(StereoFitMethod m);
/// The inverse; Error(InvalidInput) naming the choices.
StereoFitMethod parseStereoFitMethod(const std::string& name);
/// All four, in Table 4's order.
std::vector<StereoFitMethod> allStereoFitMethods();

/// The masked cloud of one pair: what every method fits.
struct StereoCylinderCloud {
  Cloud3f points;       ///< [m] left rectified camera frame: finite points of the eroded mask with a finite normal
  Cloud3f normals;      ///< PCA normals (fit_normal_radius), towards the camera centre, one per point
  cv::Mat1f disparity;  ///< [px] the matcher's, image size, NaN where not matched
  cv::Rect roi;         ///< the matched rectangle
  std::size_t mask_pixels = 0;  ///< pixels of the eroded mask
  double ms_match = 0, ms_normals = 0;
};

/// One method's answer.
struct StereoCylinderResult {
  StereoFitMethod method = StereoFitMethod::Ransac;
  CylinderFit fit;                   ///< the cloud fit (seed 3.4), before refinement
  PhotometricRefinement refinement;  ///< with stereo_cylinder.refine (else not valid, reason "off")
  Cylinder cylinder;                 ///< the answer: the refinement's when valid, else the fit's
  bool valid = false;                ///< the fit is valid (the refinement only improves it)
  std::string reason;                ///< why not
};

class StereoCylinderEstimator {
 public:
  /// The matcher refuses its parameters (Error(Config)), validateCylinderFitConfig the fit's (Error(InvalidInput)).
  /// Not thread-safe (the matcher keeps state): one estimator per thread.
  StereoCylinderEstimator(const StereoCylinderParams& params, const CylinderFitConfig& fit);
  ~StereoCylinderEstimator();
  StereoCylinderEstimator(StereoCylinderEstimator&&) noexcept;
  StereoCylinderEstimator& operator=(StereoCylinderEstimator&&) noexcept;

  /// Matches the rectified pair inside `mask`'s box grown by roi_margin (or inside `roi` when given), reprojects
  /// through Q and keeps the eroded mask's points with their normals. Error(InvalidInput) for images or a mask of
  /// other sizes, or an empty mask.
  StereoCylinderCloud cloud(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const cv::Matx44d& Q,
                            cv::Rect roi = {}) const;
  /// The cloud of another mask (of the same size) from the disparity `matched` already holds: no matching again.
  StereoCylinderCloud maskedCloud(const StereoCylinderCloud& matched, const cv::Mat& mask, const cv::Matx44d& Q) const;
  /// Fits `cloud` by `method` (`known_radius`: an enrolled cylinder's), then refines against the pair over `mask`.
  /// Too few points is an invalid result with the reason, not an error.
  StereoCylinderResult fit(const StereoCylinderCloud& cloud, const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask,
                           const cv::Matx44d& Q, StereoFitMethod method, std::optional<double> known_radius = std::nullopt) const;

  /// The cylinder_fit config this stage fits with (fit_threshold and fit_normal_radius applied).
  const CylinderFitConfig& fitConfig() const { return fit_; }

 private:
  StereoCylinderParams params_;
  CylinderFitConfig fit_;
  std::unique_ptr<stereo::DisparityMatcher> matcher_;
};

}  // namespace objrec::underwater
