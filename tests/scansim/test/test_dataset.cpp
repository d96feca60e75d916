// Whole datasets from small test meshes: the folder layout, the tables, the poses against the geometry, the
// occluders' hidden shares, byte-identical output on 1 and 2 threads, and objrec's own dataset reader.
#include "test_util.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/eval/dataset.hpp"
#include "objrec/eval/evaluate.hpp"
#include "objrec/scansim/dataset.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

namespace objrec::scansim {
namespace {

namespace fs = std::filesystem;

ScanSpec smallSpec(const fs::path& meshes) {
  ScanSpec s = presetSpec("tiny");
  s.meshes_dir = meshes.string();
  s.objects = {"cube", "slab", "ball"};
  s.unknown = {"rod"};
  return s;
}

/// Every regular file below `dir`, relative path -> content.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = test::readFile(e.path());
  return files;
}

/// Distance of an object-frame point to the surface of an axis-aligned box of half-sizes h centred at the origin.
float boxSurfaceDistance(const Eigen::Vector3f& p, const Eigen::Vector3f& h) {
  const Eigen::Vector3f q = p.cwiseAbs() - h;
  const float outside = q.cwiseMax(0.f).norm();
  const float inside = std::min(q.maxCoeff(), 0.f);
  return outside > 0 ? outside : -inside;
}

class scansimDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir("scansim-ds");
    test::writeTestMeshes(dir_->path() / "meshes");
    summary_ = generateScanDataset(smallSpec(dir_->path() / "meshes"), (dir_->path() / "out").string());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path out() { return dir_->path() / "out"; }
  static fs::path meshes() { return dir_->path() / "meshes"; }
  static test::TempDir* dir_;
  static ScanSummary summary_;
};
test::TempDir* scansimDataset::dir_ = nullptr;
ScanSummary scansimDataset::summary_;

TEST_F(scansimDataset, WritesTheDatasetLayout) {
  EXPECT_EQ(summary_.model_views, 6u);
  EXPECT_EQ(summary_.queries, 12u);
  EXPECT_EQ(summary_.unknown_queries, 2u);  // round(12 x 0.143)
  EXPECT_EQ(summary_.occluded_queries, 4u);  // round(12 x 0.3)
  for (const char* o : {"cube", "slab", "ball"})
    for (const char* v : {"view_00.pcd", "view_01.pcd"}) EXPECT_TRUE(fs::exists(out() / "models" / o / v)) << o << "/" << v;
  EXPECT_FALSE(fs::exists(out() / "models" / "rod"));
  const auto truth = test::readCsv(out() / "queries.csv");
  ASSERT_EQ(truth.size(), 13u);
  EXPECT_EQ(truth[0], (std::vector<std::string>{"id", "object", "tx", "ty", "tz", "qx", "qy", "qz", "qw"}));
  for (std::size_t k = 1; k < truth.size(); ++k) {
    EXPECT_TRUE(fs::exists(out() / "queries" / (truth[k][0] + ".pcd")));
    EXPECT_GE(std::stod(truth[k][8]), 0.0) << "canonical quaternion sign";
  }
  const auto meta = test::readCsv(out() / "meta.csv");
  ASSERT_EQ(meta.size(), 13u);
  EXPECT_EQ(meta[0], (std::vector<std::string>{"id", "object", "shape", "sensor", "water", "distance_m", "occluder",
                                                "hidden_share", "points"}));
  const nlohmann::json j = nlohmann::json::parse(test::readFile(out() / "dataset.json"));
  ASSERT_TRUE(j.contains("crop_box"));
  EXPECT_EQ(j["crop_box"].size(), 6u);
  EXPECT_EQ(j["objects"]["rod"]["enrolled"], false);
  EXPECT_EQ(j["objects"]["cube"]["symmetry"], "unknown");
  EXPECT_EQ(j["generator"]["tool"], "objrec-scansim");
  // The cube's largest extent is drawn in [0.10, 0.30] m.
  const double extent = j["objects"]["cube"]["extent_m"][0];
  EXPECT_GE(extent, 0.1);
  EXPECT_LE(extent, 0.3);
}

TEST_F(scansimDataset, QueriesAndTablesAgree) {
  const auto truth = test::readCsv(out() / "queries.csv");
  const auto meta = test::readCsv(out() / "meta.csv");
  std::size_t occluded = 0;
  for (std::size_t k = 1; k < meta.size(); ++k) {
    SCOPED_TRACE(meta[k][0]);
    EXPECT_EQ(meta[k][0], truth[k][0]);
    EXPECT_EQ(meta[k][1], truth[k][1]);
    EXPECT_EQ(meta[k][1] == "unknown", meta[k][2] == "rod");
    EXPECT_EQ(meta[k][3], "tof");
    EXPECT_EQ(meta[k][4], "none");
    const double distance = std::stod(meta[k][5]);
    EXPECT_GE(distance, 0.4 - 1e-4);
    EXPECT_LE(distance, 1.2 + 1e-4);
    const double hidden = std::stod(meta[k][7]);
    if (meta[k][6] != "none") {
      ++occluded;
      EXPECT_TRUE(meta[k][6] == "box" || meta[k][6] == "cylinder" || meta[k][6] == "sphere");
      EXPECT_GE(hidden, 0.1 - 1e-3);
      EXPECT_LE(hidden, 0.5 + 1e-3);
    } else {
      EXPECT_EQ(hidden, 0.0);
    }
    const PointCloud cloud = loadCloud((out() / "queries" / (meta[k][0] + ".pcd")).string());
    EXPECT_EQ(cloud.points.size(), std::stoul(meta[k][8]));
    EXPECT_GE(cloud.points.size(), 300u);
  }
  EXPECT_EQ(occluded, 4u);
}

