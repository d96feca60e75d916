// Stereo cylinder fits (seed 000 section 3.4): eq. 6-8 on hand-checkable cases, RANSAC / PSO / DE on generated
// pipes with known truth, determinism, bad input, a known radius, and PCL's stereo cloud of a mug on a table
// against the cylinder PCL's tutorial reports and PCL's own fit in the same run.
#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/underwater/cylinder_fit.hpp"
#include "objrec/underwater/pcl_cylinder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

using namespace objrec;
using namespace objrec::underwater;

namespace {

constexpr double kDeg = M_PI / 180;

const CylinderMethod kMethods[] = {CylinderMethod::Ransac, CylinderMethod::Pso, CylinderMethod::De};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Cloud3f normalsOf(const Cloud3f& p, const CylinderFitConfig& c) {
  return estimateNormals(p, float(c.common.normal_radius), Eigen::Vector3f::Zero());
}

template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

}  // namespace

TEST(CylinderDistance, Eq6To8OnAHandCase) {
  const Cylinder c{Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 2), 1.0};  // axis z (not unit: eq. 6 divides by |d|)
  const Eigen::Vector3d p(2, 0, 5);
  EXPECT_NEAR(euclideanDistance(c, p), 1.0, 1e-12);
  EXPECT_NEAR(euclideanDistance(c, Eigen::Vector3d(0.5, 0, -3)), 0.5, 1e-12);
  EXPECT_NEAR(normalDistance(c, p, Eigen::Vector3d(1, 0, 0)), 0.0, 1e-7);
  EXPECT_NEAR(normalDistance(c, p, Eigen::Vector3d(-3, 0, 0)), 0.0, 1e-7);  // min(alpha, pi - alpha): the sign does not matter
  EXPECT_NEAR(normalDistance(c, p, Eigen::Vector3d(0, 1, 0)), M_PI / 2, 1e-12);
  EXPECT_NEAR(normalDistance(c, p, Eigen::Vector3d(1, 1, 0)), M_PI / 4, 1e-12);
  EXPECT_NEAR(weightedDistance(c, p, Eigen::Vector3d(1, 1, 0), 0.25), 0.25 * 1.0 + 0.75 * M_PI / 4, 1e-12);
  EXPECT_NEAR(axisAngle(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, -1)), M_PI / 4, 1e-12);
  EXPECT_NEAR(axisOffset(c, Cylinder{Eigen::Vector3d(3, 4, 0), Eigen::Vector3d::UnitZ(), 1}, Eigen::Vector3d(0, 0, 7)), 5.0, 1e-12);
}

TEST(CylinderFit, NoiselessPipeIsFoundByEveryMethod) {
  SyntheticCylinderParams sp;
  sp.disparity_sigma_px = 0;
  sp.outlier_share = 0;
  sp.points = 5000;
  const CylinderFitConfig cfg;
  for (unsigned seed : {11u, 12u, 13u}) {
    const auto sc = makeSyntheticCylinder(sp, seed);
    ASSERT_EQ(sc.points.size(), 5000u);
    const Cloud3f n = normalsOf(sc.points, cfg);
    for (CylinderMethod m : kMethods) {
      const CylinderFit f = fitCylinder(sc.points, n, m, cfg);
      SCOPED_TRACE(std::string(toString(m)) + " seed " + std::to_string(seed));
      EXPECT_TRUE(f.valid) << f.reason;
      EXPECT_NEAR(f.cylinder.radius, sc.truth.radius, 0.5e-3);
      EXPECT_LT(axisAngle(f.cylinder.direction, sc.truth.direction), 0.5 * kDeg);
      EXPECT_LT(axisOffset(f.cylinder, sc.truth, sc.truth.point), 1e-3);
      EXPECT_GT(f.inlier_share, 0.95);
      EXPECT_LT(f.rms, 0.2e-3);
      EXPECT_GT(f.iterations, 0);
      EXPECT_GT(f.evaluations, 0);
    }
  }
}

