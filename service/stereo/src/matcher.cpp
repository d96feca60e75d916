// Dense matching: OpenCV's StereoBM / StereoSGBM configured as ROS stereo_image_proc configures them, plus the
// optional left-right check, WLS filter and ZNCC sub-pixel re-fit.
#include "objrec/stereo/stereo.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/census_sgm.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/disparity_filter.hpp>

#include <chrono>
#include <cmath>
#include <limits>

namespace objrec::stereo {

namespace {

constexpr float kInvalid = std::numeric_limits<float>::infinity();

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void checkParams(const MatcherParams& m, const PostFilterParams& f) {
  auto bad = [](const std::string& key, const std::string& what) {
    throw Error(ErrorCode::Config, "'stereo." + key + "' " + what);
  };
  if (m.disparity_range < 16 || m.disparity_range % 16) bad("matcher.disparity_range", "must be a positive multiple of 16");
  if (m.correlation_window_size % 2 == 0 || m.correlation_window_size < 1 || m.correlation_window_size > 255)
    bad("matcher.correlation_window_size", "must be odd, 1..255");
  if (m.algorithm == MatcherKind::BlockMatching) {
    if (m.correlation_window_size < 5) bad("matcher.correlation_window_size", "must be at least 5 for block matching");
    if (m.prefilter_size % 2 == 0 || m.prefilter_size < 5 || m.prefilter_size > 255) bad("matcher.prefilter_size", "must be odd, 5..255");
  } else if (m.algorithm == MatcherKind::SemiGlobal && m.P2 <= m.P1) {
    bad("matcher.P2", "must exceed P1");
  }
  if (m.prefilter_cap < 1 || m.prefilter_cap > 63) bad("matcher.prefilter_cap", "must be 1..63");
  if (m.uniqueness_ratio < 0 || m.uniqueness_ratio > 100) bad("matcher.uniqueness_ratio", "must be 0..100");
  if (m.speckle_size < 0 || m.speckle_range < 0) bad("matcher.speckle_size", "and speckle_range must be >= 0");
  if (!(f.lr_max_diff >= 0)) bad("post.lr_max_diff", "must be >= 0");
  if (!(f.min_confidence >= 0 && f.min_confidence <= 1)) bad("post.min_confidence", "must be 0..1");
}

cv::Mat gray8(const cv::Mat& m) {
  cv::Mat g = m;
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 256);
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4) cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  if (g.type() != CV_8UC1) throw Error(ErrorCode::InvalidInput, "stereo images must be 8/16-bit grey or BGR");
  return g;
}

// 16-bit fixed-point (1/16 px) disparity -> float pixels, +inf below min_disparity (OpenCV's invalid marker).
void toFloat(const cv::Mat& d16, int min_disparity, cv::Mat1f& out) {
  d16.convertTo(out, CV_32F, 1.0 / 16);
  out.setTo(kInvalid, d16 < min_disparity * 16);
}

// ZNCC of the (2h+1)^2 windows at (x, y) in L and (x - k, y) in R (both float); -2 when undefined.
float zncc(const cv::Mat1f& L, const cv::Mat1f& R, int x, int y, int k, int h) {
  const int xr = x - k;
  if (x - h < 0 || x + h >= L.cols || xr - h < 0 || xr + h >= R.cols || y - h < 0 || y + h >= L.rows) return -2.f;
  double sl = 0, sr = 0, sll = 0, srr = 0, slr = 0;
  for (int j = -h; j <= h; ++j) {
    const float* a = L.ptr<float>(y + j) + x;
    const float* b = R.ptr<float>(y + j) + xr;
    for (int i = -h; i <= h; ++i) {
      const double u = a[i], v = b[i];
      sl += u; sr += v; sll += u * u; srr += v * v; slr += u * v;
    }
  }
  const double n = double((2 * h + 1) * (2 * h + 1));
  const double cov = slr - sl * sr / n, vl = sll - sl * sl / n, vr = srr - sr * sr / n;
  if (vl <= 1e-6 || vr <= 1e-6) return -2.f;
  return float(cov / std::sqrt(vl * vr));
}

// Re-fits the sub-pixel part of every valid disparity: a parabola through the ZNCC at the rounded disparity and
// its two neighbours, kept only where the rounded disparity is the ZNCC maximum of the three.
void refineSubpixel(cv::Mat1f& disp, const cv::Mat& left8, const cv::Mat& right8, int half) {
  cv::Mat1f L, R;
  left8.convertTo(L, CV_32F);
  right8.convertTo(R, CV_32F);
  cv::parallel_for_(cv::Range(0, disp.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* d = disp.ptr<float>(y);
      for (int x = 0; x < disp.cols; ++x) {
        if (!std::isfinite(d[x])) continue;
        const int k = int(std::lround(d[x]));
        const float c0 = zncc(L, R, x, y, k, half);
        const float cm = zncc(L, R, x, y, k - 1, half), cp = zncc(L, R, x, y, k + 1, half);
        if (c0 < -1.f || cm < -1.f || cp < -1.f || c0 < cm || c0 < cp) continue;
        const float denom = cm - 2.f * c0 + cp;
        if (denom >= -1e-6f) continue;
        const float off = 0.5f * (cm - cp) / denom;
        if (std::abs(off) <= 0.5f) d[x] = float(k) + off;
      }
    }
  });
}

}  // namespace

