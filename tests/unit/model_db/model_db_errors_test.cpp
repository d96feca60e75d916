// Files that are not usable model databases, each with a real file: missing, not SQLite, corrupt, another
// application's, empty, newer schema. (Locks and permissions need a second process: model_db_process_test.cpp.)
#include "model_db_test_support.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

namespace objrec::test {
namespace {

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

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// Overwrites `bytes.size()` bytes at `offset` of an existing file.
void patchFile(const std::string& path, std::size_t offset, const std::string& bytes) {
  std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// A closed database with two views (closing the last connection checkpoints and removes the WAL).
std::string makeDatabase(const TempDir& dir) {
  const std::string path = dir.file("models.db");
  auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
  db.addView(makeView("mug", "front", 1, 2000));
  db.addView(makeView("mug", "side", 2, 2000));
  return path;
}

TEST(model_db_errors, MissingFileIsNotFoundUnlessCreating) {
  TempDir dir;
  const std::string path = dir.file("nope.db");
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadWrite); }, ErrorCode::NotFound,
              {path, "does not exist", "create_if_missing"});
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadOnly, true); }, ErrorCode::NotFound,
              {path, "does not exist"});
  EXPECT_FALSE(std::filesystem::exists(path)) << "a failed open must not leave a file behind";

  expectError([&] { ModelDatabase::open(dir.file("missing_dir/models.db"), OpenMode::ReadWrite, true); },
              ErrorCode::NotFound, {"missing_dir", "does not exist"});

  auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(model_db_errors, DirectoryIsNotADatabase) {
  TempDir dir;
  expectError([&] { ModelDatabase::open(dir.path().string(), OpenMode::ReadOnly); }, ErrorCode::Database,
              {"is a directory"});
}

TEST(model_db_errors, NonSqliteFileIsRefusedAndLeftUntouched) {
  TempDir dir;
  const std::string path = dir.file("notes.db");
  const std::string text = "This is a text file that someone named .db by mistake.\n";
  writeFile(path, text);
  for (auto mode : {OpenMode::ReadWrite, OpenMode::ReadOnly}) {
    expectError([&] { ModelDatabase::open(path, mode, true); }, ErrorCode::Database,
                {path, "is not an objrec model database or is corrupt", "file is not a database"});
  }
  EXPECT_EQ(readFile(path), text);
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
}

TEST(model_db_errors, DamagedHeaderIsNotADatabase) {
  TempDir dir;
  const std::string path = makeDatabase(dir);
  patchFile(path, 0, "Not SQLite at all");
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadOnly); }, ErrorCode::Database,
              {path, "is not an objrec model database or is corrupt"});
}

TEST(model_db_errors, DamagedTablePageIsReportedAsCorrupt) {
  TempDir dir;
  const std::string path = makeDatabase(dir);
  const auto page_size = std::stoul(rawQuery(path, "PRAGMA page_size"));
  const auto root = std::stoul(rawQuery(path, "SELECT rootpage FROM sqlite_schema WHERE name = 'views'"));
  patchFile(path, (root - 1) * page_size, std::string(page_size, '\x5a'));  // the views table's b-tree root

  auto db = ModelDatabase::open(path, OpenMode::ReadOnly);  // the schema page is intact: open succeeds
  expectError([&] { db.loadAllViews(); }, ErrorCode::Database,
              {path, "is not an objrec model database or is corrupt", "malformed"});
  std::vector<std::string> problems;
  try {
    problems = db.integrityCheck();
  } catch (const Error& e) {
    problems.push_back(e.what());  // SQLite may also refuse to walk the damaged tree at all
  }
  EXPECT_FALSE(problems.empty());
}

