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

TEST(Features, PrincipalExtentsTrimIgnoresStrayPoints) {
  Points3f pts;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 20; ++j) pts.emplace_back(i * 0.005f, j * 0.005f, 0.f);
  for (int k = 0; k < 5; ++k) pts.emplace_back(0.1f, 0.05f, 0.3f + 0.01f * k);  // a few mixed pixels far behind
  const Eigen::Vector3f raw = principalExtents(pts);
  const Eigen::Vector3f trimmed = principalExtents(pts, 0.02f);
  EXPECT_GT(raw[0], 0.3f) << "the stray points stretch the untrimmed box";
  EXPECT_NEAR(trimmed[0], 0.2f, 0.02f);
  EXPECT_NEAR(trimmed[1], 0.1f, 0.02f);
}

// A 0.3 m x 0.3 m plane 0.8 m in front of a sensor at the origin looking along +z, sampled on a 1.5 mrad grid of
// rays, each point moved along its ray by Gaussian depth noise of `sigma`.
Points3f noisyPlaneAlongRays(float sigma, std::uint32_t seed, float tilt = 0.3f) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, sigma);
  Points3f pts;
  for (int i = -100; i <= 100; ++i)
    for (int j = -100; j <= 100; ++j) {
      const Eigen::Vector3f ray = Eigen::Vector3f(i * 0.0015f, j * 0.0015f, 1.f).normalized();
      // Plane z = 0.8 + tilt * x: the ray's depth where it meets it.
      const float t = 0.8f / (ray.z() - tilt * ray.x());
      pts.push_back(ray * (t + noise(rng)));
    }
  return pts;
}

double depthRms(const Points3f& pts, float tilt = 0.3f) {
  double sum = 0;
  for (const auto& p : pts) {
    const Eigen::Vector3f ray = p.normalized();
    const double t = 0.8 / (ray.z() - tilt * ray.x());
    sum += (p.norm() - t) * (p.norm() - t);
  }
  return std::sqrt(sum / pts.size());
}

TEST(Features, DepthNoiseMeasuresTheSigmaAlongTheRays) {
  for (float sigma : {0.002f, 0.005f, 0.01f}) {
    const Points3f pts = noisyPlaneAlongRays(sigma, 7);
    const float measured = depthNoise(pts, Eigen::Isometry3f::Identity());
    EXPECT_NEAR(measured, sigma, 0.25f * sigma) << "sigma " << sigma;
  }
  // Surface noise saturates once the noise is as large as its neighbourhood; depth noise keeps growing.
  EXPECT_GT(depthNoise(noisyPlaneAlongRays(0.02f, 8), Eigen::Isometry3f::Identity()), 0.014f);
}

TEST(Features, SmoothingAlongTheRaysDividesTheNoiseAndKeepsADepthStep) {
  const float sigma = 0.006f;
  Points3f pts = noisyPlaneAlongRays(sigma, 9);
  // A second surface 10 cm behind the right half: smoothing must not blend the two across the step.
  for (auto& p : pts)
    if (p.x() > 0.05f) p *= (p.norm() + 0.1f) / p.norm();
  const Points3f smooth = smoothAlongRays(pts, Eigen::Isometry3f::Identity(), 32, 0.03f, sigma);
  ASSERT_EQ(smooth.size(), pts.size());
  Points3f front_raw, front_smooth, back_smooth;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f dir = (smooth[i] - pts[i]).normalized();
    if ((smooth[i] - pts[i]).norm() > 1e-6f) {
      EXPECT_GT(std::abs(dir.dot(pts[i].normalized())), 0.999f) << "moved off its ray";
    }
    if (pts[i].x() < 0.03f) {
      front_raw.push_back(pts[i]);
      front_smooth.push_back(smooth[i]);
    }
  }
  const double raw_rms = depthRms(front_raw), smooth_rms = depthRms(front_smooth);
  EXPECT_NEAR(raw_rms, sigma, 0.1 * sigma);
  EXPECT_LT(smooth_rms, raw_rms / 2.5) << "32 neighbours should divide the noise by about 5";
  // No point lands in the 10 cm gap between the surfaces.
  int in_gap = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f ray = smooth[i].normalized();
    const double front = 0.8 / (ray.z() - 0.3 * ray.x());
    const double d = smooth[i].norm() - front;
    in_gap += d > 0.03 && d < 0.07;
  }
  EXPECT_LT(in_gap, int(pts.size() / 200));
}

