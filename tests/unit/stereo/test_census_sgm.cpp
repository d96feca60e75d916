// objrec's census + semi-global matcher (the `accurate` and `fast` modes, issue 14): on rendered pairs of known
// disparity, on the real Middlebury pairs of ../shared/data against the plain OpenCV StereoSGBM call of the issue
// (skipped with a message where the data is absent), its determinism, and its configuration.
#include "support/middlebury.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/census_sgm.hpp"
#include "objrec/stereo/stereo.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

namespace objrec::stereo {
namespace {

const std::string kData = OBJREC_SHARED_DATA;

// A textured background at disparity `bg` and a textured square in front of it at disparity `fg`, both shifted
// with linear interpolation (so sub-pixel disparities are real), as a rectified BGR pair with its true disparity.
struct SyntheticPair {
  cv::Mat left, right;
  cv::Mat1f truth;
};

SyntheticPair shiftedPair(float bg, float fg, double gain = 1.0, double offset = 0.0) {
  const cv::Size size(320, 240);
  cv::RNG rng(7);
  auto texture = [&] {
    cv::Mat1f t(size);
    rng.fill(t, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(t, t, cv::Size(0, 0), 1.2);
    return t;
  };
  const cv::Mat1f back = texture(), front = texture();
  const cv::Rect square(120, 70, 100, 100);
  SyntheticPair p;
  cv::Mat1f l(size), r(size);
  p.truth = cv::Mat1f(size, bg);
  p.truth(square).setTo(fg);
  // left(x) = texture(x); right(x) = texture(x + d): the right pixel x - d sees left pixel x.
  cv::Mat1f back_r, front_r;
  cv::warpAffine(back, back_r, cv::Matx23f(1, 0, bg, 0, 1, 0), size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  cv::warpAffine(front, front_r, cv::Matx23f(1, 0, fg, 0, 1, 0), size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
  back.copyTo(l);
  front(square).copyTo(l(square));
  back_r.copyTo(r);
  const cv::Rect square_r(square.x - int(std::lround(fg)), square.y, square.width, square.height);
  front_r(square_r).copyTo(r(square_r));
  cv::Mat l8, r8;
  l.convertTo(l8, CV_8U);
  r.convertTo(r8, CV_8U, gain, offset);
  cv::cvtColor(l8, p.left, cv::COLOR_GRAY2BGR);
  cv::cvtColor(r8, p.right, cv::COLOR_GRAY2BGR);
  return p;
}

// Share of pixels off by more than `tol` px (holes count), away from the left border (no match there) and from the
// square's edges (occlusions).
double badShare(const cv::Mat1f& d, const cv::Mat1f& truth, float tol) {
  std::size_t n = 0, bad = 0;
  for (int y = 10; y < d.rows - 10; ++y)
    for (int x = 50; x < d.cols - 10; ++x) {
      const bool near_edge = (std::abs(x - 120) < 35 || std::abs(x - 220) < 6) && y > 60 && y < 180;
      if (near_edge) continue;
      ++n;
      bad += !(std::abs(d(y, x) - truth(y, x)) <= tol);
    }
  return double(bad) / double(n);
}

double regionMedian(const cv::Mat1f& d, const cv::Rect& r) {
  const cv::Mat1f sub = d(r);
  std::vector<float> v(sub.begin(), sub.end());
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

Disparity match(MatcherKind kind, const cv::Mat& l, const cv::Mat& r, int range = 48) {
  MatcherParams m;
  m.algorithm = kind;
  m.disparity_range = range;
  DisparityMatcher matcher(m);
  return matcher.compute(l, r);
}

TEST(CensusSgm, RecoversAKnownSubPixelDisparityAndADepthStep) {
  const SyntheticPair p = shiftedPair(12.5f, 30.25f);
  const Disparity d = match(MatcherKind::Accurate, p.left, p.right);
  EXPECT_LT(badShare(d.value, p.truth, 1.0f), 0.01);
  // Sub-pixel: most pixels within a quarter pixel, which integer disparities could not reach for 12.5 and 30.25.
  EXPECT_LT(badShare(d.value, p.truth, 0.25f), 0.2);
  // The median of each surface is its disparity to better than an integer disparity could be (0.25 and 0.5 off;
  // the parabola is pulled towards integers, as sub-pixel fits on aggregated costs are).
  EXPECT_NEAR(regionMedian(d.value, cv::Rect(160, 90, 50, 60)), 30.25, 0.22);
  EXPECT_NEAR(regionMedian(d.value, cv::Rect(60, 10, 200, 40)), 12.5, 0.22);
  // Every pixel has a disparity (holes are filled), and the confidence is a share.
  EXPECT_EQ(d.valid, d.value.total());
  ASSERT_EQ(d.confidence.size(), d.value.size());
  double lo, hi;
  cv::minMaxLoc(d.confidence, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
}

TEST(CensusSgm, IsIndifferentToTheRightCamerasGainAndOffset) {
  // The census keeps only the order of grey values: a darker, lower-contrast right image gives the same result.
  const SyntheticPair same = shiftedPair(12.5f, 30.25f), dim = shiftedPair(12.5f, 30.25f, 0.6, 40);
  const double a = badShare(match(MatcherKind::Accurate, same.left, same.right).value, same.truth, 1.0f);
  const double b = badShare(match(MatcherKind::Accurate, dim.left, dim.right).value, dim.truth, 1.0f);
  EXPECT_LT(b, 0.02);
  EXPECT_LT(b, a + 0.01);
}

TEST(CensusSgm, FastModeFindsTheSameScene) {
  const SyntheticPair p = shiftedPair(12.5f, 30.25f);
  const Disparity d = match(MatcherKind::Fast, p.left, p.right);
  EXPECT_LT(badShare(d.value, p.truth, 1.0f), 0.05);
}

TEST(CensusSgm, IsDeterministic) {
  const SyntheticPair p = shiftedPair(9.75f, 21.5f);
  const cv::Mat1f a = match(MatcherKind::Accurate, p.left, p.right).value, b = match(MatcherKind::Accurate, p.left, p.right).value;
  EXPECT_EQ(cv::countNonZero(a != b), 0);
}

TEST(CensusSgm, SameResultOnEveryInstructionSet) {
  // The hot loops run as AVX2 code where the CPU has it and as baseline code elsewhere (or with
  // OBJREC_CENSUS_SGM_ISA=generic); all integer arithmetic, so the disparity and confidence must agree to the bit.
  // Ranges that are and are not multiples of 16 lanes, a negative minimum disparity, both modes, 4 and 8 paths,
  // with and without cost averaging, left-right check and uniqueness.
  const SyntheticPair p = shiftedPair(9.75f, 21.5f);
  cv::Mat l, r;
  cv::cvtColor(p.left, l, cv::COLOR_BGR2GRAY);
  cv::cvtColor(p.right, r, cv::COLOR_BGR2GRAY);
  const char* saved = std::getenv("OBJREC_CENSUS_SGM_ISA");
  const std::string restore = saved ? saved : "";
  struct Case { CensusSgmParams p; int min_d, range; };
  std::vector<Case> cases;
  cases.push_back({CensusSgmParams{}, 0, 48});
  cases.push_back({fastCensusSgmDefaults(), 0, 64});
  CensusSgmParams odd = fastCensusSgmDefaults();
  odd.downscale = 1;
  odd.cost_window = 3;
  odd.uniqueness_ratio = 0;
  odd.lr_max_diff = -1;
  cases.push_back({odd, -3, 37});
  CensusSgmParams eight = odd;
  eight.paths = 8;
  eight.lr_max_diff = 0;
  eight.subpixel = false;
  cases.push_back({eight, 2, 23});
  for (const Case& c : cases) {
    unsetenv("OBJREC_CENSUS_SGM_ISA");
    const CensusSgmResult a = censusSgm(l, r, cv::Mat(), c.min_d, c.range, c.p);
    setenv("OBJREC_CENSUS_SGM_ISA", "generic", 1);
    const CensusSgmResult b = censusSgm(l, r, cv::Mat(), c.min_d, c.range, c.p);
    EXPECT_EQ(cv::norm(a.disparity != b.disparity, cv::NORM_L1), 0.0) << "range " << c.range;
    EXPECT_EQ(cv::norm(a.confidence != b.confidence, cv::NORM_L1), 0.0) << "range " << c.range;
    EXPECT_GT(cv::countNonZero(a.disparity < std::numeric_limits<float>::infinity()), l.rows * l.cols / 2);
  }
  if (saved) setenv("OBJREC_CENSUS_SGM_ISA", restore.c_str(), 1);
  else unsetenv("OBJREC_CENSUS_SGM_ISA");
}

TEST(CensusSgm, AnRoiMatchesOnlyInsideIt) {
  const SyntheticPair p = shiftedPair(12.5f, 30.25f);
  MatcherParams m;
  m.algorithm = MatcherKind::Accurate;
  m.disparity_range = 48;
  DisparityMatcher matcher(m);
  const cv::Rect roi(130, 80, 80, 80);
  const Disparity d = matcher.compute(p.left, p.right, roi);
  EXPECT_EQ(d.valid, std::size_t(roi.area()));
  EXPECT_NEAR(d.value(120, 170), 30.25f, 0.25f);
  EXPECT_FALSE(std::isfinite(d.value(20, 20)));
}

TEST(CensusSgm, ConfigurationNamesTheModesAndRejectsBadValues) {
  const StereoParams p = parseStereoParams("matcher:\n  algorithm: accurate\naccurate:\n  P1: 5\n  P2: 60\nfast:\n  paths: 8\n");
  EXPECT_EQ(p.matcher.algorithm, MatcherKind::Accurate);
  EXPECT_EQ(p.accurate.P1, 5);
  EXPECT_EQ(p.fast.paths, 8);
  EXPECT_EQ(p.fast.downscale, 2);  // untouched: the fast mode's default
  EXPECT_EQ(parseStereoParams("matcher: {algorithm: fast}").matcher.algorithm, MatcherKind::Fast);
  // Round trip through the documented YAML.
  EXPECT_EQ(stereoParamsToYaml(parseStereoParams(stereoParamsToYaml(p, true)), false), stereoParamsToYaml(p, false));
  auto fails = [](const std::string& yaml, const std::string& needle) {
    try {
      parseStereoParams(yaml);
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::Config);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  fails("matcher: {algorithm: accurate}\naccurate: {paths: 5}\n", "stereo.accurate.paths");
  fails("matcher: {algorithm: fast}\nfast: {P1: 50, P2: 40}\n", "stereo.fast.P2");
  fails("matcher: {algorithm: accurate}\naccurate: {census_width: 4}\n", "census_width");
  fails("matcher: {algorithm: accurate}\npost: {lr_check: true}\n", "bm and sgbm only");
  fails("accurate: {speckle_size: -1}\n", "speckle_size");
}

// --- real pairs -------------------------------------------------------------------------------------------

const std::vector<testing::EvalPair>& pairs() {
  static const std::vector<testing::EvalPair> all = testing::evaluationPairs(kData);
  return all;
}

#define REQUIRE_PAIRS()                                                                                         \
  if (pairs().empty()) GTEST_SKIP() << "no Middlebury pairs under " << kData << " (recorded data is optional)"

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(MiddleburyPairs, AccurateBeatsThePlainSgbmCallOnEveryPairAndByAQuarterInTheMedian) {
  REQUIRE_PAIRS();
  std::vector<double> ours, theirs;
  for (const auto& p : pairs()) {
    SCOPED_TRACE(p.family + " " + p.name);
    const testing::BadPixels ref = testing::scoreBadPixels(p, testing::plainSgbmDisparity(p.left, p.right, p.ndisp));
    const testing::BadPixels acc = testing::scoreBadPixels(p, match(MatcherKind::Accurate, p.left, p.right, p.ndisp).value);
    EXPECT_LT(acc.bad2, ref.bad2) << acc.bad2 << " vs " << ref.bad2;
    EXPECT_LT(acc.bad4, ref.bad4);
    ours.push_back(acc.bad2);
    theirs.push_back(ref.bad2);
  }
  EXPECT_LT(median(ours), 0.75 * median(theirs)) << median(ours) << " vs " << median(theirs);
}

TEST(MiddleburyPairs, FastBeatsThePlainSgbmCallInTheMedianOfEachFamily) {
  REQUIRE_PAIRS();
  for (const char* family : {"2014", "2001-2006"}) {
    std::vector<double> ours, theirs;
    for (const auto& p : pairs()) {
      if (p.family != family) continue;
      theirs.push_back(testing::scoreBadPixels(p, testing::plainSgbmDisparity(p.left, p.right, p.ndisp)).bad2);
      ours.push_back(testing::scoreBadPixels(p, match(MatcherKind::Fast, p.left, p.right, p.ndisp).value).bad2);
    }
    if (ours.empty()) continue;
    EXPECT_LT(median(ours), median(theirs)) << family << ": " << median(ours) << " vs " << median(theirs);
  }
}

TEST(MiddleburyPairs, GroundTruthIsReadAsTheReadmeSays) {
  REQUIRE_PAIRS();
  for (const auto& p : pairs()) {
    SCOPED_TRACE(p.name);
    double lo, hi;
    cv::minMaxLoc(p.gt, &lo, &hi, nullptr, nullptr, p.scored);
    EXPECT_GT(lo, 0.0);
    EXPECT_LT(hi, double(p.ndisp));
    EXPECT_GT(cv::countNonZero(p.scored), int(p.gt.total() / 2));
  }
}

}  // namespace
}  // namespace objrec::stereo
