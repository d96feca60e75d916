// ROI_shape (seed 3.2): eq. 1-3 by hand, deterministic k-means, and a rendered rotated bar found with its
// direction.
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/underwater.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace objrec::underwater;

namespace {

constexpr double kPi = 3.14159265358979323846;

Segment seg(double x0, double y0, double x1, double y1) {
  Segment s;
  s.a = cv::Point2f(float(x0), float(y0));
  s.b = cv::Point2f(float(x1), float(y1));
  s.length = std::hypot(x1 - x0, y1 - y0);
  s.angle = std::fmod(std::atan2(y1 - y0, x1 - x0) + 2 * kPi, kPi);
  return s;
}

}  // namespace

// A 100 x 50 rectangle: its four sides fall into one bin (eq. 1 folds perpendicular directions together), with
// weights 1, 1, 0.25, 0.25 (eq. 2): the ratio of eq. 3 is 1 / n_h.
TEST(Shape, HistogramOfARectangleIsOnePeak) {
  const std::vector<Segment> rect{seg(0, 0, 100, 0), seg(100, 0, 100, 50), seg(100, 50, 0, 50), seg(0, 50, 0, 0)};
  const auto h = angularHistogram(rect, 90);
  ASSERT_EQ(h.size(), 90u);
  EXPECT_DOUBLE_EQ(h[0], 2.5);
  EXPECT_DOUBLE_EQ(peakRatio(h), 1.0 / 90.0);
}

TEST(Shape, HistogramBinsFollowEquationOne) {
  // 20.5 and 110.5 degrees share bin 20 of 90; 10.5 degrees is bin 10, weighed by its squared relative length.
  const double a = 20.5 * kPi / 180, b = 110.5 * kPi / 180, c = 10.5 * kPi / 180;
  const double r = std::sqrt(200.0);
  const auto h = angularHistogram({seg(0, 0, r * std::cos(a), r * std::sin(a)), seg(0, 0, r * std::cos(b), r * std::sin(b)),
                                   seg(0, 0, 5 * std::cos(c), 5 * std::sin(c))}, 90);
  EXPECT_NEAR(h[20], 2.0, 1e-9);
  EXPECT_NEAR(h[10], 25.0 / 200.0, 1e-9);  // (5 / sqrt(200))^2
  // Five directions of equal length: mean / max = 5 / 90 > sigma_th = 0.03, the peak test fails.
  std::vector<Segment> star;
  for (int i = 0; i < 5; ++i) star.push_back(seg(0, 0, 10 * std::cos(i * 0.3), 10 * std::sin(i * 0.3)));
  EXPECT_NEAR(peakRatio(angularHistogram(star, 90)), 5.0 / 90.0, 1e-9);
  EXPECT_EQ(peakRatio({}), 1.0);
}

TEST(Shape, KmeansIsDeterministicAndFindsSeparatedGroups) {
  // Three groups of 1-D values, interleaved so that the row order carries no hint.
  cv::Mat s(300, 2, CV_32F);
  cv::RNG rng(7);
  for (int i = 0; i < 300; ++i) {
    const float centre = (i % 3 == 0) ? 0.1f : (i % 3 == 1) ? 0.5f : 0.9f;
    s.at<float>(i, 0) = centre + float(rng.gaussian(0.02));
    s.at<float>(i, 1) = centre + float(rng.gaussian(0.02));
  }
  cv::Mat centres;
  const cv::Mat a = kmeansDeterministic(s, 3, 50, &centres);
  const cv::Mat b = kmeansDeterministic(s, 3, 50);
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  // The start ranks by feature sum, so cluster 0 is the darkest group, 2 the brightest.
  for (int i = 0; i < 300; ++i) EXPECT_EQ(a.at<int>(i), i % 3) << "row " << i;
  EXPECT_NEAR(centres.at<float>(0, 0), 0.1f, 0.01f);
  EXPECT_NEAR(centres.at<float>(2, 1), 0.9f, 0.01f);
}

TEST(Shape, FindsARotatedBarWithItsDirection) {
  // A grey-orange bar at 30 degrees on a noisy blue-green seabed, 480 x 270 like the TrashCan frames.
  cv::Mat img(270, 480, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(img, cv::RNG::NORMAL, cv::Scalar(110, 95, 40), cv::Scalar(12, 12, 8));
  cv::GaussianBlur(img, img, cv::Size(5, 5), 0);
  const cv::RotatedRect bar(cv::Point2f(240, 135), cv::Size2f(260, 34), 30.f);
  cv::Point2f corners[4];
  bar.points(corners);
  std::vector<cv::Point> poly(corners, corners + 4);
  cv::fillConvexPoly(img, poly, cv::Scalar(40, 120, 220), cv::LINE_AA);
  cv::Mat truth = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::fillConvexPoly(truth, poly, cv::Scalar(255));

  const RoiShapeResult r = roiShape(img, RoiShapeParams{});
  const RoiShapeResult again = roiShape(img, RoiShapeParams{});
  ASSERT_EQ(r.detections.size(), 1u);
  EXPECT_EQ(cv::countNonZero(r.labels != again.labels), 0);  // deterministic end to end
  const Detection& d = r.detections[0];
  EXPECT_TRUE(d.valid);
  EXPECT_GT(boxIoU(d.box, cv::boundingRect(truth)), 0.85);
  EXPECT_GT(cv::countNonZero(d.mask & truth), 0.85 * cv::countNonZero(truth));  // working size is 2/3
  EXPECT_LT(d.peak_ratio, 0.03);
  EXPECT_NEAR(d.score, 1.0 - d.peak_ratio, 1e-12);
  ASSERT_FALSE(d.dominant_directions.empty());
  EXPECT_NEAR(d.dominant_directions[0] * 180.0 / kPi, 30.0, 2.0);  // the long sides first
  EXPECT_FALSE(d.contour.empty());
}

TEST(Shape, ExclusionMaskDropsTheRegionAndBorderRuleIsOptIn) {
  cv::Mat img(200, 300, CV_8UC3, cv::Scalar(110, 95, 40));
  cv::rectangle(img, cv::Rect(0, 80, 150, 30), cv::Scalar(40, 120, 220), cv::FILLED);  // touches the left border
  cv::line(img, {200, 20}, {280, 180}, cv::Scalar(40, 120, 220), 14);                  // a second, diagonal bar
  RoiShapeParams p;
  p.select = Selection::All;
  p.reject_overlay = false;  // the left bar is an axis-aligned filled box: an overlay by that rule
  ASSERT_EQ(roiShape(img, p).detections.size(), 2u);
  p.reject_border = true;
  const auto kept = roiShape(img, p);
  ASSERT_EQ(kept.detections.size(), 1u);
  EXPECT_GT(kept.detections[0].box.x, 150);
  cv::Mat excl = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::rectangle(excl, cv::Rect(180, 0, 120, 200), cv::Scalar(255), cv::FILLED);
  EXPECT_TRUE(roiShape(img, p, excl).detections.empty());
}