TEST(CylinderFit, SameCloudSameFitAndTheSeedMatters) {
  const auto sc = makeSyntheticCylinder(SyntheticCylinderParams{}, 5);
  const auto again = makeSyntheticCylinder(SyntheticCylinderParams{}, 5);
  ASSERT_EQ(sc.points, again.points);
  CylinderFitConfig cfg;
  const Cloud3f n = normalsOf(sc.points, cfg);
  for (CylinderMethod m : kMethods) {
    const CylinderFit a = fitCylinder(sc.points, n, m, cfg), b = fitCylinder(sc.points, n, m, cfg);
    EXPECT_EQ(a.cylinder.point, b.cylinder.point) << toString(m);
    EXPECT_EQ(a.cylinder.direction, b.cylinder.direction) << toString(m);
    EXPECT_EQ(a.cylinder.radius, b.cylinder.radius) << toString(m);
    EXPECT_EQ(a.inliers, b.inliers) << toString(m);
    CylinderFitConfig other = cfg;
    other.common.seed = 77;
    const CylinderFit c = fitCylinder(sc.points, n, m, other);
    EXPECT_NE(c.cylinder.point, a.cylinder.point) << toString(m) << ": another seed should draw other samples";
  }
}

TEST(CylinderFit, BadInputIsRefusedByName) {
  const CylinderFitConfig cfg;
  EXPECT_NE(errorOf([&] { fitCylinder({}, {}, CylinderMethod::Ransac, cfg); }).find("empty"), std::string::npos);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Cloud3f nans(500, Eigen::Vector3f(nan, nan, nan));
  for (CylinderMethod m : kMethods)
    EXPECT_NE(errorOf([&] { fitCylinder(nans, {}, m, cfg); }).find("only 0 of 500 points are finite"), std::string::npos);
  const Cloud3f few = {{0, 0, 1}, {0.01f, 0, 1}, {0, 0.01f, 1}};
  EXPECT_NE(errorOf([&] { fitCylinder(few, {}, CylinderMethod::De, cfg); }).find("at least 20"), std::string::npos);
  EXPECT_NE(errorOf([&] { fitCylinder(few, Cloud3f(2), CylinderMethod::Pso, cfg); }).find("2 normals for 3 points"), std::string::npos);
  EXPECT_NE(errorOf([&] { fitCylinderPcl(few, Cloud3f(2), cfg); }).find("2 normals for 3 points"), std::string::npos);
  EXPECT_NE(errorOf([&] { fitCylinderPcl(nans, nans, cfg); }).find("only 0"), std::string::npos);
  CylinderFitConfig bad = cfg;
  bad.common.weight = 1.5;
  EXPECT_NE(errorOf([&] { fitCylinder(few, {}, CylinderMethod::Ransac, bad); }).find("weight"), std::string::npos);
  EXPECT_NE(errorOf([&] { fitCylinder(few, {}, CylinderMethod::Ransac, cfg, -0.05); }).find("known radius"), std::string::npos);

  // NaN points among good ones are dropped and counted; the fit still finds the pipe.
  SyntheticCylinderParams sp;
  sp.points = 4000;
  auto sc = makeSyntheticCylinder(sp, 3);
  const std::size_t good = sc.points.size();
  for (int i = 0; i < 1000; ++i) sc.points.insert(sc.points.begin() + i * 3, Eigen::Vector3f(nan, 0, 1));
  const CylinderFit f = fitCylinder(sc.points, {}, CylinderMethod::Ransac, cfg);
  EXPECT_EQ(f.dropped + f.points, good + 1000);
  EXPECT_GE(f.dropped, 1000u);
  EXPECT_TRUE(f.valid) << f.reason;
  EXPECT_GT(f.ms_normals, 0) << "the normals were estimated and timed apart";
  EXPECT_NEAR(f.cylinder.radius, sc.truth.radius, 3e-3);
}

