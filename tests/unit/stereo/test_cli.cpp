// objrec-stereo and objrec-calibrate as processes (with a deadline): outputs for good input, and for each bad
// input a non-zero exit code with a message that names the problem.
#include "support/synthetic.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/pfm.hpp"
#include "objrec/stereo/pipeline.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace objrec::stereo {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int code = -1;
  std::string output;  // stdout and stderr
};

// Runs `args` under a 60 s deadline (timeout(1) kills a hung tool: exit 124).
ToolRun run(const std::string& exe, const std::string& args) {
  const std::string cmd = "timeout -s KILL 60 " + exe + " " + args + " 2>&1";
  ToolRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

ToolRun stereo(const std::string& args) { return run(OBJREC_STEREO_EXE, args); }
ToolRun calibrate(const std::string& args) { return run(OBJREC_CALIBRATE_EXE, args); }

fs::path dir() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("objrec_stereo_cli_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::string file(const std::string& name) { return (dir() / name).string(); }

// Removes the scratch folder when the test program ends.
struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("objrec_stereo_cli_" + std::to_string(::getpid())), ec);
  }
} cleanup;

// A textured wall seen by the ideal rig, written as PNGs, with the rig's stereo camera_info YAML.
struct Files {
  std::string left, right, calib;
  cv::Mat l, r;
  StereoCalibration rig;
};

const Files& pairFiles() {
  static const Files f = [] {
    Files x;
    const testing::Camera cam;
    testing::PlaneTexture t;
    t.image = cv::Mat(2, 2, CV_8U, cv::Scalar(0));
    t.x_min = t.y_max = 1e6;
    t.outside = [](double a, double b) { return testing::randomTexture(a, b, 0.004, 3); };
    const Eigen::Isometry3d wall = testing::pose({0.2, -0.3, 0}, {0, 0, 1.0});
    x.l = testing::renderPlane(cam, wall, t, 1);
    x.r = testing::renderPlane(cam, testing::pose({0, 0, 0}, {-0.12, 0, 0}) * wall, t, 1);
    x.left = file("left.png");
    x.right = file("right.png");
    cv::imwrite(x.left, x.l);
    cv::imwrite(x.right, x.r);
    x.rig = testing::rectifiedRig(cam, 0.12);
    x.calib = file("stereo.yaml");
    std::ofstream(x.calib) << stereoCalibrationToYaml(x.rig);
    return x;
  }();
  return f;
}

TEST(StereoCli, WritesTheDisparityAndCloudTheLibraryComputes) {
  const Files& f = pairFiles();
  const ToolRun r = stereo(f.left + " " + f.right + " --calib " + f.calib + " --matcher sgbm --disparity " + file("d.pfm") + " --cloud " + file("c.pcd"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\"valid_share\""), std::string::npos) << r.output;
  const cv::Mat1f d = readPfm(file("d.pfm"));
  StereoParams p;
  p.matcher.algorithm = MatcherKind::SemiGlobal;
  const StereoFrame lib = processStereoFiles(f.left, f.right, f.rig, p);
  ASSERT_EQ(d.size(), lib.disparity.value.size());
  std::size_t differ = 0, finite = 0;
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      const float a = d(y, x), b = lib.disparity.value(y, x);
      finite += std::isfinite(a);
      differ += std::isfinite(a) != std::isfinite(b) || (std::isfinite(a) && a != b);
    }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(finite, d.total() / 2);
  const PointCloud c = loadCloud(file("c.pcd"));
  EXPECT_EQ(c.width, 640u);
  EXPECT_EQ(c.height, 480u);
  EXPECT_EQ(countFinite(c.points), countFinite(lib.cloud.points));
}

TEST(StereoCli, AccurateAndFastMatchersAreTheLibrarysAndRefuseTheOpenCvPostFilters) {
  const Files& f = pairFiles();
  for (MatcherKind kind : {MatcherKind::Fast, MatcherKind::Accurate}) {
    SCOPED_TRACE(toString(kind));
    const ToolRun r = stereo(f.left + " " + f.right + " --calib " + f.calib + " --matcher " + toString(kind) + " --disparity " + file("census.pfm"));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find(std::string("\"matcher\": \"") + toString(kind) + "\""), std::string::npos) << r.output;
    StereoParams p;
    p.matcher.algorithm = kind;
    const StereoFrame lib = processStereoFiles(f.left, f.right, f.rig, p);
    const cv::Mat1f d = readPfm(file("census.pfm"));
    ASSERT_EQ(d.size(), lib.disparity.value.size());
    EXPECT_EQ(cv::countNonZero(d != lib.disparity.value), 0);  // the same call, deterministic
  }
  const ToolRun bad = stereo(f.left + " " + f.right + " --calib " + f.calib + " --matcher accurate --lr-check --disparity " + file("x.pfm"));
  EXPECT_EQ(bad.code, 6) << bad.output;
  EXPECT_NE(bad.output.find("bm and sgbm only"), std::string::npos) << bad.output;
}

