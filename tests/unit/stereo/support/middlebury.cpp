#include "support/middlebury.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/stereo/pfm.hpp"
#include "objrec/stereo/stereo.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

namespace objrec::stereo::testing {

namespace fs = std::filesystem;

std::vector<std::string> middleburyScenes(const std::string& data_dir) {
  std::vector<std::string> out;
  const fs::path root = fs::path(data_dir) / "middlebury2014";
  if (!fs::is_directory(root)) return out;
  for (const auto& e : fs::directory_iterator(root))
    if (fs::exists(e.path() / "calib.txt") && fs::exists(e.path() / "disp0GT.pfm")) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

MiddleburyScene loadMiddlebury(const std::string& dir) {
  MiddleburyScene s;
  s.name = fs::path(dir).filename().string();
  s.left = readImage(dir + "/im0.png").mat;
  s.right = readImage(dir + "/im1.png").mat;
  s.calib = loadStereoCalibration(dir + "/calib.txt");
  s.gt = readPfm(dir + "/disp0GT.pfm");
  const cv::Mat mask = cv::imread(dir + "/mask0nocc.png", cv::IMREAD_GRAYSCALE);
  s.nonocc = cv::Mat1b(s.gt.size(), 0);
  for (int r = 0; r < s.gt.rows; ++r)
    for (int c = 0; c < s.gt.cols; ++c) s.nonocc(r, c) = mask.at<std::uint8_t>(r, c) == 255 && std::isfinite(s.gt(r, c)) ? 255 : 0;
  return s;
}

namespace {
double median(std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}
// Z [m] of a left disparity: f * baseline / (d + doffs), with doffs = cx_right - cx_left (calib.txt).
double depthOf(const MiddleburyScene& s, double d) {
  const double f = s.calib.left.P[0], B = -s.calib.right.P[3] / s.calib.right.P[0];
  return f * B / (d + (s.calib.right.P[2] - s.calib.left.P[2]));
}
}  // namespace

DisparityScore scoreDisparity(const MiddleburyScene& s, const cv::Mat1f& d) {
  DisparityScore out;
  std::size_t missing = 0, bad1 = 0, bad2 = 0, matched = 0, bad1m = 0;
  std::vector<double> abs_mm, rel;
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) {
      if (!s.nonocc(r, c)) continue;
      ++out.scored;
      const float v = d(r, c), g = s.gt(r, c);
      if (!std::isfinite(v)) {
        ++missing, ++bad1, ++bad2;
        continue;
      }
      ++matched;
      const float e = std::abs(v - g);
      bad1 += e > 1.f;
      bad2 += e > 2.f;
      bad1m += e > 1.f;
      const double z = depthOf(s, v), zg = depthOf(s, g);
      abs_mm.push_back(std::abs(z - zg) * 1000);
      rel.push_back(std::abs(z - zg) / zg);
    }
  const double n = double(std::max<std::size_t>(out.scored, 1));
  out.missing = double(missing) / n;
  out.bad1 = double(bad1) / n;
  out.bad2 = double(bad2) / n;
  out.bad1_matched = double(bad1m) / double(std::max<std::size_t>(matched, 1));
  out.depth_median_mm = median(abs_mm);
  out.depth_median_rel = median(rel);
  return out;
}

DisparityScore scoreCloudDepth(const MiddleburyScene& s, const PointCloud& cloud) {
  DisparityScore out;
  std::size_t missing = 0;
  std::vector<double> abs_mm, rel;
  for (int r = 0; r < s.gt.rows; ++r)
    for (int c = 0; c < s.gt.cols; ++c) {
      if (!s.nonocc(r, c)) continue;
      ++out.scored;
      const Eigen::Vector3f& p = cloud.points[std::size_t(r) * cloud.width + std::size_t(c)];
      if (!p.allFinite()) {
        ++missing;
        continue;
      }
      const double zg = depthOf(s, s.gt(r, c));
      abs_mm.push_back(std::abs(p.z() - zg) * 1000);
      rel.push_back(std::abs(p.z() - zg) / zg);
    }
  out.missing = double(missing) / double(std::max<std::size_t>(out.scored, 1));
  out.depth_median_mm = median(abs_mm);
  out.depth_median_rel = median(rel);
  return out;
}

MatcherParams middleburyMatcher(const MiddleburyScene& s, MatcherKind kind) {
  MatcherParams p;
  p.algorithm = kind;
  p.disparity_range = std::max(16, (s.calib.ndisp + 15) / 16 * 16);
  return p;
}

namespace {
int roundUp16(double v) { return std::max(16, int(std::ceil(v / 16.0)) * 16); }

cv::Mat1f toPixels(const cv::Mat& d16, int min_disparity) {
  cv::Mat1f d;
  d16.convertTo(d, CV_32F, 1.0 / 16);
  d.setTo(std::numeric_limits<float>::infinity(), d16 < min_disparity * 16);
  return d;
}

cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  if (bgr.channels() == 3) cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  else g = bgr;
  return g;
}

/// OpenCV's matcher for `p`, written out here rather than through createOpenCvMatcher, so that a wrong mapping
/// there would show.
cv::Ptr<cv::StereoMatcher> referenceMatcher(const MatcherParams& p) {
  if (p.algorithm == MatcherKind::BlockMatching) {
    auto bm = cv::StereoBM::create(p.disparity_range, p.correlation_window_size);
    bm->setPreFilterType(cv::StereoBM::PREFILTER_XSOBEL);
    bm->setPreFilterSize(p.prefilter_size);
    bm->setPreFilterCap(p.prefilter_cap);
    bm->setMinDisparity(p.min_disparity);
    bm->setUniquenessRatio(p.uniqueness_ratio);
    bm->setTextureThreshold(p.texture_threshold);
    bm->setSpeckleWindowSize(p.speckle_size);
    bm->setSpeckleRange(p.speckle_range);
    bm->setDisp12MaxDiff(p.disp12_max_diff);
    return bm;
  }
  return cv::StereoSGBM::create(p.min_disparity, p.disparity_range, p.correlation_window_size, p.P1, p.P2,
                                p.disp12_max_diff, p.prefilter_cap, p.uniqueness_ratio, p.speckle_size, p.speckle_range,
                                cv::StereoSGBM::MODE_SGBM);
}
}  // namespace

