// The model store on real SQLite files: exact round trips, cascades, catalogue version, order, names, validation.
// Suite names start with model_db so that `ctest -R model_db` selects them.
#include "model_db_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

namespace objrec::test {
namespace {

// Runs `f`, expects objrec::Error with `code` and every string of `parts` in the message; returns the message.
template <typename F>
std::string expectError(F&& f, ErrorCode code, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(toString(e.code()), std::string(toString(code))) << e.what();
    for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
        << "'" << part << "' not in: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no objrec::Error thrown";
  return "";
}

std::int64_t rowCount(const std::string& path, const std::string& table) {
  return std::stoll(rawQuery(path, "SELECT count(*) FROM " + table));
}

class model_db_store : public ::testing::Test {
 protected:
  TempDir dir;
  std::string path = dir.file("models.db");
  ModelDatabase db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
};

TEST_F(model_db_store, NewFileIsAnEmptyWalDatabaseAtCatalogueVersionZero) {
  EXPECT_EQ(db.catalogueVersion(), 0u);
  EXPECT_TRUE(db.listObjects().empty());
  EXPECT_TRUE(db.loadAllViews().empty());
  EXPECT_TRUE(db.integrityCheck().empty());
  EXPECT_EQ(rawQuery(path, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'application'"), "objrec");
  EXPECT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'schema_version'"),
            std::to_string(ModelDatabase::supportedSchemaVersion()));
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM schema_migrations"),
            std::to_string(ModelDatabase::supportedSchemaVersion()));
  EXPECT_FALSE(rawQuery(path, "SELECT value FROM meta WHERE key = 'created_at'").empty());
  EXPECT_EQ(rawQuery(path, "PRAGMA application_id"), std::to_string(0x6f626a72));
  EXPECT_EQ(rawQuery(path, "PRAGMA page_size"), "16384");
}

TEST_F(model_db_store, RoundTripIsBitExact) {
  ModelViewData full = makeView("mug", "front", 1, 1000);
  // Values that a lossy encoding (text, double rounding, byte order) would change.
  full.cloud.points[0] = {-0.0f, std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::max()};
  full.cloud.points[1] = {1.0f / 3.0f, -std::numeric_limits<float>::min(), 0.1f};
  full.fpfh[0].values[0] = std::numeric_limits<float>::epsilon();
  full.global_descriptor[0] = -0.0f;
  full.voxel_size = 0.0031f;

  ModelViewData bare = makeView("mug", "bare", 2, 10);  // no normals, no descriptors, unknown viewpoint
  bare.cloud.normals.clear();
  bare.fpfh.clear();
  bare.global_descriptor.clear();
  bare.viewpoint = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());

  ModelViewData one_radius = makeView("bowl", "top", 3, 300);
  fillDescriptors(one_radius, 3, {0.005f}, 0);  // a single FPFH radius, no global descriptor
  FpfhSet empty_set;                              // and a radius at which no keypoint had a descriptor
  empty_set.radius = 0.05f;
  one_radius.fpfh.push_back(empty_set);

  const auto id_full = db.addView(full);
  const auto id_bare = db.addView(bare);
  const auto id_one = db.addView(one_radius);

  EXPECT_EQ(differenceBetween(db.getView("mug", "front"), full), "");
  EXPECT_EQ(differenceBetween(db.getView(id_full), full), "");
  EXPECT_EQ(differenceBetween(db.getView(id_bare), bare), "");
  EXPECT_EQ(differenceBetween(db.getView(id_one), one_radius), "");
  EXPECT_EQ(db.getView(id_full).id, id_full);

  const auto all = db.loadAllViews();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(differenceBetween(all[0], one_radius), "");  // bowl/top
  EXPECT_EQ(differenceBetween(all[1], bare), "");        // mug/bare
  EXPECT_EQ(differenceBetween(all[2], full), "");        // mug/front
  EXPECT_EQ(all[2].id, id_full);

