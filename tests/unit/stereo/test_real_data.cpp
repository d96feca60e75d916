// The stereo and depth pipelines on real recorded data from ../shared/data (skipped with a message where it is
// absent): the Middlebury 2014 pairs against their ground-truth disparity and depth, next to OpenCV's own
// StereoBM / StereoSGBM with the same parameters, and PCL's Kinect frames (depth + RGB TIFF against the organized
// cloud PCL's grabber made from the same frame).
#include "support/middlebury.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/depth_image.hpp"
#include "objrec/stereo/pipeline.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <map>

namespace objrec::stereo {
namespace {

namespace fs = std::filesystem;
const std::string kData = OBJREC_SHARED_DATA;

const std::vector<testing::MiddleburyScene>& scenes() {
  static const std::vector<testing::MiddleburyScene> all = [] {
    std::vector<testing::MiddleburyScene> s;
    for (const auto& name : testing::middleburyScenes(kData)) s.push_back(testing::loadMiddlebury(kData + "/middlebury2014/" + name));
    return s;
  }();
  return all;
}

#define REQUIRE_MIDDLEBURY()                                                                                  \
  if (scenes().empty()) GTEST_SKIP() << "no " << kData << "/middlebury2014 (recorded data is optional)"

StereoFrame run(const testing::MiddleburyScene& s, const StereoParams& p) {
  StereoPipeline pipe(s.calib, p);
  return pipe.process({s.left, Encoding::Bgr8}, {s.right, Encoding::Bgr8});
}

StereoParams tableI(const testing::MiddleburyScene& s, MatcherKind kind) {
  StereoParams p;
  p.matcher = testing::middleburyMatcher(s, kind);
  return p;
}

// The most accurate configuration measured by objrec-bench-stereo (docs/stereo.md): semi-global matching with
// full 8-path dynamic programming, a 3x3 window and the usual 8 w^2 / 32 w^2 penalties.
StereoParams best(const testing::MiddleburyScene& s) {
  StereoParams p = tableI(s, MatcherKind::SemiGlobal);
  p.matcher.sgbm_mode = SgbmMode::HH;
  p.matcher.correlation_window_size = 3;
  p.matcher.P1 = 8 * 9;
  p.matcher.P2 = 32 * 9;
  return p;
}

TEST(Middlebury2014, OurMatchersAreAtLeastAsGoodAsOpenCvsWithTheSameParameters) {
  REQUIRE_MIDDLEBURY();
  for (const auto& s : scenes())
    for (MatcherKind kind : {MatcherKind::BlockMatching, MatcherKind::SemiGlobal}) {
      SCOPED_TRACE(s.name + " " + toString(kind));
      const StereoParams p = tableI(s, kind);
      const cv::Mat1f theirs = testing::openCvDisparity(s, p.matcher);
      const StereoFrame f = run(s, p);
      const testing::DisparityScore ours = testing::scoreDisparity(s, f.disparity.value), ref = testing::scoreDisparity(s, theirs);
      EXPECT_LE(ours.bad1, ref.bad1 + 1e-12);
      EXPECT_LE(ours.bad2, ref.bad2 + 1e-12);
      EXPECT_LE(ours.missing, ref.missing + 1e-12);
      // Depth through our calibration, Q and reprojection against the GT depth, next to OpenCV's disparity
      // turned into depth by calib.txt's formula.
      const testing::DisparityScore z = testing::scoreCloudDepth(s, f.cloud);
      // 1 um: the cloud stores metres as float32.
      EXPECT_LE(z.depth_median_mm, ref.depth_median_mm + 1e-3) << z.depth_median_mm << " vs " << ref.depth_median_mm;
      // Absolute sanity of the figures themselves (docs/stereo.md has them): Table I matching on these scenes is
      // right to 1 px on most matched pixels and to well under 1 % in depth.
      EXPECT_LT(ours.bad1_matched, kind == MatcherKind::BlockMatching ? 0.12 : 0.18);
      EXPECT_LT(z.depth_median_rel, 0.005);
    }
}

TEST(Middlebury2014, ReprojectionLosesNothing) {
  REQUIRE_MIDDLEBURY();
  // Every point's Z is calib.txt's Z = f * baseline / (d + doffs) of OpenCV's own disparity at that pixel, and X, Y
  // follow the README's X = (x - cx0) Z / f, Y = (y - cy) Z / f.
  for (const auto& s : scenes()) {
    SCOPED_TRACE(s.name);
    const StereoParams p = tableI(s, MatcherKind::BlockMatching);
    const cv::Mat1f d = testing::openCvDisparity(s, p.matcher);
    const StereoFrame f = run(s, p);
    const double fpx = s.calib.left.K[0], cx0 = s.calib.left.K[2], cy = s.calib.left.K[5];
    const double B = -s.calib.right.P[3] / s.calib.right.P[0];
    std::size_t checked = 0;
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        const Eigen::Vector3f& q = f.cloud.points[std::size_t(y) * f.cloud.width + std::size_t(x)];
        if (!std::isfinite(d(y, x))) {
          ASSERT_FALSE(q.allFinite()) << x << "," << y;
          continue;
        }
        const double Z = fpx * B / (d(y, x) + s.calib.doffs);
        ASSERT_TRUE(q.allFinite()) << x << "," << y;
        ASSERT_NEAR(q.z(), Z, 1e-5 * Z);
        ASSERT_NEAR(q.x(), (x - cx0) * Z / fpx, 1e-5 * Z);
        ASSERT_NEAR(q.y(), (y - cy) * Z / fpx, 1e-5 * Z);
        ++checked;
      }
    EXPECT_GT(checked, d.total() / 2);
    EXPECT_TRUE(f.cloud.hasRgb());
  }
}

TEST(Middlebury2014, BestMatcherBeatsPlainSgbm) {
  REQUIRE_MIDDLEBURY();
  double ours_sum = 0, plain_sum = 0;
  for (const auto& s : scenes()) {
    SCOPED_TRACE(s.name);
    const testing::DisparityScore plain = testing::scoreDisparity(s, testing::openCvDisparity(s, tableI(s, MatcherKind::SemiGlobal).matcher));
    const StereoFrame f = run(s, best(s));
    const testing::DisparityScore ours = testing::scoreDisparity(s, f.disparity.value);
    EXPECT_LT(ours.bad1, plain.bad1) << ours.bad1 << " vs " << plain.bad1;
    EXPECT_LT(testing::scoreCloudDepth(s, f.cloud).depth_median_rel, 0.005);
    ours_sum += ours.bad1;
    plain_sum += plain.bad1;
  }
  // Over the four scenes, clearly better: at least 10 % fewer bad pixels.
  EXPECT_LT(ours_sum, 0.9 * plain_sum) << ours_sum / double(scenes().size()) << " vs " << plain_sum / double(scenes().size());
}

TEST(Middlebury2014, TheRightImageOfAnotherSceneIsAMismatch) {
  REQUIRE_MIDDLEBURY();
  // A pair that does not belong together matches far worse: the figures above measure something.
  ASSERT_GE(scenes().size(), 2u);
  const auto& a = scenes()[0];
  const auto& b = scenes()[1];
  cv::Mat right;
  cv::resize(b.right, right, a.right.size());
  StereoPipeline pipe(a.calib, tableI(a, MatcherKind::SemiGlobal));
  const StereoFrame f = pipe.process({a.left, Encoding::Bgr8}, {right, Encoding::Bgr8});
  EXPECT_GT(testing::scoreDisparity(a, f.disparity.value).bad1, 0.7);
}

// ---- PCL's Kinect frames ----

const std::string kFrames = kData + "/pcl/grabber_sequences";

// The intrinsics PCL's OpenNI grabber used for these frames (Kinect's 525 px focal length, principal point at the
// image centre); they are the input, the test checks what the depth code does with them.
CameraInfo kinect() {
  CameraInfo c;
  c.width = 640;
  c.height = 480;
  c.frame_id = "kinect_rgb_optical";
  c.K = {525, 0, 320, 0, 525, 240, 0, 0, 1};
  c.P = {525, 0, 320, 0, 0, 525, 240, 0, 0, 0, 1, 0};
  return c;
}

std::vector<std::string> frameStems() {
  std::vector<std::string> out;
  if (!fs::is_directory(kFrames + "/tiff")) return out;
  for (const auto& e : fs::directory_iterator(kFrames + "/tiff")) {
    const std::string n = e.path().filename().string();
    const auto k = n.find("_depth.tiff");
    if (k != std::string::npos) out.push_back(n.substr(0, k));
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(KinectDepth, DepthAndRgbImagesGiveTheCloudPclsGrabberMade) {
  const auto stems = frameStems();
  if (stems.empty()) GTEST_SKIP() << "no " << kFrames << " (recorded data is optional)";
  for (const auto& stem : stems) {
    SCOPED_TRACE(stem);
    const Image depth = readImage(kFrames + "/tiff/" + stem + "_depth.tiff", true);
    ASSERT_EQ(depth.encoding, Encoding::Depth16U);
    const Image rgb = readImage(kFrames + "/tiff/" + stem + "_rgb.tiff");
    const PointCloud ours = depthToCloud(depth, kinect(), rgb, {});
    const PointCloud pcl = loadCloud(kFrames + "/pcd/" + stem + ".pcd");
    ASSERT_EQ(ours.width, pcl.width);
    ASSERT_EQ(ours.height, pcl.height);
    ASSERT_TRUE(ours.hasRgb());
    ASSERT_TRUE(pcl.hasRgb());
    std::size_t both = 0, colour_same = 0;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      // Same validity pixel for pixel, the same point to a micrometre.
      ASSERT_EQ(ours.points[i].allFinite(), pcl.points[i].allFinite()) << i;
      if (!ours.points[i].allFinite()) continue;
      ++both;
      ASSERT_LT((ours.points[i] - pcl.points[i]).norm(), 2e-6f) << i << ": " << ours.points[i].transpose() << " vs " << pcl.points[i].transpose();
      colour_same += ours.rgb[i] == pcl.rgb[i];
    }
    EXPECT_GT(both, ours.size() / 2);
    EXPECT_GT(double(colour_same) / double(both), 0.99);
  }
}

TEST(KinectDepth, AnotherFocalLengthGivesAnotherCloud) {
  const auto stems = frameStems();
  if (stems.empty()) GTEST_SKIP() << "no " << kFrames << " (recorded data is optional)";
  // The comparison above can fail: with a 5 % longer focal length the points move by centimetres.
  CameraInfo c = kinect();
  c.K[0] = c.K[4] = c.P[0] = c.P[5] = 551.25;
  const PointCloud ours = depthToCloud(readImage(kFrames + "/tiff/" + stems[0] + "_depth.tiff", true), c, {}, {});
  const PointCloud pcl = loadCloud(kFrames + "/pcd/" + stems[0] + ".pcd");
  std::size_t far = 0, n = 0;
  for (std::size_t i = 0; i < ours.size(); ++i)
    if (ours.points[i].allFinite()) {
      ++n;
      far += (ours.points[i] - pcl.points[i]).norm() > 0.005f;
    }
  EXPECT_GT(double(far) / double(n), 0.5);
}

TEST(KinectDepth, FilesWithTheWrongCameraInfoAreAClearError) {
  const auto stems = frameStems();
  if (stems.empty()) GTEST_SKIP() << "no " << kFrames << " (recorded data is optional)";
  CameraInfo c = kinect();
  c.width = 320;
  c.height = 240;
  try {
    depthToCloud(readImage(kFrames + "/tiff/" + stems[0] + "_depth.tiff", true), c, {}, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("depth image is 640x480 but its camera_info is for 320x240"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace objrec::stereo
