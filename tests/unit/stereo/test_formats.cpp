// camera_info YAML, Middlebury calib.txt, PFM, the stereo config section, image views: tiny hand-checkable cases
// and the errors each bad input must give.
#include "objrec/error.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/stereo/pfm.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

namespace objrec::stereo {
namespace {

namespace fs = std::filesystem;

std::string tmpFile(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "objrec_stereo_formats";
  fs::create_directories(dir);
  const std::string p = (dir / name).string();
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

template <class F>
void expectError(F&& f, ErrorCode code, const std::string& needle) {
  try {
    f();
    FAIL() << "no error; expected one containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(int(e.code()), int(code)) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// The exact text of the ../shared/data copy of Adirondack's calib.txt, irregular whitespace included.
const char* kAdirondack =
    "cam0=[ 1038.018 0 322.037 ; 0 1038.018 243.393 ; 0 0 1 ] \n"
    "cam1=[ 1038.018 0 375.308 ; 0 1038.018 243.393 ; 0 0 1 ]\n"
    " doffs= 53.271 \n"
    "baseline= 176.252\n"
    " width= 718\n"
    "height= 496\n"
    " ndisp= 73\n"
    " isint=0\n"
    " vmin= 8 \n"
    "vmax= 65\n"
    " dyavg= 0.184\n"
    " dymax= 0.423\n";

TEST(Middlebury, ParsesIrregularWhitespace) {
  const StereoCalibration c = parseMiddleburyCalib(kAdirondack);
  EXPECT_EQ(c.left.width, 718u);
  EXPECT_EQ(c.left.height, 496u);
  EXPECT_DOUBLE_EQ(c.left.K[0], 1038.018);
  EXPECT_DOUBLE_EQ(c.left.K[2], 322.037);
  EXPECT_DOUBLE_EQ(c.right.K[2], 375.308);
  EXPECT_EQ(c.ndisp, 73);
  EXPECT_NEAR(c.doffs, 53.271, 1e-9);
  EXPECT_NEAR(baselineMetres(c), 0.176252, 1e-12);
  // CRLF line endings and a semicolon-free matrix also parse.
  std::string crlf;
  for (char ch : std::string(kAdirondack)) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  EXPECT_NO_THROW(parseMiddleburyCalib(crlf));
}

TEST(Middlebury, QGivesTheDatasetsDepthFormula) {
  const StereoCalibration c = parseMiddleburyCalib(kAdirondack);
  const cv::Matx44d Q = disparityToDepthQ(c);
  // Z[mm] = baseline * f / (d + doffs), X = (x - cx0) Z / f, Y = (y - cy) Z / f  (data README).
  for (double d : {8.0, 30.5, 65.0}) {
    const double x = 100, y = 400;
    const cv::Vec4d h = Q * cv::Vec4d(x, y, d, 1);
    const double Z = 176.252 * 1038.018 / (d + 53.271) / 1000;
    EXPECT_NEAR(h[2] / h[3], Z, 1e-9);
    EXPECT_NEAR(h[0] / h[3], (x - 322.037) * Z / 1038.018, 1e-9);
    EXPECT_NEAR(h[1] / h[3], (y - 243.393) * Z / 1038.018, 1e-9);
  }
}

TEST(Middlebury, BadFilesNameTheKey) {
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0 1]\nbaseline=100\nwidth=10\nheight=10\n"); }, ErrorCode::Config, "cam1");
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0]\ncam1=[1 0 0; 0 1 0; 0 0 1]\nbaseline=1\nwidth=1\nheight=1\n"); },
              ErrorCode::Config, "8 numbers");
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0 1]\ncam1=[1 0 0; 0 1 0; 0 0 1]\nbaseline=abc\nwidth=1\nheight=1\n"); },
              ErrorCode::Config, "'baseline'");
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0 1]\ncam1=[1 0 0; 0 1 0; 0 0 1]\nwidth=1\nheight=1\n"); },
              ErrorCode::Config, "missing 'baseline='");
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0 1]\ncam1=[1 0 5; 0 1 0; 0 0 1]\nbaseline=1\nwidth=1\nheight=1\ndoffs=9\n"); },
              ErrorCode::Config, "doffs");
  // Sizes beyond any camera were cast to integers unchecked (undefined behaviour, found writing the fuzz harness).
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0 1]\ncam1=[1 0 0; 0 1 0; 0 0 1]\nbaseline=1\nwidth=1e30\nheight=1\n"); },
              ErrorCode::Config, "from 1 to 100000");
  expectError([] { parseMiddleburyCalib("cam0=[1 0 0; 0 1 0; 0 0 1]\ncam1=[1 0 0; 0 1 0; 0 0 1]\nbaseline=1\nwidth=1\nheight=1\nndisp=-5e20\n"); },
              ErrorCode::Config, "'ndisp'");
  expectError([] { loadStereoCalibration("/nonexistent/calib.txt"); }, ErrorCode::NotFound, "does not exist");
  const std::string bin = tmpFile("binary.txt", std::string("\x89PNG\0\0\0", 7));
  expectError([&] { loadStereoCalibration(bin); }, ErrorCode::Config, "binary");
}

