// Enhancement (seed 3.1), ROI_area / ROI_colour, input errors and the `underwater:` config section.
#include "objrec/config.hpp"
#include "objrec/error.hpp"
#include "objrec/underwater/underwater.hpp"
#include "objrec/underwater/underwater_config.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <sstream>

using namespace objrec;
using namespace objrec::underwater;

namespace {

// The error's code and a word of its message, so a test fails when the message stops naming the problem.
template <class F>
void expectInvalid(F f, const std::string& word) {
  try {
    f();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
  }
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

// L_out = 1.5 L_in - 0.5 median(L_in): a lone bright pixel on a flat field keeps the field and is pushed up.
TEST(Enhance, ContrastMaskFormulaOnAKnownImage) {
  cv::Mat l(31, 31, CV_8UC1, cv::Scalar(100));
  l.at<uchar>(15, 15) = 160;  // the 15x15 median around it is 100: 1.5 * 160 - 0.5 * 100 = 190
  l.at<uchar>(5, 5) = 220;    // 1.5 * 220 - 50 = 280: saturates to 255
  const cv::Mat out = contrastMaskL(l, ContrastMaskParams{});
  EXPECT_EQ(out.at<uchar>(15, 15), 190);
  EXPECT_EQ(out.at<uchar>(5, 5), 255);
  EXPECT_EQ(out.at<uchar>(25, 25), 100);  // the flat field: 1.5 * 100 - 0.5 * 100
  ContrastMaskParams g2;
  g2.gain = 2.0f;  // 2 * 160 - 1 * 100
  EXPECT_EQ(contrastMaskL(l, g2).at<uchar>(15, 15), 220);
}

TEST(Enhance, ContrastMaskAndClaheKeepAGreyImageGrey) {
  cv::Mat img(64, 64, CV_8UC3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(uchar(60 + x / 2 + (y % 8 == 0 ? 30 : 0)));
  const cv::Mat out = enhance(img, EnhanceParams{});
  double sum_spread = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const cv::Vec3b v = out.at<cv::Vec3b>(y, x);
      sum_spread += std::max({v[0], v[1], v[2]}) - std::min({v[0], v[1], v[2]});
    }
  EXPECT_LT(sum_spread / (64 * 64), 2.0);  // only L changed
  cv::Scalar m_in, s_in, m_out, s_out;
  cv::meanStdDev(img, m_in, s_in);
  cv::meanStdDev(out, m_out, s_out);
  EXPECT_GT(s_out[0], 1.2 * s_in[0]);  // contrast went up
}

TEST(Enhance, GrayWorldEqualisesTheChannelMeansAndRedCompensationRaisesRed) {
  cv::Mat img(40, 40, CV_8UC3);
  cv::randu(img, cv::Scalar(80, 60, 5), cv::Scalar(160, 140, 45));  // blue-green water: B > G >> R
  ColourRestoreParams gw;
  gw.method = ColourMethod::GrayWorld;
  const cv::Scalar m = cv::mean(restoreColour(img, gw));
  EXPECT_NEAR(m[0], m[1], 1.5);
  EXPECT_NEAR(m[1], m[2], 1.5);
  ColourRestoreParams rc;
  rc.method = ColourMethod::RedCompensation;
  EXPECT_GT(cv::mean(restoreColour(img, rc))[2], cv::mean(img)[2] + 20);
  ColourRestoreParams none;
  none.method = ColourMethod::None;
  EXPECT_EQ(cv::norm(restoreColour(img, none), img, cv::NORM_INF), 0);
}

TEST(Enhance, EmptyOrWrongTypeImagesAreErrorsNamingTheProblem) {
  expectInvalid([] { enhance(cv::Mat(), EnhanceParams{}); }, "empty");
  expectInvalid([] { enhance(cv::Mat(10, 10, CV_8UC1, cv::Scalar(3)), EnhanceParams{}); }, "3-channel");
  expectInvalid([] { roiShape(cv::Mat(10, 10, CV_32FC3, cv::Scalar::all(0)), RoiShapeParams{}); }, "32-bit");
  expectInvalid([] { roiArea(cv::Mat(), RoiAreaParams{}); }, "roiArea");
  expectInvalid([] { roiColour(cv::Mat(4, 4, CV_8UC4), RoiColourParams{}); }, "4 channel");
  expectInvalid([] { roiShape(cv::Mat(40, 40, CV_8UC3, cv::Scalar::all(9)), RoiShapeParams{}, cv::Mat(20, 20, CV_8UC1)); }, "exclusion");
}

TEST(Roi, ColourFindsTheOrangeBarAndAreaLeavesTheBackgroundOut) {
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(120, 90, 20));     // blue-green background (BGR)
  cv::rectangle(img, cv::Rect(40, 50, 80, 16), cv::Scalar(60, 110, 160), cv::FILLED);  // orange bar: hue 30 deg, s 0.63, v 0.63
  const cv::Mat colour = roiColour(img, RoiColourParams{});
  EXPECT_EQ(cv::countNonZero(colour(cv::Rect(40, 50, 80, 16))), 80 * 16);
  EXPECT_EQ(cv::countNonZero(colour), 80 * 16);
  const cv::Mat area = roiArea(img, RoiAreaParams{});
  EXPECT_GT(cv::countNonZero(area(cv::Rect(42, 52, 76, 12))), 76 * 12 * 0.95);
  EXPECT_LT(cv::countNonZero(area), 0.2 * 120 * 160);  // the background level covers > 50 %: not in the ROI
}

TEST(Config, TheProjectFileHasTheSectionAndTheCoreStillReadsIt) {
  const std::string text = readFile(std::string(OBJREC_SOURCE_DIR) + "/config/objrec.yaml");
  const UnderwaterParams p = parseUnderwaterParams(text, "config/objrec.yaml");
  EXPECT_EQ(underwaterParamsToYaml(p, false), underwaterParamsToYaml(UnderwaterParams{}, false))
      << "config/objrec.yaml's underwater section differs from the built-in defaults";
  EXPECT_NO_THROW(parseConfig(text, "config/objrec.yaml"));  // the core ignores the section, does not refuse it
}

TEST(Config, UnknownKeysBadValuesAndOverrides) {
  try {
    parseUnderwaterParams("underwater:\n  shape:\n    clustres: 4\n");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Config);
    EXPECT_NE(std::string(e.what()).find("shape.clustres"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseUnderwaterParams("underwater:\n  shape:\n    clusters: 1\n"), Error);
  EXPECT_THROW(parseUnderwaterParams("underwater:\n  enhance:\n    median_size: 4\n"), Error);
  const UnderwaterParams p = parseUnderwaterParams("underwater:\n  shape:\n    clusters: 5\n", "t", {"shape.sigma_th=0.05", "enhance.colour=gray_world"});
  EXPECT_EQ(p.shape.clusters, 5);
  EXPECT_DOUBLE_EQ(p.shape.sigma_th, 0.05);
  EXPECT_EQ(p.enhance.colour.method, ColourMethod::GrayWorld);
  const UnderwaterParams back = parseUnderwaterParams(underwaterParamsToYaml(p, true));
  EXPECT_EQ(underwaterParamsToYaml(back, false), underwaterParamsToYaml(p, false));
}
