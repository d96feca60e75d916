// Whole datasets: layout and tables as in docs/dataset-format.md, ground truth that really lines the model views up
// with the queries, unknown objects without models, determinism, presets.
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/pcd_writer.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "test_util.hpp"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

namespace objrec::datagen {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

DatasetSpec smallSpec() {
  DatasetSpec s = presetSpec("test-small");
  s.seed = 5;
  return s;
}

Eigen::Isometry3f rowPose(const std::vector<std::string>& r) {
  PoseTQ p;
  p.t = Eigen::Vector3d(std::stod(r[2]), std::stod(r[3]), std::stod(r[4]));
  p.q = Eigen::Quaterniond(std::stod(r[8]), std::stod(r[5]), std::stod(r[6]), std::stod(r[7]));
  return toIsometry(p).cast<float>();
}

TEST(datagenDataset, TestSmallHasTheDocumentedLayout) {
  TempDir dir("layout");
  const DatasetSpec spec = smallSpec();
  const DatasetSummary sum = generateDataset(spec, dir.str());
  EXPECT_EQ(sum.model_views, spec.objects.size() * std::size_t(spec.views));
  EXPECT_EQ(sum.isolated_queries, std::size_t(spec.queries));
  EXPECT_EQ(sum.scenes, std::size_t(spec.scenes));
  EXPECT_GT(sum.unknown_queries, 0u);

  // models/: one folder per enrolled object with `views` clouds; none for unknown objects.
  std::set<std::string> folders;
  for (const auto& e : fs::directory_iterator(dir.path() / "models")) folders.insert(e.path().filename().string());
  EXPECT_EQ(folders, std::set<std::string>(spec.objects.begin(), spec.objects.end()));
  for (const auto& u : spec.unknown) EXPECT_FALSE(fs::exists(dir.path() / "models" / u)) << u;
  EXPECT_FALSE(fs::exists(dir.path() / "models" / "unknown"));
  for (const auto& o : spec.objects)
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.path() / "models" / o), fs::directory_iterator{}), spec.views);

  // queries.csv: exact header, one row per isolated query and per scene instance, a cloud for every id.
  const auto rows = test::readCsv(dir.path() / "queries.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows[0], (std::vector<std::string>{"id", "object", "tx", "ty", "tz", "qx", "qy", "qz", "qw"}));
  EXPECT_EQ(rows.size() - 1, sum.query_rows);
  std::map<std::string, std::vector<std::string>> by_id;
  std::size_t unknown_rows = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 9u);
    by_id[rows[i][0]].push_back(rows[i][1]);
    unknown_rows += rows[i][1] == "unknown";
    const std::string& obj = rows[i][1];
    EXPECT_TRUE(obj == "unknown" || folders.count(obj)) << obj;
    EXPECT_TRUE(fs::exists(dir.path() / "queries" / (rows[i][0] + ".pcd")));
    const Eigen::Isometry3f T = rowPose(rows[i]);
    EXPECT_GT(T.translation().z(), 0.3f);
    EXPECT_NEAR(Eigen::Quaternionf(T.rotation()).norm(), 1.f, 1e-5f);
  }
  EXPECT_GE(unknown_rows, sum.unknown_queries);
  EXPECT_EQ(by_id.size(), sum.isolated_queries + sum.scenes);
  std::size_t scene_ids = 0;
  for (const auto& [id, objects] : by_id) {
    if (id[0] != 's') {
      EXPECT_EQ(objects.size(), 1u) << id;
      continue;
    }
    ++scene_ids;
    EXPECT_GE(objects.size(), std::size_t(spec.scene.objects_min)) << id;
    EXPECT_LE(objects.size(), std::size_t(spec.scene.objects_max)) << id;
  }
  EXPECT_EQ(scene_ids, sum.scenes);

  // meta.csv has a row per queries.csv row; dataset.json's crop box holds every object centre.
  const auto meta = test::readCsv(dir.path() / "meta.csv");
  EXPECT_EQ(meta.size(), rows.size());
  EXPECT_EQ(meta[0][0], "id");
  const auto json = nlohmann::json::parse(test::readFile(dir.path() / "dataset.json"));
  ASSERT_TRUE(json.contains("crop_box"));
  const auto box = json["crop_box"].get<std::vector<double>>();
  ASSERT_EQ(box.size(), 6u);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const Eigen::Vector3f t = rowPose(rows[i]).translation();
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(t[k], box[k]);
      EXPECT_LT(t[k], box[k + 3]);
    }
  }
}

