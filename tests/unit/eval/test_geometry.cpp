// Diameter, symmetry detection and symmetry-aware pose errors (RRE, RTE, ADD).
#include "objrec/eval/geometry.hpp"

#include "eval_test_util.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace objrec::eval {
namespace {

using test::boxSurface;
using test::cylinderSurface;
using test::lShape;
using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d pose(double angle_deg, const Vector3d& axis, const Vector3d& t) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = AngleAxisd(angle_deg * M_PI / 180, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

/// ADD-S (nearest model point instead of the same point): the lenient metric we must NOT use; here only to show
/// that the test cases below are ones where it would wrongly pass.
double addS(const Points3f& pts, const Isometry3d& T_est, const Isometry3d& T_gt) {
  double sum = 0;
  for (const auto& p : pts) {
    const Vector3d a = T_est * p.cast<double>();
    double best = 1e9;
    for (const auto& q : pts) best = std::min(best, (a - T_gt * q.cast<double>()).norm());
    sum += best;
  }
  return sum / pts.size();
}

TEST(eval_diameter, ExactOnKnownPoints) {
  const Points3f pts{{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 0.5f}};
  EXPECT_NEAR(diameterOf(pts), std::sqrt(5.0), 1e-6);
  EXPECT_EQ(diameterOf({}), 0.0);
}

TEST(eval_diameter, OfABoxIsItsSpaceDiagonal) {
  const ObjectGeometry g = buildObjectGeometry("box", boxSurface(0.04, 0.06, 0.10, 0.003));
  EXPECT_NEAR(g.diameter, std::sqrt(0.04 * 0.04 + 0.06 * 0.06 + 0.10 * 0.10), 0.004);
  EXPECT_GT(g.spacing, 0.0005);
  EXPECT_LT(g.spacing, 0.004);
}

TEST(eval_pose_error, AddOfAKnownOffsetIsTheOffset) {
  const Points3f pts = boxSurface(0.05, 0.05, 0.05, 0.01);
  const Isometry3d T_gt = pose(20, {1, 2, 3}, {0.1, -0.2, 0.8});
  Isometry3d T_est = T_gt;
  T_est.translation() += Vector3d(0.003, 0.004, 0);  // 5 mm
  EXPECT_NEAR(addDistance(pts, T_est, T_gt), 0.005, 1e-9);
}

TEST(eval_pose_error, RreAndRteOfAKnownRotationAndShift) {
  // An asymmetric object, so that no symmetry hides the error.
  const ObjectGeometry g = buildObjectGeometry("L", lShape(0.10, 0.06, 0.02, 0.01, 0.004));
  ASSERT_EQ(g.symmetry.kind, SymmetryGroup::Kind::None);
  const Isometry3d T_gt = pose(10, {0, 1, 0}, {0.0, 0.0, 0.6});
  const Isometry3d T_est = T_gt * pose(30, {0, 0, 1}, {0.02, 0, 0});
  const PoseError e = poseError(g, T_est, T_gt);
  EXPECT_NEAR(e.rre_deg, 30.0, 1e-6);
  EXPECT_NEAR(e.rre_raw_deg, 30.0, 1e-6);
  EXPECT_NEAR(e.rte_m, (T_est.translation() - T_gt.translation()).norm(), 1e-9);
  EXPECT_NEAR(e.rte_m, 0.02, 1e-9);
  EXPECT_FALSE(e.correct);
  EXPECT_NEAR(e.add_threshold_m, 0.1 * g.diameter, 1e-12);

  const PoseError exact = poseError(g, T_gt, T_gt);
  EXPECT_NEAR(exact.add_m, 0.0, 1e-9);
  EXPECT_NEAR(exact.rre_deg, 0.0, 1e-6);
  EXPECT_TRUE(exact.correct);
}

TEST(eval_symmetry, SquareSectionedBoxHasFourRotationsAboutItsAxisAndFourFlips) {
  const ObjectGeometry g = buildObjectGeometry("box", boxSurface(0.06, 0.06, 0.12, 0.003));
  EXPECT_EQ(g.symmetry.kind, SymmetryGroup::Kind::Discrete) << g.symmetry.describe();
  EXPECT_EQ(g.symmetry.order(), 8u) << g.symmetry.describe();  // D4: 4 rotations about z + 4 flips
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d::UnitZ()), 4);
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d::UnitX()), 2);
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d(1, 1, 0)), 2);   // diagonal flip
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d(1, 0, 1)), 1);   // not an axis
}

TEST(eval_symmetry, RectangularBoxHasThreeFlips) {
  const ObjectGeometry g = buildObjectGeometry("box", boxSurface(0.04, 0.07, 0.11, 0.003));
  EXPECT_EQ(g.symmetry.kind, SymmetryGroup::Kind::Discrete);
  EXPECT_EQ(g.symmetry.order(), 4u) << g.symmetry.describe();  // D2
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(g.symmetry.foldAbout(Vector3d::Unit(i)), 2);
}