  // And the same from a second, read-only connection (what the service does).
  auto reader = ModelDatabase::open(path, OpenMode::ReadOnly);
  EXPECT_EQ(differenceBetween(reader.getView("mug", "front"), full), "");
}

TEST_F(model_db_store, FpfhSetsComeBackOrderedByRadius) {
  ModelViewData v = makeView("mug", "front", 1, 200);
  fillDescriptors(v, 7, {0.03f, 0.01f, 0.02f});
  db.addView(v);
  const auto stored = db.getView("mug", "front");
  ASSERT_EQ(stored.fpfh.size(), 3u);
  EXPECT_EQ(stored.fpfh[0].radius, 0.01f);
  EXPECT_EQ(stored.fpfh[1].radius, 0.02f);
  EXPECT_EQ(stored.fpfh[2].radius, 0.03f);
  EXPECT_TRUE(sameBytes(stored.fpfh[0].values, v.fpfh[1].values));
}

TEST_F(model_db_store, EmptyAddedAtIsSetToNowInUtc) {
  ModelViewData v = makeView("mug", "front", 1, 20);
  v.added_at.clear();
  db.addView(v);
  const std::string added_at = db.getView("mug", "front").added_at;
  ASSERT_EQ(added_at.size(), 20u) << added_at;  // 2024-05-01T12:34:56Z
  EXPECT_EQ(added_at[10], 'T');
  EXPECT_EQ(added_at.back(), 'Z');
}

TEST_F(model_db_store, CatalogueVersionCountsEveryChangeAndNoRead) {
  std::uint64_t expected = 0;
  auto expectVersion = [&](const char* after) { EXPECT_EQ(db.catalogueVersion(), expected) << "after " << after; };

  const auto id = db.addView(makeView("mug", "front", 1, 100));
  ++expected;
  expectVersion("addView (new object)");
  db.addView(makeView("mug", "side", 2, 100));
  ++expected;
  expectVersion("addView (existing object)");
  const auto replaced = db.addView(makeView("mug", "side", 3, 100), IfViewExists::Replace);
  ++expected;
  expectVersion("addView Replace");
  ModelViewData d = makeView("mug", "front", 1, 100);
  fillDescriptors(d, 99);
  db.replaceDescriptors(id, d.fpfh, d.global_descriptor);
  ++expected;
  expectVersion("replaceDescriptors");
  db.setObjectMetadata("mug", R"({"colour": "red"})");
  ++expected;
  expectVersion("setObjectMetadata");

  // Reads do not count.
  db.listObjects();
  db.listViews("mug");
  db.getView("mug", "front");
  db.getView(replaced);
  std::uint64_t snapshot_version = 0;
  db.loadAllViews(&snapshot_version);
  EXPECT_EQ(snapshot_version, expected);
  db.integrityCheck();
  expectVersion("reads");

  // Failed changes do not count either.
  EXPECT_THROW(db.addView(makeView("mug", "front", 5, 100)), Error);
  EXPECT_THROW(db.removeView("mug", "nope"), Error);
  EXPECT_THROW(db.removeObject("nope"), Error);
  EXPECT_THROW(db.replaceDescriptors(987654, {}, {}), Error);
  expectVersion("failed changes");

  db.removeView("mug", "side");
  ++expected;
  expectVersion("removeView");
  db.removeObject("mug");
  ++expected;
  expectVersion("removeObject");

  // Another connection sees the same number.
  EXPECT_EQ(ModelDatabase::open(path, OpenMode::ReadOnly).catalogueVersion(), expected);
}

TEST_F(model_db_store, DuplicateViewFailsUnlessReplaceIsAsked) {
  const ModelViewData first = makeView("mug", "front", 1, 100);
  const auto first_id = db.addView(first);
  expectError([&] { db.addView(makeView("mug", "front", 2, 100)); }, ErrorCode::InvalidInput,
              {"mug/front", "already exists", path});
  EXPECT_EQ(differenceBetween(db.getView("mug", "front"), first), "") << "a failed add must not change the view";

  // The same view name under another object is a different view.
  db.addView(makeView("bowl", "front", 3, 100));

  const ModelViewData second = makeView("mug", "front", 4, 150);
  const auto second_id = db.addView(second, IfViewExists::Replace);
  EXPECT_NE(second_id, first_id) << "ids are never reused";
  EXPECT_EQ(differenceBetween(db.getView("mug", "front"), second), "");
  expectError([&] { db.getView(first_id); }, ErrorCode::NotFound, {std::to_string(first_id)});
  EXPECT_EQ(rowCount(path, "views"), 2);
  EXPECT_EQ(rowCount(path, "descriptors"), 6) << "the replaced view's descriptors are gone";
}

TEST_F(model_db_store, IdsAreNeverReused) {
  const auto a = db.addView(makeView("mug", "a", 1, 10));
  db.removeView("mug", "a");  // the largest id is deleted: plain rowids would hand it out again
  const auto b = db.addView(makeView("mug", "a", 1, 10));
  EXPECT_GT(b, a);
}

TEST_F(model_db_store, RemoveViewDeletesItsDescriptorsAndKeepsTheObject) {
  db.addView(makeView("mug", "front", 1, 100));
  const auto side = db.addView(makeView("mug", "side", 2, 100));
  EXPECT_EQ(rowCount(path, "descriptors"), 6);  // 2 FPFH radii + 1 global per view

  db.removeView("mug", "front");
  EXPECT_EQ(rowCount(path, "views"), 1);
  EXPECT_EQ(rowCount(path, "descriptors"), 3);
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM descriptors WHERE view_id != " + std::to_string(side)), "0");
  expectError([&] { db.getView("mug", "front"); }, ErrorCode::NotFound, {"front", "side"});

  db.removeView("mug", "side");
  const auto objects = db.listObjects();
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].name, "mug");
  EXPECT_EQ(objects[0].view_count, 0u);
  EXPECT_EQ(rowCount(path, "descriptors"), 0);
}

