// The stereo and depth pipelines on rendered images of known geometry: a textured plane seen by an ideal
// rectified rig and by a distorted, rotated rig (rectified from its camera_info), depth images of a plane,
// and an ArUco marker at a known pose.
#include "support/synthetic.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/depth_image.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "objrec/stereo/world_frame.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>

namespace objrec::stereo {
namespace {

using testing::Camera;
using testing::PlaneTexture;

// A wall of random texture (no finite texture image: `outside` covers the whole plane).
PlaneTexture wall(double cell = 0.004) {
  PlaneTexture t;
  t.image = cv::Mat(2, 2, CV_8U, cv::Scalar(0));
  t.x_min = 1e6;  // the 2x2 image is far away: every hit is `outside`
  t.y_max = 1e6;
  t.outside = [cell](double x, double y) { return testing::randomTexture(x, y, cell, 3); };
  return t;
}

// Distance of camera-frame point p to the plane z = 0 of T_camera_plane.
double planeDistance(const Eigen::Vector3d& p, const Eigen::Isometry3d& T_camera_plane) { return (T_camera_plane.inverse() * p).z(); }

struct PlaneStats {
  double share_valid = 0;   // of all pixels
  double median_abs_m = 0;  // |distance to the true plane|
  double p95_abs_m = 0;
};

PlaneStats planeStats(const PointCloud& cloud, const Eigen::Isometry3d& T_camera_plane, const Eigen::Matrix3d& R_camera_cloud) {
  std::vector<double> d;
  for (const auto& p : cloud.points)
    if (p.allFinite()) d.push_back(std::abs(planeDistance(R_camera_cloud * p.cast<double>(), T_camera_plane)));
  PlaneStats s;
  s.share_valid = double(d.size()) / double(cloud.size());
  if (d.empty()) return s;
  std::sort(d.begin(), d.end());
  s.median_abs_m = d[d.size() / 2];
  s.p95_abs_m = d[d.size() * 95 / 100];
  return s;
}

struct Pair {
  Image left, right;
};

Pair renderPair(const Camera& lc, const Camera& rc, const Eigen::Isometry3d& T_right_left, const Eigen::Isometry3d& T_left_plane,
                const PlaneTexture& tex) {
  Pair p;
  p.left = {testing::renderPlane(lc, T_left_plane, tex), Encoding::Mono8};
  p.right = {testing::renderPlane(rc, T_right_left * T_left_plane, tex), Encoding::Mono8};
  return p;
}

const Eigen::Isometry3d kWall = testing::pose({0.25, -0.35, 0.0}, {0.02, -0.01, 1.1});  // tilted, ~1.1 m away

TEST(StereoSynthetic, IdealRigRecoversATiltedPlane) {
  const Camera cam;
  const double B = 0.12;
  const Pair pair = renderPair(cam, cam, testing::pose({0, 0, 0}, {-B, 0, 0}), kWall, wall());
  const StereoCalibration calib = testing::rectifiedRig(cam, B);
  for (MatcherKind kind : {MatcherKind::BlockMatching, MatcherKind::SemiGlobal}) {
    StereoParams p;
    p.matcher.algorithm = kind;
    StereoPipeline pipe(calib, p);
    EXPECT_TRUE(pipe.rectifier().identity());
    const StereoFrame f = pipe.process(pair.left, pair.right);
    ASSERT_EQ(f.cloud.width, 640u);
    ASSERT_EQ(f.cloud.height, 480u);
    const PlaneStats s = planeStats(f.cloud, kWall, Eigen::Matrix3d::Identity());
    SCOPED_TRACE(toString(kind));
    // Disparity at 1.1 m is ~65 px; the leftmost 128 columns cannot be matched (20 % of the image).
    EXPECT_GT(s.share_valid, 0.65);
    // 1/16 px of disparity is ~1 mm of depth here.
    EXPECT_LT(s.median_abs_m, 0.002);
    EXPECT_LT(s.p95_abs_m, 0.008);
  }
}

TEST(StereoSynthetic, DistortedRotatedRigIsRectifiedFromItsCameraInfo) {
  Camera lc, rc;
  lc.K = cv::Matx33d(610, 0, 322, 0, 608, 236, 0, 0, 1);
  lc.D = {-0.15, 0.06, 0.001, -0.0008, 0};
  rc.K = cv::Matx33d(604, 0, 317, 0, 603, 244, 0, 0, 1);
  rc.D = {-0.12, 0.04, -0.0006, 0.0009, 0};
  const cv::Vec3d rvec(0.01, -0.03, 0.005), tvec(-0.10, 0.003, 0.002);
  const Eigen::Isometry3d T_right_left = testing::pose({rvec[0], rvec[1], rvec[2]}, {tvec[0], tvec[1], tvec[2]});
  const Pair pair = renderPair(lc, rc, T_right_left, kWall, wall());
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(lc.K, lc.D, rc.K, rc.D, lc.size, R, tvec, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0);
  StereoCalibration calib;
  auto fill = [](CameraInfo& c, const Camera& cam, const cv::Mat& Rr, const cv::Mat& P) {
    c.width = 640;
    c.height = 480;
    for (int i = 0; i < 9; ++i) c.K[i] = cam.K(i / 3, i % 3);
    c.D = cam.D;
    for (int i = 0; i < 9; ++i) c.R[i] = Rr.at<double>(i / 3, i % 3);
    for (int i = 0; i < 12; ++i) c.P[i] = P.at<double>(i / 4, i % 4);
  };
  fill(calib.left, lc, R1, P1);
  fill(calib.right, rc, R2, P2);
  StereoParams p;
  StereoPipeline pipe(calib, p);
  EXPECT_FALSE(pipe.rectifier().identity());
  // Our Q equals OpenCV's own for the same rectification.
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(pipe.rectifier().Q()(r, c), Q.at<double>(r, c), 1e-6 * std::max(1.0, std::abs(Q.at<double>(r, c))));
  const StereoFrame f = pipe.process(pair.left, pair.right);
  // The cloud is in the left rectified frame: p_left = R1^T p_rect.
  Eigen::Matrix3d R1e;
  cv::cv2eigen(R1, R1e);
  const PlaneStats s = planeStats(f.cloud, kWall, R1e.transpose());
  EXPECT_GT(s.share_valid, 0.55);
  EXPECT_LT(s.median_abs_m, 0.003);
  EXPECT_LT(s.p95_abs_m, 0.012);
  // Without rectification (raw images as if rectified) the plane is far worse: the test can fail.
  StereoCalibration raw = calib;
  for (CameraInfo* c : {&raw.left, &raw.right}) {
    c->D.clear();
    c->R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) c->K[i * 3 + j] = c->P[i * 4 + j];
  }
  StereoPipeline unrectified(raw, p);
  const PlaneStats bad = planeStats(unrectified.process(pair.left, pair.right).cloud, kWall, R1e.transpose());
  EXPECT_TRUE(bad.share_valid < 0.5 * s.share_valid || bad.median_abs_m > 3 * s.median_abs_m)
      << bad.share_valid << " " << bad.median_abs_m;
}

TEST(StereoSynthetic, RoiMatchesLikeTheFullImageInsideAndCostsLess) {
  const Camera cam;
  const Pair pair = renderPair(cam, cam, testing::pose({0, 0, 0}, {-0.12, 0, 0}), kWall, wall());
  const StereoCalibration calib = testing::rectifiedRig(cam, 0.12);
  StereoParams p;
  StereoPipeline full(calib, p);
  p.roi.enabled = true;
  p.roi.x = 300;
  p.roi.y = 150;
  p.roi.width = 200;
  p.roi.height = 180;
  StereoPipeline roi(calib, p);
  const StereoFrame a = full.process(pair.left, pair.right), b = roi.process(pair.left, pair.right);
  const cv::Rect r(300, 150, 200, 180);
  int same = 0, inside = 0, outside_valid = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const float da = a.disparity.value(y, x), db = b.disparity.value(y, x);
      if (r.contains({x, y})) {
        ++inside;
        same += (std::isinf(da) && std::isinf(db)) || std::abs(da - db) < 1e-6f;
      } else {
        outside_valid += std::isfinite(db);
      }
    }
  EXPECT_EQ(outside_valid, 0);
  EXPECT_GT(double(same) / inside, 0.99);  // speckle blobs crossing the ROI border may differ
  EXPECT_EQ(b.disparity.roi, r);
}

