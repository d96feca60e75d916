// Mono box pose (issue 11 section 2): from the exact silhouette corners of boxes seen with three, two and one
// faces, and end to end from rendered silhouettes (ROI_shape -> silhouette corners -> pose).
#include "cylinder_scene.hpp"
#include "objrec/underwater/underwater.hpp"

#include <gtest/gtest.h>

#include <cstdio>

using namespace objrec::underwater;
using namespace objrec::underwater::test;

namespace {

Eigen::Matrix3d turn(double ax, double ay, double az) {
  return (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

struct View {
  const char* name;
  Box box;
  std::size_t corners;
};

std::vector<View> views() {
  return {
      {"three faces, 1.5 m", makeBox(1.5, 300, 260, turn(0.5, 0.6, 0.3)), 6},
      {"three faces, 2.5 m", makeBox(2.5, 350, 220, turn(-0.4, 2.2, 0.9)), 6},
      {"three faces, 1.8 m", makeBox(1.8, 280, 300, turn(0.9, -0.5, 1.4)), 6},
      {"three faces, 2.0 m", makeBox(2.0, 360, 200, turn(-0.7, -0.9, -0.3)), 6},
      {"three faces, 1.8 m (CLI)", makeBox(1.8, 300, 260, turn(0.5, 0.6, 0.3)), 6},
      // Centred on the optical axis: a turn about it changes which faces are seen by nothing. (Left level, the
      // square-on views are axis-aligned filled rectangles, which ROI_shape drops as overlay boxes.)
      {"two faces, 2.0 m", makeBox(2.0, 320, 240, turn(0, 0.6, 0.25)), 6},
      {"one face, 2.0 m", makeBox(2.0, 320, 240, turn(0, 0, 0.3)), 4},
  };
}

}  // namespace

TEST(BoxPose, ExactSilhouetteCornersGiveTheExactPose) {
  for (const View& v : views()) {
    const auto corners = boxSilhouette(v.box);
    ASSERT_EQ(corners.size(), v.corners) << v.name;
    for (bool reverse : {false, true}) {
      auto c = corners;
      if (reverse) std::reverse(c.begin(), c.end());
      const BoxPose p = monoBoxPose(c, camera(), v.box.sides);
      ASSERT_TRUE(p.valid) << v.name << ": " << p.reason;
      EXPECT_LT(p.rms_px, 1e-3) << v.name;
      EXPECT_NEAR(p.distance, v.box.T_camera_object.translation().norm(), 1e-4) << v.name;
      EXPECT_LT(cornerSetError(v.box.T_camera_object, p.T_camera_object, v.box.sides), 1e-4) << v.name;
      EXPECT_NEAR(p.T_camera_object.linear().determinant(), 1.0, 1e-9);
    }
  }
}

TEST(BoxPose, WrongSidesOrCornerCountsAreNotAPose) {
  const View v = views().front();
  const auto corners = boxSilhouette(v.box);
  // A box twice the size fits the same silhouette twice as far: the sides are what gives the distance.
  const BoxPose twice = monoBoxPose(corners, camera(), 2 * v.box.sides);
  ASSERT_TRUE(twice.valid) << twice.reason;
  EXPECT_NEAR(twice.distance / v.box.T_camera_object.translation().norm(), 2.0, 1e-4);
  // Sides in other proportions do not fit.
  const BoxPose other = monoBoxPose(corners, camera(), Eigen::Vector3d(0.4, 0.1, 0.4));
  EXPECT_FALSE(other.valid);
  EXPECT_NE(other.reason.find("px off"), std::string::npos) << other.reason;
  EXPECT_FALSE(monoBoxPose({corners.begin(), corners.begin() + 5}, camera(), v.box.sides).valid);
  EXPECT_FALSE(monoBoxPose(corners, camera(), Eigen::Vector3d(0.4, 0, 0.2)).valid);
}

// Rendered silhouettes (clean: no water, noise or blur, like the cylinder's development figure) through
// ROI_shape: distance within 1 % and every corner within 1 % of the distance (measured: 0.13 % and 4.4 mm at
// worst). The peak test is opened
// (sigma_th = 1): a hexagon's three edge directions are not the parallel pair it looks for (seed 3.2).
TEST(BoxPose, RenderedBoxGivesDistanceAndCorners) {
  for (const View& v : views()) {
    const cv::Mat img = render(v.box);
    RoiShapeParams sp;
    sp.working_width = 0;
    sp.sigma_th = 1.0;
    const RoiShapeResult r = roiShape(img, sp);
    std::string why;
    for (const auto& d : r.rejected) why += " [" + d.reason + ", area " + std::to_string(d.area) + "]";
    ASSERT_EQ(r.detections.size(), 1u) << v.name << ", rejected:" << why;
    const auto corners = boxSilhouetteCorners(r.detections[0], img);
    ASSERT_TRUE(corners.has_value()) << v.name;
    EXPECT_EQ(corners->size(), v.corners) << v.name;
    const BoxPose p = monoBoxPose(*corners, camera(), v.box.sides);
    ASSERT_TRUE(p.valid) << v.name << ": " << p.reason;
    const double d = v.box.T_camera_object.translation().norm();
    const double err = cornerSetError(v.box.T_camera_object, p.T_camera_object, v.box.sides);
    std::printf("rendered box, %s: distance error %.2f %%, worst corner %.1f mm, rms %.2f px\n", v.name,
                100.0 * (p.distance / d - 1.0), 1000.0 * err, p.rms_px);
    EXPECT_NEAR(p.distance / d, 1.0, 0.01) << v.name;
    EXPECT_LT(err, 0.01 * d) << v.name;
  }
}