TEST_F(model_db_store, RemoveObjectDeletesItsViewsAndDescriptors) {
  db.addView(makeView("mug", "front", 1, 100));
  db.addView(makeView("mug", "side", 2, 100));
  db.addView(makeView("bowl", "top", 3, 100));
  db.setObjectMetadata("mug", "{}");
  db.removeObject("mug");
  EXPECT_EQ(rowCount(path, "objects"), 1);
  EXPECT_EQ(rowCount(path, "views"), 1);
  EXPECT_EQ(rowCount(path, "descriptors"), 3);
  EXPECT_EQ(rawQuery(path, "PRAGMA foreign_key_check"), "");
  expectError([&] { db.listViews("mug"); }, ErrorCode::NotFound, {"'mug'", "'bowl'"});
  EXPECT_TRUE(db.integrityCheck().empty());
}

TEST_F(model_db_store, LoadAllViewsIsOrderedByObjectThenViewBytewise) {
  std::vector<std::pair<std::string, std::string>> names = {
      {"mug", "b"}, {"Mug", "a"}, {"bowl", "z"}, {"bowl", "Z"}, {"mug", "a"}, {"bowl", "10"},
      {"bowl", "9"}, {"\xc3\xa9tui", "x"}, {"mug", "a b"}, {"box", "a"}};
  std::mt19937 rng(7);
  std::shuffle(names.begin(), names.end(), rng);
  std::uint64_t seed = 1;
  for (const auto& [object, view] : names) db.addView(makeView(object, view, seed++, 5));

  auto sorted = names;
  std::sort(sorted.begin(), sorted.end());
  const auto all = db.loadAllViews();
  ASSERT_EQ(all.size(), sorted.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].object, sorted[i].first) << i;
    EXPECT_EQ(all[i].name, sorted[i].second) << i;
  }
  // listObjects and listViews use the same order.
  const auto objects = db.listObjects();
  ASSERT_EQ(objects.size(), 5u);
  EXPECT_EQ(objects[0].name, "Mug");
  EXPECT_EQ(objects[4].name, "\xc3\xa9tui");
  const auto views = db.listViews("bowl");
  ASSERT_EQ(views.size(), 4u);
  EXPECT_EQ(views[0].name, "10");
  EXPECT_EQ(views[1].name, "9");
  EXPECT_EQ(views[2].name, "Z");
  EXPECT_EQ(views[3].name, "z");
}

