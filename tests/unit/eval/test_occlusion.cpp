// The seed's occlusion generator: removed share in range, a ball around a cloud point, deterministic.
#include "objrec/eval/occlusion.hpp"

#include "eval_test_util.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace objrec::eval {
namespace {

PointCloud cloudOf(const Points3f& pts) {
  PointCloud c;
  c.points = pts;
  c.width = static_cast<std::uint32_t>(pts.size());
  c.height = 1;
  return c;
}

TEST(eval_occlusion_ranges, ParseAndLabel) {
  const auto r = parseOcclusionRanges("0.1:0.2,0.2:0.3, 0.3 : 0.4");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0].lo, 0.1);
  EXPECT_DOUBLE_EQ(r[2].hi, 0.4);
  EXPECT_EQ(r[2].label(), "0.30-0.40");
  EXPECT_EQ(r[2].idSuffix(), "@occl0.30-0.40");
  EXPECT_EQ(parseOcclusionRanges("0.125:0.25")[0].label(), "0.125-0.25");
  for (const char* bad : {"0.4:0.3", "30:40", "abc", "0.1", "0.1:", "0.1:0.2,0.1:0.2", "", "-0.1:0.2"}) {
    try {
      parseOcclusionRanges(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << bad;
    }
  }
}

TEST(eval_occlusion_seed, IsStableAndDependsOnIdRangeAndSeed) {
  const OcclusionRange r{0.3, 0.4};
  // A fixed value: the same occlusion on every platform and in every later build.
  EXPECT_EQ(occlusionSeed("q0001", r, 1), 1134430280211131529ull);
  std::set<std::uint64_t> seeds{occlusionSeed("q0001", r, 1), occlusionSeed("q0002", r, 1),
                                occlusionSeed("q0001", {0.1, 0.2}, 1), occlusionSeed("q0001", r, 2)};
  EXPECT_EQ(seeds.size(), 4u);
}

TEST(eval_occlusion, RemovedShareIsInRangeAndTheRemovedPointsFormABall) {
  const PointCloud cloud = cloudOf(test::boxSurface(0.06, 0.05, 0.08, 0.002));
  ASSERT_GT(cloud.size(), 2000u);
  for (const auto& range : parseOcclusionRanges("0.1:0.2,0.2:0.3,0.3:0.4,0.5:0.5")) {
    for (int q = 0; q < 20; ++q) {
      const std::string id = "q" + std::to_string(q);
      const OcclusionResult res = occlude(cloud, range, occlusionSeed(id, range, 7));
      EXPECT_GE(res.removed_share, range.lo - 1e-12) << id << " " << range.label();
      EXPECT_LE(res.removed_share, range.hi + 1e-12) << id << " " << range.label();
      EXPECT_GE(res.target_share, range.lo);
      EXPECT_LE(res.target_share, range.hi);
      EXPECT_EQ(res.removed + res.cloud.size(), cloud.size());
      EXPECT_EQ(res.eligible, cloud.size());
      EXPECT_NEAR(res.removed_share, static_cast<double>(res.removed) / cloud.size(), 1e-12);
      // Kept points are outside the radius, and exactly `removed` points of the input are inside it.
      std::size_t inside = 0;
      for (const auto& p : cloud.points) inside += (p - res.center).norm() < res.radius ? 1 : 0;
      EXPECT_EQ(inside, res.removed);
      for (const auto& p : res.cloud.points) EXPECT_GE((p - res.center).norm(), res.radius);
    }
  }
}

TEST(eval_occlusion, IsDeterministicPerIdLevelAndSeed) {
  const PointCloud cloud = cloudOf(test::cylinderSurface(0.03, 0.1, 0.003));
  const OcclusionRange r{0.2, 0.3};
  const OcclusionResult a = occlude(cloud, r, occlusionSeed("x", r, 1));
  const OcclusionResult b = occlude(cloud, r, occlusionSeed("x", r, 1));
  EXPECT_EQ(a.removed, b.removed);
  EXPECT_EQ(a.center, b.center);
  EXPECT_EQ(a.radius, b.radius);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  for (std::size_t i = 0; i < a.cloud.size(); ++i) ASSERT_EQ(a.cloud.points[i], b.cloud.points[i]);
  const OcclusionResult c = occlude(cloud, r, occlusionSeed("y", r, 1));
  EXPECT_FALSE(c.center == a.center && c.removed == a.removed);
}

TEST(eval_occlusion, OrganizedCloudsKeepTheirLayoutAndNanPointsAreNotCounted) {
  PointCloud cloud;
  cloud.width = 40;
  cloud.height = 30;
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u)
      cloud.points.emplace_back(u * 0.01f, v * 0.01f, (u + v) % 7 == 0 ? NAN : 1.0f);
  const std::size_t finite = countFinite(cloud.points);
  const OcclusionRange r{0.3, 0.4};
  const OcclusionResult res = occlude(cloud, r, 42);
  EXPECT_EQ(res.cloud.size(), cloud.size());
  EXPECT_EQ(res.cloud.width, 40u);
  EXPECT_EQ(res.cloud.height, 30u);
  EXPECT_EQ(res.eligible, finite);
  EXPECT_EQ(countFinite(res.cloud.points), finite - res.removed);
  EXPECT_GE(res.removed_share, 0.3);
  EXPECT_LE(res.removed_share, 0.4);
}

TEST(eval_occlusion, OnlyPointsInsideTheRegionCountAndGetRemoved) {
  Points3f pts = test::boxSurface(0.05, 0.05, 0.05, 0.002);
  const std::size_t object = pts.size();
  for (int i = 0; i < 3000; ++i) pts.emplace_back(0.5f + 0.001f * (i % 50), 0.001f * (i / 50), 0.0f);  // background
  Aabb region;
  region.min = Eigen::Vector3f::Constant(-0.1f);
  region.max = Eigen::Vector3f::Constant(0.1f);
  const OcclusionRange r{0.3, 0.4};
  const OcclusionResult res = occlude(cloudOf(pts), r, 3, region);
  EXPECT_EQ(res.eligible, object);
  EXPECT_GE(res.removed_share, 0.3);
  EXPECT_LE(res.removed_share, 0.4);
  std::size_t background = 0;
  for (const auto& p : res.cloud.points) background += p.x() > 0.4f ? 1 : 0;
  EXPECT_EQ(background, 3000u);
}

TEST(eval_occlusion, DuplicatePointsStillGiveAShareInRange) {
  Points3f pts;
  for (int i = 0; i < 100; ++i)
    for (int k = 0; k < 4; ++k) pts.emplace_back(0.001f * i, 0.0f, 0.0f);  // every point four times
  const OcclusionRange r{0.3, 0.4};
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const OcclusionResult res = occlude(cloudOf(pts), r, seed);
    EXPECT_GE(res.removed_share, 0.3);
    EXPECT_LE(res.removed_share, 0.4);
    std::size_t inside = 0;
    for (const auto& p : pts) inside += (p - res.center).norm() < res.radius ? 1 : 0;
    EXPECT_EQ(inside, res.removed) << "seed " << seed;
  }
}

TEST(eval_occlusion, EmptyCloudIsReturnedUnchanged) {
  const OcclusionResult res = occlude(PointCloud{}, {0.1, 0.2}, 1);
  EXPECT_TRUE(res.cloud.empty());
  EXPECT_EQ(res.removed, 0u);
  EXPECT_EQ(res.removed_share, 0.0);
}

}  // namespace
}  // namespace objrec::eval
