// Parametric primitives (issue 11 section 2): cylinders and boxes enrolled by name, without views, in real SQLite
// files; and the schema 2 -> 3 migration of a file written by the build before them (data/schema_v2.db).
#include "model_db_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace objrec::test {
namespace {

template <typename F>
std::string expectError(F&& f, ErrorCode code, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(toString(e.code()), std::string(toString(code))) << e.what();
    for (const auto& part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "'" << part << "' not in: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no objrec::Error thrown";
  return "";
}

// A copy of the schema-2 file that objrec-enroll of commit 2b76fbf wrote (see data/README.md): objects 'ball'
// (views 'a', 'b') and 'cube' (view 'top'), catalogue version 3.
std::string copySchemaV2(const TempDir& dir) {
  const std::string path = dir.file("v2.db");
  std::filesystem::copy_file(std::string(OBJREC_MODEL_DB_TEST_DATA) + "/schema_v2.db", path);
  return path;
}

class model_db_primitive : public ::testing::Test {
 protected:
  TempDir dir;
  std::string path = dir.file("models.db");
  ModelDatabase db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
};

TEST_F(model_db_primitive, CylindersAndBoxesAreStoredListedAndCounted) {
  db.addView(makeView("mug", "front", 1));
  EXPECT_EQ(db.catalogueVersion(), 1u);
  db.addPrimitive("pipe", Primitive::cylinder(0.05, 1.2));
  db.addPrimitive("hose", Primitive::cylinder(0.02));
  db.addPrimitive("crate", Primitive::box(0.4, 0.3, 0.2));
  EXPECT_EQ(db.catalogueVersion(), 4u);  // one change each

  const auto objects = db.listObjects();
  ASSERT_EQ(objects.size(), 4u);
  EXPECT_EQ(objects[0].name, "crate");
  ASSERT_TRUE(objects[0].primitive);
  EXPECT_EQ(objects[0].primitive->shape, PrimitiveShape::Box);
  EXPECT_EQ(objects[0].primitive->sides, Eigen::Vector3d(0.4, 0.3, 0.2));
  EXPECT_EQ(objects[0].view_count, 0u);
  EXPECT_EQ(objects[1].name, "hose");
  ASSERT_TRUE(objects[1].primitive);
  EXPECT_EQ(objects[1].primitive->radius, 0.02);
  EXPECT_EQ(objects[1].primitive->length, 0.0);  // not given
  EXPECT_EQ(objects[2].name, "mug");
  EXPECT_FALSE(objects[2].primitive);
  EXPECT_EQ(objects[2].view_count, 1u);
  ASSERT_TRUE(objects[3].primitive);
  EXPECT_EQ(objects[3].primitive->shape, PrimitiveShape::Cylinder);
  EXPECT_EQ(objects[3].primitive->radius, 0.05);
  EXPECT_EQ(objects[3].primitive->length, 1.2);
  EXPECT_FALSE(objects[3].created_at.empty());

  EXPECT_EQ(describe(*objects[3].primitive), "cylinder, radius 0.05 m, length 1.2 m");
  EXPECT_EQ(describe(*objects[1].primitive), "cylinder, radius 0.02 m, length not given");
  EXPECT_EQ(describe(*objects[0].primitive), "box, sides 0.4 x 0.3 x 0.2 m");
  ASSERT_TRUE(db.getPrimitive("pipe"));
  EXPECT_EQ(db.getPrimitive("pipe")->radius, 0.05);
  EXPECT_FALSE(db.getPrimitive("mug"));
  expectError([&] { db.getPrimitive("valve"); }, ErrorCode::NotFound, {"no object 'valve'", "'pipe'"});

  // A primitive has no views: the recogniser's views are the view-based objects' only.
  const auto views = db.loadAllViews();
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0].object, "mug");
  EXPECT_TRUE(db.listViews("pipe").empty());
  EXPECT_TRUE(db.integrityCheck().empty());
}

TEST_F(model_db_primitive, RemoveObjectRemovesAPrimitiveAndBumpsTheVersion) {
  db.addPrimitive("pipe", Primitive::cylinder(0.05));
  db.removeObject("pipe");
  EXPECT_EQ(db.catalogueVersion(), 2u);
  EXPECT_TRUE(db.listObjects().empty());
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM primitives"), "0");
  expectError([&] { db.removeObject("pipe"); }, ErrorCode::NotFound, {"no object 'pipe'"});
  // The name is free again, for a primitive or for views.
  db.addView(makeView("pipe", "front", 3));
  EXPECT_FALSE(db.getPrimitive("pipe"));
}