CameraInfo sampleCamera() {
  CameraInfo c;
  c.camera_name = "narrow_stereo/left";
  c.width = 640;
  c.height = 480;
  c.K = {612.5, 0, 318.25, 0, 611.75, 241.5, 0, 0, 1};
  c.D = {-0.11, 0.052, 0.0011, -0.0007, 0};
  c.R = {0.999, -0.0447101778, 0, 0.0447101778, 0.999, 0, 0, 0, 1};
  c.P = {600, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0};
  return c;
}

TEST(CameraInfoYaml, RoundTripsInTheRosLayout) {
  CameraInfo c = sampleCamera();
  const std::string yaml = cameraInfoToYaml(c);
  for (const char* key : {"image_width: 640", "image_height: 480", "camera_name: narrow_stereo/left", "camera_matrix:", "rows: 3",
                          "distortion_model: plumb_bob", "distortion_coefficients:", "cols: 5", "rectification_matrix:",
                          "projection_matrix:", "cols: 4"})
    EXPECT_NE(yaml.find(key), std::string::npos) << key << "\n" << yaml;
  const CameraInfo back = parseCameraInfoYaml(yaml);
  EXPECT_EQ(back.width, c.width);
  EXPECT_EQ(back.camera_name, c.camera_name);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(back.K[i], c.K[i]);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(back.R[i], c.R[i]);
  for (int i = 0; i < 12; ++i) EXPECT_DOUBLE_EQ(back.P[i], c.P[i]);
  ASSERT_EQ(back.D.size(), 5u);
  EXPECT_DOUBLE_EQ(back.D[0], -0.11);
}

TEST(CameraInfoYaml, ReadsAFileAsCameraCalibrationParsersWritesIt) {
  // Shape of a file written by ROS camera_calibration (image_width first, flow-style data lists).
  const char* ros =
      "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
      "  data: [ 430.15, 0, 306.9, 0, 430.2, 237.3, 0, 0, 1]\ndistortion_model: plumb_bob\n"
      "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.3, 0.1, 0.0, 0.0, 0.0]\n"
      "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
      "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [430.15, 0, 306.9, 0, 0, 430.2, 237.3, 0, 0, 0, 1, 0]\n";
  const CameraInfo c = parseCameraInfoYaml(ros);
  EXPECT_DOUBLE_EQ(c.K[0], 430.15);
  EXPECT_DOUBLE_EQ(c.rectifiedK()(1, 2), 237.3);
}

TEST(CameraInfoYaml, BadFilesNameTheKey) {
  expectError([] { parseCameraInfoYaml("image_width: 640\nimage_height: 480\n"); }, ErrorCode::Config, "camera_matrix");
  expectError([] { parseCameraInfoYaml("image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1, 2]}\n"); },
              ErrorCode::Config, "camera_matrix");
  expectError([] { parseCameraInfoYaml("image_width: 0\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1,0,0,0,1,0,0,0,1]}\n"); },
              ErrorCode::Config, "image size");
  expectError([] { parseCameraInfoYaml("image_width: 10\nimage_height: 10\ncamera_matrix: {rows: 3, cols: 3, data: [1,0,0,0,1,0,0,0,1]}\n"
                                       "distortion_model: equidistant\ndistortion_coefficients: {rows: 1, cols: 4, data: [0,0,0,0]}\n"); },
              ErrorCode::Config, "fisheye");
  expectError([] { parseCameraInfoYaml("a: [unclosed\n"); }, ErrorCode::Config, "not valid YAML");
}

