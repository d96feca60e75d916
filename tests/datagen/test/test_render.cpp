// The rasterizer against hand-checkable cases and against a slow, obvious ray caster.
#include "objrec/datagen/render.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/views.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

namespace objrec::datagen {
namespace {

Eigen::Isometry3f pose(const Eigen::Vector3f& t, const Eigen::Matrix3f& R = Eigen::Matrix3f::Identity()) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

TEST(datagenRender, BoxFacingTheCameraHasExactDepthNormalsAndFootprint) {
  const CameraIntrinsics cam;
  const Mesh box = makeBox(0.1f, 0.1f, 0.1f);
  const RenderResult r = render(cam, {{&box, pose({0, 0, 0.6f})}});
  const std::size_t centre = 240u * 640u + 320u;
  ASSERT_TRUE(r.hit(centre));
  EXPECT_NEAR(r.depth[centre], 0.55f, 1e-5f);
  EXPECT_EQ(r.object[centre], 0);
  EXPECT_NEAR(r.normal_camera[centre].z(), -1.f, 1e-5f);
  EXPECT_NEAR(r.point_object[centre].z(), -0.05f, 1e-5f);
  // The front face spans 0.1 m at 0.55 m: 525 * 0.1 / 0.55 = 95.45 px per side.
  const double side = 525.0 * 0.1 / 0.55;
  EXPECT_NEAR(double(r.countObject(0)), side * side, 2 * 2 * side);
  EXPECT_TRUE(std::isnan(r.depth[0]));
  EXPECT_EQ(r.object[0], -1);
}

TEST(datagenRender, EveryPixelOfARotatedBoxLiesOnItsFaces) {
  const CameraIntrinsics cam;
  const Mesh box = makeBox(0.19f, 0.07f, 0.28f);
  const Eigen::Matrix3f R = (Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitX()) * Eigen::AngleAxisf(-0.4f, Eigen::Vector3f::UnitY()) *
                             Eigen::AngleAxisf(1.1f, Eigen::Vector3f::UnitZ())).toRotationMatrix();
  const RenderResult r = render(cam, {{&box, pose({0.03f, -0.02f, 0.7f}, R)}});
  ASSERT_GT(r.countObject(0), 5000u);
  const Eigen::Array3f half(0.095f, 0.035f, 0.14f);
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!r.hit(i)) continue;
    const Eigen::Array3f p = r.point_object[i].array();
    ASSERT_TRUE((p.abs() <= half + 1e-4f).all()) << "point outside the box";
    ASSERT_LT((half - p.abs()).minCoeff(), 1e-4f) << "point not on a face";
    // Camera-frame point from depth agrees with the object-frame point moved by the pose.
    const int u = int(i % 640), v = int(i / 640);
    const Eigen::Vector3f pc = cam.ray(float(u), float(v)) * r.depth[i];
    ASSERT_LT((pose({0.03f, -0.02f, 0.7f}, R) * r.point_object[i] - pc).norm(), 1e-5f);
    ASSERT_GE(r.intensity[i], 0.f);
    ASSERT_LE(r.intensity[i], 1.f);
  }
}

TEST(datagenRender, NearerObjectOccludesFartherOne) {
  const CameraIntrinsics cam;
  const Mesh a = makeBox(0.1f, 0.1f, 0.1f), b = makeBox(0.3f, 0.3f, 0.05f);
  const RenderResult r = render(cam, {{&b, pose({0, 0, 0.9f})}, {&a, pose({0, 0, 0.6f})}});
  const std::size_t centre = 240u * 640u + 320u;
  EXPECT_EQ(r.object[centre], 1);
  EXPECT_NEAR(r.depth[centre], 0.55f, 1e-5f);
  EXPECT_EQ(r.object[240u * 640u + 380u], 0);  // beside the small box: the big one behind
  EXPECT_NEAR(r.depth[240u * 640u + 380u], 0.875f, 1e-5f);
}

