// Mono cylinder pose (seed eq. 4-5): from exact tangent lines, and end to end from a rendered cylinder image
// (silhouette of a known cylinder through a known K -> ROI_shape -> contour lines -> pose).
#include "cylinder_scene.hpp"
#include "objrec/underwater/underwater.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

using namespace objrec::underwater;
using namespace objrec::underwater::test;

namespace {

// The two tangent planes through the camera centre, as image lines l = K^-T n.
std::pair<Line2, Line2> tangentLines(const Cylinder& c) {
  const Eigen::Vector3d u = c.point.normalized(), e = c.direction.cross(u);
  const double sb = c.radius / c.point.norm(), cb = std::sqrt(1 - sb * sb);
  const Eigen::Matrix3d KinvT = camera().inverse().transpose();
  return {KinvT * (cb * e + sb * u), KinvT * (cb * e - sb * u)};
}

}  // namespace

TEST(MonoPose, ExactTangentLinesGiveTheExactPose) {
  for (double distance : {0.8, 1.5, 3.0})
    for (double tilt : {0.0, 0.7, 2.0}) {
      const Cylinder c = makeCylinder(distance, 300, 260, tilt);
      const auto [l1, l2] = tangentLines(c);
      const CylinderPose p = monoCylinderPose(l1 * 3.0, -l2, camera(), MonoCylinderParams{});  // any scale and sign
      ASSERT_TRUE(p.valid) << p.reason;
      EXPECT_NEAR(p.distance, distance, 1e-9);
      EXPECT_LT(angleDeg(p.axis_direction, c.direction), 1e-6);
      EXPECT_LT((p.axis_point - c.point).norm(), 1e-9);
      EXPECT_LT((p.T_camera_object.translation() - c.point).norm(), 1e-9);
      EXPECT_LT(angleDeg(p.T_camera_object.linear().col(2), c.direction), 1e-6);  // object z along the axis
      EXPECT_NEAR(p.T_camera_object.linear().determinant(), 1.0, 1e-9);
    }
}

TEST(MonoPose, ParallelLinesAndBadRadiusAreNotAPose) {
  const Line2 l(0, 1, -100);
  EXPECT_FALSE(monoCylinderPose(l, l, camera(), MonoCylinderParams{}).valid);
  MonoCylinderParams bad;
  bad.radius = 0;
  const auto [l1, l2] = tangentLines(makeCylinder(1.5, 320, 240, 0.3));
  const CylinderPose p = monoCylinderPose(l1, l2, camera(), bad);
  EXPECT_FALSE(p.valid);
  EXPECT_NE(p.reason.find("radius"), std::string::npos);
}

// The whole chain on rendered images at 1-2 m (clean: no water, noise or blur): distance within 1 % and the axis
// within 1 degree (measured: under 0.1 % and 0.25 degrees; the target is 3 % at the clearest level).
TEST(MonoPose, RenderedCylinderGivesDistanceAndAxis) {
  for (double distance : {1.0, 1.5, 2.0})
    for (double tilt : {0.3, 1.2}) {
      const Cylinder c = makeCylinder(distance, 330, 250, tilt);
      cv::Mat truth;
      const cv::Mat img = render(c, &truth);
      RoiShapeParams sp;
      sp.working_width = 0;  // full size: the line fit needs the pixels
      const RoiShapeResult r = roiShape(img, sp);
      std::string why;
      for (const auto& d : r.rejected) why += " [" + d.reason + ", area " + std::to_string(d.area) + "]";
      ASSERT_EQ(r.detections.size(), 1u) << "distance " << distance << " tilt " << tilt << ", rejected:" << why;
      const auto lines = cylinderContourLines(r.detections[0], img);
      ASSERT_TRUE(lines.has_value());
      MonoCylinderParams mp;
      mp.radius = c.radius;
      const CylinderPose p = monoCylinderPose(lines->first, lines->second, camera(), mp);
      ASSERT_TRUE(p.valid) << p.reason;
      std::printf("rendered cylinder at %.1f m, tilt %.1f rad: distance error %.2f %%, axis error %.2f deg\n", distance, tilt,
                  100.0 * (p.distance / distance - 1.0), angleDeg(p.axis_direction, c.direction));
      EXPECT_NEAR(p.distance / distance, 1.0, 0.01) << "distance " << distance << " tilt " << tilt;
      EXPECT_LT(angleDeg(p.axis_direction, c.direction), 1.0) << "distance " << distance << " tilt " << tilt;
    }
}
