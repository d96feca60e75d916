// Features against oracles: normals and FPFH against PCL's own classes (objrec computes them itself to share
// one neighbourhood search across radii), the voxel filter against input order, and small hand-checked cases.
#include "objrec/features.hpp"

#include <pcl/features/fpfh.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace objrec {
namespace {

// A bumpy patch plus a box corner: curved, flat and sharp geometry, ~2,000 points at ~4 mm.
Points3f testSurface() {
  Points3f pts;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> jitter(-0.0008f, 0.0008f);
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) {
      const float x = i * 0.004f, y = j * 0.004f;
      pts.emplace_back(x + jitter(rng), y + jitter(rng), 0.01f * std::sin(x * 40) * std::cos(y * 30));
    }
  for (int i = 0; i < 25; ++i)
    for (int j = 0; j < 25; ++j) {
      pts.emplace_back(0.2f + i * 0.004f, j * 0.004f, 0.f);
      pts.emplace_back(0.2f, j * 0.004f, 0.004f + i * 0.004f);
    }
  return pts;
}

TEST(Features, NormalsMatchPclNormalEstimation) {
  const Points3f pts = testSurface();
  const Eigen::Vector3f viewpoint(0.1f, 0.05f, 1.f);
  const Points3f ours = estimateNormals(pts, 0.012f, viewpoint);

  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : pts) pc->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(pc);
  ne.setRadiusSearch(0.012);
  ne.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  pcl::PointCloud<pcl::Normal> theirs;
  ne.compute(theirs);
  ASSERT_EQ(theirs.size(), ours.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f n = theirs[i].getNormalVector3fMap();
    ASSERT_TRUE(ours[i].allFinite()) << i;
    EXPECT_GT(n.dot(ours[i]), 0.999f) << "point " << i;  // same axis and same orientation
  }
}

TEST(Features, FpfhMatchesPclFpfhEstimationAtEveryRadius) {
  const Points3f pts = testSurface();
  OrientedPoints cloud{pts, estimateNormals(pts, 0.012f, Eigen::Vector3f(0.1f, 0.05f, 1.f))};
  const std::vector<std::uint32_t> keypoints = selectKeypoints(cloud.points, 0.012f);
  ASSERT_GT(keypoints.size(), 50u);
  const std::vector<float> radii{0.015f, 0.025f};
  const std::vector<FpfhSet> ours = computeFpfh(cloud, keypoints, radii);
  ASSERT_EQ(ours.size(), 2u);

  pcl::PointCloud<pcl::PointXYZ>::Ptr surface(new pcl::PointCloud<pcl::PointXYZ>), input(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    surface->push_back(pcl::PointXYZ(pts[i].x(), pts[i].y(), pts[i].z()));
    pcl::Normal n;
    n.getNormalVector3fMap() = cloud.normals[i];
    normals->push_back(n);
  }
  for (std::uint32_t k : keypoints) input->push_back((*surface)[k]);
  for (std::size_t r = 0; r < radii.size(); ++r) {
    pcl::FPFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fpfh;
    fpfh.setInputCloud(input);
    fpfh.setSearchSurface(surface);
    fpfh.setInputNormals(normals);
    fpfh.setRadiusSearch(radii[r]);
    pcl::PointCloud<pcl::FPFHSignature33> theirs;
    fpfh.compute(theirs);
    ASSERT_EQ(ours[r].size(), keypoints.size());
    double worst = 0;
    for (std::size_t k = 0; k < keypoints.size(); ++k)
      for (int b = 0; b < kFpfhSize; ++b) worst = std::max(worst, double(std::abs(ours[r].row(k)[b] - theirs[k].histogram[b])));
    EXPECT_LT(worst, 0.05) << "radius " << radii[r];  // histograms sum to 300; float summation order differs
  }
}