TEST_F(model_db_primitive, ReplaceChangesTheShapeInOneChange) {
  db.addPrimitive("pipe", Primitive::cylinder(0.05));
  expectError([&] { db.addPrimitive("pipe", Primitive::cylinder(0.06)); }, ErrorCode::InvalidInput,
              {"primitive 'pipe' already exists", "cylinder, radius 0.05 m", "replace"});
  EXPECT_EQ(db.catalogueVersion(), 1u);
  db.addPrimitive("pipe", Primitive::box(1, 2, 3), true);
  EXPECT_EQ(db.catalogueVersion(), 2u);
  EXPECT_EQ(db.getPrimitive("pipe")->shape, PrimitiveShape::Box);
  EXPECT_EQ(db.listObjects().size(), 1u);
}

TEST_F(model_db_primitive, BadShapesAndNameClashesAreRefusedAndNothingIsStored) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  expectError([&] { db.addPrimitive("pipe", Primitive::cylinder(-0.05)); }, ErrorCode::InvalidInput,
              {path, "primitive 'pipe'", "radius must be > 0", "-0.05"});
  expectError([&] { db.addPrimitive("pipe", Primitive::cylinder(0)); }, ErrorCode::InvalidInput, {"radius must be > 0"});
  expectError([&] { db.addPrimitive("pipe", Primitive::cylinder(nan)); }, ErrorCode::InvalidInput, {"radius must be > 0"});
  expectError([&] { db.addPrimitive("pipe", Primitive::cylinder(0.05, -1)); }, ErrorCode::InvalidInput,
              {"length must be > 0 (or 0: not given)"});
  expectError([&] { db.addPrimitive("pipe", Primitive::cylinder(0.05, inf)); }, ErrorCode::InvalidInput, {"length"});
  expectError([&] { db.addPrimitive("crate", Primitive::box(0.4, 0, 0.2)); }, ErrorCode::InvalidInput,
              {"box side 2 must be > 0"});
  expectError([&] { db.addPrimitive("crate", Primitive::box(0.4, 0.3, nan)); }, ErrorCode::InvalidInput,
              {"box side 3 must be > 0"});
  expectError([&] { db.addPrimitive("", Primitive::cylinder(0.05)); }, ErrorCode::InvalidInput, {"object name is empty"});

  db.addView(makeView("mug", "front", 1));
  expectError([&] { db.addPrimitive("mug", Primitive::cylinder(0.04)); }, ErrorCode::InvalidInput,
              {"object 'mug' already exists with 1 view", "not a primitive"});
  expectError([&] { db.addPrimitive("mug", Primitive::cylinder(0.04), true); }, ErrorCode::InvalidInput,
              {"object 'mug' already exists with 1 view"});
  db.removeView("mug", "front");  // an object without views is still a view-based object
  expectError([&] { db.addPrimitive("mug", Primitive::cylinder(0.04)); }, ErrorCode::InvalidInput,
              {"object 'mug' already exists with 0 views"});

  db.addPrimitive("pipe", Primitive::cylinder(0.05));
  expectError([&] { db.addView(makeView("pipe", "front", 2)); }, ErrorCode::InvalidInput,
              {"view 'pipe/front'", "object 'pipe' is a primitive (cylinder, radius 0.05 m", "has no views"});
  EXPECT_EQ(db.catalogueVersion(), 3u);  // mug/front, its removal, pipe
  EXPECT_TRUE(db.listViews("pipe").empty());
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM primitives"), "1");
}

TEST_F(model_db_primitive, IntegrityCheckReportsDamagedPrimitives) {
  db.addPrimitive("pipe", Primitive::cylinder(0.05));
  db.addPrimitive("crate", Primitive::box(0.4, 0.3, 0.2));
  db.addView(makeView("mug", "front", 1));
  EXPECT_TRUE(db.integrityCheck().empty());
  // What the code refuses, written behind its back: a view under a primitive, a radius the CHECK would refuse.
  rawExec(path, "PRAGMA ignore_check_constraints = ON; UPDATE primitives SET radius = -1 WHERE object_id = "
                "(SELECT id FROM objects WHERE name = 'pipe'); "
                "UPDATE views SET object_id = (SELECT id FROM objects WHERE name = 'crate')");
  // SQLite's integrity_check sees the failed CHECK; ours names the object and the value.
  const auto problems = db.integrityCheck();
  ASSERT_EQ(problems.size(), 3u) << ::testing::PrintToString(problems);
  EXPECT_EQ(problems[0], "integrity_check: CHECK constraint failed in primitives");
  EXPECT_EQ(problems[1], "primitive 'crate' has 1 view (a primitive has none; remove them or the primitive)");
  EXPECT_EQ(problems[2], "primitive 'pipe': the cylinder's radius must be > 0 m (got -1)");
}