TEST(CameraInfoYaml, NumbersThatAreNotFiniteAreRefusedByField) {
  // fx = inf passed "fx > 0", and a NaN cx or P entry passed every test (found by fuzzing IMAGE requests).
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  CameraInfo c = sampleCamera();
  c.K[0] = inf;
  expectError([&] { validateCameraInfo(c, "left"); }, ErrorCode::Config, "left: camera_matrix entry 0 is inf");
  c = sampleCamera();
  c.K[2] = nan;
  expectError([&] { validateCameraInfo(c, "left"); }, ErrorCode::Config, "camera_matrix entry 2");
  c = sampleCamera();
  c.D[1] = nan;
  expectError([&] { validateCameraInfo(c, "left"); }, ErrorCode::Config, "distortion_coefficients entry 1");
  c = sampleCamera();
  c.P[3] = -inf;
  expectError([&] { validateCameraInfo(c, "left"); }, ErrorCode::Config, "projection_matrix entry 3");
  EXPECT_NO_THROW(validateCameraInfo(sampleCamera(), "left"));
}

TEST(StereoCalibrationFiles, OneFileOrTwo) {
  StereoCalibration s;
  s.left = sampleCamera();
  s.right = sampleCamera();
  s.right.camera_name = "narrow_stereo/right";
  s.right.P[3] = -600 * 0.12;
  const std::string both = tmpFile("stereo.yaml", stereoCalibrationToYaml(s));
  const StereoCalibration a = loadStereoCalibration(both);
  EXPECT_NEAR(baselineMetres(a), 0.12, 1e-12);
  const std::string l = tmpFile("left.yaml", cameraInfoToYaml(s.left)), r = tmpFile("right.yaml", cameraInfoToYaml(s.right));
  const StereoCalibration b = loadStereoCalibration(l, r);
  EXPECT_NEAR(baselineMetres(b), 0.12, 1e-12);
  // The left camera twice has no baseline.
  expectError([&] { loadStereoCalibration(l, l); }, ErrorCode::Config, "no baseline");
  // A single camera_info is not a stereo file.
  expectError([&] { loadStereoCalibration(l); }, ErrorCode::Config, "'left:' and 'right:'");
  // Different image sizes.
  s.right.width = 320;
  expectError([&] { loadStereoCalibration(tmpFile("sizes.yaml", stereoCalibrationToYaml(s))); }, ErrorCode::Config, "right is 320x480");
}

TEST(Pfm, RoundTripKeepsInfAndOrientation) {
  cv::Mat1f m(3, 4);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = float(r * 10 + c) + 0.25f;
  m(1, 2) = std::numeric_limits<float>::infinity();
  const std::string p = tmpFile("d.pfm", "");
  writePfm(p, m);
  const cv::Mat1f back = readPfm(p);
  ASSERT_EQ(back.size(), m.size());
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(back(r, c), m(r, c));
  // The file stores the bottom row first.
  std::ifstream in(p, std::ios::binary);
  std::string magic, scale;
  int w, h;
  in >> magic >> w >> h >> scale;
  in.get();
  float first;
  in.read(reinterpret_cast<char*>(&first), 4);
  EXPECT_EQ(magic, "Pf");
  EXPECT_EQ(scale, "-1");
  EXPECT_EQ(first, m(2, 0));
  expectError([&] { readPfm(tmpFile("bad.pfm", "P6\n1 1\n255\nabc")); }, ErrorCode::InvalidInput, "not a PFM");
  expectError([&] { readPfm(tmpFile("short.pfm", "Pf\n4 4\n-1\nabcd")); }, ErrorCode::Io, "truncated");
  expectError([&] { writePfm(p, cv::Mat(2, 2, CV_8U)); }, ErrorCode::InvalidInput, "float");
}