cv::Mat1f openCvDisparity(const MiddleburyScene& s, const MatcherParams& p) {
  cv::Mat d16;
  referenceMatcher(p)->compute(grey(s.left), grey(s.right), d16);
  return toPixels(d16, p.min_disparity);
}

EvalPair loadMiddlebury2001(const std::string& dir) {
  EvalPair p;
  p.family = "2001-2006";
  p.name = fs::path(dir).filename().string();
  auto read = [&](const std::string& f, int flags) {
    cv::Mat m = cv::imread(dir + "/" + f, flags);
    if (m.empty()) throw Error(ErrorCode::NotFound, dir + "/" + f + ": missing or unreadable");
    return m;
  };
  std::string l, r, g;
  double k = 0;
  if (fs::exists(dir + "/view1.png")) l = "view1.png", r = "view5.png", g = "disp1.png", k = 3;        // 2005 / 2006, third size
  else if (fs::exists(dir + "/disp2.png")) l = "imL.png", r = "imR.png", g = "disp2.png", k = 4;       // Cones, Teddy
  else if (fs::exists(dir + "/truedisp.pgm")) l = "imL.png", r = "imR.png", g = "truedisp.pgm", k = 16;  // Tsukuba
  else if (fs::exists(dir + "/disp2.pgm")) l = "imL.png", r = "imR.png", g = "disp2.pgm", k = 8;       // Venus
  else throw Error(ErrorCode::NotFound, dir + ": not a known Middlebury 2001-2006 layout");
  p.left = read(l, cv::IMREAD_COLOR);
  p.right = read(r, cv::IMREAD_COLOR);
  const cv::Mat gt8 = read(g, cv::IMREAD_GRAYSCALE);
  p.gt = cv::Mat1f(gt8.size(), std::numeric_limits<float>::infinity());
  p.scored = cv::Mat1b(gt8.size(), 0);
  cv::Mat nonocc;
  if (fs::exists(dir + "/nonocc.png")) nonocc = read("nonocc.png", cv::IMREAD_GRAYSCALE);
  double max_d = 0;
  for (int y = 0; y < gt8.rows; ++y)
    for (int x = 0; x < gt8.cols; ++x) {
      const int v = gt8.at<std::uint8_t>(y, x);
      if (v == 0) continue;  // 0 = unknown
      p.gt(y, x) = float(v / k);
      max_d = std::max(max_d, v / k);
      if (nonocc.empty() || nonocc.at<std::uint8_t>(y, x) > 0) p.scored(y, x) = 255;
    }
  p.ndisp = roundUp16(max_d + 1);
  return p;
}

std::vector<EvalPair> evaluationPairs(const std::string& data_dir) {
  std::vector<EvalPair> out;
  for (const auto& name : middleburyScenes(data_dir)) {
    const MiddleburyScene s = loadMiddlebury(data_dir + "/middlebury2014/" + name);
    EvalPair p;
    p.family = "2014";
    p.name = s.name;
    p.left = s.left;
    p.right = s.right;
    p.gt = s.gt;
    p.scored = s.nonocc;
    p.ndisp = roundUp16(s.calib.ndisp);
    out.push_back(p);
  }
  const fs::path old = fs::path(data_dir) / "middlebury_2001_2006";
  if (fs::is_directory(old)) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(old))
      if (e.is_directory()) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    for (const auto& n : names) out.push_back(loadMiddlebury2001((old / n).string()));
  }
  return out;
}

BadPixels scoreBadPixels(const EvalPair& p, const cv::Mat1f& d) {
  BadPixels out;
  std::size_t n = 0, b1 = 0, b2 = 0, b4 = 0;
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      if (!p.scored(y, x)) continue;
      ++n;
      const float v = d(y, x);
      const float e = std::isfinite(v) ? std::abs(v - p.gt(y, x)) : std::numeric_limits<float>::infinity();
      b1 += e > 1.f;
      b2 += e > 2.f;
      b4 += e > 4.f;
    }
  const double total = double(std::max<std::size_t>(n, 1));
  out.bad1 = double(b1) / total;
  out.bad2 = double(b2) / total;
  out.bad4 = double(b4) / total;
  out.density = density(d);
  return out;
}

cv::Mat1f plainSgbmDisparity(const cv::Mat& left, const cv::Mat& right, int ndisp) {
  auto m = cv::StereoSGBM::create(0, ndisp, 5, 8 * 25, 32 * 25, 0, 0, 10, 90, 2, cv::StereoSGBM::MODE_SGBM_3WAY);
  cv::Mat d16;
  m->compute(grey(left), grey(right), d16);
  return toPixels(d16, 0);
}

cv::Mat1f tableIBmDisparity(const cv::Mat& left, const cv::Mat& right, int ndisp) {
  MatcherParams p;  // Table I's block matching (the defaults)
  p.algorithm = MatcherKind::BlockMatching;
  p.disparity_range = ndisp;
  cv::Mat d16;
  referenceMatcher(p)->compute(grey(left), grey(right), d16);
  return toPixels(d16, p.min_disparity);
}

}  // namespace objrec::stereo::testing
