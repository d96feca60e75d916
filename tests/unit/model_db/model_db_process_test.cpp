// Tests with a second, real process (model_db_test_helper, started with posix_spawn so it shares no SQLite state
// with the test): crash safety under SIGKILL, readers during writes, locks, and file permissions.
#include "model_db_change_plan.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <iostream>
#include <random>
#include <set>
#include <thread>

#ifndef OBJREC_MODEL_DB_HELPER
#error "OBJREC_MODEL_DB_HELPER must name the helper executable"
#endif

namespace objrec::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const std::string kHelper = OBJREC_MODEL_DB_HELPER;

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

// The number N of the last complete "<word> N" line in `output`, or `fallback`.
std::uint64_t lastNumberAfter(const std::string& output, const std::string& word, std::uint64_t fallback) {
  std::uint64_t last = fallback;
  std::size_t pos = 0;
  const std::string key = "\n" + word + " ";
  const std::string text = "\n" + output;
  while ((pos = text.find(key, pos)) != std::string::npos) {
    pos += key.size();
    const auto end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a line cut by the kill
    last = std::stoull(text.substr(pos, end - pos));
  }
  return last;
}

// ---- crash safety -------------------------------------------------------------------------------------------

// A child enrols large views (and replaces, re-indexes and removes them) back to back; it is SIGKILLed at random
// moments, several rounds. After each kill the file must be sound, hold exactly the first N changes of the plan
// where N is its catalogue version (every view complete: points, normals, descriptors bit-exact), and N must be
// the number the child reported committed, or one more (killed after the commit record reached the WAL, e.g.
// during the fsync of synchronous=FULL, before COMMIT returned and the child could report it).
TEST(model_db_process, KilledWriterLeavesTheDatabaseBeforeOrAfterEachChange) {
  TempDir dir;
  const std::string path = dir.file("models.db");
  const char* seed_env = std::getenv("OBJREC_KILL_SEED");
  const std::uint32_t seed = seed_env ? static_cast<std::uint32_t>(std::stoul(seed_env)) : std::random_device{}();
  std::cout << "kill schedule seed " << seed << " (rerun with OBJREC_KILL_SEED=" << seed << ")\n";
  RecordProperty("kill_seed", std::to_string(seed));
  std::mt19937 rng(seed);

  constexpr int kRounds = 16;
  constexpr std::size_t kMinPoints = 3000, kMaxPoints = 8000;
  ChangePlan plan(kMinPoints, kMaxPoints);
  int rounds_with_unreported_commit = 0;
  int kills_inside_a_write = 0;  // killed after "writing N" and before "committed N": inside the ModelDatabase call
  int kills_rolled_back = 0;     // ...and change N is not in the file: killed before its commit record was written
  const auto start = Clock::now();
  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    ChildProcess child({kHelper, "enrol", path, "1000000", std::to_string(kMinPoints), std::to_string(kMaxPoints)});
    std::uint64_t reported = plan.version();
    // Every third round is killed while it may still be opening the file (WAL recovery after the last kill).
    if (round > 0 && round % 3 == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 30)(rng)));
    } else {
      const auto ready = child.readLine(10s);
      ASSERT_TRUE(ready && ready->rfind("ready ", 0) == 0) << (ready ? *ready : "no output") << child.readRest();
      std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(20, 500)(rng)));
    }
    child.killHard();
    const int status = child.wait();
    const std::string output = child.readRest();
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the child ended on its own: " << output;
    const std::uint64_t writing = lastNumberAfter(output, "writing", 0);
    reported = lastNumberAfter(output, "committed", reported);
    if (writing > reported) ++kills_inside_a_write;

    // What a service would do next: open the file read-only (this also recovers the WAL) and check it.
    auto db = ModelDatabase::open(path, OpenMode::ReadOnly);
    EXPECT_EQ(rawQuery(path, "PRAGMA integrity_check"), "ok");
    const auto problems = db.integrityCheck();
    EXPECT_TRUE(problems.empty()) << problems.front();
    std::uint64_t version = 0;
    const auto views = db.loadAllViews(&version);
    ASSERT_GE(version, reported) << "a change reported as committed was lost";
    ASSERT_LE(version, reported + 1) << "more changes than the child made";
    if (version == reported + 1) ++rounds_with_unreported_commit;
    if (writing > reported && version == reported) ++kills_rolled_back;
    ASSERT_GE(version, plan.version());
    plan.advanceTo(version);
    EXPECT_EQ(compareWithPlan(views, plan), "");
    std::cout << "round " << round << ": catalogue version " << version << ", " << views.size() << " views\n";
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::cout << kRounds << " kills, " << kills_inside_a_write << " of them inside a ModelDatabase change call ("
            << kills_rolled_back << " before the commit record, " << rounds_with_unreported_commit
            << " after it, e.g. during the fsync), " << plan.version() << " committed changes, " << seconds << " s\n";
  EXPECT_GT(plan.version(), 20u) << "too few changes to mean anything";
  // Most of the child's time is spent inside the write calls (blob inserts, fsync), so with 8 rounds killed at
  // random moments of the loop, missing every one of them means the test no longer tests what it claims.
  EXPECT_GE(kills_inside_a_write, 2);
}