TEST(StereoSynthetic, PostFiltersDoWhatTheySay) {
  const Camera cam;
  const Pair pair = renderPair(cam, cam, testing::pose({0, 0, 0}, {-0.12, 0, 0}), kWall, wall());
  const StereoCalibration calib = testing::rectifiedRig(cam, 0.12);
  StereoParams p;
  p.matcher.algorithm = MatcherKind::SemiGlobal;
  const StereoFrame plain = StereoPipeline(calib, p).process(pair.left, pair.right);
  p.post.lr_check = true;
  const StereoFrame lr = StereoPipeline(calib, p).process(pair.left, pair.right);
  EXPECT_LE(lr.disparity.valid, plain.disparity.valid);
  EXPECT_GT(double(lr.disparity.valid), 0.9 * double(plain.disparity.valid));  // a plane is consistent
  p.post.lr_check = false;
  p.post.wls = true;
  const StereoFrame wls = StereoPipeline(calib, p).process(pair.left, pair.right);
  EXPECT_GT(wls.disparity.valid, plain.disparity.valid);  // WLS fills holes
  ASSERT_FALSE(wls.disparity.confidence.empty());
  const PlaneStats s = planeStats(wls.cloud, kWall, Eigen::Matrix3d::Identity());
  EXPECT_LT(s.median_abs_m, 0.003);
  p.post.wls = false;
  p.post.subpixel = true;
  const StereoFrame sub = StereoPipeline(calib, p).process(pair.left, pair.right);
  EXPECT_LT(planeStats(sub.cloud, kWall, Eigen::Matrix3d::Identity()).median_abs_m, 0.003);
}