TEST(datagenDataset, CloudsAreReadableByTheCoreAndCarryTheViewpoint) {
  TempDir dir("pcd");
  DatasetSpec spec = smallSpec();
  spec.queries = 2;
  spec.scenes = 0;
  generateDataset(spec, dir.str());
  for (const auto& o : spec.objects)
    for (const auto& e : fs::directory_iterator(dir.path() / "models" / o)) {
      const PointCloud c = loadCloud(e.path().string());
      EXPECT_GT(c.size(), 500u);
      ASSERT_TRUE(c.sensor_origin.has_value()) << e.path();
      const float r = c.sensor_origin->norm();
      EXPECT_GE(r, spec.view_sphere.radius_min_m - 1e-4f);
      EXPECT_LE(r, spec.view_sphere.radius_max_m + 1e-4f);
      // Every point lies within the object's box plus the crop margin, and the view is of the camera's side.
      const Aabb b = bounds(c.points);
      EXPECT_LT(std::max(b.max.cwiseAbs().maxCoeff(), b.min.cwiseAbs().maxCoeff()), 0.5f * 0.3f + 0.021f);
      EXPECT_GT(centroid(c.points).dot(*c.sensor_origin), 0.f);
    }
  const PointCloud q = loadCloud((dir.path() / "queries" / "q0001.pcd").string());
  EXPECT_FALSE(q.sensor_origin.has_value()) << "query clouds are in the sensor frame: viewpoint at the origin";
}

TEST(datagenDataset, GroundTruthPoseLinesModelViewsUpWithTheQuery) {
  TempDir dir("gt");
  DatasetSpec spec = smallSpec();
  spec.noise = {"clean"};
  spec.views = 12;  // enough views that every part of the surface a query sees is in some view
  spec.frames = 1;
  spec.queries = 6;
  spec.unknown.clear();
  spec.scenes = 1;
  generateDataset(spec, dir.str());
  std::map<std::string, Points3f> models;
  for (const auto& o : spec.objects)
    for (const auto& e : fs::directory_iterator(dir.path() / "models" / o)) {
      const auto pts = loadCloud(e.path().string()).points;
      models[o].insert(models[o].end(), pts.begin(), pts.end());
    }
  const auto rows = test::readCsv(dir.path() / "queries.csv");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    SCOPED_TRACE(rows[i][0] + " " + rows[i][1]);
    Points3f model = models.at(rows[i][1]);
    transformInPlace(model, rowPose(rows[i]));
    const Points3f query = loadCloud((dir.path() / "queries" / (rows[i][0] + ".pcd")).string()).points;
    if (rows[i][0][0] == 'q') {
      // Isolated: nearly every query point has a model point within the 1 mm voxel spacing.
      EXPECT_LT(test::median(test::nearestDistances(query, model)), 0.002f);
    } else {
      // Scene: the scene points inside the object's box (above the table) lie on the posed model.
      const Eigen::Isometry3f T_object_sensor = rowPose(rows[i]).inverse();
      const Aabb box = meshBounds(makeShape(rows[i][1]));
      Points3f inside;
      for (const auto& p : query) {
        const Eigen::Vector3f q = T_object_sensor * p;
        if ((q.array() >= box.min.array()).all() && (q.array() <= box.max.array()).all() && q.z() > box.min.z() + 0.01f)
          inside.push_back(p);
      }
      EXPECT_GT(inside.size(), 300u);
      EXPECT_LT(test::median(test::nearestDistances(inside, model)), 0.002f);
    }
  }
}

