// The noise model: clean is exact, stereo sigma follows k z^2 (1.5 mm at 0.7 m), drop-outs grow towards grazing
// angles, outliers and flying pixels appear at their documented rates, turbid levels are worse, all seeded.
#include "objrec/datagen/noise.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace objrec::datagen {
namespace {

Eigen::Isometry3f at(float z, float tilt_deg = 0) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(tilt_deg * 3.14159265f / 180.f, Eigen::Vector3f::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3f(0, 0, z);
  return T;
}

/// A wall filling the whole image, facing the camera at depth z (its front face).
RenderResult wall(const CameraIntrinsics& cam, const Mesh& plane, float z, float tilt_deg = 0) {
  return render(cam, {{&plane, at(z + 0.005f, tilt_deg)}});
}

std::size_t countKind(const NoisyCloud& c, PointKind k) {
  return static_cast<std::size_t>(std::count(c.kind.begin(), c.kind.end(), k));
}

TEST(datagenNoise, CleanLevelReturnsExactlyTheRenderedSurface) {
  const CameraIntrinsics cam;
  const Mesh box = makeBox(0.1f, 0.1f, 0.1f);
  const RenderResult r = render(cam, {{&box, at(0.6f, 30)}});
  Rng rng(1);
  const NoisyCloud c = applyNoise(r, cam, noiseLevel("clean"), rng);
  ASSERT_EQ(c.size(), r.countObject(0));
  std::size_t k = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!r.hit(i)) continue;
    const Eigen::Vector3f expected = cam.ray(float(i % 640), float(i / 640)) * r.depth[i];
    ASSERT_LT((c.points[k] - expected).norm(), 1e-7f);
    ASSERT_EQ(c.kind[k], PointKind::Surface);
    ++k;
  }
}

double depthSigma(const NoiseParams& p, float z) {
  const CameraIntrinsics cam;
  const Mesh plane = makeBox(4.f, 4.f, 0.01f);
  const RenderResult r = wall(cam, plane, z);
  Rng rng(7);
  const NoisyCloud c = applyNoise(r, cam, p, rng);
  double s2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.kind[i] == PointKind::Surface) s2 += std::pow(double(c.points[i].z()) - z, 2), ++n;
  return std::sqrt(s2 / double(n));
}

TEST(datagenNoise, StereoDepthSigmaIs1_5mmAt0_7mAndGrowsWithZSquared) {
  const NoiseParams stereo = noiseLevel("stereo");
  EXPECT_NEAR(depthSigma(stereo, 0.7f), 0.0015, 0.0001);
  EXPECT_NEAR(depthSigma(stereo, 1.0f), 0.0015 / 0.49, 0.0002);
  EXPECT_GT(depthSigma(noiseLevel("turbid2"), 0.7f), 2.5 * 0.0015);
}

TEST(datagenNoise, DropOutsGrowTowardsGrazingAngles) {
  CameraIntrinsics cam;  // a narrow field of view, so that the angle is nearly the same over the image
  cam.fx = cam.fy = 5000.f;
  NoiseParams p = noiseLevel("stereo");
  p.outlier_fraction = 0;
  p.flying_pixel_prob = 0;
  const Mesh plane = makeBox(1.f, 0.5f, 0.01f);
  auto keptFraction = [&](float tilt) {
    const RenderResult r = wall(cam, plane, 1.0f, tilt);
    Rng rng(3);
    return double(applyNoise(r, cam, p, rng).size()) / double(r.countObject(0));
  };
  const double k30 = keptFraction(30), k70 = keptFraction(70), k80 = keptFraction(80);
  EXPECT_GT(k30, 0.999);  // below grazing_start_deg nothing drops
  EXPECT_LT(k70, 0.9);
  EXPECT_LT(k80, k70);
  // At ~80 deg (the ray angle varies a little over the image) the model predicts ((80 - 60) / 30)^1.5 = 54 % lost.
  EXPECT_NEAR(k80, 1 - 0.544, 0.05);
}

TEST(datagenNoise, OutliersAreAbout0_2PercentOfValidPixels) {
  const CameraIntrinsics cam;
  const Mesh plane = makeBox(4.f, 4.f, 0.01f);
  const RenderResult r = wall(cam, plane, 0.8f);
  Rng rng(11);
  const NoisyCloud c = applyNoise(r, cam, noiseLevel("stereo"), rng);
  const double f = double(countKind(c, PointKind::Outlier)) / double(r.countObject(0));
  EXPECT_NEAR(f, 0.002, 0.0004);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.kind[i] == PointKind::Outlier) {
      ASSERT_GE(c.points[i].z(), 0.25f);
      ASSERT_LE(c.points[i].z(), 1.7f);
    }
}