// ---- concurrency --------------------------------------------------------------------------------------------

// A service-like reader loads the whole catalogue again and again while another process enrols. Every snapshot
// must be exactly the plan's state at the snapshot's catalogue version, and versions never go back.
TEST(model_db_process, ReaderSeesConsistentSnapshotsWhileAnotherProcessWrites) {
  TempDir dir;
  const std::string path = dir.file("models.db");
  ModelDatabase::open(path, OpenMode::ReadWrite, true);
  constexpr std::uint64_t kChanges = 40;
  auto reader = ModelDatabase::open(path, OpenMode::ReadOnly, false, 1000ms);
  ChildProcess writer({kHelper, "enrol", path, std::to_string(kChanges), "2000", "5000"});

  ChangePlan plan(2000, 5000);
  std::set<std::uint64_t> seen;
  int reads = 0;
  bool done = false;
  const auto deadline = Clock::now() + 60s;
  while (!done && Clock::now() < deadline) {
    std::uint64_t version = 0;
    const auto views = reader.loadAllViews(&version);
    ++reads;
    ASSERT_GE(version, plan.version()) << "the catalogue version went back";
    plan.advanceTo(version);
    ASSERT_EQ(compareWithPlan(views, plan), "");
    EXPECT_GE(reader.catalogueVersion(), version);
    seen.insert(version);
    while (auto line = writer.readLine(0ms)) {
      ASSERT_NE(line->rfind("error", 0), 0u) << *line;
      done = done || *line == "committed " + std::to_string(kChanges);
    }
  }
  ASSERT_TRUE(done) << "the writer did not finish";
  const int status = writer.wait();
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << writer.readRest();
  EXPECT_EQ(reader.catalogueVersion(), kChanges);
  std::size_t intermediate = 0;
  for (auto v : seen) intermediate += (v > 0 && v < kChanges);
  std::cout << reads << " consistent snapshots, " << intermediate << " distinct versions seen mid-enrolment\n";
  EXPECT_GE(intermediate, 3u) << "the reader did not overlap the writer";
}

// ---- locks --------------------------------------------------------------------------------------------------

TEST(model_db_process, WriteLockOfAnotherProcessBlocksWritersButNotReaders) {
  TempDir dir;
  const std::string path = dir.file("models.db");
  ModelDatabase::open(path, OpenMode::ReadWrite, true).addView(makeView("mug", "front", 1, 1000));

  ChildProcess holder({kHelper, "hold-write-lock", path});
  ASSERT_EQ(holder.readLine(10s).value_or("no output"), "locked");

  // Opening works (nothing to create or migrate), and so does reading: WAL readers use the last commit.
  auto db = ModelDatabase::open(path, OpenMode::ReadWrite, false, 1000ms);
  const auto t0 = Clock::now();
  EXPECT_EQ(db.loadAllViews().size(), 1u);
  EXPECT_EQ(db.listObjects().size(), 1u) << "the holder's uncommitted object is invisible";
  EXPECT_EQ(db.catalogueVersion(), 1u);
  EXPECT_LT(Clock::now() - t0, 500ms) << "reads must not wait for the writer (they would take >= 1000 ms)";

  const auto t1 = Clock::now();
  expectError([&] { db.addView(makeView("mug", "side", 2, 100)); }, ErrorCode::Busy,
              {"model database " + path + " is locked by another process", "1000 ms"});
  EXPECT_GE(Clock::now() - t1, 950ms) << "the busy timeout was not waited";
  EXPECT_EQ(db.catalogueVersion(), 1u);

  holder.writeLine("release");
  EXPECT_EQ(holder.wait(), 0);
  db.addView(makeView("mug", "side", 2, 100));
  EXPECT_EQ(db.catalogueVersion(), 2u);
}