TEST(StereoCli, MiddleburyPairWithItsCalibTxt) {
  const std::string scene = std::string(OBJREC_SHARED_DATA) + "/middlebury2014/Adirondack";
  if (!fs::exists(scene + "/calib.txt")) GTEST_SKIP() << "no " << scene << " (recorded data is optional)";
  const ToolRun r = stereo(scene + "/im0.png " + scene + "/im1.png --calib " + scene + "/calib.txt --disparity " + file("adirondack.pfm"));
  ASSERT_EQ(r.code, 0) << r.output;
  const cv::Mat1f d = readPfm(file("adirondack.pfm")), gt = readPfm(scene + "/disp0GT.pfm");
  ASSERT_EQ(d.size(), gt.size());
  // Most matched pixels within 1 px of the ground truth (Table I BM; the figures are in docs/stereo.md).
  std::size_t matched = 0, good = 0;
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x)
      if (std::isfinite(d(y, x)) && std::isfinite(gt(y, x))) {
        ++matched;
        good += std::abs(d(y, x) - gt(y, x)) <= 1.f;
      }
  EXPECT_GT(matched, d.total() / 3);
  EXPECT_GT(double(good) / double(matched), 0.85);
}

TEST(StereoCli, BadInputIsANamedErrorAndANonZeroExit) {
  const Files& f = pairFiles();
  const std::string out = " --disparity " + file("bad.pfm");
  // Missing image: exit 3, named.
  ToolRun r = stereo(file("nope.png") + " " + f.right + " --calib " + f.calib + out);
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("nope.png"), std::string::npos) << r.output;
  // Not an image: exit 5.
  std::ofstream(file("text.png")) << "not a png";
  r = stereo(file("text.png") + " " + f.right + " --calib " + f.calib + out);
  EXPECT_EQ(r.code, 5) << r.output;
  EXPECT_NE(r.output.find("text.png"), std::string::npos) << r.output;
  // Mismatched pair: exit 2, both sizes named.
  cv::Mat half;
  cv::resize(f.r, half, {320, 240});
  cv::imwrite(file("half.png"), half);
  r = stereo(f.left + " " + file("half.png") + " --calib " + f.calib + out);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("320x240"), std::string::npos) << r.output;
  // Images of another size than the calibration's.
  cv::Mat big;
  cv::resize(f.l, big, {800, 600});
  cv::imwrite(file("big_l.png"), big);
  cv::imwrite(file("big_r.png"), big);
  r = stereo(file("big_l.png") + " " + file("big_r.png") + " --calib " + f.calib + out);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("800x600"), std::string::npos) << r.output;
  // A calibration with a zero focal length: exit 6, the key named.
  StereoCalibration bad = f.rig;
  bad.left.K[0] = 0;
  std::ofstream(file("bad.yaml")) << stereoCalibrationToYaml(bad);
  r = stereo(f.left + " " + f.right + " --calib " + file("bad.yaml") + out);
  EXPECT_EQ(r.code, 6) << r.output;
  EXPECT_NE(r.output.find("fx and fy must be positive"), std::string::npos) << r.output;
  // A calibration that is not YAML at all.
  std::ofstream(file("garbage.yaml")) << "left: [1, 2\n";
  r = stereo(f.left + " " + f.right + " --calib " + file("garbage.yaml") + out);
  EXPECT_EQ(r.code, 6) << r.output;
  EXPECT_NE(r.output.find("garbage.yaml"), std::string::npos) << r.output;
  // Missing calibration file, and no output asked for.
  r = stereo(f.left + " " + f.right + " --calib " + file("none.yaml") + out);
  EXPECT_EQ(r.code, 3) << r.output;
  r = stereo(f.left + " " + f.right + " --calib " + f.calib);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--disparity"), std::string::npos) << r.output;
}