TEST(model_db_primitive_migration, ASchema2FileIsMigratedInPlaceKeepingEverything) {
  TempDir dir;
  const std::string path = copySchemaV2(dir);
  ASSERT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'schema_version'"), "2");
  ASSERT_EQ(rawQuery(path, "SELECT count(*) FROM sqlite_schema WHERE name = 'primitives'"), "0");
  std::vector<ModelViewData> before;
  {
    // A reader of this build reads the old file as it is (the migration adds a table only) ...
    auto ro = ModelDatabase::open(path, OpenMode::ReadOnly);
    before = ro.loadAllViews();
    ASSERT_EQ(before.size(), 3u);
    EXPECT_EQ(ro.listObjects().size(), 2u);
    EXPECT_FALSE(ro.listObjects()[0].primitive);
    EXPECT_FALSE(ro.getPrimitive("ball"));
    EXPECT_TRUE(ro.integrityCheck().empty());
    EXPECT_EQ(ro.catalogueVersion(), 3u);
  }
  ASSERT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'schema_version'"), "2");  // ... and leaves it so
  {
    auto db = ModelDatabase::open(path, OpenMode::ReadWrite);  // migrates
    EXPECT_EQ(db.catalogueVersion(), 3u);                       // a migration is not a catalogue change
    const auto after = db.loadAllViews();
    ASSERT_EQ(after.size(), before.size());
    for (std::size_t i = 0; i < after.size(); ++i) {
      EXPECT_EQ(after[i].id, before[i].id);
      EXPECT_EQ(differenceBetween(after[i], before[i]), "") << after[i].object << "/" << after[i].name;
    }
    db.addPrimitive("pipe", Primitive::cylinder(0.05, 2.0));
    EXPECT_EQ(db.catalogueVersion(), 4u);
    EXPECT_TRUE(db.integrityCheck().empty());
  }
  EXPECT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'schema_version'"), "3");
  EXPECT_EQ(rawQuery(path, "SELECT group_concat(version) FROM schema_migrations"), "1,2,3");
  EXPECT_EQ(rawQuery(path, "SELECT description FROM schema_migrations WHERE version = 3"),
            "objects can be parametric primitives (cylinder, box) without views");
  auto again = ModelDatabase::open(path, OpenMode::ReadOnly);
  EXPECT_EQ(again.listObjects().size(), 3u);
  EXPECT_EQ(again.getPrimitive("pipe")->length, 2.0);
}

TEST(model_db_primitive_migration, AFailedMigrationLeavesTheFileAsItWas) {
  TempDir dir;
  const std::string path = copySchemaV2(dir);
  // A table in the way makes migration 3's CREATE TABLE fail half-way through the open.
  rawExec(path, "CREATE TABLE primitives (x INTEGER)");
  const std::string before = rawQuery(path, "SELECT group_concat(version) FROM schema_migrations");
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadWrite); }, ErrorCode::Database,
              {path, "schema migration 3"});
  EXPECT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'schema_version'"), "2");
  EXPECT_EQ(rawQuery(path, "SELECT group_concat(version) FROM schema_migrations"), before);
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM views"), "3");
}

TEST(model_db_primitive_migration, AReadOnlyOpenOfAFileWithoutDescriptorSignaturesStillNeedsAMigration) {
  // Schema 1 lacks a column this build reads: a reader must still be told to migrate it.
  TempDir dir;
  const std::string path = copySchemaV2(dir);
  rawExec(path, "UPDATE meta SET value = 1 WHERE key = 'schema_version'; DELETE FROM schema_migrations WHERE version = 2");
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadOnly); }, ErrorCode::Database,
              {"schema version 1 is older", "open it ReadWrite once to migrate it"});
}

}  // namespace
}  // namespace objrec::test
