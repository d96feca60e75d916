// Stereo calibration on rendered chessboard pairs of a known rig: the recovered focal lengths and baseline,
// the reprojection error, and a pair without a board that must be named and skipped.
#include "support/synthetic.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/calibration.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace objrec::stereo {
namespace {

struct Rig {
  testing::Camera left, right;
  Eigen::Isometry3d T_right_left;
};

Rig knownRig() {
  Rig r;
  r.left.K = cv::Matx33d(620, 0, 318, 0, 618, 243, 0, 0, 1);
  r.left.D = {-0.13, 0.07, 0.0008, -0.0005, 0};
  r.right.K = cv::Matx33d(612, 0, 324, 0, 611, 238, 0, 0, 1);
  r.right.D = {-0.11, 0.05, -0.0006, 0.0004, 0};
  r.T_right_left = testing::pose({0.006, -0.02, 0.004}, {-0.12, 0.002, -0.001});
  return r;
}

std::vector<CalibrationPair> renderPairs(const Rig& rig, const ChessboardParams& p, bool with_empty_pair, std::size_t count = 12) {
  const testing::PlaneTexture board = testing::chessboardTexture(p.pattern, p.square_size, 24);
  // The board centre is at (4 * sq, -2.5 * sq) in its texture frame; poses put it in front of both cameras.
  const double cx = 0.5 * (p.pattern.width - 1) * p.square_size, cy = -0.5 * (p.pattern.height - 1) * p.square_size;
  std::vector<CalibrationPair> pairs;
  int k = 0;
  for (double z : {0.7, 0.9, 1.1})
    for (const Eigen::Vector3d& rv : {Eigen::Vector3d(0.35, 0, 0), Eigen::Vector3d(-0.3, 0.3, 0.1), Eigen::Vector3d(0.1, -0.4, -0.2),
                                      Eigen::Vector3d(0.0, 0.25, 0.4)}) {
      if (pairs.size() == count) break;
      // Rotate about the board centre, then place the centre at (shift, shift, z) in the left camera; x is
      // shifted towards the right camera (at +12 cm) so that both cameras see the whole board.
      const double sx = 0.06 * ((k % 3) - 1) + 0.03, sy = 0.04 * ((k % 2) * 2 - 1);
      const Eigen::Isometry3d T = testing::pose({0, 0, 0}, {sx, sy, z}) * testing::pose(rv, {0, 0, 0}) * testing::pose({0, 0, 0}, {-cx, -cy, 0});
      CalibrationPair pr;
      pr.name = "pair" + std::to_string(k++);
      pr.left = testing::renderPlane(rig.left, T, board, 2, 128);
      pr.right = testing::renderPlane(rig.right, rig.T_right_left * T, board, 2, 128);
      pairs.push_back(pr);
    }
  if (with_empty_pair) {
    CalibrationPair pr;
    pr.name = "empty_wall";
    pr.left = cv::Mat(480, 640, CV_8U, cv::Scalar(128));
    pr.right = pr.left.clone();
    pairs.insert(pairs.begin() + 3, pr);
  }
  return pairs;
}


TEST(Calibration, RecoversAKnownRigAndSkipsAPairWithoutBoard) {
  const Rig rig = knownRig();
  ChessboardParams p;
  p.pattern = {9, 6};
  p.square_size = 0.03;
  const auto pairs = renderPairs(rig, p, true);
  const StereoCalibrationResult r = calibrateStereo(pairs, p);
  std::string skipped;
  for (const auto& sk : r.skipped) skipped += sk.name + ": " + sk.reason + "; ";
  ASSERT_EQ(r.skipped.size(), 1u) << skipped;
  EXPECT_EQ(r.skipped[0].name, "empty_wall");
  EXPECT_NE(r.skipped[0].reason.find("board not found"), std::string::npos);
  EXPECT_EQ(r.used.size(), pairs.size() - 1);
  EXPECT_LT(r.rms_px, 0.3);
  // Baseline within 0.5 %, focal lengths within 0.5 %, principal points within 3 px.
  const double B = rig.T_right_left.translation().norm();
  EXPECT_NEAR(r.baseline_m, B, 0.005 * B);
  EXPECT_NEAR(r.calibration.left.K[0], 620, 3.1);
  EXPECT_NEAR(r.calibration.left.K[4], 618, 3.1);
  EXPECT_NEAR(r.calibration.right.K[0], 612, 3.1);
  EXPECT_NEAR(r.calibration.left.K[2], 318, 3);
  EXPECT_NEAR(r.calibration.right.K[5], 238, 3);
  EXPECT_NEAR(r.calibration.left.D[0], -0.13, 0.02);
  // t_right_left and the rotation.
  EXPECT_NEAR(r.t_right_left[0], -0.12, 0.002);
  cv::Vec3d rv;
  cv::Rodrigues(r.R_right_left, rv);
  // 0.005 rad is what a 3 px principal-point error at f = 620 px trades against; rectification below is the
  // stricter check.
  EXPECT_NEAR(rv[1], -0.02, 0.005);
  // Rectified with the result, a board's corners lie on the same rows in both images.
  for (std::size_t i : {std::size_t(1), std::size_t(7)}) {
    std::vector<cv::Point2f> cl, cr, rl, rr;
    ASSERT_TRUE(cv::findChessboardCorners(pairs[i].left, p.pattern, cl));
    ASSERT_TRUE(cv::findChessboardCorners(pairs[i].right, p.pattern, cr));
    cv::cornerSubPix(pairs[i].left, cl, {5, 5}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3});
    cv::cornerSubPix(pairs[i].right, cr, {5, 5}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3});
    const CameraInfo& L = r.calibration.left;
    const CameraInfo& R = r.calibration.right;
    cv::undistortPoints(cl, rl, cv::Mat(L.Kmat()), L.Dmat(), cv::Mat(L.Rmat()), cv::Mat(L.Pmat()));
    cv::undistortPoints(cr, rr, cv::Mat(R.Kmat()), R.Dmat(), cv::Mat(R.Rmat()), cv::Mat(R.Pmat()));
    double worst = 0;
    for (std::size_t k = 0; k < rl.size(); ++k) worst = std::max(worst, double(std::abs(rl[k].y - rr[k].y)));
    EXPECT_LT(worst, 0.3) << pairs[i].name;
  }
  // The rectified pair: P_right(0,3) = -fx * baseline, both P share fx, fy, cy.
  EXPECT_NEAR(-r.calibration.right.P[3] / r.calibration.right.P[0], B, 0.005 * B);
  EXPECT_DOUBLE_EQ(r.calibration.left.P[6], r.calibration.right.P[6]);
}

TEST(Calibration, TooFewBoardsAndBadPatternsAreErrors) {
  const Rig rig = knownRig();
  ChessboardParams p;
  p.pattern = {9, 6};
  p.square_size = 0.03;
  // Rendering is the slow part: four pairs are enough to show each error.
  auto four = renderPairs(rig, p, false, 4);
  auto pairs = four;
  pairs.resize(2);
  EXPECT_THROW(calibrateStereo(pairs, p), Error);
  p.pattern = {7, 7};
  EXPECT_THROW(calibrateStereo(pairs, p), Error);
  p.pattern = {9, 6};
  p.square_size = 0;
  EXPECT_THROW(calibrateStereo(pairs, p), Error);
  // The wrong pattern size finds no board at all: every pair is named.
  p.square_size = 0.03;
  p.pattern = {8, 5};
  try {
    calibrateStereo(four, p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("only 0 of 4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace objrec::stereo