TEST_F(model_db_store, ListObjectsAndViewsDescribeWhatIsStored) {
  db.addView(makeView("mug", "front", 1, 100));
  ModelViewData side = makeView("mug", "side", 2, 250);
  side.cloud.normals.clear();
  side.source = "file:side.pcd";
  side.frames = 4;
  fillDescriptors(side, 2, {0.02f}, 16);
  db.addView(side);
  db.addView(makeView("bowl", "top", 3, 40));
  db.setObjectMetadata("mug", R"({"colour":"red"})");

  const auto objects = db.listObjects();
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[1].name, "mug");
  EXPECT_EQ(objects[1].view_count, 2u);
  EXPECT_EQ(objects[1].total_points, 350u);
  EXPECT_EQ(objects[1].metadata, R"({"colour":"red"})");
  EXPECT_EQ(objects[0].metadata, "");
  EXPECT_EQ(objects[0].created_at.back(), 'Z');

  const auto views = db.listViews("mug");
  ASSERT_EQ(views.size(), 2u);
  const ViewInfo& s = views[1];
  EXPECT_EQ(s.name, "side");
  EXPECT_EQ(s.object, "mug");
  EXPECT_EQ(s.points, 250u);
  EXPECT_FALSE(s.has_normals);
  EXPECT_TRUE(views[0].has_normals);
  EXPECT_EQ(s.source, "file:side.pcd");
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.voxel_size, 0.003f);
  EXPECT_EQ(s.added_at, side.added_at);
  EXPECT_EQ(s.viewpoint, side.viewpoint);
  ASSERT_EQ(s.descriptors.size(), 2u);
  EXPECT_EQ(s.descriptors[0].kind, "fpfh");
  EXPECT_EQ(s.descriptors[0].radius, 0.02f);
  EXPECT_EQ(s.descriptors[0].dim, kFpfhSize);
  EXPECT_EQ(s.descriptors[0].count, 25u);
  EXPECT_EQ(s.descriptors[1].kind, "global");
  EXPECT_EQ(s.descriptors[1].dim, 16);
  EXPECT_EQ(s.descriptors[1].count, 1u);
  EXPECT_EQ(views[0].descriptors.size(), 3u);
}

TEST_F(model_db_store, UnknownNamesAreNotFoundAndSayWhatExists) {
  expectError([&] { db.listViews("mug"); }, ErrorCode::NotFound, {"no object 'mug'", "has no objects", path});
  db.addView(makeView("mug", "front", 1, 10));
  db.addView(makeView("mug", "side", 2, 10));
  db.addView(makeView("bowl", "top", 3, 10));
  expectError([&] { db.getView("mugg", "front"); }, ErrorCode::NotFound, {"'mugg'", "2 objects: 'bowl', 'mug'"});
  expectError([&] { db.getView("mug", "frnt"); }, ErrorCode::NotFound, {"'frnt'", "'mug'", "'front', 'side'"});
  expectError([&] { db.removeView("mug", "top"); }, ErrorCode::NotFound, {"'top'"});
  expectError([&] { db.removeObject("cup"); }, ErrorCode::NotFound, {"'cup'"});
  expectError([&] { db.getView(424242); }, ErrorCode::NotFound, {"424242"});
  expectError([&] { db.setObjectMetadata("cup", "{}"); }, ErrorCode::NotFound, {"'cup'"});

  // A long list is cut short.
  for (int i = 0; i < 15; ++i) db.addView(makeView("obj" + std::to_string(100 + i), "v", 10 + i, 5));
  expectError([&] { db.getView("nope", "v"); }, ErrorCode::NotFound, {"17 objects", "and 7 more"});
}