TEST_F(scansimDataset, CubeQueriesAndViewsLieOnTheCubeUnderTheirPoses) {
  const nlohmann::json j = nlohmann::json::parse(test::readFile(out() / "dataset.json"));
  const Eigen::Vector3f half = 0.5f * Eigen::Vector3f(j["objects"]["cube"]["extent_m"][0].get<float>(),
                                                      j["objects"]["cube"]["extent_m"][1].get<float>(),
                                                      j["objects"]["cube"]["extent_m"][2].get<float>());
  const auto truth = test::readCsv(out() / "queries.csv");
  const auto meta = test::readCsv(out() / "meta.csv");
  std::size_t checked = 0;
  for (std::size_t k = 1; k < truth.size(); ++k) {
    if (truth[k][1] != "cube" || meta[k][6] != "none") continue;
    Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
    T.translation() = Eigen::Vector3f(std::stof(truth[k][2]), std::stof(truth[k][3]), std::stof(truth[k][4]));
    T.linear() = Eigen::Quaternionf(std::stof(truth[k][8]), std::stof(truth[k][5]), std::stof(truth[k][6]), std::stof(truth[k][7]))
                     .normalized()
                     .toRotationMatrix();
    const PointCloud cloud = loadCloud((out() / "queries" / (truth[k][0] + ".pcd")).string());
    std::vector<float> d;
    for (const auto& p : cloud.points) d.push_back(boxSurfaceDistance(T.inverse() * p, half));
    std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
    EXPECT_LT(d[d.size() / 2], 0.004f) << truth[k][0];
    ++checked;
  }
  EXPECT_GE(checked, 1u);
  for (const char* v : {"view_00.pcd", "view_01.pcd"}) {
    const PointCloud view = loadCloud((out() / "models" / "cube" / v).string());
    ASSERT_GT(view.points.size(), 1000u);
    std::vector<float> d;
    for (const auto& p : view.points) d.push_back(boxSurfaceDistance(p, half));
    std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
    EXPECT_LT(d[d.size() / 2], 0.003f) << v;
    ASSERT_TRUE(view.sensor_origin.has_value());
    EXPECT_GE(view.sensor_origin->norm(), 0.5f - 1e-3f);
    EXPECT_LE(view.sensor_origin->norm(), 0.7f + 1e-3f);
  }
}

TEST_F(scansimDataset, TheReferenceSurfaceIsTheCubeAndSetsTheEvaluatorsGeometry) {
  const nlohmann::json j = nlohmann::json::parse(test::readFile(out() / "dataset.json"));
  const Eigen::Vector3f extent(j["objects"]["cube"]["extent_m"][0].get<float>(),
                               j["objects"]["cube"]["extent_m"][1].get<float>(),
                               j["objects"]["cube"]["extent_m"][2].get<float>());
  const PointCloud reference = loadCloud((out() / "reference" / "cube.pcd").string());
  ASSERT_GE(reference.points.size(), 19990u);
  for (const auto& p : reference.points) ASSERT_LT(boxSurfaceDistance(p, 0.5f * extent), 1e-4f);
  EXPECT_FALSE(fs::exists(out() / "reference" / "rod.pcd")) << "unknown objects have no reference";
  // The evaluator takes the diameter from it: the box's diagonal, not the views' (noisier, partial) points.
  const eval::Dataset ds = eval::loadDataset(out().string());
  const auto geometry = eval::loadGeometries(ds, eval::SymmetryParams{});
  const eval::ObjectGeometry& cube = geometry.at("cube");
  EXPECT_EQ(cube.points_source, "reference/cube.pcd");
  EXPECT_NEAR(cube.diameter, extent.norm(), 0.01 * extent.norm());
}

TEST_F(scansimDataset, ObjrecsDatasetReaderReadsIt) {
  const eval::Dataset ds = eval::loadDataset(out().string());
  EXPECT_EQ(ds.queries.size(), 12u);
  EXPECT_EQ(ds.instanceCount(), 12u);
  EXPECT_EQ(ds.objectNames(), (std::vector<std::string>{"ball", "cube", "slab"}));
  for (const auto& [name, views] : ds.models) EXPECT_EQ(views.size(), 2u) << name;
  ASSERT_TRUE(ds.crop_box.has_value());
  std::size_t unknown = 0;
  for (const auto& q : ds.queries) {
    ASSERT_EQ(q.truth.size(), 1u);
    EXPECT_TRUE(q.truth[0].pose.has_value());
    unknown += q.truth[0].object == "unknown";
  }
  EXPECT_EQ(unknown, 2u);
}