cv::Ptr<cv::StereoMatcher> createOpenCvMatcher(const MatcherParams& p) {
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
  int mode = cv::StereoSGBM::MODE_SGBM;
  switch (p.sgbm_mode) {
    case SgbmMode::Sgbm: mode = cv::StereoSGBM::MODE_SGBM; break;
    case SgbmMode::HH: mode = cv::StereoSGBM::MODE_HH; break;
    case SgbmMode::Sgbm3Way: mode = cv::StereoSGBM::MODE_SGBM_3WAY; break;
    case SgbmMode::HH4: mode = cv::StereoSGBM::MODE_HH4; break;
  }
  return cv::StereoSGBM::create(p.min_disparity, p.disparity_range, p.correlation_window_size, p.P1, p.P2,
                                p.disp12_max_diff, p.prefilter_cap, p.uniqueness_ratio, p.speckle_size, p.speckle_range, mode);
}

bool isCensusSgm(MatcherKind k) { return k == MatcherKind::Accurate || k == MatcherKind::Fast; }

struct DisparityMatcher::Impl {
  CensusSgmParams census;            // accurate / fast
  cv::Ptr<cv::StereoMatcher> left;
  cv::Ptr<cv::StereoMatcher> right;  // for the LR check and WLS
  cv::Ptr<cv::ximgproc::DisparityWLSFilter> wls;
};

DisparityMatcher::DisparityMatcher(const MatcherParams& matcher, const PostFilterParams& post)
    : DisparityMatcher(matcher, post, matcher.algorithm == MatcherKind::Fast ? fastCensusSgmDefaults() : CensusSgmParams{}) {}

DisparityMatcher::DisparityMatcher(const MatcherParams& matcher, const PostFilterParams& post, const CensusSgmParams& census)
    : matcher_(matcher), post_(post), impl_(std::make_unique<Impl>()) {
  checkParams(matcher_, post_);
  if (isCensusSgm(matcher_.algorithm)) {
    checkCensusSgmParams(census, std::string("stereo.") + toString(matcher_.algorithm) + ".");
    if (post_.lr_check || post_.wls || post_.subpixel)
      throw Error(ErrorCode::Config, std::string("'stereo.post' filters apply to bm and sgbm only; the ") + toString(matcher_.algorithm) +
                                         " matcher has its own left-right check, sub-pixel step and hole filling");
    impl_->census = census;
    return;
  }
  impl_->left = createOpenCvMatcher(matcher_);
  if (post_.lr_check || post_.wls) impl_->right = cv::ximgproc::createRightMatcher(impl_->left);
  if (post_.wls) {
    impl_->wls = cv::ximgproc::createDisparityWLSFilter(impl_->left);
    impl_->wls->setLambda(post_.wls_lambda);
    impl_->wls->setSigmaColor(post_.wls_sigma);
  }
}

DisparityMatcher::~DisparityMatcher() = default;
DisparityMatcher::DisparityMatcher(DisparityMatcher&&) noexcept = default;
DisparityMatcher& DisparityMatcher::operator=(DisparityMatcher&&) noexcept = default;

