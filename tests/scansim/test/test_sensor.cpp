// The sensor models: ToF noise statistics and quantisation, mixed pixels, the structured-light disparity grid and
// projector shadow, speckle holes, and the water levels' drop-out and backscatter.
#include "objrec/scansim/primitives.hpp"
#include "objrec/scansim/sensor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace objrec::scansim {
namespace {

Placement wallAt(const Shape& box, float z, int label = 0) {
  // A 4 m square, 2 cm thick, whose front face is the plane z.
  return {&box, Eigen::Translation3f(0.f, 0.f, z + 0.01f) * Eigen::Scaling(Eigen::Vector3f(4.f, 4.f, 0.02f)), label};
}

Placement cubeAt(const Shape& box, const Eigen::Vector3f& centre, float side, int label) {
  return {&box, Eigen::Translation3f(centre) * Eigen::Scaling(Eigen::Vector3f::Constant(side)), label};
}

TEST(scansimSensor, TofRangeNoiseFollowsTheFormulaAtOneMetre) {
  const Shape box(unitBox());
  const Scene scene(std::vector<Placement>{wallAt(box, 1.f)});
  const SensorModel tof = sensorModel("tof");
  const RangeImage img = castImage(scene, tof.camera);
  Random rng(7);
  double sum2 = 0;
  std::size_t n = 0, off_grid = 0;
  for (int frame = 0; frame < 3; ++frame)
    for (const SensorReturn& r : captureFrame(img, {}, tof, waterLevel("none"), 0, rng)) {
      ASSERT_EQ(r.kind, ReturnKind::Surface);  // one flat wall: no depth edges, no mixed pixels
      const float range = r.point.norm();
      const float steps = range / tof.range_step_m;
      off_grid += std::abs(steps - std::round(steps)) > 0.01f;
      const float cos_inc = -img.normal[r.pixel].dot(r.point.normalized());
      const float sigma = (0.001f + 0.0015f * 1.f) / std::sqrt(std::max(cos_inc, 0.1f));  // z = 1 on the wall
      const double e = (range - img.range[r.pixel]) / sigma;
      sum2 += e * e;
      ++n;
    }
  EXPECT_EQ(off_grid, 0u) << "ranges are quantised to 1 mm";
  const double ratio = std::sqrt(sum2 / double(n));
  EXPECT_NEAR(ratio, 1.0, 0.2) << "measured sigma / formula sigma over " << n << " returns";
  // Random drop-out 1 % (no pixel of the wall is grazing at 80 degrees).
  EXPECT_NEAR(double(n) / (3.0 * double(img.range.size())), 0.99, 0.005);
}

TEST(scansimSensor, TofMixedPixelsLieBetweenForegroundAndBackground) {
  const Shape box(unitBox());
  const Scene scene(std::vector<Placement>{wallAt(box, 1.2f, 1), cubeAt(box, {0.f, 0.f, 0.6f}, 0.1f, 0)});
  const SensorModel tof = sensorModel("tof");
  const RangeImage img = castImage(scene, tof.camera);
  Random rng(3);
  std::size_t mixed = 0, between = 0;
  for (const SensorReturn& r : captureFrame(img, {}, tof, waterLevel("none"), 0, rng)) {
    if (r.kind != ReturnKind::Mixed) {
      EXPECT_NEAR(r.point.norm(), img.range[r.pixel], 0.03f);  // surface points stay on their surface
      continue;
    }
    ++mixed;
    EXPECT_EQ(r.label, 0) << "a mixed pixel belongs to its foreground";
    between += r.point.z() > 0.53f && r.point.z() < 1.22f;
  }
  // The cube's outline is about 4 x 60 pixels long; each edge pixel and its outer neighbour mix with p = 0.5.
  EXPECT_GT(mixed, 100u);
  EXPECT_GT(double(between), 0.97 * double(mixed));
}

TEST(scansimSensor, TheDepthEdgeFilterRemovesMixedPixelsAndKeepsSurfaces) {
  const Shape box(unitBox());
  const Scene scene(std::vector<Placement>{wallAt(box, 1.2f, 1), cubeAt(box, {0.f, 0.f, 0.6f}, 0.1f, 0)});
  const SensorModel tof = sensorModel("tof");
  const RangeImage img = castImage(scene, tof.camera);
  Random rng(3);
  const auto raw = captureFrame(img, {}, tof, waterLevel("none"), 0, rng);
  const auto kept = dropDepthEdges(raw, tof.camera);
  std::size_t mixed_before = 0, mixed_after = 0, surface_before = 0, surface_after = 0;
  for (const auto& r : raw) (r.kind == ReturnKind::Mixed ? mixed_before : surface_before)++;
  for (const auto& r : kept) (r.kind == ReturnKind::Mixed ? mixed_after : surface_after)++;
  EXPECT_GT(mixed_before, 100u);
  EXPECT_LT(double(mixed_after), 0.05 * double(mixed_before));
  EXPECT_GT(double(surface_after), 0.98 * double(surface_before));
}

TEST(scansimSensor, StructuredDepthsLieOnTheDisparityGrid) {
  const Shape box(unitBox());
  const Scene scene(std::vector<Placement>{wallAt(box, 1.3f)});
  const SensorModel sl = sensorModel("structured");
  const RangeImage img = castImage(scene, sl.camera);
  const auto lit = projectorVisibility(scene, img, sl);
  Random rng(11);
  const auto returns = captureFrame(img, lit, sl, waterLevel("none"), 0, rng);
  ASSERT_GT(returns.size(), img.range.size() / 2);
  std::set<long> levels;
  double sum2 = 0;
  for (const SensorReturn& r : returns) {
    const double d = sl.camera.fx * sl.baseline_m / r.point.z() / sl.disparity_step_px;
    ASSERT_NEAR(d, std::round(d), 1e-3) << "z " << r.point.z();
    levels.insert(std::lround(d));
    const double e = r.point.z() - 1.3;
    sum2 += e * e;
  }
  EXPECT_LE(levels.size(), 12u);  // a flat wall: a handful of disparity steps
  // Depth sigma ~ z^2 / (f b) * sqrt(0.08^2 + 0.125^2 / 12) ~ 3.9 mm at 1.3 m.
  EXPECT_NEAR(std::sqrt(sum2 / double(returns.size())), 1.3 * 1.3 / (570 * 0.075) * std::sqrt(0.0064 + 0.125 * 0.125 / 12), 0.0012);
}

TEST(scansimSensor, StructuredLightHasAProjectorShadowBehindABox) {
  const Shape box(unitBox());
  const Scene scene(std::vector<Placement>{wallAt(box, 1.0f, 1), cubeAt(box, {0.f, 0.f, 0.6f}, 0.1f, 0)});
  const SensorModel sl = sensorModel("structured");
  const RangeImage img = castImage(scene, sl.camera);
  const auto lit = projectorVisibility(scene, img, sl);
  // The projector sits 7.5 cm to the right: the box's shadow falls on the wall left of it.
  std::size_t left = 0, right = 0;
  int min_u = sl.camera.width, max_u = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const std::size_t i = img.index(u, v);
      if (img.label[i] == 0) min_u = std::min(min_u, u), max_u = std::max(max_u, u);
      if (img.label[i] != 1 || lit[i]) continue;
      (float(u) < sl.camera.cx ? left : right)++;
    }
  // Shadow width on the wall: b (z_wall - z_box) / z_box = 7.5 cm x 0.45 / 0.55 ~ 6 cm ~ 350 px^2 per row... about
  // 37 px wide at f 570 and z 1, over the box's ~104 rows.
  EXPECT_GT(left, 2500u);
  EXPECT_EQ(right, 0u);
  Random rng(5);
  for (const SensorReturn& r : captureFrame(img, lit, sl, waterLevel("none"), 0, rng)) EXPECT_TRUE(lit[r.pixel]);
  // A time-of-flight camera lights from its own centre: no shadow there.
  EXPECT_TRUE(projectorVisibility(scene, img, sensorModel("tof")).empty());
}