TEST(CylinderFit, KnownRadiusNarrowsTheSearchAndIsChecked) {
  const auto sc = makeSyntheticCylinder(SyntheticCylinderParams{}, 8);
  const CylinderFitConfig cfg;
  const Cloud3f n = normalsOf(sc.points, cfg);
  for (CylinderMethod m : kMethods) {
    const CylinderFit f = fitCylinder(sc.points, n, m, cfg, sc.truth.radius);
    EXPECT_TRUE(f.valid && f.radius_ok) << toString(m) << ": " << f.reason;
    EXPECT_NEAR(f.cylinder.radius, sc.truth.radius, cfg.common.radius_tolerance);
    // Told twice the radius, the fit cannot agree with the cloud: not valid, and it says why.
    const CylinderFit w = fitCylinder(sc.points, n, m, cfg, 2 * sc.truth.radius);
    EXPECT_FALSE(w.valid && w.radius_ok) << toString(m);
    EXPECT_FALSE(w.valid) << toString(m);
    EXPECT_FALSE(w.reason.empty());
  }
}

// The issue's targets on generated pipes (radius 40-60 mm at 1-2 m, stereo noise growing with z^2, 10 % outliers):
// radius error median <= 3 mm, axis angle median <= 2 degrees. Seeds 2000+ were not used to choose any setting.
TEST(CylinderFit, GeneratedPipesMeetTheIssueTargets) {
  SyntheticCylinderParams sp;
  sp.points = 5000;  // a smaller cloud than the bench's 20k keeps the test short; the noise per point is the same
  const CylinderFitConfig cfg;
  for (CylinderMethod m : kMethods) {
    std::vector<double> r_err, a_err;
    for (unsigned seed = 2000; seed < 2010; ++seed) {
      const auto sc = makeSyntheticCylinder(sp, seed);
      const CylinderFit f = fitCylinder(sc.points, normalsOf(sc.points, cfg), m, cfg);
      r_err.push_back(std::abs(f.cylinder.radius - sc.truth.radius) * 1e3);
      a_err.push_back(axisAngle(f.cylinder.direction, sc.truth.direction) / kDeg);
    }
    std::printf("%-6s radius error median %.2f mm, axis error median %.2f deg (10 clouds of 5k points)\n", toString(m), median(r_err),
                median(a_err));
    EXPECT_LE(median(r_err), 3.0) << toString(m);
    EXPECT_LE(median(a_err), 2.0) << toString(m);
  }
}

