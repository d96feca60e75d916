// A cylinder from a rectified stereo pair and a mask (stereo_cylinder.hpp).
#include "objrec/underwater/stereo_cylinder.hpp"

#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/stereo/stereo.hpp"
#include "objrec/underwater/pcl_cylinder.hpp"

#include <opencv2/imgproc.hpp>

#include <chrono>

namespace objrec::underwater {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

stereo::MatcherParams matcherParams(const StereoCylinderParams& p) {
  stereo::MatcherParams mp;
  mp.algorithm = p.matcher == StereoCylinderMatcher::BlockMatching ? stereo::MatcherKind::BlockMatching
                 : p.matcher == StereoCylinderMatcher::SemiGlobal  ? stereo::MatcherKind::SemiGlobal
                                                                   : stereo::MatcherKind::Accurate;
  mp.disparity_range = p.disparity_range;
  mp.correlation_window_size = p.window;
  return mp;
}
}  // namespace

const char* toString(StereoFitMethod m) {
  switch (m) {
    case StereoFitMethod::Ransac: return "ransac";
    case StereoFitMethod::Pso: return "pso";
    case StereoFitMethod::De: return "de";
    case StereoFitMethod::Pcl: return "pcl";
  }
  return "?";
}

StereoFitMethod parseStereoFitMethod(const std::string& name) {
  for (StereoFitMethod m : allStereoFitMethods())
    if (name == toString(m)) return m;
  throw Error(ErrorCode::InvalidInput, "unknown cylinder fit method '" + name + "': ransac, pso, de or pcl");
}

std::vector<StereoFitMethod> allStereoFitMethods() {
  return {StereoFitMethod::Ransac, StereoFitMethod::Pso, StereoFitMethod::De, StereoFitMethod::Pcl};
}

StereoCylinderEstimator::StereoCylinderEstimator(const StereoCylinderParams& params, const CylinderFitConfig& fit)
    : params_(params), fit_(fit), matcher_(std::make_unique<stereo::DisparityMatcher>(matcherParams(params), stereo::PostFilterParams{})) {
  if (params_.fit_threshold > 0) fit_.common.threshold = params_.fit_threshold;
  if (params_.fit_normal_radius > 0) fit_.common.normal_radius = params_.fit_normal_radius;
  validateCylinderFitConfig(fit_);
}

StereoCylinderEstimator::~StereoCylinderEstimator() = default;
StereoCylinderEstimator::StereoCylinderEstimator(StereoCylinderEstimator&&) noexcept = default;
StereoCylinderEstimator& StereoCylinderEstimator::operator=(StereoCylinderEstimator&&) noexcept = default;

StereoCylinderCloud StereoCylinderEstimator::cloud(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const cv::Matx44d& Q,
                                                   cv::Rect roi) const {
  if (left.empty() || right.empty() || left.size() != right.size())
    throw Error(ErrorCode::InvalidInput, "stereo cylinder: the left image is " + sizeText(left.size()) + ", the right " +
                                             sizeText(right.size()) + " (a rectified pair of one size needed)");
  if (mask.size() != left.size() || mask.type() != CV_8UC1)
    throw Error(ErrorCode::InvalidInput, "stereo cylinder: the mask is " + sizeText(mask.size()) + " (8-bit, one channel), the images " +
                                             sizeText(left.size()));
  const cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0) throw Error(ErrorCode::InvalidInput, "stereo cylinder: the mask is empty");
  const int m = params_.roi_margin;
  if (roi.area() == 0) roi = cv::Rect(box.x - m, box.y - m, box.width + 2 * m, box.height + 2 * m);
  roi &= cv::Rect(0, 0, left.cols, left.rows);
  StereoCylinderCloud c;
  auto t0 = Clock::now();
  const stereo::Disparity disp = matcher_->compute(left, right, roi);
  c.ms_match = msSince(t0);
  c.disparity = disp.value;
  c.roi = disp.roi;
  StereoCylinderCloud out = maskedCloud(c, mask, Q);
  out.ms_match = c.ms_match;
  return out;
}

StereoCylinderCloud StereoCylinderEstimator::maskedCloud(const StereoCylinderCloud& matched, const cv::Mat& mask, const cv::Matx44d& Q) const {
  if (mask.size() != matched.disparity.size() || mask.type() != CV_8UC1)
    throw Error(ErrorCode::InvalidInput, "stereo cylinder: the mask is " + sizeText(mask.size()) + " (8-bit, one channel), the disparity " +
                                             sizeText(matched.disparity.size()));
  StereoCylinderCloud c;
  c.disparity = matched.disparity;
  c.roi = matched.roi;
  stereo::ReprojectParams rp;
  rp.colour = false;
  const PointCloud cloud = stereo::disparityToCloud(c.disparity, Q, cv::Mat(), rp);
  cv::Mat eroded;  // a new buffer: the caller's mask stays as it is
  if (params_.erode_px > 0) {
    const int k = 2 * params_.erode_px + 1;
    cv::erode(mask, eroded, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
  } else {
    eroded = mask;
  }
  Cloud3f pts;
  for (int v = 0; v < eroded.rows; ++v)
    for (int u = 0; u < eroded.cols; ++u) {
      if (!eroded.at<uchar>(v, u)) continue;
      ++c.mask_pixels;
      const auto& q = cloud.points[std::size_t(v) * cloud.width + std::size_t(u)];
      if (q.allFinite()) pts.push_back(q);
    }
  const auto t0 = Clock::now();
  const Cloud3f normals = pts.empty() ? Cloud3f{} : estimateNormals(pts, float(fit_.common.normal_radius), Eigen::Vector3f::Zero());
  c.ms_normals = msSince(t0);
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (normals[i].allFinite()) {
      c.points.push_back(pts[i]);
      c.normals.push_back(normals[i]);
    }
  return c;
}

StereoCylinderResult StereoCylinderEstimator::fit(const StereoCylinderCloud& cloud, const cv::Mat& left, const cv::Mat& right,
                                                  const cv::Mat& mask, const cv::Matx44d& Q, StereoFitMethod method,
                                                  std::optional<double> known_radius) const {
  StereoCylinderResult r;
  r.method = method;
  r.refinement.reason = "off";
  if (cloud.points.size() < std::size_t(fit_.common.min_points)) {
    r.reason = "the masked cloud has " + std::to_string(cloud.points.size()) + " points with a normal (" +
               std::to_string(fit_.common.min_points) + " needed)";
    return r;
  }
  // Seed 3.4: the cloud fit.
  if (method == StereoFitMethod::Pcl) {
    r.fit = fitCylinderPcl(cloud.points, cloud.normals, fit_, known_radius);
  } else {
    const CylinderMethod m = method == StereoFitMethod::Ransac ? CylinderMethod::Ransac
                             : method == StereoFitMethod::Pso  ? CylinderMethod::Pso
                                                               : CylinderMethod::De;
    r.fit = fitCylinder(cloud.points, cloud.normals, m, fit_, known_radius);
  }
  r.cylinder = r.fit.cylinder;
  r.valid = r.fit.valid;
  r.reason = r.fit.reason;
  if (!r.fit.valid || !params_.refine) return r;
  // Not in the seed: the cylinder against the two images (photometric_cylinder.hpp).
  r.refinement = refineCylinderPhotometric(left, right, mask, rigFromQ(Q), r.fit.cylinder, params_, fit_.common);
  if (r.refinement.valid) r.cylinder = r.refinement.cylinder;
  return r;
}

}  // namespace objrec::underwater
