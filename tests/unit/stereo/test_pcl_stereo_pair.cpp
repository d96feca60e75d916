// PCL's rectified stereo pair (../shared/data/pcl/stereo_left.pcd, stereo_right.pcd: a road seen from a car,
// stored as 640x480 RGBA clouds, no calibration). There is no ground truth, but the road is a plane: on a
// rectified pair a plane's disparity is an affine function of the pixel, and for a road ahead it grows row by
// row towards the bottom of the image (v-disparity, what PCL's ground segmentation relies on).
#include "objrec/stereo/stereo.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cstring>
#include <filesystem>

namespace objrec::stereo {
namespace {

const std::string kPcl = std::string(OBJREC_SHARED_DATA) + "/pcl";

// An RGBA-only PCD as an 8-bit BGR image.
cv::Mat loadRgbaPcd(const std::string& path) {
  pcl::PCLPointCloud2 c;
  if (pcl::io::loadPCDFile(path, c) != 0) return {};
  const auto f = std::find_if(c.fields.begin(), c.fields.end(), [](const pcl::PCLPointField& x) { return x.name == "rgba" || x.name == "rgb"; });
  if (f == c.fields.end()) return {};
  cv::Mat3b m(int(c.height), int(c.width));
  for (std::size_t i = 0; i < std::size_t(c.width) * c.height; ++i) {
    std::uint32_t v;
    std::memcpy(&v, &c.data[i * c.point_step + f->offset], 4);
    m(int(i / c.width), int(i % c.width)) = cv::Vec3b(std::uint8_t(v), std::uint8_t(v >> 8), std::uint8_t(v >> 16));
  }
  return m;
}

struct Pair {
  cv::Mat left, right;
};

const Pair& pair() {
  static const Pair p{loadRgbaPcd(kPcl + "/stereo_left.pcd"), loadRgbaPcd(kPcl + "/stereo_right.pcd")};
  return p;
}

#define REQUIRE_PAIR() \
  if (pair().left.empty() || pair().right.empty()) GTEST_SKIP() << "no " << kPcl << "/stereo_left.pcd (recorded data is optional)"

// Robust fit d = a + b u + c v over the finite disparities of `region` (least squares, then twice again on the
// pixels within 2 px of the previous fit). Returns the share of matched pixels within 1 px of the final plane.
double planeFit(const cv::Mat1f& d, cv::Rect region, cv::Vec3d& abc, std::size_t& n) {
  std::vector<cv::Vec3d> px;  // u, v, d
  for (int v = region.y; v < region.y + region.height; ++v)
    for (int u = region.x; u < region.x + region.width; ++u)
      if (std::isfinite(d(v, u))) px.emplace_back(u, v, d(v, u));
  n = px.size();
  if (n < 3) return 0;
  auto residual = [&](const cv::Vec3d& p) { return std::abs(p[2] - (abc[0] + abc[1] * p[0] + abc[2] * p[1])); };
  for (int round = 0; round < 3; ++round) {
    cv::Mat A(0, 3, CV_64F), y(0, 1, CV_64F);
    for (const auto& p : px)
      if (round == 0 || residual(p) < 2.0) {
        A.push_back(cv::Mat(cv::Matx13d(1.0, p[0], p[1])));
        y.push_back(p[2]);
      }
    if (A.rows < 3) return 0;
    cv::Mat x;
    cv::solve(A, y, x, cv::DECOMP_SVD);
    abc = cv::Vec3d(x.at<double>(0), x.at<double>(1), x.at<double>(2));
  }
  std::size_t close = 0;
  for (const auto& p : px) close += residual(p) < 1.0;
  return double(close) / double(n);
}

// The road between the horizon and the bonnet. Asphalt is weakly textured: only a share of it matches.
const cv::Rect kRoad(160, 240, 440, 85);

TEST(PclStereoPair, TheRoadIsAPlaneInDisparity) {
  REQUIRE_PAIR();
  ASSERT_EQ(pair().left.size(), cv::Size(640, 480));
  std::vector<double> slopes;
  for (MatcherKind kind : {MatcherKind::BlockMatching, MatcherKind::SemiGlobal}) {
    SCOPED_TRACE(toString(kind));
    MatcherParams m;
    m.algorithm = kind;
    PostFilterParams post;
    post.lr_check = true;
    DisparityMatcher matcher(m, post);
    const Disparity d = matcher.compute(pair().left, pair().right);
    cv::Vec3d abc;
    std::size_t n = 0;
    const double on_plane = planeFit(d.value, kRoad, abc, n);
    EXPECT_GT(n, 1000u) << "road pixels matched";
    // Block matching leaves asphalt it cannot match empty; SGBM with Table I's small penalties fills it with
    // noise, so only BM's matches are held to the plane (measured: 44 % of BM's, 17 % of SGBM's within 1 px).
    if (kind == MatcherKind::BlockMatching) {
      EXPECT_GT(on_plane, 0.35) << "share of the road's disparities within 1 px of one plane";
    }
    EXPECT_GT(abc[2], 0.1) << "disparity grows towards the bottom rows";
    EXPECT_LT(std::abs(abc[1]), 0.1 * abc[2]) << "and barely along a row";
    slopes.push_back(abc[2]);
  }
  // Two different matchers find the same road.
  EXPECT_NEAR(slopes[0], slopes[1], 0.1 * slopes[0]);
}

TEST(PclStereoPair, OursEqualsOpenCvsBlockMatcherAndTheSwappedPairFails) {
  REQUIRE_PAIR();
  MatcherParams m;
  m.disparity_range = 64;
  DisparityMatcher matcher(m);
  const Disparity d = matcher.compute(pair().left, pair().right);
  cv::Mat gl, gr, d16;
  cv::cvtColor(pair().left, gl, cv::COLOR_BGR2GRAY);
  cv::cvtColor(pair().right, gr, cv::COLOR_BGR2GRAY);
  auto bm = cv::StereoBM::create(64, 15);
  bm->setPreFilterSize(9);
  bm->setPreFilterCap(31);
  bm->setUniquenessRatio(15);
  bm->setTextureThreshold(9);
  bm->setSpeckleWindowSize(90);
  bm->setSpeckleRange(4);
  bm->compute(gl, gr, d16);
  std::size_t differ = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const short s = d16.at<short>(v, u);
      const float o = d.value(v, u);
      differ += s < 0 ? std::isfinite(o) : std::abs(o - s / 16.f) > 1e-6f;
    }
  EXPECT_EQ(differ, 0u);
  // Left and right swapped: the road is no longer a plane of positive disparities.
  const Disparity bad = matcher.compute(pair().right, pair().left);
  cv::Vec3d abc;
  std::size_t n = 0;
  const double on_plane = planeFit(bad.value, kRoad, abc, n);
  EXPECT_TRUE(n < 1000u || on_plane < 0.5 || abc[2] < 0.1) << n << " " << on_plane << " " << abc;
}

}  // namespace
}  // namespace objrec::stereo