Disparity DisparityMatcher::compute(const cv::Mat& left_in, const cv::Mat& right_in, cv::Rect roi) {
  if (left_in.empty() || right_in.empty()) throw Error(ErrorCode::InvalidInput, "stereo matching: an image is empty");
  if (left_in.size() != right_in.size())
    throw Error(ErrorCode::InvalidInput, "stereo matching: left is " + std::to_string(left_in.cols) + "x" + std::to_string(left_in.rows) +
                                             " but right is " + std::to_string(right_in.cols) + "x" + std::to_string(right_in.rows));
  const cv::Rect full(0, 0, left_in.cols, left_in.rows);
  if (roi.empty()) roi = full;
  if ((roi & full) != roi)
    throw Error(ErrorCode::InvalidInput, "stereo matching: ROI " + std::to_string(roi.x) + "," + std::to_string(roi.y) + " " +
                                             std::to_string(roi.width) + "x" + std::to_string(roi.height) + " lies outside the " +
                                             std::to_string(full.width) + "x" + std::to_string(full.height) + " image");
  const auto& m = matcher_;
  // Step 1: crop to the ROI plus what the matcher needs around it: the search range to the left (right image),
  // half a window on every side.
  const bool census = isCensusSgm(m.algorithm);
  const auto& cp = impl_->census;
  const int half = census ? (std::max(cp.census_width, cp.census_height) / 2 + cp.cost_window / 2) * cp.downscale
                          : m.correlation_window_size / 2;
  const int reach_left = std::max(0, m.min_disparity + m.disparity_range - 1) + half;
  const int reach_right = std::max(0, -m.min_disparity) + half;
  const int x0 = std::max(0, roi.x - reach_left), x1 = std::min(full.width, roi.x + roi.width + reach_right);
  const int y0 = std::max(0, roi.y - half), y1 = std::min(full.height, roi.y + roi.height + half);
  const cv::Rect crop(x0, y0, x1 - x0, y1 - y0);
  const bool cropped = crop != full;
  const cv::Mat left8 = gray8(cropped ? left_in(crop) : left_in);
  const cv::Mat right8 = gray8(cropped ? right_in(crop) : right_in);

  Disparity out;
  out.roi = roi;
  cv::Mat1f d;
  if (census) {
    // objrec's own matcher does its own post-processing; its time is all match_ms.
    auto t0 = std::chrono::steady_clock::now();
    cv::Mat guide = cropped ? left_in(crop) : left_in;
    if (guide.depth() != CV_8U) guide.convertTo(guide, CV_8U, 1.0 / 256);
    CensusSgmResult r = censusSgm(left8, right8, guide, m.min_disparity, m.disparity_range, cp);
    d = r.disparity;
    out.confidence = r.confidence;
    out.match_ms = msSince(t0);
  } else {
    // Step 2: match (stereo_image_proc: StereoBM / StereoSGBM on the rectified mono pair, 1/16 px fixed point).
    auto t0 = std::chrono::steady_clock::now();
    cv::Mat d16, d16_right;
    impl_->left->compute(left8, right8, d16);
    if (impl_->right) impl_->right->compute(right8, left8, d16_right);
    out.match_ms = msSince(t0);

    // Step 3: post-processing.
    t0 = std::chrono::steady_clock::now();
    if (post_.wls) {
      cv::Mat guide = cropped ? left_in(crop) : left_in;
      if (guide.depth() != CV_8U) guide.convertTo(guide, CV_8U, 1.0 / 256);
      cv::Mat filtered;
      impl_->wls->filter(d16, guide, filtered, d16_right, cv::Rect(), cropped ? right_in(crop) : right_in);
      const cv::Mat conf = impl_->wls->getConfidenceMap();  // CV_32F, 0..255
      const cv::Rect valid = impl_->wls->getROI();
      toFloat(filtered, m.min_disparity, d);
      cv::Mat1f confidence(d.size(), 0.f);
      conf(valid).convertTo(confidence(valid), CV_32F, 1.0 / 255.0);
      for (int r = 0; r < d.rows; ++r)
        for (int c = 0; c < d.cols; ++c)
          if (!valid.contains(cv::Point(c, r)) || confidence(r, c) < post_.min_confidence) d(r, c) = kInvalid;
      out.confidence = confidence;
    } else {
      toFloat(d16, m.min_disparity, d);
    }
    if (post_.lr_check) {
      // A left pixel x whose matcher disparity is d must see, at x - d in the right map, a disparity of about -d.
      // With WLS, holes the filter filled keep their value; matched pixels that fail the check are dropped.
      cv::Mat1f raw, dr;
      if (post_.wls) toFloat(d16, m.min_disparity, raw);
      else raw = d;
      toFloat(d16_right, -(m.min_disparity + m.disparity_range) + 1, dr);
      // Right pixels past this column cannot search the whole range (OpenCV leaves them invalid): no evidence
      // against the left match, so those left pixels are kept.
      const int right_searchable = d.cols - (m.min_disparity + m.disparity_range);
      for (int r = 0; r < d.rows; ++r) {
        float* o = d.ptr<float>(r);
        const float* t = raw.ptr<float>(r);
        const float* rr = dr.ptr<float>(r);
        for (int c = 0; c < d.cols; ++c) {
          if (!std::isfinite(o[c]) || !std::isfinite(t[c])) continue;
          const int xr = int(std::lround(float(c) - t[c]));
          if (xr < 0 || xr >= d.cols) o[c] = kInvalid;
          else if (!std::isfinite(rr[xr])) { if (xr <= right_searchable) o[c] = kInvalid; }
          else if (std::abs(t[c] + rr[xr]) > post_.lr_max_diff) o[c] = kInvalid;
        }
      }
    }
    if (post_.subpixel) refineSubpixel(d, left8, right8, 3);
    out.post_ms = msSince(t0);
  }

  // Step 4: back into the full image; outside the ROI nothing is known.
  if (cropped || roi != full) {
    out.value = cv::Mat1f(full.size(), kInvalid);
    const cv::Rect inner(roi.x - crop.x, roi.y - crop.y, roi.width, roi.height);
    d(inner).copyTo(out.value(roi));
    if (!out.confidence.empty()) {
      cv::Mat1f conf(full.size(), 0.f);
      out.confidence(inner).copyTo(conf(roi));
      out.confidence = conf;
    }
  } else {
    out.value = d;
  }
  out.valid = std::size_t(cv::countNonZero(out.value < kInvalid));
  return out;
}

double density(const cv::Mat1f& disparity) {
  if (disparity.empty()) return 0;
  return double(cv::countNonZero(disparity < kInvalid)) / double(disparity.total());
}

}  // namespace objrec::stereo