TEST(datagenDataset, NoisyGroundTruthStillOverlapsWithinTheNoise) {
  TempDir dir("gtnoise");
  DatasetSpec spec = smallSpec();
  spec.views = 12;
  spec.queries = 4;
  spec.unknown.clear();
  spec.scenes = 0;
  generateDataset(spec, dir.str());
  const auto rows = test::readCsv(dir.path() / "queries.csv");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    Points3f model;
    for (const auto& e : fs::directory_iterator(dir.path() / "models" / rows[i][1])) {
      const auto pts = loadCloud(e.path().string()).points;
      model.insert(model.end(), pts.begin(), pts.end());
    }
    transformInPlace(model, rowPose(rows[i]));
    const Points3f query = loadCloud((dir.path() / "queries" / (rows[i][0] + ".pcd")).string()).points;
    EXPECT_LT(test::median(test::nearestDistances(query, model)), 0.004f) << rows[i][0];
  }
}

std::map<std::string, std::string> allFiles(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = test::readFile(e.path());
  return files;
}

TEST(datagenDataset, SameSeedGivesByteIdenticalOutputWhateverTheThreadCount) {
  TempDir a("det-a"), b("det-b"), c("det-c");
  DatasetSpec spec = smallSpec();
  spec.noise = {"stereo", "turbid2"};
  generateDataset(spec, a.str());
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);  // other schedule, same bytes
    generateDataset(spec, b.str());
  }
  spec.seed += 1;
  generateDataset(spec, c.str());
  const auto fa = allFiles(a.path()), fb = allFiles(b.path()), fc = allFiles(c.path());
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(fb.count(name) && fb.at(name) == bytes) << name;
  EXPECT_NE(fa.at("queries.csv"), fc.at("queries.csv"));
  EXPECT_NE(fa.at("models/mug/view_00.pcd"), fc.at("models/mug/view_00.pcd"));
}

TEST(datagenDataset, OnlyUnknownObjectsGiveOnlyUnknownQueriesAndNoModels) {
  TempDir dir("only-unknown");
  DatasetSpec spec = smallSpec();
  spec.objects.clear();
  spec.unknown = {"cup", "cone"};
  spec.queries = 4;
  spec.scenes = 1;
  const DatasetSummary sum = generateDataset(spec, dir.str());
  EXPECT_EQ(sum.isolated_queries, 4u);
  EXPECT_EQ(sum.unknown_queries, 4u);
  EXPECT_TRUE(fs::is_empty(dir.path() / "models"));
  const auto rows = test::readCsv(dir.path() / "queries.csv");
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(rows[i][1], "unknown");
}

TEST(datagenDataset, RefusesNonEmptyFolderUnlessOverwriting) {
  TempDir dir("force");
  DatasetSpec spec = smallSpec();
  spec.queries = 1;
  spec.scenes = 0;
  test::writeFile(dir.path() / "notes.txt", "keep me");
  try {
    generateDataset(spec, dir.str());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos);
  }
  fs::create_directories(dir.path() / "models" / "stale_object");
  generateDataset(spec, dir.str(), true);
  EXPECT_FALSE(fs::exists(dir.path() / "models" / "stale_object"));
  EXPECT_EQ(test::readFile(dir.path() / "notes.txt"), "keep me");
}

TEST(datagenDataset, BadSpecsAndNamesFailBeforeWriting) {
  TempDir dir("bad");
  DatasetSpec spec = smallSpec();
  spec.objects.push_back("teapot");
  try {
    generateDataset(spec, dir / "out");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::NotFound);
    EXPECT_NE(std::string(e.what()).find("teapot"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(dir.path() / "out"));
  spec = smallSpec();
  spec.unknown = {"mug"};  // also enrolled
  EXPECT_THROW(validateSpec(spec), Error);
  spec = smallSpec();
  spec.objects = {"Mug"};
  EXPECT_THROW(validateSpec(spec), Error);
  spec = smallSpec();
  spec.views = 0;
  EXPECT_THROW(validateSpec(spec), Error);
  spec = smallSpec();
  spec.noise = {"murky"};
  EXPECT_THROW(validateSpec(spec), Error);
  // A regular file where a folder should be: not writable, whoever runs the test.
  test::writeFile(dir.path() / "file", "x");
  try {
    generateDataset(smallSpec(), dir / "file/sub");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Io);
  }
}