TEST(datagenRender, PlaneReachingBehindTheCameraIsClippedNotDropped) {
  // One 10 m quad through (0, 0, 1), tilted 60 deg about x: most of its corners are behind the camera.
  const CameraIntrinsics cam;
  Mesh quad;
  quad.vertices = {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  const RenderResult r = render(cam, {{&quad, pose({0, 0, 1}, Eigen::AngleAxisf(1.0472f, Eigen::Vector3f::UnitX()).toRotationMatrix())}});
  const std::size_t centre = 240u * 640u + 320u;
  ASSERT_TRUE(r.hit(centre));
  EXPECT_NEAR(r.depth[centre], 1.f + std::tan(1.0472f) * (0.5f / 525.f) * r.depth[centre], 1e-3f);
  EXPECT_GT(r.countObject(0), r.size() / 2);
  for (std::size_t i = 0; i < r.size(); ++i)
    if (r.hit(i)) {
      ASSERT_GE(r.depth[i], cam.near_m - 1e-6f);
    }
}

/// Nearest hit along the pixel ray by testing every triangle (Moller-Trumbore).
float rayCast(const Mesh& m, const Eigen::Isometry3f& T, const Eigen::Vector3f& dir) {
  float best = std::numeric_limits<float>::infinity();
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f a = T * m.vertices[t[0]], b = T * m.vertices[t[1]], c = T * m.vertices[t[2]];
    const Eigen::Vector3f e1 = b - a, e2 = c - a, p = dir.cross(e2);
    const float det = e1.dot(p);
    if (std::abs(det) < 1e-12f) continue;
    const Eigen::Vector3f s = -a;
    const float u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3f q = s.cross(e1);
    const float v = dir.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const float l = e2.dot(q) / det;
    if (l > 0) best = std::min(best, l * dir.z());
  }
  return best;
}

TEST(datagenRender, AgreesWithBruteForceRayCasting) {
  CameraIntrinsics cam;
  cam.width = 160, cam.height = 120, cam.fx = cam.fy = 131.25f, cam.cx = 79.5f, cam.cy = 59.5f;
  for (const char* name : {"mug", "drill", "torus"}) {
    SCOPED_TRACE(name);
    const Mesh m = makeShape(name);
    const Eigen::Isometry3f T = lookAt({0.35f, -0.3f, 0.25f}, Eigen::Vector3f::Zero()).inverse();
    const RenderResult r = render(cam, {{&m, T}});
    int disagree = 0, hits = 0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const float z = rayCast(m, T, cam.ray(float(u), float(v)));
        const std::size_t i = std::size_t(v) * cam.width + u;
        hits += std::isfinite(z);
        const bool same = std::isfinite(z) ? (r.hit(i) && std::abs(r.depth[i] - z) < 1e-4f) : !r.hit(i);
        disagree += !same;
      }
    EXPECT_GT(hits, 500);
    EXPECT_LE(disagree, hits / 200 + 2) << "only pixels exactly on triangle edges may differ";
  }
}

TEST(datagenRender, FullFrameWithSeveral10kTriangleMeshesIsFast) {
  const CameraIntrinsics cam;
  const Mesh t = makeTorus(0.07f, 0.025f, 128, 40);  // 10,240 triangles
  const Mesh s = makeSphere(0.06f, 100);              // ~10,000 triangles
  ASSERT_GE(t.triangleCount(), 10000u);
  std::vector<RenderItem> items{{&t, pose({-0.12f, 0, 0.6f})}, {&s, pose({0.12f, 0, 0.6f})}, {&t, pose({0, 0.1f, 0.7f})}};
  RenderResult r;
  renderInto(cam, items, r);  // warm up: allocates the buffers once
  const auto start = std::chrono::steady_clock::now();
  const int n = 5;
  for (int k = 0; k < n; ++k) renderInto(cam, items, r);  // all outputs, intensity and object points included
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() / n;
  RecordProperty("render_ms", std::to_string(ms));
#ifdef NDEBUG
  EXPECT_LT(ms, 100.0);
#else
  EXPECT_LT(ms, 400.0);
#endif
}

TEST(datagenRender, TextureVariesOverTheSurface) {
  float lo = 1, hi = 0;
  for (int i = 0; i < 100; ++i) {
    const float t = proceduralTexture(Eigen::Vector3f(i * 0.003f, i * 0.002f, 0.01f), 3, 0.02f);
    lo = std::min(lo, t), hi = std::max(hi, t);
  }
  EXPECT_GE(lo, 0.15f);
  EXPECT_LE(hi, 0.95f);
  EXPECT_GT(hi - lo, 0.4f);
}

}  // namespace
}  // namespace objrec::datagen