// PCL's stereo cloud of a mug on a table, as PCL's cylinder tutorial runs it: z in (0, 1.5], normals, the table
// plane removed, then the cylinder. The tutorial reports point (0.0452, 0.0925, 0.7902), direction (0.2050,
// -0.7216, -0.6612), radius 39.64 mm; PCL's own fit in this run (same cloud, same normals) is the second
// reference. The tutorial's axis is 13 degrees from PCL's fit here (with the tutorial's 5 cm threshold too) and
// from the table's normal, which a standing mug's axis follows: it is held to 15 degrees, PCL's to 1 degree, the
// table normal to 3 degrees, the radius to 2 mm of the tutorial's and 0.5 mm of PCL's.
TEST(CylinderFitMug, EveryMethodAgreesWithPclOnTheMug) {
  const std::string path = std::string(OBJREC_SHARED_DATA) + "/pcl/table_scene_mug_stereo_textured.pcd";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const PointCloud cloud = loadCloud(path);
  Cloud3f pts;
  for (const auto& p : cloud.points)
    if (p.allFinite() && p.z() > 0 && p.z() <= 1.5f) pts.push_back(p);
  CylinderFitConfig cfg;
  Cloud3f n = normalsOf(pts, cfg);
  Eigen::Vector4d plane;
  const auto keep = removeDominantPlane(pts, n, 0.03, 0.1, 100, &plane);
  Cloud3f p2, n2;
  for (auto i : keep) {
    p2.push_back(pts[i]);
    n2.push_back(n[i]);
  }
  ASSERT_GT(p2.size(), 5000u);
  const Cylinder tutorial{{0.0452105, 0.0924601, 0.790215}, Eigen::Vector3d(0.20495, -0.721649, -0.661225).normalized(), 0.0396354};
  const CylinderFit pcl = fitCylinderPcl(p2, n2, cfg);
  ASSERT_TRUE(pcl.valid) << pcl.reason;
  EXPECT_NEAR(pcl.cylinder.radius, tutorial.radius, 2e-3);
  std::printf("pcl    r %.2f mm, axis %.2f deg from the tutorial's, %.1f mm apart, %.1f %% inliers, %.1f ms\n", pcl.cylinder.radius * 1e3,
              axisAngle(pcl.cylinder.direction, tutorial.direction) / kDeg, axisOffset(pcl.cylinder, tutorial, pcl.cylinder.point) * 1e3,
              100 * pcl.inlier_share, pcl.ms_fit);
  const Eigen::Vector3d table = plane.head<3>().normalized();
  for (CylinderMethod m : kMethods) {
    const CylinderFit f = fitCylinder(p2, n2, m, cfg);
    SCOPED_TRACE(toString(m));
    std::printf("%-6s r %.2f mm, axis %.2f deg from the tutorial's (%.2f from PCL's, %.2f from the table normal), %.1f mm apart, "
                "%.1f %% inliers, %.1f ms\n",
                toString(m), f.cylinder.radius * 1e3, axisAngle(f.cylinder.direction, tutorial.direction) / kDeg,
                axisAngle(f.cylinder.direction, pcl.cylinder.direction) / kDeg, axisAngle(f.cylinder.direction, table) / kDeg,
                axisOffset(f.cylinder, tutorial, f.cylinder.point) * 1e3, 100 * f.inlier_share, f.ms_fit);
    ASSERT_TRUE(f.valid) << f.reason;
    EXPECT_NEAR(f.cylinder.radius, tutorial.radius, 2e-3);
    EXPECT_NEAR(f.cylinder.radius, pcl.cylinder.radius, 0.5e-3);
    EXPECT_LT(axisAngle(f.cylinder.direction, tutorial.direction), 15 * kDeg);
    EXPECT_LT(axisAngle(f.cylinder.direction, pcl.cylinder.direction), 1 * kDeg);
    EXPECT_LT(axisAngle(f.cylinder.direction, table), 3 * kDeg);
    EXPECT_LT(axisOffset(f.cylinder, tutorial, f.cylinder.point), 6e-3);
    EXPECT_LT(axisOffset(f.cylinder, pcl.cylinder, f.cylinder.point), 2e-3);
    EXPECT_GT(f.inlier_share, 0.2);
  }
}

// The masked cloud of issue 11: the mug's pixels of the organized 640x480 cloud (those within 8 cm of the tutorial's
// axis point, as a detection's mask would give them), no table removal; the table points left in it are outliers.
TEST(CylinderFitMug, TheMaskedCloudGivesTheSameMug) {
  const std::string path = std::string(OBJREC_SHARED_DATA) + "/pcl/table_scene_mug_stereo_textured.pcd";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  const PointCloud cloud = loadCloud(path);
  ASSERT_TRUE(cloud.organized());
  const Eigen::Vector3f centre(0.0452105f, 0.0924601f, 0.790215f);
  Cloud3f masked;
  for (const auto& p : cloud.points)
    if (p.allFinite() && (p - centre).norm() < 0.08f) masked.push_back(p);
  ASSERT_GT(masked.size(), 3000u);
  const CylinderFitConfig cfg;
  const Cloud3f n = normalsOf(masked, cfg);
  const CylinderFit pcl = fitCylinderPcl(masked, n, cfg);
  for (CylinderMethod m : kMethods) {
    const CylinderFit f = fitCylinder(masked, n, m, cfg);
    std::printf("masked %-6s r %.2f mm, %.2f deg from PCL's axis, %.1f %% of %zu points inliers, %.1f ms (PCL r %.2f mm, %.1f ms)\n",
                toString(m), f.cylinder.radius * 1e3, axisAngle(f.cylinder.direction, pcl.cylinder.direction) / kDeg,
                100 * f.inlier_share, f.points, f.ms_fit, pcl.cylinder.radius * 1e3, pcl.ms_fit);
    EXPECT_TRUE(f.valid) << toString(m) << ": " << f.reason;
    EXPECT_NEAR(f.cylinder.radius, 0.0396354, 2e-3) << toString(m);
    EXPECT_LT(axisAngle(f.cylinder.direction, pcl.cylinder.direction), 1 * kDeg) << toString(m);
  }
}