TEST_F(scansimDataset, SameSeedGivesIdenticalFilesOnOneAndTwoThreads) {
  const fs::path again = dir_->path() / "again";
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    generateScanDataset(smallSpec(meshes()), again.string());
  }
  EXPECT_EQ(snapshot(out()), snapshot(again));
  // Another seed gives other poses.
  ScanSpec other = smallSpec(meshes());
  other.seed = 2;
  other.queries = 3;
  generateScanDataset(other, (dir_->path() / "other").string());
  EXPECT_NE(test::readFile(dir_->path() / "other" / "queries" / "q0001.pcd"), test::readFile(out() / "queries" / "q0001.pcd"));
}

TEST(scansimDatasetErrors, MissingMeshesAndBadSettingsAreNamed) {
  test::TempDir dir("scansim-err");
  test::writeTestMeshes(dir.path() / "meshes");
  ScanSpec s = smallSpec(dir.path() / "meshes");
  s.objects = {"cube", "teapot"};
  try {
    generateScanDataset(s, dir.file("out"));
    FAIL() << "no error for a missing mesh";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NotFound);
    EXPECT_NE(std::string(e.what()).find("teapot"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("fetch-meshes.sh"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(dir.path() / "out")) << "nothing is written before the meshes are found";
  s = smallSpec(dir.path() / "meshes");
  s.sensor = "lidar";
  EXPECT_THROW(validateSpec(s), Error);
  EXPECT_THROW(presetSpec("huge"), Error);
  for (const auto& name : presetNames()) EXPECT_NO_THROW(validateSpec(presetSpec(name))) << name;
}

TEST(scansimDatasetErrors, TheModelFilterThinsTheModelViewsOnly) {
  test::TempDir dir("scansim-filter");
  test::writeTestMeshes(dir.path() / "meshes");
  ScanSpec s = smallSpec(dir.path() / "meshes");
  s.objects = {"slab"};
  s.unknown = {};
  s.queries = 2;
  s.views = 1;
  generateScanDataset(s, dir.file("raw"));
  s.model_filter = "edges";
  generateScanDataset(s, dir.file("edges"));
  const auto raw = loadCloud(dir.file("raw/models/slab/view_00.pcd")), edges = loadCloud(dir.file("edges/models/slab/view_00.pcd"));
  EXPECT_LT(edges.points.size(), raw.points.size());
  EXPECT_GT(edges.points.size(), raw.points.size() / 2);
  EXPECT_EQ(test::readFile(dir.path() / "raw" / "queries" / "q0001.pcd"), test::readFile(dir.path() / "edges" / "queries" / "q0001.pcd"));
}

// A sheet seen edge-on gives structured light no return at all: every model view still holds some surface
// (the camera is tilted about the object until it does).
TEST(scansimDatasetErrors, EveryModelViewOfASheetHoldsSurface) {
  test::TempDir dir("scansim-sheet");
  fs::create_directories(dir.path() / "meshes");
  test::writeOff(dir.path() / "meshes" / "sheet.off", test::scaled(unitBox(), {1.f, 1.f, 0.002f}));
  ScanSpec s = presetSpec("tiny");
  s.meshes_dir = (dir.path() / "meshes").string();
  s.objects = {"sheet"};
  s.unknown = {};
  s.sensor = "structured";
  s.queries = 1;
  s.views = 24;
  generateScanDataset(s, dir.file("out"));
  for (int v = 0; v < s.views; ++v) {
    char name[32];
    std::snprintf(name, sizeof name, "view_%02d.pcd", v);
    const auto view = loadCloud(dir.file(std::string("out/models/sheet/") + name));
    EXPECT_GE(view.points.size(), 100u) << name;
  }
}

TEST(scansimDatasetErrors, StructuredWaterDatasetWithOccludersOnly) {
  test::TempDir dir("scansim-sw");
  test::writeTestMeshes(dir.path() / "meshes");
  ScanSpec s = smallSpec(dir.path() / "meshes");
  s.sensor = "structured";
  s.water = "water2";
  s.queries = 5;
  s.views = 1;
  s.occluder_fraction = 1.0;
  const ScanSummary summary = generateScanDataset(s, dir.file("out"));
  EXPECT_EQ(summary.occluded_queries, 5u);
  const auto meta = test::readCsv(dir.path() / "out" / "meta.csv");
  ASSERT_EQ(meta.size(), 6u);
  for (std::size_t k = 1; k < meta.size(); ++k) {
    EXPECT_EQ(meta[k][3], "structured");
    EXPECT_EQ(meta[k][4], "water2");
    EXPECT_NE(meta[k][6], "none");
  }
}

}  // namespace
}  // namespace objrec::scansim