// cloudFromFiles: the offline image path objrec-recognize is to call.
TEST(StereoFiles, CloudFromFilesTakesAPairOrADepthImage) {
  const Files& f = pairFiles();
  ImageFiles in;
  in.left = f.left;
  in.right = f.right;
  in.calib = f.calib;
  const ImageCloud a = cloudFromFiles(in, StereoParams{});
  EXPECT_TRUE(a.stereo);
  EXPECT_EQ(countFinite(a.cloud.points), countFinite(processStereoFiles(f.left, f.right, f.rig, StereoParams{}).cloud.points));
  EXPECT_GT(countFinite(a.cloud.points), 640u * 480u / 2);
  EXPECT_FALSE(a.world.valid);

  // A 16-bit depth PNG in mm of a plane at 1.25 m, with its camera_info and a grey image.
  cv::Mat1w mm(120, 160, std::uint16_t(1250));
  mm(0, 0) = 0;
  cv::imwrite(file("depth.png"), mm);
  cv::imwrite(file("grey.png"), cv::Mat(120, 160, CV_8U, cv::Scalar(77)));
  CameraInfo ci;
  ci.width = 160;
  ci.height = 120;
  ci.K = {150, 0, 79.5, 0, 150, 59.5, 0, 0, 1};
  ci.P = {150, 0, 79.5, 0, 0, 150, 59.5, 0, 0, 0, 1, 0};
  saveCameraInfo(file("depth.yaml"), ci);
  ImageFiles d;
  d.depth = file("depth.png");
  d.camera_info = file("depth.yaml");
  d.image = file("grey.png");
  const ImageCloud b = cloudFromFiles(d, StereoParams{});
  EXPECT_FALSE(b.stereo);
  ASSERT_EQ(b.cloud.width, 160u);
  EXPECT_EQ(countFinite(b.cloud.points), 160u * 120u - 1);
  EXPECT_FLOAT_EQ(b.cloud.points[60 * 160 + 100].z(), 1.25f);
  ASSERT_TRUE(b.cloud.hasIntensity());
  EXPECT_FLOAT_EQ(b.cloud.intensity[5], 77.f);

  auto expectMessage = [](const ImageFiles& x, const std::string& needle) {
    try {
      cloudFromFiles(x, StereoParams{});
      ADD_FAILURE() << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  ImageFiles bad = in;
  bad.calib.clear();
  expectMessage(bad, "needs --calib");
  bad = in;
  bad.depth = d.depth;
  expectMessage(bad, "not both");
  bad = d;
  bad.camera_info.clear();
  expectMessage(bad, "needs --camera-info");
  expectMessage(ImageFiles{}, "no image input");
  bad = d;
  bad.depth = file("grey.png");
  expectMessage(bad, "must be 16-bit grey");
}

TEST(CalibrateCli, WritesCameraInfosAndNamesTheSkippedPair) {
  // Four views of a 7x5 board by a distorted rig, plus a pair without a board.
  testing::Camera lc, rc;
  lc.K = rc.K = cv::Matx33d(600, 0, 320, 0, 600, 240, 0, 0, 1);
  lc.D = {-0.1, 0.03, 0, 0, 0};
  rc.D = {-0.08, 0.02, 0, 0, 0};
  const Eigen::Isometry3d T_right_left = testing::pose({0, -0.01, 0}, {-0.1, 0, 0});
  const cv::Size pattern(7, 5);
  const double sq = 0.04;
  const testing::PlaneTexture board = testing::chessboardTexture(pattern, sq, 24);
  const fs::path L = dir() / "cal_left", R = dir() / "cal_right";
  fs::create_directories(L);
  fs::create_directories(R);
  int k = 0;
  for (const Eigen::Vector3d& rv : {Eigen::Vector3d(0.3, 0, 0), Eigen::Vector3d(-0.3, 0.3, 0.1), Eigen::Vector3d(0.1, -0.35, -0.2),
                                    Eigen::Vector3d(0.0, 0.25, 0.4), Eigen::Vector3d(-0.2, -0.2, 0.0)}) {
    const Eigen::Isometry3d T = testing::pose({0, 0, 0}, {0.05, 0, 0.8 + 0.05 * k}) * testing::pose(rv, {0, 0, 0}) *
                                testing::pose({0, 0, 0}, {-3 * sq, 2 * sq, 0});
    const std::string name = "pair" + std::to_string(k++) + ".png";
    cv::imwrite((L / name).string(), testing::renderPlane(lc, T, board, 1, 128));
    cv::imwrite((R / name).string(), testing::renderPlane(rc, T_right_left * T, board, 1, 128));
  }
  cv::imwrite((L / "zz_blank.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  cv::imwrite((R / "zz_blank.png").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  const fs::path out = dir() / "cal_out";
  const ToolRun r = calibrate("--left-dir " + L.string() + " --right-dir " + R.string() + " --pattern 7x5 --square 0.04 --out-dir " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("zz_blank.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rms reprojection error"), std::string::npos) << r.output;
  const StereoCalibration c = loadStereoCalibration((out / "left.yaml").string(), (out / "right.yaml").string());
  EXPECT_NEAR(baselineMetres(c), 0.1, 0.003);
  EXPECT_NEAR(c.left.K[0], 600, 6);
  EXPECT_NEAR(baselineMetres(loadStereoCalibration((out / "stereo.yaml").string())), baselineMetres(c), 1e-9);

  // Too few usable pairs, a malformed pattern, a missing folder.
  ToolRun bad = calibrate("--left-dir " + L.string() + " --right-dir " + R.string() + " --pattern 7x5 --square 0.04 --min-pairs 9 --out-dir " + out.string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("only 5 of 6"), std::string::npos) << bad.output;
  bad = calibrate("--left-dir " + L.string() + " --right-dir " + R.string() + " --pattern 7by5 --out-dir " + out.string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("7by5"), std::string::npos) << bad.output;
  bad = calibrate("--left-dir " + (dir() / "nowhere").string() + " --right-dir " + R.string() + " --out-dir " + out.string());
  EXPECT_EQ(bad.code, 3) << bad.output;
  EXPECT_NE(bad.output.find("nowhere"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace objrec::stereo