TEST(eval_symmetry, CubeHasTwentyFourRotations) {
  const ObjectGeometry g = buildObjectGeometry("cube", boxSurface(0.06, 0.06, 0.06, 0.004));
  EXPECT_EQ(g.symmetry.kind, SymmetryGroup::Kind::Discrete);
  EXPECT_EQ(g.symmetry.order(), 24u) << g.symmetry.describe();
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d::UnitX()), 4);
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d(1, 1, 1)), 3);
}

TEST(eval_symmetry, CylinderIsContinuousAboutItsAxisWithAFlip) {
  const ObjectGeometry g = buildObjectGeometry("can", cylinderSurface(0.03, 0.12, 0.003));
  ASSERT_EQ(g.symmetry.kind, SymmetryGroup::Kind::Continuous) << g.symmetry.describe();
  EXPECT_GT(std::abs(g.symmetry.axis.dot(Vector3d::UnitZ())), 0.999);
  EXPECT_EQ(g.symmetry.order(), 2u);  // identity and the end-over-end flip
  EXPECT_EQ(g.symmetry.foldAbout(Vector3d::UnitZ()), 0);
}

TEST(eval_symmetry, AsymmetricLHasOnlyTheIdentity) {
  const ObjectGeometry g = buildObjectGeometry("L", lShape(0.10, 0.06, 0.02, 0.01, 0.003));
  EXPECT_EQ(g.symmetry.kind, SymmetryGroup::Kind::None) << g.symmetry.describe();
  EXPECT_EQ(g.symmetry.order(), 1u);
}

TEST(eval_symmetry, EqualArmedLHasItsDiagonalFlip) {
  const ObjectGeometry g = buildObjectGeometry("L", lShape(0.08, 0.08, 0.02, 0.01, 0.003));
  EXPECT_EQ(g.symmetry.order(), 2u) << g.symmetry.describe();
}

TEST(eval_symmetry, OffCentreObjectFrameWorks) {
  // The same square box with its frame at a corner and turned: the symmetries act about the box centre.
  const Isometry3d T = pose(35, {1, -2, 0.5}, {0.2, 0.1, -0.05});
  const ObjectGeometry g = buildObjectGeometry("box", test::transformed(boxSurface(0.06, 0.06, 0.12, 0.003), T));
  EXPECT_EQ(g.symmetry.order(), 8u) << g.symmetry.describe();
  EXPECT_EQ(g.symmetry.foldAbout(T.linear() * Vector3d::UnitZ()), 4);
}

TEST(eval_pose_error, SymmetricBoxFlippedBy180DegreesIsCorrect) {
  const ObjectGeometry g = buildObjectGeometry("box", boxSurface(0.04, 0.07, 0.11, 0.003));
  const Isometry3d T_gt = pose(40, {1, 1, 0}, {0.05, -0.02, 0.7});
  // The estimate is turned by 180 degrees about the box's x axis (one of its flip symmetries), plus a small error.
  const Isometry3d T_est = T_gt * pose(180, {1, 0, 0}, {0, 0, 0}) * pose(2, {0, 0, 1}, {0.001, 0, 0});
  const PoseError e = poseError(g, T_est, T_gt);
  EXPECT_TRUE(e.correct) << "add " << e.add_m << " threshold " << e.add_threshold_m;
  EXPECT_NEAR(e.rre_raw_deg, 180.0, 2.5);
  EXPECT_LT(e.rre_deg, 3.0);
  EXPECT_LT(e.rte_m, 0.003);
  EXPECT_GT(e.add_raw_m, e.add_threshold_m);  // plain ADD would call it wrong
}

TEST(eval_pose_error, SquareBoxQuarterTurnIsCorrectButNotForARectangularBox) {
  const Isometry3d T_gt = pose(-25, {0, 1, 1}, {0, 0, 0.5});
  const Isometry3d T_est = T_gt * pose(90, {0, 0, 1}, {0, 0, 0});
  const ObjectGeometry square = buildObjectGeometry("sq", boxSurface(0.06, 0.06, 0.12, 0.003));
  const ObjectGeometry rect = buildObjectGeometry("rect", boxSurface(0.04, 0.07, 0.12, 0.003));
  EXPECT_TRUE(poseError(square, T_est, T_gt).correct);
  EXPECT_LT(poseError(square, T_est, T_gt).rre_deg, 1.5);
  EXPECT_FALSE(poseError(rect, T_est, T_gt).correct);
}