TEST(scansimSensor, StructuredSpeckleDropsPixelsWithFewValidNeighbours) {
  const Shape box(unitBox());
  // A 1 cm cube at 1 m covers about 6 x 6 pixels: its rim pixels have fewer than 15 valid of 25.
  const Scene scene(std::vector<Placement>{cubeAt(box, {0.f, 0.f, 1.f}, 0.01f, 0)});
  const SensorModel sl = sensorModel("structured");
  const RangeImage img = castImage(scene, sl.camera);
  const auto lit = projectorVisibility(scene, img, sl);
  Random rng(2);
  const auto returns = captureFrame(img, lit, sl, waterLevel("none"), 0, rng);
  const std::size_t hits = img.count(0);
  EXPECT_GT(hits, 20u);
  EXPECT_LT(returns.size(), hits * 3 / 4);
  EXPECT_GT(returns.size(), 0u);
}

TEST(scansimSensor, WaterDropOutGrowsWithRangeAndLevel) {
  const Shape box(unitBox());
  const SensorModel tof = sensorModel("tof");
  auto kept = [&](float z, const std::string& level) {
    const Scene scene(std::vector<Placement>{wallAt(box, z)});
    const RangeImage img = castImage(scene, tof.camera);
    Random rng(13);
    std::size_t n = 0;
    for (const SensorReturn& r : captureFrame(img, {}, tof, waterLevel(level), 0, rng)) n += r.kind == ReturnKind::Surface;
    return double(n) / double(img.range.size());
  };
  double previous_near = 1.0, previous_far = 1.0;
  for (const std::string level : {"water1", "water2", "water3"}) {
    const double near = kept(0.5f, level), far = kept(1.2f, level);
    const WaterLevel w = waterLevel(level);
    EXPECT_LT(far, near) << level;
    EXPECT_LT(near, previous_near) << level;
    EXPECT_LT(far, previous_far) << level;
    // Wall pixels are at depth z exactly: keep = exp(-2 (z - 0.4) / L), times the 1 % drop-out, less backscatter.
    EXPECT_NEAR(far, 0.99 * std::exp(-2 * (1.2 - 0.4) / w.attenuation_m) * (1 - w.backscatter_share), 0.01) << level;
    previous_near = near, previous_far = far;
  }
}