TEST(StereoConfig, DefaultsAreTableOneAndTheSectionRoundTrips) {
  const StereoParams d;
  EXPECT_EQ(d.matcher.prefilter_size, 9);
  EXPECT_EQ(d.matcher.prefilter_cap, 31);
  EXPECT_EQ(d.matcher.correlation_window_size, 15);
  EXPECT_EQ(d.matcher.min_disparity, 0);
  EXPECT_EQ(d.matcher.disparity_range, 128);
  EXPECT_EQ(d.matcher.uniqueness_ratio, 15);
  EXPECT_EQ(d.matcher.texture_threshold, 9);
  EXPECT_EQ(d.matcher.speckle_size, 90);
  EXPECT_EQ(d.matcher.speckle_range, 4);
  StereoParams p;
  p.matcher.algorithm = MatcherKind::SemiGlobal;
  p.post.wls = true;
  p.world.source = WorldSource::Marker;
  p.world.marker.marker_id = 7;
  p.world.marker.dictionary = "DICT_6X6_250";
  const std::string yaml = stereoParamsToYaml(p, true);
  const StereoParams back = parseStereoParams(yaml);
  EXPECT_EQ(back.matcher.algorithm, MatcherKind::SemiGlobal);
  EXPECT_TRUE(back.post.wls);
  EXPECT_EQ(back.world.source, WorldSource::Marker);
  EXPECT_EQ(back.world.marker.marker_id, 7);
  EXPECT_EQ(back.world.marker.dictionary, "DICT_6X6_250");
  EXPECT_EQ(stereoParamsToYaml(back, false), stereoParamsToYaml(p, false));
  // A main config without the section is all defaults.
  EXPECT_EQ(parseStereoParams("recognition:\n  threads: 2\n").matcher.disparity_range, 128);
}

TEST(StereoConfig, BadValuesNameTheKey) {
  expectError([] { parseStereoParams("matcher:\n  disparity_range: 100\n"); }, ErrorCode::Config, "matcher.disparity_range");
  expectError([] { parseStereoParams("matcher:\n  correlation_window_size: 14\n"); }, ErrorCode::Config, "correlation_window_size");
  expectError([] { parseStereoParams("matcher:\n  algorithm: graphcut\n"); }, ErrorCode::Config, "bm, sgbm");
  expectError([] { parseStereoParams("matcher:\n  uniquenes_ratio: 10\n"); }, ErrorCode::Config, "unknown key 'matcher.uniquenes_ratio'");
  expectError([] { parseStereoParams("world:\n  marker_dictionary: DICT_9X9\n"); }, ErrorCode::Config, "DICT_9X9");
  expectError([] { parseStereoParams("world:\n  T_world_camera: [1, 2]\n"); }, ErrorCode::Config, "T_world_camera");
  expectError([] { parseStereoParams("post:\n  min_confidence: 0.5\n"); }, ErrorCode::Config, "needs post.wls");
}

TEST(ImageView, WrapsBuffersAndRefusesBadLayouts) {
  std::vector<std::uint8_t> buf(4 * 3 * 2, 0);
  buf[0] = 9;
  ImageView v;
  v.width = 3;
  v.height = 2;
  v.encoding = "mono16";
  v.step = 8;  // 6 bytes of pixels + 2 of padding
  v.data = buf.data();
  v.data_size = 16;
  const Image img = toImage(v);
  EXPECT_EQ(img.encoding, Encoding::Mono16);
  EXPECT_EQ(img.mat.at<std::uint16_t>(0, 0), 9);
  v.is_bigendian = true;
  EXPECT_EQ(toImage(v).mat.at<std::uint16_t>(0, 0), 9 * 256);
  v.step = 4;
  expectError([&] { toImage(v, "left"); }, ErrorCode::InvalidInput, "left: step 4");
  v.step = 8;
  v.data_size = 10;
  expectError([&] { toImage(v); }, ErrorCode::InvalidInput, "data holds 10 bytes");
  v.encoding = "yuv422";
  expectError([&] { toImage(v); }, ErrorCode::InvalidInput, "yuv422");
  expectError([] { readImage("/nonexistent.png"); }, ErrorCode::NotFound, "does not exist");
  expectError([] { readImage(tmpFile("not_an_image.png", "hello")); }, ErrorCode::Io, "cannot be read or decoded");
}

}  // namespace
}  // namespace objrec::stereo