TEST(Features, VeilPointsLieAlongTheRays) {
  // A plane facing the sensor, and a veil of mixed pixels that runs along the rays from its edge.
  Points3f pts, normals;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      pts.emplace_back(i * 0.004f, j * 0.004f, 0.6f);
      normals.emplace_back(0.f, 0.f, -1.f);
    }
  const std::size_t surface = pts.size();
  for (int k = 1; k <= 20; ++k)
    for (int j = 0; j < 20; ++j) {
      const Eigen::Vector3f on_edge(0.08f, j * 0.004f, 0.6f);
      pts.push_back(on_edge * (1.f + 0.01f * k));           // along the ray through the edge
      normals.emplace_back(Eigen::Vector3f(1.f, 0.f, -0.08f / 0.6f).normalized());  // perpendicular to it
    }
  normals.emplace_back(std::nanf(""), 0.f, 0.f);
  pts.emplace_back(0.f, 0.f, 0.6f);
  const std::vector<char> veil = markVeilPoints(pts, normals, Eigen::Vector3f::Zero(), 0.1f);
  ASSERT_EQ(veil.size(), pts.size());
  for (std::size_t i = 0; i < surface; ++i) EXPECT_FALSE(veil[i]) << i;
  for (std::size_t i = surface; i + 1 < pts.size(); ++i) EXPECT_TRUE(veil[i]) << i;
  EXPECT_FALSE(veil.back()) << "a point without a normal is not judged";
}

TEST(Features, TheMedianRatioRemovesAVeilThatTheDeviationTestKeeps) {
  // A 4 mm grid (a voxel-filtered surface seen from 0.6 m) and, behind one edge, a tenth as many scattered
  // returns spread over 30 cm along the rays of a 2-pixel band, as a time-of-flight camera's mixed pixels are
  // (about one per millimetre of edge): they widen the deviation of the k-NN distance until mean + 2 sigma lets
  // many of them through.
  Points3f pts;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) pts.emplace_back(i * 0.004f, j * 0.004f, 0.6f);
  const std::size_t surface = pts.size();
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> along(0.005f, 0.3f), across(0.f, 0.156f), band(0.157f, 0.159f);
  std::vector<float> behind;  // of each veil point [m]
  for (int k = 0; k < 150; ++k) {
    behind.push_back(along(rng));
    pts.push_back(Eigen::Vector3f(band(rng), across(rng), 0.6f) * (1.f + behind.back() / 0.6f));
  }
  // Veil points more than 5 cm behind the edge that a test keeps (those nearer are close to the surface anyway).
  const auto farVeilKept = [&](const std::vector<char>& outlier) {
    std::size_t kept = 0;
    for (std::size_t i = surface; i < pts.size(); ++i) kept += !outlier[i] && behind[i - surface] > 0.05f;
    return kept;
  };
  const auto surfaceLost = [&](const std::vector<char>& outlier) {
    return std::size_t(std::count(outlier.begin(), outlier.begin() + long(surface), 1));
  };
  const std::vector<char> deviation = markStatisticalOutliers(pts, 20, 2.f);
  const std::vector<char> median = markStatisticalOutliers(pts, 20, 2.f, {}, pts.size(), 3.f);
  EXPECT_GT(farVeilKept(deviation), 15u) << "the deviation test alone keeps some of the far veil";
  EXPECT_LT(farVeilKept(median), 4u) << "the median ratio removes nearly all of it";
  EXPECT_EQ(surfaceLost(median), surfaceLost(deviation)) << "and no more of the surface";
}

}  // namespace
}  // namespace objrec