TEST(datagenNoise, FlyingPixelsLieBetweenForegroundAndBackground) {
  const CameraIntrinsics cam;
  const Mesh box = makeBox(0.1f, 0.1f, 0.1f), back = makeBox(4.f, 4.f, 0.01f);
  Eigen::Isometry3f T_box = at(0.6f);  // front face at 0.55 m
  const RenderResult r = render(cam, {{&box, T_box}, {&back, at(1.005f)}});  // background at 1.0 m
  Rng rng(5);
  NoiseParams p = noiseLevel("stereo");
  p.depth_sigma_k = 0;
  p.outlier_fraction = 0;
  const NoisyCloud c = applyNoise(r, cam, p, rng);
  const std::size_t flying = countKind(c, PointKind::Flying);
  // The silhouette is 4 x 95 px; about flying_pixel_prob of the background pixels along it fly.
  EXPECT_GT(flying, 60u);
  EXPECT_LT(flying, 200u);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.kind[i] == PointKind::Flying) {
      ASSERT_EQ(c.label[i], 0) << "flying pixels belong to the foreground object";
      ASSERT_GT(c.points[i].z(), 0.55f);
      ASSERT_LT(c.points[i].z(), 1.0f);
    }
}

TEST(datagenNoise, TurbidLevelsAddBackscatterInFrontAndLoseMorePixels) {
  const CameraIntrinsics cam;
  const Mesh plane = makeBox(4.f, 4.f, 0.01f);
  const RenderResult r = wall(cam, plane, 0.9f);
  std::size_t previous_kept = r.countObject(0) + 1;
  for (const char* level : {"turbid1", "turbid2", "turbid3"}) {
    SCOPED_TRACE(level);
    Rng rng(9);
    const NoisyCloud c = applyNoise(r, cam, noiseLevel(level), rng);
    const std::size_t back = countKind(c, PointKind::Backscatter);
    EXPECT_GT(back, 100u);
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (c.kind[i] == PointKind::Backscatter) {
        ASSERT_LT(c.points[i].z(), 0.9f + 0.1f);  // in front of the wall, up to the depth noise
      }
    }
    const std::size_t kept = countKind(c, PointKind::Surface);
    EXPECT_LT(kept, previous_kept);
    previous_kept = kept;
  }
}

TEST(datagenNoise, SameSeedSameNoiseOtherSeedOtherNoise) {
  const CameraIntrinsics cam;
  const Mesh m = makeShape("mug");
  const RenderResult r = render(cam, {{&m, at(0.7f, 40)}});
  Rng a(42), b(42), c(43);
  const NoiseParams p = noiseLevel("turbid1");
  const NoisyCloud x = applyNoise(r, cam, p, a), y = applyNoise(r, cam, p, b), z = applyNoise(r, cam, p, c);
  ASSERT_EQ(x.size(), y.size());
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(x.points[i], y.points[i]);
  EXPECT_TRUE(x.size() != z.size() || !std::equal(x.points.begin(), x.points.end(), z.points.begin()));
}

TEST(datagenNoise, LevelsByName) {
  for (const auto& n : noiseLevelNames()) EXPECT_EQ(noiseLevel(n).name, n);
  EXPECT_TRUE(noiseLevel("clean").isClean());
  EXPECT_FALSE(noiseLevel("stereo").isClean());
  EXPECT_NEAR(noiseLevel("stereo").depth_sigma_k * 0.49f, 0.0015f, 1e-7f);
  EXPECT_THROW(noiseLevel("foggy"), Error);
  NoiseParams bad;
  bad.outlier_fraction = 2;
  EXPECT_THROW(validateNoise(bad), Error);
  NoiseParams p = noiseLevel("stereo");
  setNoiseField(p, "outlier_fraction", 0.01f);
  EXPECT_FLOAT_EQ(p.outlier_fraction, 0.01f);
  EXPECT_THROW(setNoiseField(p, "fog_density", 1.f), Error);
}

}  // namespace
}  // namespace objrec::datagen