TEST(datagenDataset, RealMeshesComeFromTheMeshesFolderScaledToHouseholdSize) {
  TempDir dir("meshes");
  fs::create_directories(dir.path() / "meshes");
  // A 2 x 1 x 1 box in "arbitrary units" as an OFF file.
  test::writeFile(dir.path() / "meshes" / "brick.off",
                  "OFF\n8 6 0\n0 0 0\n2 0 0\n2 1 0\n0 1 0\n0 0 1\n2 0 1\n2 1 1\n0 1 1\n"
                  "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n");
  DatasetSpec spec = smallSpec();
  spec.meshes_dir = (dir.path() / "meshes").string();
  spec.objects = {"brick", "mug"};
  spec.unknown = {"brick_v1"};
  const auto objects = resolveObjects(spec);
  ASSERT_EQ(objects.size(), 3u);
  const Aabb b = meshBounds(objects[0].mesh);
  EXPECT_GE(b.size().maxCoeff(), spec.mesh_size_min_m - 1e-6f);
  EXPECT_LE(b.size().maxCoeff(), spec.mesh_size_max_m + 1e-6f);
  EXPECT_NEAR(b.size().x(), 2 * b.size().y(), 1e-4f);
  EXPECT_LT(b.center().norm(), 1e-6f);
  EXPECT_FALSE(objects[2].enrolled);
  spec.queries = 3;
  spec.scenes = 1;
  generateDataset(spec, dir / "out");
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "models" / "brick" / "view_00.pcd"));
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "models" / "brick_v1"));
  spec.meshes_dir.clear();
  EXPECT_THROW(resolveObjects(spec), Error);
}

TEST(datagenDataset, PresetsHaveTheDocumentedSizes) {
  for (const auto& name : presetNames()) EXPECT_NO_THROW(validateSpec(presetSpec(name))) << name;
  EXPECT_THROW(presetSpec("huge"), Error);
  const DatasetSpec bench = presetSpec("benchmark");
  EXPECT_GE(bench.objects.size(), 10u);
  EXPECT_EQ(bench.views, 8);
  EXPECT_GE(bench.queries, 400);
  EXPECT_EQ(bench.unknown.size(), 4u);
  EXPECT_GT(bench.unknown_fraction * float(bench.queries), 20.f);
  const DatasetSpec big = presetSpec("benchmark-1000");
  const std::size_t views = big.objects.size() * std::size_t(big.views);
  EXPECT_GE(views, 900u);
  EXPECT_LE(views, 1200u);
  EXPECT_EQ(resolveObjects(big).size(), big.objects.size() + big.unknown.size());
  EXPECT_EQ(presetSpec("scenes").queries, 0);
  EXPECT_GT(presetSpec("scenes").scenes, 20);
  EXPECT_EQ(presetSpec("near-confusers").unknown, std::vector<std::string>{"cup"});
  const DatasetSpec wide = presetSpec("wide");  // the benchmark's objects, other views, distances and seed
  EXPECT_EQ(wide.objects, bench.objects);
  EXPECT_NE(wide.seed, bench.seed);
  EXPECT_LT(wide.view_sphere.elevation_min_deg, bench.view_sphere.elevation_min_deg);
  EXPECT_LT(wide.query_pose.distance_min_m, bench.query_pose.distance_min_m);
  EXPECT_GT(wide.query_pose.distance_max_m, bench.query_pose.distance_max_m);
  const DatasetSpec demo = presetSpec("demo");
  EXPECT_EQ(demo.objects.size(), 6u);
  EXPECT_EQ(demo.unknown.size(), 1u);
}

TEST(datagenDataset, PcdWriterRoundTripsThroughTheCoreReader) {
  TempDir dir("pcdw");
  const Points3f pts{{0.1f, 0.2f, 0.3f}, {-1.f, 0.5f, 2.f}};
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.translation() = Eigen::Vector3f(0.3f, -0.2f, 0.5f);
  T.linear() = Eigen::AngleAxisf(0.5f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  writePcdBinary(dir / "a.pcd", pts, T);
  const PointCloud c = loadCloud(dir / "a.pcd");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[1], pts[1]);
  ASSERT_TRUE(c.sensor_origin.has_value());
  EXPECT_LT((*c.sensor_origin - T.translation()).norm(), 1e-6f);
  EXPECT_NE(test::readFile(dir.path() / "a.pcd").find("VIEWPOINT 0.3 -0.2 0.5 0.9689124"), std::string::npos);
}

}  // namespace
}  // namespace objrec::datagen
