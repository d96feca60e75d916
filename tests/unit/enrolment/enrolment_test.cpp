// Tests of objrec::Enroller (model_db/include/objrec/enrolment.hpp) on real SQLite files and generated datasets.
// Every test generates the data it needs (each ctest entry is its own process), mostly tiny datasets; only the
// recognition test imports the whole test-small preset.
#include "enrolment_test_support.hpp"

#include "objrec/catalogue.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/error.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/view_builder.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace objrec {
namespace {

using test::TempDir;

// The (object, view) -> id map of a database.
std::map<std::pair<std::string, std::string>, std::int64_t> viewIds(ModelDatabase& db) {
  std::map<std::pair<std::string, std::string>, std::int64_t> ids;
  for (const auto& o : db.listObjects())
    for (const auto& v : db.listViews(o.name)) ids[{o.name, v.name}] = v.id;
  return ids;
}

template <class Fn>
ErrorCode codeOf(Fn&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no objrec::Error thrown";
  return ErrorCode::Internal;
}

template <class Fn>
std::string messageOf(Fn&& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no objrec::Error thrown";
  return "";
}

// ---- import + recognition --------------------------------------------------------------------------------

TEST(Enrolment, ImportedTestSmallDatasetRecognisesItsIsolatedQueries) {
  TempDir tmp("recognise");
  const std::string data = test::makeDataset(datagen::presetSpec("test-small"), tmp / "data");
  auto db = ModelDatabase::open(tmp / "models.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  std::size_t calls = 0;
  const ImportReport report = enroller.importDataset(data, ImportOptions{}, [&](const ImportProgress& p) {
    ++calls;
    EXPECT_EQ(p.total, 12u);
    EXPECT_EQ(p.done, calls);
  });
  EXPECT_EQ(report.files, 12u);
  EXPECT_EQ(report.imported, 12u);
  EXPECT_EQ(report.skipped, 0u);
  EXPECT_TRUE(report.errors.empty()) << report.errors.front().message;
  EXPECT_EQ(calls, 12u);
  const auto objects = db.listObjects();
  ASSERT_EQ(objects.size(), 3u);
  for (const auto& o : objects) EXPECT_EQ(o.view_count, 4u) << o.name;
  EXPECT_EQ(db.catalogueVersion(), 12u);  // one transaction per view

  // Each stored view remembers its file and its viewpoint (the PCD VIEWPOINT of the generated files).
  const ModelViewData mug = db.getView("mug", "view_00");
  EXPECT_NE(mug.source.find("models/mug/view_00.pcd"), std::string::npos) << mug.source;
  EXPECT_TRUE(mug.viewpoint.allFinite());
  EXPECT_EQ(mug.fpfh.size(), Config{}.recognition.features.fpfh_radii.size());

  // Recognise the isolated queries of enrolled objects with the same calls the service makes.
  std::uint64_t version = 0;
  auto views = db.loadAllViews(&version);
  const Config config;
  auto library = ModelLibrary::build(std::move(views), config.recognition, version);
  EXPECT_EQ(library->missingDescriptors(), 0u);
  const Recognizer recognizer(config.recognition, library);
  int enrolled = 0, correct = 0;
  for (const auto& row : test::readCsv(test::fs::path(data) / "queries.csv")) {
    if (row[0] == "id" || row[0][0] != 'q' || row[1] == kUnknownObject) continue;
    ++enrolled;
    const RecognitionOutput out = recognizer.recognize(loadCloud(data + "/queries/" + row[0] + ".pcd"));
    ASSERT_FALSE(out.clusters.empty()) << row[0];
    EXPECT_EQ(out.catalogue_version, version);
    if (out.clusters.front().valid && out.clusters.front().object == row[1]) ++correct;
  }
  ASSERT_GE(enrolled, 4);
  // Lenient on purpose (the recogniser is being tuned): most, not all.
  EXPECT_GE(correct * 3, enrolled * 2) << correct << " of " << enrolled << " isolated enrolled queries recognised";
}

// ---- re-import, replace, determinism ---------------------------------------------------------------------

TEST(Enrolment, ReimportSkipsExistingViewsAndReplaceRebuildsThem) {
  TempDir tmp("reimport");
  const std::string data = test::makeDataset(test::smallSpec({"mug", "hammer"}, 2), tmp / "data");
  auto db = ModelDatabase::open(tmp / "a.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  ImportOptions two_jobs;
  two_jobs.jobs = 2;
  const ImportReport first = enroller.importDataset(data, two_jobs);
  EXPECT_EQ(first.imported, 4u);
  const auto ids = viewIds(db);
  ASSERT_EQ(ids.size(), 4u);
  // Ids follow the sorted file order whatever the number of jobs.
  EXPECT_LT(ids.at({"hammer", "view_00"}), ids.at({"hammer", "view_01"}));
  EXPECT_LT(ids.at({"hammer", "view_01"}), ids.at({"mug", "view_00"}));

  // Second import: everything is skipped, nothing is written.
  const std::uint64_t version = db.catalogueVersion();
  const ImportReport again = enroller.importDataset(data);
  EXPECT_EQ(again.imported, 0u);
  EXPECT_EQ(again.skipped, 4u);
  EXPECT_TRUE(again.errors.empty());
  EXPECT_EQ(db.catalogueVersion(), version);
  EXPECT_EQ(viewIds(db), ids);

  // With replace: every view is rebuilt and stored under a new id; still 2 views per object.
  ImportOptions replace;
  replace.replace = true;
  replace.jobs = 1;
  const ImportReport replaced = enroller.importDataset(data, replace);
  EXPECT_EQ(replaced.imported, 4u);
  EXPECT_EQ(replaced.replaced, 4u);
  EXPECT_EQ(replaced.skipped, 0u);
  const auto new_ids = viewIds(db);
  ASSERT_EQ(new_ids.size(), 4u);
  for (const auto& [key, id] : new_ids) EXPECT_GT(id, ids.at(key)) << key.first << "/" << key.second;

  // The view content does not depend on the number of jobs (jobs=2 first, jobs=1 for the replacement).
  auto db2 = ModelDatabase::open(tmp / "b.db", OpenMode::ReadWrite, true);
  Enroller other(db2, Config{});
  ImportOptions many;
  many.jobs = 3;
  other.importDataset(data, many);
  for (const auto& [key, id] : new_ids) {
    const ModelViewData a = db.getView(key.first, key.second);
    const ModelViewData b = db2.getView(key.first, key.second);
    ASSERT_EQ(a.cloud.points.size(), b.cloud.points.size());
    EXPECT_TRUE(a.cloud.points == b.cloud.points);
    ASSERT_EQ(a.fpfh.size(), b.fpfh.size());
    for (std::size_t r = 0; r < a.fpfh.size(); ++r) EXPECT_EQ(a.fpfh[r].values, b.fpfh[r].values);
  }
}

TEST(Enrolment, ImportReportsBadFilesByNameAndGoesOn) {
  TempDir tmp("badfiles");
  const std::string data = test::makeDataset(test::smallSpec({"mug"}, 2), tmp / "data");
  const test::fs::path models = test::fs::path(data) / "models";
  test::fs::create_directories(models / "junk");
  test::writeFile(models / "junk" / "text.pcd", "this is not a point cloud\n");
  test::writeNanPly(models / "junk" / "nan.ply", 50);
  test::writeFile(models / "junk" / "README.txt", "ignored: not a cloud extension\n");
  test::fs::copy_file(models / "mug" / "view_00.pcd", models / "junk" / "twice.pcd");
  test::writeFile(models / "junk" / "twice.ply", "ply\n");

  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  const ImportReport report = enroller.importDataset(data);
  EXPECT_EQ(report.files, 5u);  // junk/{nan,text,twice} + mug/{view_00,view_01}; README.txt is ignored
  EXPECT_EQ(report.imported, 2u);
  ASSERT_EQ(report.errors.size(), 3u);
  EXPECT_FALSE(report.stopped);
  // In file order: junk/nan.ply, junk/text.pcd, junk/twice.*
  EXPECT_EQ(report.errors[0].view, "nan");
  EXPECT_EQ(report.errors[0].code, ErrorCode::InvalidInput);
  EXPECT_NE(report.errors[0].message.find("nan.ply"), std::string::npos) << report.errors[0].message;
  EXPECT_EQ(report.errors[1].view, "text");
  EXPECT_EQ(report.errors[1].code, ErrorCode::InvalidInput);
  EXPECT_NE(report.errors[1].message.find("text.pcd"), std::string::npos) << report.errors[1].message;
  EXPECT_EQ(report.errors[2].view, "twice");
  EXPECT_NE(report.errors[2].message.find("twice.pcd"), std::string::npos) << report.errors[2].message;
  EXPECT_NE(report.errors[2].message.find("twice.ply"), std::string::npos) << report.errors[2].message;
  EXPECT_EQ(db.listObjects().size(), 1u);  // nothing of "junk" was stored

  // stop_on_error ends the import at the first bad file (junk/ sorts before mug/).
  auto db2 = ModelDatabase::open(tmp / "stop.db", OpenMode::ReadWrite, true);
  Enroller stopper(db2, Config{});
  ImportOptions stop;
  stop.stop_on_error = true;
  stop.jobs = 2;
  const ImportReport stopped = stopper.importDataset(data, stop);
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(stopped.errors.size(), 1u);
  EXPECT_EQ(stopped.imported, 0u);
  EXPECT_TRUE(db2.listObjects().empty());
}

TEST(Enrolment, ImportRefusesFoldersThatAreNotDatasets) {
  TempDir tmp("notdataset");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  EXPECT_EQ(codeOf([&] { enroller.importDataset(tmp / "missing"); }), ErrorCode::NotFound);
  EXPECT_NE(messageOf([&] { enroller.importDataset(tmp.path().string()); }).find("models/"), std::string::npos);
  test::fs::create_directories(tmp.path() / "models" / "empty_object");
  EXPECT_EQ(codeOf([&] { enroller.importDataset(tmp.path().string()); }), ErrorCode::InvalidInput);
  EXPECT_EQ(db.catalogueVersion(), 0u);
}

// ---- addView ---------------------------------------------------------------------------------------------

TEST(Enrolment, AddViewStoresReplacesAndRefuses) {
  TempDir tmp("addview");
  const std::string data = test::makeDataset(test::smallSpec({"mug"}, 2, 2), tmp / "data");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  const PointCloud frame = loadCloud(data + "/models/mug/view_00.pcd");

  const AddViewResult a = enroller.addView("mug", "front", {frame, frame}, "test frames");
  EXPECT_GT(a.view_id, 0);
  EXPECT_FALSE(a.replaced);
  EXPECT_FALSE(a.registration.performed);
  const ModelViewData stored = db.getView("mug", "front");
  EXPECT_EQ(stored.frames, 2);
  EXPECT_EQ(stored.source, "test frames");
  EXPECT_EQ(stored.cloud.size(), a.points);
  EXPECT_TRUE(stored.viewpoint.isApprox(viewpointOf(frame)));  // taken from the frames' PCD VIEWPOINT

  // An explicit viewpoint wins over the file's.
  const Eigen::Vector3f eye(0.f, 0.f, 1.f);
  enroller.addView("mug", "explicit", {frame}, "test", eye);
  EXPECT_TRUE(db.getView("mug", "explicit").viewpoint.isApprox(eye));

  // The same name again: refused before any work, unless replacing.
  const std::uint64_t version = db.catalogueVersion();
  EXPECT_NE(messageOf([&] { enroller.addView("mug", "front", {frame}, "again"); }).find("already exists"), std::string::npos);
  EXPECT_EQ(db.catalogueVersion(), version);
  const AddViewResult b = enroller.addView("mug", "front", {frame}, "again", std::nullopt, IfViewExists::Replace);
  EXPECT_TRUE(b.replaced);
  EXPECT_GT(b.view_id, a.view_id);
  EXPECT_EQ(db.listViews("mug").size(), 2u);

  // Bad input: names, no frames, no finite points, too few points, non-finite viewpoint.
  EXPECT_EQ(codeOf([&] { enroller.addView("", "v", {frame}, "x"); }), ErrorCode::InvalidInput);
  EXPECT_EQ(codeOf([&] { enroller.addView("mug", "", {frame}, "x"); }), ErrorCode::InvalidInput);
  EXPECT_EQ(codeOf([&] { enroller.addView("mug", "none", {}, "x"); }), ErrorCode::InvalidInput);
  PointCloud nan_frame;
  nan_frame.points.assign(500, Eigen::Vector3f::Constant(std::nanf("")));
  nan_frame.width = 500;
  EXPECT_NE(messageOf([&] { enroller.addView("mug", "nan", {nan_frame}, "x"); }).find("'mug/nan'"), std::string::npos);
  PointCloud tiny;
  tiny.points = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0.01f, 0, 0), Eigen::Vector3f(0, 0.01f, 0)};
  tiny.width = 3;
  EXPECT_EQ(codeOf([&] { enroller.addView("mug", "tiny", {tiny}, "x"); }), ErrorCode::InvalidInput);
  EXPECT_EQ(codeOf([&] { enroller.addView("mug", "bad_eye", {frame}, "x", Eigen::Vector3f(0, std::nanf(""), 0)); }),
            ErrorCode::InvalidInput);
  EXPECT_EQ(db.listViews("mug").size(), 2u);
}

// ---- registration to the object's views ------------------------------------------------------------------

// LocalCatalogue (objrec/catalogue.hpp): each act's result says what was done, as the file then holds it.
TEST(Enrolment, LocalCatalogueActsReportWhatTheyDid) {
  TempDir tmp("catalogue");
  const std::string data = test::makeDataset(test::smallSpec({"mug", "hammer"}, 3), tmp / "data");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  LocalCatalogue catalogue(db, Config{});

  const ImportedDataset imported = catalogue.importDataset(data, {});
  EXPECT_EQ(imported.files, 6u);
  EXPECT_EQ(imported.imported, 6u);
  EXPECT_EQ(imported.failed, 0u);
  EXPECT_FALSE(imported.failure);
  ASSERT_TRUE(imported.replaced && imported.stopped && imported.issues);
  EXPECT_EQ(*imported.replaced, 0u);
  EXPECT_EQ(imported.catalogue_version, db.catalogueVersion());

  const CatalogueList list = catalogue.list();
  ASSERT_EQ(list.objects.size(), 2u);
  EXPECT_EQ(list.objects[0].name, "hammer");
  EXPECT_EQ(list.objects[0].views, 3u);
  EXPECT_TRUE(list.objects[0].shape_known);
  EXPECT_FALSE(list.objects[0].primitive);
  EXPECT_EQ(list.catalogue_version, db.catalogueVersion());

  AddViewAct act;
  act.object = "mug";
  act.view = "extra";
  act.frames = {loadCloud(data + "/models/mug/view_00.pcd")};
  act.source = "test";
  const AddedView added = catalogue.addView(act);
  EXPECT_EQ(added.view_id, viewIds(db).at({"mug", "extra"}));
  EXPECT_EQ(added.points, db.getView("mug", "extra").cloud.size());
  EXPECT_EQ(added.frames, 1u);
  EXPECT_FALSE(added.replaced);
  EXPECT_EQ(added.catalogue_version, list.catalogue_version + 1);
  act.replace = true;
  EXPECT_TRUE(catalogue.addView(act).replaced);

  const ShownObject one = catalogue.show("mug", "extra");
  ASSERT_EQ(one.views.size(), 1u);
  EXPECT_EQ(one.views[0].source, std::optional<std::string>("test"));
  ASSERT_TRUE(one.views[0].descriptors);
  EXPECT_FALSE(one.views[0].descriptors->empty());
  EXPECT_EQ(catalogue.show("mug").views.size(), 4u);
  EXPECT_EQ(codeOf([&] { catalogue.show("mug", "nope"); }), ErrorCode::NotFound);
  EXPECT_EQ(codeOf([&] { catalogue.show("teapot"); }), ErrorCode::NotFound);

  const Removal view = catalogue.remove("mug", "extra");
  EXPECT_EQ(view.removed_views, std::optional<std::size_t>(1));
  const Removal object = catalogue.remove("mug");
  EXPECT_EQ(object.removed_views, std::optional<std::size_t>(3));
  ASSERT_TRUE(object.primitive);
  EXPECT_FALSE(*object.primitive);
  EXPECT_EQ(object.catalogue_version, view.catalogue_version + 1);
  EXPECT_EQ(codeOf([&] { catalogue.remove("mug"); }), ErrorCode::NotFound);

  const AddedPrimitive pipe = catalogue.addPrimitive("pipe", Primitive::cylinder(0.05, 1.2), false);
  EXPECT_FALSE(pipe.replaced);
  EXPECT_TRUE(catalogue.addPrimitive("pipe", Primitive::cylinder(0.06, 0.0), true).replaced);
  const ShownObject shown = catalogue.show("pipe");
  ASSERT_TRUE(shown.primitive);
  EXPECT_DOUBLE_EQ(shown.primitive->radius, 0.06);
  const Removal gone = catalogue.remove("pipe");
  ASSERT_TRUE(gone.primitive && *gone.primitive);
  EXPECT_EQ(gone.removed_views, std::optional<std::size_t>(0));
  EXPECT_EQ(catalogue.list().objects.size(), 1u);
}

TEST(Enrolment, RegisterToObjectBringsAMovedViewBackIntoTheObjectFrame) {
  TempDir tmp("register");
  // The drill has no rotational symmetry, so its pose is unique; with 8 views around it, a held-out view
  // overlaps its neighbours well.
  const std::string data = test::makeDataset(test::smallSpec({"drill"}, 8, 2), tmp / "data");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  Config config;
  Enroller plain(db, config);
  ASSERT_EQ(plain.importDataset(data).imported, 8u);
  const ModelViewData original = db.getView("drill", "view_06");
  db.removeView("drill", "view_06");  // register it to the seven others only

  // The view as a sensor frame would give it: moved by 25 deg about a skew axis and 6 cm.
  const PointCloud frame = loadCloud(data + "/models/drill/view_06.pcd");
  Eigen::Isometry3f T_input_object = Eigen::Isometry3f::Identity();
  T_input_object.linear() = Eigen::AngleAxisf(25.f * float(M_PI) / 180.f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  T_input_object.translation() = Eigen::Vector3f(0.05f, -0.03f, 0.02f);
  PointCloud moved = frame;
  transformInPlace(moved.points, T_input_object);
  if (moved.sensor_origin) moved.sensor_origin = T_input_object * *moved.sensor_origin;

  config.enrolment.register_to_object = true;

  // Registration below register_min_fitness is refused, naming the fitness; nothing is stored.
  Config strict_config = config;
  strict_config.enrolment.register_min_fitness = 1.0f;
  Enroller strict(db, strict_config);
  const std::uint64_t version = db.catalogueVersion();
  const std::string msg = messageOf([&] { strict.addView("drill", "refused", {moved}, "test"); });
  EXPECT_NE(msg.find("fitness"), std::string::npos) << msg;
  EXPECT_NE(msg.find("register_min_fitness"), std::string::npos) << msg;
  EXPECT_EQ(db.catalogueVersion(), version);

  Enroller registering(db, config);
  const AddViewResult r = registering.addView("drill", "view_06_moved", {moved}, "test");
  ASSERT_TRUE(r.registration.performed);
  EXPECT_EQ(r.registration.reference_views, 7u);
  EXPECT_GE(r.registration.fitness, config.enrolment.register_min_fitness);

  const Eigen::Isometry3d expected = T_input_object.inverse().cast<double>();
  EXPECT_LT(rotationErrorDeg(r.registration.T_object_input.rotation(), expected.rotation()), 3.0);
  const Eigen::Vector3d c = centroid(moved.points).cast<double>();
  EXPECT_LT((r.registration.T_object_input * c - expected * c).norm(), 0.005);

  // The stored view lies where the original view lay, and its viewpoint came back with it.
  const ModelViewData stored = db.getView("drill", "view_06_moved");
  EXPECT_LT((centroid(stored.cloud.points) - centroid(original.cloud.points)).norm(), 0.005f);
  ASSERT_TRUE(stored.viewpoint.allFinite());
  EXPECT_LT((stored.viewpoint - original.viewpoint).norm(), 0.02f);

  // The first view of a new object has nothing to register to: stored as given.
  const AddViewResult first = registering.addView("drill_copy", "v0", {moved}, "test");
  EXPECT_FALSE(first.registration.performed);

}

// ---- export, reindex, check ------------------------------------------------------------------------------

TEST(Enrolment, ExportRoundTripsPointsAsPcdAndPly) {
  TempDir tmp("export");
  const std::string data = test::makeDataset(test::smallSpec({"mug"}, 1), tmp / "data");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  enroller.importDataset(data);
  const ModelViewData view = db.getView("mug", "view_00");
  for (const std::string ext : {".pcd", ".ply"}) {
    const std::string path = tmp / ("out" + ext);
    enroller.exportView("mug", "view_00", path);
    const PointCloud back = loadCloud(path);
    ASSERT_EQ(back.size(), view.cloud.size()) << ext;
    EXPECT_TRUE(back.points == view.cloud.points) << ext;  // binary float32: exact
  }
  EXPECT_EQ(codeOf([&] { enroller.exportView("mug", "view_00", tmp / "out.xyz"); }), ErrorCode::InvalidInput);
  EXPECT_EQ(codeOf([&] { enroller.exportView("mug", "nope", tmp / "x.pcd"); }), ErrorCode::NotFound);
  EXPECT_EQ(codeOf([&] { enroller.exportView("teapot", "view_00", tmp / "x.pcd"); }), ErrorCode::NotFound);
  EXPECT_EQ(codeOf([&] { enroller.exportView("mug", "view_00", tmp / "no/such/dir/x.pcd"); }), ErrorCode::Io);

  // Exporting works on a read-only database too.
  auto ro = ModelDatabase::open(tmp / "m.db", OpenMode::ReadOnly);
  Enroller reader(ro, Config{});
  reader.exportView("mug", "view_00", tmp / "ro.ply");
  EXPECT_TRUE(test::fs::exists(tmp / "ro.ply"));
}

TEST(Enrolment, ReindexRecomputesDescriptorsWhenTheRadiiChange) {
  TempDir tmp("reindex");
  const std::string data = test::makeDataset(test::smallSpec({"mug", "hammer"}, 1), tmp / "data");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  const Config old_config;
  Enroller enroller(db, old_config);
  enroller.importDataset(data);
  const ModelViewData before = db.getView("mug", "view_00");
  EXPECT_TRUE(enroller.check().ok());
  EXPECT_TRUE(enroller.check().warnings.empty());

  // Same config: recomputing gives the same descriptors (deterministic), but still stores them.
  const std::uint64_t v0 = db.catalogueVersion();
  const ReindexReport same = enroller.reindex();
  EXPECT_EQ(same.views, 2u);
  EXPECT_EQ(same.changed, 0u);
  EXPECT_EQ(db.catalogueVersion(), v0 + 2);

  // Other radii: check warns, reindex changes every view, check is then clean.
  Config new_config;
  new_config.recognition.features.fpfh_radii = {0.02f, 0.03f, 0.04f};
  Enroller reindexer(db, new_config);
  const CheckReport stale = reindexer.check();
  EXPECT_TRUE(stale.ok());
  ASSERT_EQ(stale.warnings.size(), 2u);
  EXPECT_NE(stale.warnings[0].find("reindex"), std::string::npos) << stale.warnings[0];
  std::vector<std::size_t> progress;
  const ReindexReport changed = reindexer.reindex(2, [&](std::size_t done, std::size_t total) {
    EXPECT_EQ(total, 2u);
    progress.push_back(done);
  });
  EXPECT_EQ(changed.views, 2u);
  EXPECT_EQ(changed.changed, 2u);
  EXPECT_EQ(progress, (std::vector<std::size_t>{1, 2}));
  const ModelViewData after = db.getView("mug", "view_00");
  ASSERT_EQ(after.fpfh.size(), 3u);
  EXPECT_FLOAT_EQ(after.fpfh[0].radius, 0.02f);
  EXPECT_FLOAT_EQ(after.fpfh[2].radius, 0.04f);
  EXPECT_NE(after.global_descriptor, before.global_descriptor);
  EXPECT_TRUE(after.cloud.points == before.cloud.points);  // points untouched
  EXPECT_TRUE(reindexer.check().warnings.empty());
  // A library built with the new radii finds nothing to recompute.
  auto lib = ModelLibrary::build(db.loadAllViews(), new_config.recognition, 0);
  EXPECT_EQ(lib->missingDescriptors(), 0u);

  // A view filtered at another voxel size is reported (reindex cannot change stored points).
  Config coarse = new_config;
  coarse.enrolment.voxel_size = 0.005f;
  coarse.recognition.features.voxel_size = 0.005f;
  Enroller coarse_enroller(db, coarse);
  const ReindexReport warned = coarse_enroller.reindex();
  EXPECT_EQ(warned.warnings.size(), 2u);
}

TEST(Enrolment, CheckReportsObjectsWithoutViews) {
  TempDir tmp("check");
  const std::string data = test::makeDataset(test::smallSpec({"mug"}, 1), tmp / "data");
  auto db = ModelDatabase::open(tmp / "m.db", OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  enroller.importDataset(data);
  db.removeView("mug", "view_00");
  const CheckReport report = enroller.check();
  EXPECT_TRUE(report.ok());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("no views"), std::string::npos) << report.warnings[0];
}

TEST(Enrolment, LoadCloudCheckedRefusesFilesPclWouldCrashOn) {
  TempDir tmp("load");
  test::writeFile(tmp.path() / "text.pcd", "hello, I am text\n");
  test::writeFile(tmp.path() / "empty.pcd", "");
  EXPECT_EQ(codeOf([&] { loadCloudChecked(tmp / "text.pcd"); }), ErrorCode::InvalidInput);
  EXPECT_EQ(codeOf([&] { loadCloudChecked(tmp / "empty.pcd"); }), ErrorCode::InvalidInput);
  EXPECT_EQ(codeOf([&] { loadCloudChecked(tmp / "missing.pcd"); }), ErrorCode::NotFound);
  saveCloud(tmp / "good.pcd", Points3f{Eigen::Vector3f(1, 2, 3)});
  EXPECT_EQ(loadCloudChecked(tmp / "good.pcd").size(), 1u);
}

}  // namespace
}  // namespace objrec