TEST(model_db_errors, AnotherApplicationsDatabaseIsRefusedAndLeftUntouched) {
  TempDir dir;
  const std::string path = dir.file("other.db");
  rawExec(path, "CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT); CREATE TABLE orders (id INTEGER)");
  const std::string before = readFile(path);
  for (auto mode : {OpenMode::ReadWrite, OpenMode::ReadOnly}) {
    expectError([&] { ModelDatabase::open(path, mode, true); }, ErrorCode::Database,
                {path, "is not an objrec model database", "no objrec meta table", "its tables: customers, orders"});
  }
  EXPECT_EQ(readFile(path), before) << "not switched to WAL, not initialised";
  EXPECT_EQ(rawQuery(path, "PRAGMA journal_mode"), "delete");

  // A `meta` table of someone else's.
  const std::string other = dir.file("other_meta.db");
  rawExec(other, "CREATE TABLE meta (name TEXT, data BLOB)");
  expectError([&] { ModelDatabase::open(other, OpenMode::ReadWrite); }, ErrorCode::Database,
              {"is not an objrec model database", "meta table is not objrec's"});
  const std::string third = dir.file("third_meta.db");
  rawExec(third, "CREATE TABLE meta (key TEXT, value); INSERT INTO meta VALUES ('application', 'photos')");
  expectError([&] { ModelDatabase::open(third, OpenMode::ReadOnly); }, ErrorCode::Database,
              {"is not an objrec model database", "application 'objrec'"});
}

TEST(model_db_errors, EmptyFileIsInitialisedOnlyWhenCreating) {
  TempDir dir;
  const std::string path = dir.file("empty.db");
  writeFile(path, "");
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadWrite); }, ErrorCode::Database,
              {path, "empty SQLite file", "create_if_missing"});
  expectError([&] { ModelDatabase::open(path, OpenMode::ReadOnly); }, ErrorCode::Database, {"empty SQLite file"});
  auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
  EXPECT_EQ(db.catalogueVersion(), 0u);
}

TEST(model_db_errors, NewerSchemaIsRefusedWithAnUpgradeHint) {
  TempDir dir;
  const std::string path = makeDatabase(dir);
  rawExec(path, "UPDATE meta SET value = 99 WHERE key = 'schema_version'");
  const std::string expected = "schema version 99 is newer than this build supports (" +
                               std::to_string(ModelDatabase::supportedSchemaVersion()) + "); upgrade objrec";
  for (auto mode : {OpenMode::ReadWrite, OpenMode::ReadOnly}) {
    expectError([&] { ModelDatabase::open(path, mode); }, ErrorCode::Database, {path, expected});
  }
  EXPECT_EQ(rawQuery(path, "SELECT value FROM meta WHERE key = 'schema_version'"), "99");
}

TEST(model_db_errors, CreatingTwiceKeepsTheExistingDatabase) {
  TempDir dir;
  const std::string path = makeDatabase(dir);
  auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
  EXPECT_EQ(db.loadAllViews().size(), 2u);
  EXPECT_EQ(db.catalogueVersion(), 2u);
}

TEST(model_db_errors, AFileAtItsSizeCapRefusesAChangeAsDiskFullAndKeepsWorking) {
  TempDir dir;
  const std::string path = makeDatabase(dir);
  auto db = ModelDatabase::open(path, OpenMode::ReadWrite);
  db.setMaxSize(std::filesystem::file_size(path));  // no page more than the file has now
  for (int attempt = 0; attempt < 2; ++attempt)  // the failed transaction was rolled back: the second fails alike
    expectError([&] { db.addView(makeView("mug", "big" + std::to_string(attempt), 3, 20000)); }, ErrorCode::Database,
                {path, "the disk is full", "nothing was changed"});
  EXPECT_EQ(db.catalogueVersion(), 2u);
  EXPECT_EQ(db.loadAllViews().size(), 2u);
  EXPECT_TRUE(db.integrityCheck().empty());
  db.setMaxSize(0);  // no cap: the same change goes in
  db.addView(makeView("mug", "big0", 3, 20000));
  EXPECT_EQ(db.catalogueVersion(), 3u);
}

}  // namespace
}  // namespace objrec::test