TEST(Features, ThinnedNeighbourhoodsKeepTheHistogramShape) {
  const Points3f pts = testSurface();
  OrientedPoints cloud{pts, estimateNormals(pts, 0.012f, Eigen::Vector3f(0.1f, 0.05f, 1.f))};
  const auto keypoints = selectKeypoints(cloud.points, 0.012f);
  const auto full = computeFpfh(cloud, keypoints, {0.025f});
  const auto thin = computeFpfh(cloud, keypoints, {0.025f}, 24);
  double mean_diff = 0;
  for (std::size_t k = 0; k < keypoints.size(); ++k)
    for (int b = 0; b < kFpfhSize; ++b) mean_diff += std::abs(full[0].row(k)[b] - thin[0].row(k)[b]);
  mean_diff /= double(keypoints.size());
  EXPECT_LT(mean_diff, 40.0);  // of 300: the shape survives
  EXPECT_GT(mean_diff, 0.0);   // and the cap did take effect
}

TEST(Features, VoxelFilterDoesNotDependOnInputOrder) {
  Points3f pts = testSurface();
  const Points3f a = voxelFilter(pts, 0.006f);
  std::mt19937 rng(1);
  std::shuffle(pts.begin(), pts.end(), rng);
  const Points3f b = voxelFilter(pts, 0.006f);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-6f);
  EXPECT_LT(a.size(), pts.size());
}

TEST(Features, VoxelFilterAveragesAVoxel) {
  const Points3f pts{{0.001f, 0.001f, 0.001f}, {0.003f, 0.003f, 0.003f}, {0.5f, 0.5f, 0.5f},
                     Eigen::Vector3f::Constant(std::nanf(""))};
  const Points3f out = voxelFilter(pts, 0.01f);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_LT((out[0] - Eigen::Vector3f::Constant(0.002f)).norm(), 1e-6f);
}

TEST(Features, KeypointsAreOnePerVoxelAndRealPoints) {
  const Points3f pts = testSurface();
  const auto kp = selectKeypoints(pts, 0.02f);
  EXPECT_TRUE(std::is_sorted(kp.begin(), kp.end()));
  for (std::size_t a = 0; a < kp.size(); ++a)
    for (std::size_t b = a + 1; b < kp.size(); ++b) EXPECT_NE(kp[a], kp[b]);
  EXPECT_LT(kp.size(), pts.size() / 10);
  EXPECT_GT(kp.size(), 20u);
}

TEST(Features, MostDistinctiveKeepsTheOutliersOfTheSet) {
  FpfhSet set;
  set.radius = 0.02f;
  for (std::uint32_t i = 0; i < 10; ++i) {
    set.keypoints.push_back(i);
    for (int b = 0; b < kFpfhSize; ++b) set.values.push_back(i == 3 || i == 7 ? float(100 * (b % 2)) : 10.f);
  }
  const FpfhSet kept = mostDistinctive(set, 2);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept.keypoints[0], 3u);
  EXPECT_EQ(kept.keypoints[1], 7u);
  EXPECT_FLOAT_EQ(kept.row(1)[1], 100.f);
}

TEST(Features, GlobalDescriptorSeparatesSizes) {
  // The same shape at two scales: the surflet part carries size.
  Points3f small = testSurface(), large;
  for (const auto& p : small) large.push_back(p * 2.f);
  const auto describe = [](const Points3f& p) {
    OrientedPoints c{p, estimateNormals(p, 0.012f, Eigen::Vector3f(0.1f, 0.05f, 1.f))};
    const auto fpfh = computeFpfh(c, selectKeypoints(c.points, 0.01f), {0.02f});
    return globalDescriptor(c, fpfh);
  };
  const auto a = describe(small), b = describe(large), a2 = describe(small);
  ASSERT_EQ(a.size(), std::size_t(globalDescriptorSize(1)));
  double dab = 0, daa = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    dab += (a[i] - b[i]) * (a[i] - b[i]);
    daa += (a[i] - a2[i]) * (a[i] - a2[i]);
  }
  EXPECT_EQ(daa, 0.0);
  EXPECT_GT(dab, 0.1);
}

TEST(Features, PrincipalExtentsOfABox) {
  Points3f pts;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j)
      for (int k = 0; k <= 10; ++k) pts.emplace_back(i * 0.02f, j * 0.01f, k * 0.005f);
  const Eigen::Vector3f e = principalExtents(pts);
  EXPECT_NEAR(e[0], 0.2f, 1e-4f);
  EXPECT_NEAR(e[1], 0.1f, 1e-4f);
  EXPECT_NEAR(e[2], 0.05f, 1e-4f);
}

}  // namespace
}  // namespace objrec