TEST_F(model_db_store, InvalidViewsAreRejectedAndNothingIsStored) {
  const ModelViewData good = makeView("mug", "front", 1, 100);
  auto rejects = [&](const char* why, auto&& edit, const std::string& part) {
    ModelViewData v = good;
    edit(v);
    expectError([&] { db.addView(v); }, ErrorCode::InvalidInput, {part});
    EXPECT_EQ(rowCount(path, "views"), 0) << why;
    EXPECT_EQ(rowCount(path, "objects"), 0) << why;
  };
  rejects("no object", [](ModelViewData& v) { v.object.clear(); }, "object name is empty");
  rejects("no name", [](ModelViewData& v) { v.name.clear(); }, "view name is empty");
  rejects("no points", [](ModelViewData& v) { v.cloud = {}; v.fpfh.clear(); }, "no points");
  rejects("normals", [](ModelViewData& v) { v.cloud.normals.pop_back(); }, "99 normals for 100 points");
  rejects("voxel", [](ModelViewData& v) { v.voxel_size = -1.f; }, "voxel_size");
  rejects("frames", [](ModelViewData& v) { v.frames = 0; }, "frames");
  rejects("viewpoint", [](ModelViewData& v) { v.viewpoint.x() = std::numeric_limits<float>::quiet_NaN(); },
          "viewpoint");
  rejects("radius", [](ModelViewData& v) { v.fpfh[0].radius = 0.f; }, "radius must be > 0");
  rejects("duplicate radius", [](ModelViewData& v) { v.fpfh[1].radius = v.fpfh[0].radius; }, "appears twice");
  rejects("values", [](ModelViewData& v) { v.fpfh[0].values.pop_back(); }, "values for 10 keypoints");
  rejects("keypoint", [](ModelViewData& v) { v.fpfh[1].keypoints[3] = 100; }, "keypoint index 100");
  EXPECT_EQ(db.catalogueVersion(), 0u);
  expectError([&] { db.setObjectMetadata("mug", "{not json"); }, ErrorCode::InvalidInput, {"not valid JSON"});
}

TEST_F(model_db_store, ReplaceDescriptorsSwapsThemInOneChange) {
  const ModelViewData original = makeView("mug", "front", 1, 300);
  const auto id = db.addView(original);
  ModelViewData reindexed = original;
  fillDescriptors(reindexed, 42, {0.01f, 0.02f, 0.04f}, 64);
  db.replaceDescriptors(id, reindexed.fpfh, reindexed.global_descriptor);
  EXPECT_EQ(differenceBetween(db.getView(id), reindexed), "");

  // Empty sets remove every descriptor; the view itself stays.
  db.replaceDescriptors(id, {}, {});
  const auto bare = db.getView(id);
  EXPECT_TRUE(bare.fpfh.empty());
  EXPECT_TRUE(bare.global_descriptor.empty());
  EXPECT_TRUE(sameBytes(bare.cloud.points, original.cloud.points));

  // Invalid descriptors change nothing.
  FpfhSet bad;
  bad.radius = 0.01f;
  bad.keypoints = {300};  // out of range
  bad.values.resize(kFpfhSize);
  expectError([&] { db.replaceDescriptors(id, {bad}, {1.f}); }, ErrorCode::InvalidInput, {"keypoint index 300"});
  EXPECT_EQ(rowCount(path, "descriptors"), 0);
  expectError([&] { db.replaceDescriptors(id + 100, {}, {}); }, ErrorCode::NotFound, {std::to_string(id + 100)});
}

