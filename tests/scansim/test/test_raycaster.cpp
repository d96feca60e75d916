// The Embree ray caster against analytic depths: a sphere and a box at known distances, exact without noise.
#include "objrec/scansim/primitives.hpp"
#include "objrec/scansim/raycaster.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace objrec::scansim {
namespace {

Eigen::Affine3f placed(const Eigen::Vector3f& t, const Eigen::Vector3f& scale, const Eigen::Matrix3f& R = Eigen::Matrix3f::Identity()) {
  return Eigen::Translation3f(t) * Eigen::Affine3f(R) * Eigen::Scaling(scale);
}

TEST(scansimRaycaster, SphereRangesMatchTheAnalyticSphere) {
  const Shape sphere(unitSphere(5));  // 20480 faces: the facets stay within 2e-5 m of a 0.1 m sphere
  const Eigen::Vector3f c(0.05f, -0.03f, 0.9f);
  const float radius = 0.1f;
  const Scene scene(std::vector<Placement>{{&sphere, placed(c, Eigen::Vector3f::Constant(2 * radius)), 0}});
  const Camera cam;
  const RangeImage img = castImage(scene, cam);
  std::size_t checked = 0, hits = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = img.index(u, v);
      const Eigen::Vector3f d = cam.rayDirection(u, v);
      const float b = d.dot(c), disc = b * b - (c.squaredNorm() - radius * radius);
      if (img.label[i] >= 0) ++hits;
      if (disc < 0) {
        EXPECT_LT(img.label[i], 0) << "hit outside the sphere's disk at " << u << "," << v;
        continue;
      }
      const float t = b - std::sqrt(disc);
      const Eigen::Vector3f n = (t * d - c).normalized();
      if (-n.dot(d) < 0.5f) continue;  // near the silhouette the facets and the sphere part ways
      ASSERT_EQ(img.label[i], 0) << u << "," << v;
      EXPECT_NEAR(img.range[i], t, 1e-4f) << u << "," << v;
      EXPECT_GT(img.normal[i].dot(n), 0.995f);
      ++checked;
    }
  EXPECT_GT(checked, 3000u);
  // The projected disk: pi (f r / z)^2 pixels, roughly.
  const double disk = M_PI * std::pow(cam.fx * radius / c.norm(), 2);
  EXPECT_NEAR(double(hits), disk, 0.05 * disk);
}

TEST(scansimRaycaster, BoxFaceRangesAreExact) {
  const Shape box(unitBox());
  // A 0.2 x 0.1 x 0.3 box with its centre 0.75 m ahead: the front face is the plane z = 0.6.
  const Scene scene(std::vector<Placement>{{&box, placed({0.f, 0.f, 0.75f}, {0.2f, 0.1f, 0.3f}), 3}});
  const Camera cam;
  const RangeImage img = castImage(scene, cam);
  std::size_t n = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = img.index(u, v);
      const Eigen::Vector3f d = cam.rayDirection(u, v);
      const Eigen::Vector3f p = d * (0.6f / d.z());
      const bool inside = std::abs(p.x()) < 0.1f - 1e-4f && std::abs(p.y()) < 0.05f - 1e-4f;
      const bool outside = std::abs(p.x()) > 0.1f + 1e-4f || std::abs(p.y()) > 0.05f + 1e-4f;
      if (inside) {
        ASSERT_EQ(img.label[i], 3);
        EXPECT_NEAR(img.range[i], 0.6f / d.z(), 1e-5f);
        EXPECT_NEAR(img.normal[i].z(), -1.f, 1e-5f);
        ++n;
      } else if (outside) {
        EXPECT_EQ(img.label[i], -1);  // the side faces are hidden behind the front face's edges
      }
    }
  EXPECT_NEAR(double(n), (0.2 * 365 / 0.6) * (0.1 * 365 / 0.6), 200);
}

TEST(scansimRaycaster, TheNearestPlacementWinsAndSegmentsSeeBlockers) {
  const Shape box(unitBox());
  const Scene scene(std::vector<Placement>{{&box, placed({0.f, 0.f, 1.0f}, {1.f, 1.f, 0.02f}), 0},
                                           {&box, placed({0.f, 0.f, 0.5f}, {0.05f, 0.05f, 0.05f}), 1}});
  const Hit centre = scene.cast(Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ());
  EXPECT_EQ(centre.label, 1);
  EXPECT_NEAR(centre.range, 0.475f, 1e-5f);
  const Hit side = scene.cast(Eigen::Vector3f::Zero(), Eigen::Vector3f(0.2f, 0.f, 1.f).normalized());
  EXPECT_EQ(side.label, 0);
  EXPECT_NEAR(side.range * Eigen::Vector3f(0.2f, 0.f, 1.f).normalized().z(), 0.99f, 1e-5f);
  EXPECT_TRUE(scene.blocked(Eigen::Vector3f::Zero(), Eigen::Vector3f(0.f, 0.f, 0.99f)));
  EXPECT_FALSE(scene.blocked(Eigen::Vector3f::Zero(), Eigen::Vector3f(0.2f, 0.f, 0.99f)));
  const Hit miss = scene.cast(Eigen::Vector3f::Zero(), Eigen::Vector3f(0.f, 0.f, -1.f));
  EXPECT_FALSE(miss.valid());
}

}  // namespace
}  // namespace objrec::scansim