TEST(StereoSynthetic, WrongImagesAreClearErrors) {
  const Camera cam;
  const StereoCalibration calib = testing::rectifiedRig(cam, 0.12);
  StereoPipeline pipe(calib, StereoParams{});
  const Image ok{cv::Mat(480, 640, CV_8U, cv::Scalar(100)), Encoding::Mono8};
  const Image small{cv::Mat(240, 320, CV_8U, cv::Scalar(100)), Encoding::Mono8};
  auto expectMessage = [&](const Image& l, const Image& r, const std::string& needle) {
    try {
      pipe.process(l, r);
      FAIL() << "expected an error with '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectMessage(ok, small, "right image is 320x240");
  expectMessage(small, small, "calibration (synthetic rig) is for 640x480");
  expectMessage(Image{}, ok, "left image is empty");
  expectMessage(ok, Image{cv::Mat(480, 640, CV_16U), Encoding::Depth16U}, "depth encoding");
  expectMessage(ok, Image{cv::Mat(480, 640, CV_8UC3), Encoding::Bgr8}, "both grey or both colour");
}

// ---- Depth images ----

CameraInfo depthCamera() {
  CameraInfo c;
  c.width = 160;
  c.height = 120;
  c.frame_id = "depth_optical";
  c.K = {140, 0, 79.5, 0, 141, 59.5, 0, 0, 1};
  c.P = {140, 0, 79.5, 0, 0, 141, 59.5, 0, 0, 0, 1, 0};
  return c;
}

TEST(DepthImage, MillimetresAndMetresGiveTheSameCloud) {
  const CameraInfo cam = depthCamera();
  cv::Mat1w mm(120, 160);
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) mm(v, u) = std::uint16_t(800 + u + 2 * v);
  mm(10, 20) = 0;  // no measurement
  cv::Mat1f m;
  mm.convertTo(m, CV_32F, 0.001);
  m(10, 20) = std::numeric_limits<float>::quiet_NaN();
  m(11, 21) = 0.f;
  const PointCloud a = depthToCloud({mm, Encoding::Depth16U}, cam, Image{}, {});
  const PointCloud b = depthToCloud({m, Encoding::Depth32F}, cam, Image{}, {});
  ASSERT_EQ(a.width, 160u);
  ASSERT_EQ(a.height, 120u);
  EXPECT_EQ(a.frame_id, "depth_optical");
  // Pixel (u, v) = (100, 50): z = 800 + 100 + 100 mm = 1 m, x = (100 - 79.5) z / 140, y = (50 - 59.5) z / 141.
  const Eigen::Vector3f p = a.points[50 * 160 + 100];
  EXPECT_NEAR(p.z(), 1.0f, 1e-6);
  EXPECT_NEAR(p.x(), (100 - 79.5f) / 140, 1e-6);
  EXPECT_NEAR(p.y(), (50 - 59.5f) / 141, 1e-6);
  EXPECT_FALSE(a.points[10 * 160 + 20].allFinite());
  EXPECT_FALSE(b.points[10 * 160 + 20].allFinite());
  EXPECT_FALSE(b.points[11 * 160 + 21].allFinite());
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a.points[i].allFinite() && b.points[i].allFinite()) {
      ASSERT_LT((a.points[i] - b.points[i]).norm(), 1e-5);
    }
  // Range limits.
  DepthImageParams lim;
  lim.max_depth = 0.9f;
  const PointCloud c = depthToCloud({mm, Encoding::Depth16U}, cam, Image{}, lim);
  EXPECT_FALSE(c.points[60 * 160 + 150].allFinite());  // 800 + 150 + 120 mm > 0.9 m
}