TEST(eval_pose_error, CylinderTurnedAboutItsAxisIsCorrect) {
  const ObjectGeometry g = buildObjectGeometry("can", cylinderSurface(0.03, 0.12, 0.003));
  const Isometry3d T_gt = pose(60, {1, 0, 0}, {0.1, 0, 0.6});
  const Isometry3d T_est = T_gt * pose(73, {0, 0, 1}, {0, 0, 0});
  const PoseError e = poseError(g, T_est, T_gt);
  EXPECT_TRUE(e.correct);
  EXPECT_LT(e.rre_deg, 0.5);
  EXPECT_NEAR(e.rre_raw_deg, 73, 1e-6);
  // Tilting the axis is still an error.
  const PoseError tilted = poseError(g, T_gt * pose(40, {1, 0, 0}, {0, 0, 0}), T_gt);
  EXPECT_FALSE(tilted.correct);
  EXPECT_NEAR(tilted.rre_deg, 40, 1.0);
}

TEST(eval_pose_error, CompactObjectRotated150DegreesAboutItsCentreFailsAlthoughAddSWouldPass) {
  // A compact, asymmetric object: a 5 x 4 x 3 cm box with a 2 cm knob on one corner.
  Points3f pts = boxSurface(0.05, 0.04, 0.03, 0.003, 7);
  for (const auto& p : boxSurface(0.02, 0.02, 0.02, 0.003, 8)) pts.push_back(p + Eigen::Vector3f(0.025f, 0.02f, 0.015f));
  const ObjectGeometry g = buildObjectGeometry("knob", pts);
  EXPECT_EQ(g.symmetry.kind, SymmetryGroup::Kind::None) << g.symmetry.describe();

  const Isometry3d T_gt = pose(15, {0, 1, 0}, {0.02, 0.01, 0.5});
  const Vector3d c = g.centroid;
  Isometry3d turn = pose(150, {1, 1, 1}, {0, 0, 0});
  turn.translation() = c - turn.linear() * c;  // about the object's centre
  const Isometry3d T_est = T_gt * turn;
  const PoseError e = poseError(g, T_est, T_gt);
  EXPECT_FALSE(e.correct) << "add " << e.add_m << " threshold " << e.add_threshold_m;
  EXPECT_GT(e.rre_deg, 100.0);
  // The leniency we avoid: ADD-S of this pose is below the threshold.
  Points3f sample;
  for (std::size_t i = 0; i < g.eval_points.size(); i += 3) sample.push_back(g.eval_points[i]);
  EXPECT_LT(addS(sample, T_est, T_gt), e.add_threshold_m);
}

TEST(eval_symmetry, ClassNamesAsTheDataGeneratorWritesThem) {
  EXPECT_EQ(symmetryFromName("none")->order(), 1u);
  const auto d2 = symmetryFromName("d2");
  ASSERT_TRUE(d2);
  EXPECT_EQ(d2->order(), 4u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(d2->foldAbout(Vector3d::Unit(i)), 2);
  EXPECT_EQ(symmetryFromName("c4_z")->foldAbout(Vector3d::UnitZ()), 4);
  EXPECT_EQ(symmetryFromName("c12_z")->order(), 12u);
  EXPECT_EQ(symmetryFromName("d6")->order(), 12u);
  const auto cube = symmetryFromName("octahedral");
  EXPECT_EQ(cube->order(), 24u);
  EXPECT_EQ(cube->foldAbout(Vector3d(1, 1, 1)), 3);
  const auto torus = symmetryFromName("revolution_z+flip");
  EXPECT_EQ(torus->kind, SymmetryGroup::Kind::Continuous);
  EXPECT_EQ(torus->order(), 2u);
  EXPECT_EQ(symmetryFromName("revolution_z")->order(), 1u);
  EXPECT_EQ(symmetryFromName("sphere")->kind, SymmetryGroup::Kind::Spherical);
  for (const char* bad : {"unknown", "c13_z", "c1_z", "d", "D2", "revolution_x", ""}) EXPECT_FALSE(symmetryFromName(bad)) << bad;
}

TEST(eval_symmetry, OutliersDoNotSetTheDiameterOrHideTheSymmetry) {
  Points3f pts = cylinderSurface(0.03, 0.12, 0.002);
  for (int i = 0; i < 40; ++i) pts.emplace_back(0.1f + 0.003f * i, 0.05f, 0.02f * (i % 5));  // stray points, 1 %
  const ObjectGeometry g = buildObjectGeometry("can", pts);
  EXPECT_GE(g.outliers_removed, 30u);
  EXPECT_NEAR(g.diameter, std::sqrt(0.06 * 0.06 + 0.12 * 0.12), 0.005);
  EXPECT_EQ(g.symmetry.kind, SymmetryGroup::Kind::Continuous) << g.symmetry.describe();
}

TEST(eval_geometry, TooFewPointsIsAnError) {
  try {
    buildObjectGeometry("tiny", {{0, 0, 0}, {1, 0, 0}});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("tiny"), std::string::npos);
  }
}

}  // namespace
}  // namespace objrec::eval