TEST_F(model_db_store, DamagedBlobsAreDatabaseErrorsNamingTheView) {
  db.addView(makeView("mug", "front", 1, 3000));
  db.addView(makeView("mug", "side", 2, 100));
  const std::string front = rawQuery(path, "SELECT id FROM views WHERE name = 'front'");

  rawExec(path, "UPDATE views SET points = substr(points, 1, 10) WHERE id = " + front);
  const std::vector<std::string> parts = {"view 'mug/front' (id " + front + ")", "points blob has 10 bytes",
                                          "expected 36000 for 3000 points", path};
  expectError([&] { db.getView("mug", "front"); }, ErrorCode::Database, parts);
  expectError([&] { db.loadAllViews(); }, ErrorCode::Database, parts);
  EXPECT_NO_THROW(db.getView("mug", "side")) << "other views stay readable";
  auto problems = db.integrityCheck();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("mug/front"), std::string::npos) << problems[0];

  db.addView(makeView("mug", "front", 1, 3000), IfViewExists::Replace);  // re-enrolling repairs it
  EXPECT_TRUE(db.integrityCheck().empty());

  const std::string id = rawQuery(path, "SELECT id FROM views WHERE name = 'front'");
  rawExec(path, "UPDATE views SET normals = zeroblob(12) WHERE id = " + id);
  expectError([&] { db.getView("mug", "front"); }, ErrorCode::Database, {"normals blob has 12 bytes"});
  db.addView(makeView("mug", "front", 1, 3000), IfViewExists::Replace);

  const std::string id2 = rawQuery(path, "SELECT id FROM views WHERE name = 'front'");
  rawExec(path, "UPDATE descriptors SET feature_values = substr(feature_values, 1, 7) WHERE kind = 'fpfh' AND view_id = " + id2);
  expectError([&] { db.getView("mug", "front"); }, ErrorCode::Database, {"mug/front", "fpfh", "feature_values blob has 7 bytes"});
  db.addView(makeView("mug", "front", 1, 3000), IfViewExists::Replace);

  const std::string id3 = rawQuery(path, "SELECT id FROM views WHERE name = 'front'");
  std::vector<unsigned char> keypoints(4 * 300, 0);  // 300 keypoints (every 10th of 3000 points), all 0...
  for (int i = 0; i < 4; ++i) keypoints[4 + i] = 0xFF;  // ...but the second, which is 0xFFFFFFFF
  rawExecWithBlob(path, "UPDATE descriptors SET keypoints = ?1 WHERE kind = 'fpfh' AND view_id = " + id3, keypoints);
  expectError([&] { db.getView("mug", "front"); }, ErrorCode::Database, {"mug/front", "keypoint index 4294967295"});
  rawExec(path, "UPDATE descriptors SET keypoints = substr(keypoints, 1, 3) WHERE kind = 'fpfh' AND view_id = " + id3);
  expectError([&] { db.getView("mug", "front"); }, ErrorCode::Database, {"keypoints blob has 3 bytes"});
  rawExec(path, "UPDATE descriptors SET count = 2 WHERE kind = 'global' AND view_id = " + id3);
  EXPECT_EQ(db.integrityCheck().size(), 1u);
}

TEST_F(model_db_store, ReadOnlyConnectionReadsButRefusesChanges) {
  db.addView(makeView("mug", "front", 1, 100));
  auto reader = ModelDatabase::open(path, OpenMode::ReadOnly);
  EXPECT_EQ(reader.mode(), OpenMode::ReadOnly);
  EXPECT_EQ(reader.loadAllViews().size(), 1u);
  const std::vector<std::string> parts = {path, "is read-only (opened ReadOnly)"};
  expectError([&] { reader.addView(makeView("mug", "side", 2, 100)); }, ErrorCode::Database, parts);
  expectError([&] { reader.removeView("mug", "front"); }, ErrorCode::Database, parts);
  expectError([&] { reader.removeObject("mug"); }, ErrorCode::Database, parts);
  expectError([&] { reader.replaceDescriptors(1, {}, {}); }, ErrorCode::Database, parts);
  expectError([&] { reader.setObjectMetadata("mug", "{}"); }, ErrorCode::Database, parts);
  EXPECT_EQ(reader.catalogueVersion(), 1u);
  // The check above is ours; SQLite itself also refuses writes on this connection (SQLITE_OPEN_READONLY),
  // which a raw write through the same flags shows:
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(raw, "DELETE FROM views", nullptr, nullptr, nullptr), SQLITE_READONLY);
  sqlite3_close_v2(raw);
}

TEST_F(model_db_store, CatalogueVersionPollingSeesAnotherConnectionsChange) {
  auto reader = ModelDatabase::open(path, OpenMode::ReadOnly);
  EXPECT_EQ(reader.catalogueVersion(), 0u);
  db.addView(makeView("mug", "front", 1, 100));
  EXPECT_EQ(reader.catalogueVersion(), 1u) << "a poll must not be stuck on an old snapshot";
  std::uint64_t version = 0;
  EXPECT_EQ(reader.loadAllViews(&version).size(), 1u);
  EXPECT_EQ(version, 1u);
}

TEST_F(model_db_store, MovedDatabaseKeepsWorking) {
  db.addView(makeView("mug", "front", 1, 10));
  ModelDatabase moved = std::move(db);
  EXPECT_EQ(moved.listObjects().size(), 1u);
  EXPECT_EQ(moved.path(), path);
}

}  // namespace
}  // namespace objrec::test