TEST(scansimSensor, BackscatterLiesInFrontOfTheSurfaceNearTheSilhouette) {
  const Shape box(unitBox());
  const SensorModel tof = sensorModel("tof");
  const Scene scene(std::vector<Placement>{cubeAt(box, {0.f, 0.f, 0.8f}, 0.15f, 0)});
  const RangeImage img = castImage(scene, tof.camera);
  std::size_t counts[4] = {0, 0, 0, 0};
  int level_index = 0;
  for (const std::string level : {"none", "water1", "water2", "water3"}) {
    Random rng(17);
    for (const SensorReturn& r : captureFrame(img, {}, tof, waterLevel(level), 0, rng)) {
      if (r.kind != ReturnKind::Backscatter) continue;
      ++counts[level_index];
      EXPECT_GE(r.point.norm(), 0.1f - 1e-3f);
      if (img.label[r.pixel] == 0) {
        EXPECT_LT(r.point.norm(), img.range[r.pixel]);
      }
      // Within 10 px of the cube's pixels: the cube spans about +-38 px around the centre at 0.725 m.
      const int u = int(r.pixel % std::uint32_t(img.width)), v = int(r.pixel / std::uint32_t(img.width));
      EXPECT_LE(std::abs(u - 255.5), 39 + 11) << level;
      EXPECT_LE(std::abs(v - 211.5), 39 + 11) << level;
    }
    ++level_index;
  }
  EXPECT_EQ(counts[0], 0u);
  EXPECT_GT(counts[1], 20u);
  EXPECT_GT(counts[2], counts[1]);
  EXPECT_GT(counts[3], counts[2]);
}

}  // namespace
}  // namespace objrec::scansim