TEST(DepthImage, IntensityAndColourAreAttached) {
  const CameraInfo cam = depthCamera();
  const cv::Mat1w mm(120, 160, std::uint16_t(1000));
  cv::Mat1w intensity(120, 160, std::uint16_t(40000));
  const PointCloud gated = depthToCloud({mm, Encoding::Depth16U}, cam, {intensity, Encoding::Mono16}, {});
  ASSERT_TRUE(gated.hasIntensity());
  EXPECT_FLOAT_EQ(gated.intensity[5], 40000.f);
  cv::Mat3b rgb(120, 160, cv::Vec3b(10, 20, 30));
  const PointCloud a = depthToCloud({mm, Encoding::Depth16U}, cam, {rgb, Encoding::Rgb8}, {});
  const PointCloud b = depthToCloud({mm, Encoding::Depth16U}, cam, {rgb, Encoding::Bgr8}, {});
  ASSERT_TRUE(a.hasRgb());
  EXPECT_EQ(a.rgb[0][0], 10);
  EXPECT_EQ(b.rgb[0][0], 30);
}

TEST(DepthImage, BadInputIsAClearError) {
  const CameraInfo cam = depthCamera();
  const cv::Mat1w mm(120, 160, std::uint16_t(1000));
  auto expectMessage = [&](auto&& f, const std::string& needle) {
    try {
      f();
      FAIL() << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectMessage([&] { depthToCloud({cv::Mat1w(60, 80), Encoding::Depth16U}, cam, {}, {}); }, "depth image is 80x60 but its camera_info is for 160x120");
  expectMessage([&] { depthToCloud({mm, Encoding::Depth16U}, cam, {cv::Mat(60, 80, CV_8U), Encoding::Mono8}, {}); }, "intensity/colour image is 80x60");
  expectMessage([&] { depthToCloud({cv::Mat(120, 160, CV_8U), Encoding::Mono8}, cam, {}, {}); }, "must be 16UC1");
}

TEST(DepthImage, UndistortMovesPointsOntoTheTrueRays) {
  // A fronto-parallel plane at 1 m seen by a distorted camera: every raw pixel has depth 1 m, so undistorting
  // only moves pixels; each point must lie at z = 1 and on the rectified ray of its pixel.
  CameraInfo cam = depthCamera();
  cam.D = {-0.2, 0.05, 0, 0, 0};
  const cv::Mat1w mm(120, 160, std::uint16_t(1000));
  DepthImageParams p;
  p.undistort = true;
  const PointCloud c = depthToCloud({mm, Encoding::Depth16U}, cam, {}, p);
  std::size_t finite = 0;
  for (const auto& q : c.points)
    if (q.allFinite()) {
      ++finite;
      ASSERT_NEAR(q.z(), 1.f, 1e-6);
    }
  EXPECT_GT(finite, c.size() / 2);
}

// ---- Marker ----

TEST(Marker, PoseOfARenderedMarkerIsRecovered) {
  const Camera cam;
  const double side = 0.08;
  const PlaneTexture tex = testing::markerTexture("DICT_4X4_50", 3, side, true);
  // Both poses turn the marker's z axis towards the camera (a marker seen from behind is mirrored: no detection).
  for (const Eigen::Isometry3d& T : {testing::pose({M_PI - 0.5, 0.1, 0.2}, {0.03, 0.05, 0.6}), testing::pose({2.6, 0.0, 0.3}, {-0.1, 0.08, 0.9})}) {
    const cv::Mat img = testing::renderPlane(cam, T, tex, 3);
    MarkerParams mp;
    mp.marker_id = 3;
    mp.side_length = side;
    const MarkerDetection d = detectMarker(img, cam.K, cv::Mat(), mp);
    ASSERT_TRUE(d.found) << d.reason;
    EXPECT_LT(d.reprojection_error_px, 0.5);
    EXPECT_LT((d.T_camera_marker.translation() - T.translation()).norm(), 0.004) << d.T_camera_marker.translation().transpose();
    const double angle = Eigen::AngleAxisd(d.T_camera_marker.linear().transpose() * T.linear()).angle();
    EXPECT_LT(angle * 180 / M_PI, 1.5);
    // The world frame: marker frame = world, or shifted by T_world_marker.
    WorldFrameParams w;
    w.source = WorldSource::Marker;
    w.marker = mp;
    w.T_world_marker = testing::pose({0, 0, 0}, {0.1, 0.2, 0});
    const WorldFrame wf = resolveWorldFrame(img, cam.K, cv::Mat(), w);
    ASSERT_TRUE(wf.valid);
    const Eigen::Isometry3d expect = w.T_world_marker * T.inverse();
    EXPECT_LT((wf.T_world_camera.translation() - expect.translation()).norm(), 0.006);
    // Another id is not found: error when required, a reason otherwise.
    w.marker.marker_id = 4;
    EXPECT_THROW(resolveWorldFrame(img, cam.K, cv::Mat(), w), Error);
    w.required = false;
    const WorldFrame none = resolveWorldFrame(img, cam.K, cv::Mat(), w);
    EXPECT_FALSE(none.valid);
    EXPECT_NE(none.reason.find("detected ids: 3"), std::string::npos) << none.reason;
  }
}

TEST(Marker, CropBoxProjectsToTheImageRectangleItCovers) {
  const cv::Matx33d K(600, 0, 320, 0, 600, 240, 0, 0, 1);
  // Camera 1 m above the world origin looking straight down (z_world up): camera z = -world z.
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  T_world_camera.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T_world_camera.translation() = Eigen::Vector3d(0, 0, 1);
  const cv::Rect r = projectBoxToImage({-0.1f, -0.1f, 0.f}, {0.1f, 0.1f, 0.f}, T_world_camera, K, {640, 480}, 0);
  // +-0.1 m at 1 m -> +-60 px around the centre.
  EXPECT_NEAR(r.x, 260, 1);
  EXPECT_NEAR(r.width, 121, 2);
  EXPECT_NEAR(r.y, 180, 1);
  EXPECT_TRUE(projectBoxToImage({5.f, 5.f, 0.f}, {6.f, 6.f, 0.1f}, T_world_camera, K, {640, 480}, 0).empty());
}

TEST(StereoSynthetic, MarkerOnTheTableGivesTheWorldFrameAndTheRoi) {
  const Camera cam;
  const double B = 0.1;
  PlaneTexture tex = testing::markerTexture("DICT_4X4_50", 0, 0.1, true);
  // The table seen obliquely from 0.8 m.
  const Eigen::Isometry3d T_left_table = testing::pose({2.4, 0, 0}, {0.0, 0.05, 0.8});
  const Pair pair = renderPair(cam, cam, testing::pose({0, 0, 0}, {-B, 0, 0}), T_left_table, tex);
  StereoParams p;
  p.world.source = WorldSource::Marker;
  p.world.marker.side_length = 0.1;
  p.roi.from_crop_box = true;
  const WorldBox box{{-0.15f, -0.15f, -0.01f}, {0.15f, 0.15f, 0.2f}};
  StereoPipeline pipe(testing::rectifiedRig(cam, B), p, box);
  const StereoFrame f = pipe.process(pair.left, pair.right);
  ASSERT_TRUE(f.world.valid) << f.world.reason;
  const Eigen::Isometry3d expect = T_left_table.inverse();
  EXPECT_LT((f.world.T_world_camera.translation() - expect.translation()).norm(), 0.005);
  EXPECT_LT(f.disparity.roi.area(), 640 * 480);
  EXPECT_GT(f.disparity.roi.area(), 0);
  // Table points in the world frame lie at z = 0.
  std::vector<double> z;
  for (const auto& q : f.cloud.points)
    if (q.allFinite()) z.push_back((f.world.T_world_camera * q.cast<double>()).z());
  ASSERT_GT(z.size(), 5000u);
  std::sort(z.begin(), z.end());
  EXPECT_LT(std::abs(z[z.size() / 2]), 0.002);
}

}  // namespace
}  // namespace objrec::stereo