TEST(model_db_process, ExclusiveLockOfAnotherProcessIsReportedAtOpen) {
  TempDir dir;
  const std::string path = dir.file("models.db");
  ModelDatabase::open(path, OpenMode::ReadWrite, true).addView(makeView("mug", "front", 1, 100));

  ChildProcess holder({kHelper, "hold-exclusive-lock", path});
  ASSERT_EQ(holder.readLine(10s).value_or("no output"), "locked");
  for (auto mode : {OpenMode::ReadOnly, OpenMode::ReadWrite}) {
    expectError([&] { ModelDatabase::open(path, mode, false, 200ms); }, ErrorCode::Busy,
                {path, "is locked by another process", "200 ms"});
  }
  holder.closeStdin();
  EXPECT_EQ(holder.wait(), 0);
  EXPECT_EQ(ModelDatabase::open(path, OpenMode::ReadOnly).loadAllViews().size(), 1u);
}

// ---- permissions --------------------------------------------------------------------------------------------

// Runs `try-open` in the helper as an unprivileged user: root (these tests run as root in CI) ignores file
// permissions, so chmod alone would prove nothing. The helper drops to uid/gid 65534 when it is root; when the
// tests run unprivileged it keeps the current user, for whom chmod is effective as it is. Returns the helper's
// result line ("ok <views>" / "error ...").
std::string tryOpenUnprivileged(const std::string& path, const char* mode) {
  ChildProcess child({kHelper, "try-open", path, mode, "1"});
  const std::string uid = child.readLine(10s).value_or("no output");
  if (uid.rfind("uid ", 0) != 0) return "skip: " + uid + child.readRest();
  if (uid == "uid 0") return "skip: could not drop root privileges";
  const std::string result = child.readLine(10s).value_or("no output");
  child.wait();
  return result;
}

void allowEveryone(const std::filesystem::path& p, mode_t mode) { ASSERT_EQ(chmod(p.c_str(), mode), 0); }

TEST(model_db_process, ReadOnlyFileIsReportedToAWriterAndStillReadable) {
  TempDir dir;
  const std::string path = dir.file("models.db");
  {
    auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
    db.addView(makeView("mug", "front", 1, 100));
    db.addView(makeView("mug", "side", 2, 100));
  }
  allowEveryone(dir.path(), 0777);  // the directory is writable (for -wal/-shm), only the file is not
  allowEveryone(path, 0444);

  const std::string rw = tryOpenUnprivileged(path, "rw");
  if (rw.rfind("skip", 0) == 0) GTEST_SKIP() << rw;
  EXPECT_EQ(rw.rfind("error database error: ", 0), 0u) << rw;
  EXPECT_NE(rw.find("model database " + path + " is read-only"), std::string::npos) << rw;
  EXPECT_EQ(tryOpenUnprivileged(path, "ro"), "ok 2");
  EXPECT_EQ(rawQuery(path, "SELECT count(*) FROM views"), "2") << "nothing was written";
}

TEST(model_db_process, ReadOnlyDirectoryIsReportedToWritersAndReaders) {
  TempDir dir;
  const auto sub = dir.path() / "ro";
  std::filesystem::create_directory(sub);
  const std::string path = (sub / "models.db").string();
  {
    auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
    db.addView(makeView("mug", "front", 1, 100));
  }  // closed: no -wal/-shm left, a writer would have to create them
  ASSERT_FALSE(std::filesystem::exists(path + "-wal"));
  allowEveryone(dir.path(), 0755);
  allowEveryone(path, 0666);  // the file itself is writable...
  allowEveryone(sub, 0555);   // ...but its directory is not

  const std::string rw = tryOpenUnprivileged(path, "rw");
  if (rw.rfind("skip", 0) == 0) GTEST_SKIP() << rw;
  EXPECT_EQ(rw.rfind("error database error: ", 0), 0u) << rw;
  EXPECT_NE(rw.find("model database " + path + " is read-only"), std::string::npos) << rw;

  // A WAL limitation, not a choice of ours: even a reader must create <file>-shm, so in a read-only directory
  // (without a -shm left behind) it cannot read either. The message must say so rather than "read-only".
  const std::string ro = tryOpenUnprivileged(path, "ro");
  EXPECT_NE(ro.find("cannot be read: it is in WAL mode"), std::string::npos) << ro;
  EXPECT_NE(ro.find(path + "-shm"), std::string::npos) << ro;
  allowEveryone(sub, 0755);
}

}  // namespace
}  // namespace objrec::test
