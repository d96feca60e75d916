// Faults around the model database, with the real service process, a real SQLite file and real clients (issue 12
// section 3): the service killed (SIGKILL) in the middle of live enrolments at many points, objrec-enroll and the
// service killed during a dataset import, a database that cannot grow (disk full), and a database locked by
// another writer. Nothing committed may be lost, nothing half
// written may appear, the catalogue version never goes backwards, and recognition goes on.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <future>
#include <mutex>
#include <set>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 20;
const Watchdog watchdog(std::chrono::seconds(420));

using Clock = std::chrono::steady_clock;

std::vector<PointCloud> viewFrames(const std::string& dataset, const std::string& object, int view) {
  char name[32];
  std::snprintf(name, sizeof name, "view_%02d.pcd", view);
  return {loadCloud((fs::path(dataset) / "models" / object / name).string())};
}

/// What the file holds, read with the library while the service is down.
struct DbState {
  std::uint64_t version = 0;
  std::set<std::string> probe_views;  // views of the object the test enrols
};

DbState readState(const std::string& path, const std::string& probe) {
  auto db = ModelDatabase::open(path, OpenMode::ReadOnly);
  DbState s;
  s.version = db.catalogueVersion();
  for (const auto& o : db.listObjects()) {
    if (o.name != probe) continue;
    for (const auto& v : db.listViews(probe)) {
      // A view that is there is whole: its points and every descriptor it was stored with.
      const ModelViewData d = db.getView(probe, v.name);
      EXPECT_GT(d.cloud.size(), 0u) << v.name;
      EXPECT_FALSE(d.fpfh.empty()) << v.name;
      EXPECT_FALSE(d.global_descriptor.empty()) << v.name;
      s.probe_views.insert(v.name);
    }
  }
  return s;
}

/// Every view a database file holds, in the order an import writes them ((object, view) sorted), with its
/// points; each checked whole (points and descriptors). An absent file holds none.
using Views = std::map<std::pair<std::string, std::string>, std::size_t>;
Views viewsIn(const std::string& path, std::uint64_t* version = nullptr) {
  Views out;
  if (version) *version = 0;
  if (!fs::exists(path)) return out;
  auto db = ModelDatabase::open(path, OpenMode::ReadOnly);
  if (version) *version = db.catalogueVersion();
  for (const auto& o : db.listObjects())
    for (const auto& v : db.listViews(o.name)) {
      const ModelViewData d = db.getView(o.name, v.name);
      EXPECT_GT(d.cloud.size(), 0u) << o.name << "/" << v.name;
      EXPECT_FALSE(d.fpfh.empty()) << o.name << "/" << v.name;
      EXPECT_FALSE(d.global_descriptor.empty()) << o.name << "/" << v.name;
      out[{o.name, v.name}] = d.cloud.size();
    }
  return out;
}

/// True when `part` is the first part.size() views of `all`, with the same points: what an import that was
/// stopped after part.size() views leaves behind.
bool isPrefix(const Views& part, const Views& all) {
  if (part.size() > all.size()) return false;
  return std::equal(part.begin(), part.end(), all.begin());
}

/// Polls `path`'s catalogue version (read-only, beside the writer: WAL) until it reaches `version`, `stop()`
/// holds or `timeout` passes. True when the version was reached.
template <class Stop>
bool waitForVersion(const std::string& path, std::uint64_t version, Stop stop, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end && !stop()) {
    try {
      if (fs::exists(path) && ModelDatabase::open(path, OpenMode::ReadOnly).catalogueVersion() >= version) return true;
    } catch (const std::exception&) {
      // The writer is still creating the file.
    }
    std::this_thread::sleep_for(2ms);
  }
  return false;
}

/// Deletes a database file with its WAL and journal files (the process that wrote it is gone).
void removeDatabase(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path + suffix);
}

/// A child process (args[0] the executable) with stdout and stderr appended to `log`; killed with the test.
pid_t spawn(std::vector<std::string> args, const std::string& log) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) std::_Exit(127);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  return pid;
}

class DatabaseFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    db = tmp / "models.db";
  }
  ServiceOptions serviceOptions(std::vector<std::string> extra = {}) const {
    return ServiceOptions{db, domain, 2, 16, std::move(extra), tmp / "service.log"};
  }
  std::string writeConfig(const std::string& enrolment_yaml) const {
    const std::string path = tmp / "faults.yaml";
    std::ofstream(path) << "enrolment:\n" << enrolment_yaml;
    return path;
  }
  ProcessResult check() const {
    return runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(db) + " check", tmp.path());
  }
  Query firstQuery() const { return readQueries(dataset).front(); }

  TempDir tmp{"faults_db"};
  std::string dataset, db;
  int domain = 0;
};

// kill -9 at seeded random points of a stream of live enrolments: each restart finds a sound file holding every
// acknowledged change, at most the one change in flight besides (whole), and a catalogue version that only grew.
TEST_F(DatabaseFaults, KillNineDuringLiveEnrolmentLosesNothingAndLeavesNoHalfChange) {
  const std::string probe = "probe";
  const std::string source_object = smallSpec().objects.front();
  std::vector<std::vector<PointCloud>> frames;
  for (int v = 0; v < 2; ++v) frames.push_back(viewFrames(dataset, source_object, v));

  std::mt19937 rng(12);  // seeded: the same kill points every run
  std::uniform_int_distribution<int> delay_ms(0, 2500);
  constexpr int kIterations = 12;
  const auto budget = Clock::now() + 300s;  // bounded in time as well as in count
  ServiceProcess service(serviceOptions());
  std::uint64_t highest_seen = readState(db, probe).version;
  std::set<std::string> expected;  // the probe's views the file must hold: acknowledged, plus in-flight changes it kept
  int kills_mid_change = 0, in_flight_kept = 0, iterations = 0;
  for (int it = 0; it < kIterations && Clock::now() < budget; ++it, ++iterations) {
    const DbState before = readState(db, probe);
    ASSERT_GE(before.version, highest_seen);
    if (it > 0) service.start();
    const int kill_after = delay_ms(rng);

    Client client(clientOptions(domain));
    ASSERT_TRUE(client.waitForService(20s)) << service.log();
    // The restarted service serves the file as it is: never an older version than any seen before.
    const auto status = client.status(5s);
    ASSERT_TRUE(status);
    EXPECT_GE(status->catalogue_version, highest_seen);

    // Enrolments back to back (adds, and removes of earlier adds) until the service dies.
    std::mutex mutex;
    std::vector<std::string> acked_adds, acked_removes;
    std::string in_flight;  // "+view" or "-view" of the change whose answer did not come
    std::uint64_t last_version = 0;
    std::thread enroller([&] {
      for (int n = 0;; ++n) {
        const bool remove = n % 3 == 2;
        const std::string view = "k" + std::to_string(it) + "_" + std::to_string(remove ? n - 1 : n);
        {
          std::lock_guard<std::mutex> lock(mutex);
          in_flight = (remove ? "-" : "+") + view;
        }
        const EnrolmentReply r = remove ? client.removeView(probe, view, 4s)
                                        : client.addView(probe, view, frames[n % 2], {}, 4s);
        std::lock_guard<std::mutex> lock(mutex);
        if (!r.ok()) return;  // the service is gone (SERVICE_LOST, TIMEOUT): this change is in doubt
        EXPECT_GT(r.catalogue_version, last_version);
        last_version = r.catalogue_version;
        (remove ? acked_removes : acked_adds).push_back(view);
        in_flight.clear();
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(kill_after));
    EXPECT_EQ(service.stop(SIGKILL, 10s), 128 + SIGKILL);
    enroller.join();

    // After the kill: the file is sound ...
    const ProcessResult c = check();
    ASSERT_EQ(c.exit_code, 0) << "kill after " << kill_after << " ms: " << c.out << c.err;
    // ... holds every acknowledged change and the one in flight either whole or not at all.
    const DbState after = readState(db, probe);
    const std::uint64_t acked = acked_adds.size() + acked_removes.size();
    ASSERT_TRUE(after.version == before.version + acked ||
                (!in_flight.empty() && after.version == before.version + acked + 1))
        << "iteration " << it << " kill after " << kill_after << " ms: version " << before.version << " -> "
        << after.version << " with " << acked << " acknowledged, in flight '" << in_flight << "'";
    const bool in_flight_committed = after.version == before.version + acked + 1;
    kills_mid_change += in_flight.empty() ? 0 : 1;
    EXPECT_EQ(before.probe_views, expected);  // nothing changed while the service was down
    for (const auto& v : acked_adds) expected.insert(v);
    for (const auto& v : acked_removes) expected.erase(v);
    in_flight_kept += in_flight_committed ? 1 : 0;
    if (in_flight_committed) {
      if (in_flight[0] == '+') expected.insert(in_flight.substr(1));
      else expected.erase(in_flight.substr(1));
    }
    EXPECT_EQ(after.probe_views, expected) << "iteration " << it << ", in flight '" << in_flight << "'";
    EXPECT_GE(after.version, last_version);
    highest_seen = std::max({highest_seen, after.version, last_version});
  }
  EXPECT_GE(iterations, 5) << "too few iterations within the time budget";
  EXPECT_GE(kills_mid_change, 1) << "no kill hit a change in flight";
  EXPECT_EQ(readState(db, probe).probe_views, expected);
  std::printf("kill -9 during live enrolment: %d kills, %d during a change (%d of those kept whole, the others not "
              "at all), %zu probe views at the end, catalogue version %llu\n",
              iterations, kills_mid_change, in_flight_kept, expected.size(), (unsigned long long)highest_seen);

  // And the last restart serves recognition from the file as it was left.
  service.start();
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  const RecognitionReply r = client.recognize(loadCloud(firstQuery().file), {}, 30s);
  EXPECT_TRUE(r.ok()) << toString(r.status) << ": " << r.message;
  EXPECT_EQ(r.output.catalogue_version, highest_seen);
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();
}

/// The import tests' bookkeeping: after each run, killed or not, the file passes `objrec-enroll check` and holds
/// each view whole or not at all -- exactly the import's first views in its write order, as many as the catalogue
/// version counts -- and the version never went back.
struct ImportRuns {
  Views all;           // what the uninterrupted import stores
  std::string target;  // the file imported into
  fs::path dir;        // for check's output files
  std::size_t stored = 0;
  std::uint64_t version = 0;
  int kills = 0, partial = 0;  // partial: kills that left some but not all views

  bool enough() const { return kills >= 4 && partial >= 1; }

  /// Where run `run` is killed. Even runs: at a random time within what the missing views take of `import_ms`
  /// (a resumed import skips the stored ones). Odd runs: once the file holds k more views, k random, so that
  /// kills land mid-import too.
  struct KillPoint {
    bool by_time = true;
    long delay_ms = 0;
    std::uint64_t at_version = 0;
    std::string str() const {
      return by_time ? "kill after " + std::to_string(delay_ms) + " ms" : "kill at " + std::to_string(at_version) + " views";
    }
  };
  KillPoint killPoint(int run, long import_ms, std::mt19937& rng) const {
    const std::size_t missing = all.size() - stored;
    KillPoint k;
    k.by_time = run % 2 == 0 || missing < 2;
    k.delay_ms = std::uniform_int_distribution<long>(0, import_ms * long(missing) / long(all.size()))(rng);
    k.at_version = version + std::uniform_int_distribution<std::size_t>(1, std::max<std::size_t>(1, missing - 1))(rng);
    return k;
  }
  void record(int run, bool killed) {
    std::uint64_t v = 0;
    const Views now = viewsIn(target, &v);
    if (fs::exists(target)) {
      const ProcessResult c = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(target) + " check", dir);
      EXPECT_EQ(c.exit_code, 0) << "run " << run << ": " << c.out << c.err;
    }
    EXPECT_TRUE(isPrefix(now, all)) << "run " << run << ": " << now.size() << " views are not the import's first ones";
    EXPECT_EQ(v, now.size()) << "run " << run;  // each stored view is one change; nothing else was written
    EXPECT_GE(v, version) << "run " << run;
    kills += killed ? 1 : 0;
    partial += killed && !now.empty() && now.size() < all.size() ? 1 : 0;
    version = v;
    stored = now.size();
  }
  /// At the end: enough kills, one of them mid-import, and the uninterrupted import's views.
  void expectEnd(const char* what, long import_ms) const {
    EXPECT_GE(kills, 4);
    EXPECT_GE(partial, 1) << "no kill hit the import between its first and last view";
    EXPECT_EQ(viewsIn(target), all);
    std::printf("kill -9 %s an import of %zu views (%ld ms uninterrupted): %d kills, %d of them with part of the "
                "views stored\n", what, all.size(), import_ms, kills, partial);
  }
  /// When a kill came after the last view there is nothing left to interrupt: the next run starts from no file.
  void startOverIfComplete() {
    if (stored < all.size()) return;
    removeDatabase(target);
    stored = 0;
    version = 0;
  }
};

// kill -9 of objrec-enroll during an offline dataset import, at seeded random points, then the same import again
// (it skips what is stored), each run checked by ImportRuns. A last run left alone ends with the views of an
// uninterrupted import.
TEST_F(DatabaseFaults, KillNineDuringAnOfflineImportLeavesWholeViewsAndTheImportResumes) {
  const std::string ref = tmp / "reference.db";
  const auto t0 = Clock::now();
  const ProcessResult full = runProcess(std::string(OBJREC_ENROLL_EXE) + " --db " + q(ref) + " import --dataset " + q(dataset), tmp.path());
  const long full_ms = long(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count());
  ASSERT_EQ(full.exit_code, 0) << full.out << full.err;
  ImportRuns runs{viewsIn(ref), tmp / "import.db", tmp.path()};
  ASSERT_GE(runs.all.size(), 6u);

  const std::string log = tmp / "import.log";
  std::mt19937 rng(31);  // seeded: the same kill points every run
  bool finished = false;
  const auto budget = Clock::now() + 150s;  // bounded in time as well as in count
  for (int run = 0; run < 16 && Clock::now() < budget && !HasFailure(); ++run) {
    const bool kill = run < 12 && !runs.enough();
    const auto at = runs.killPoint(run, full_ms, rng);
    const pid_t pid = spawn({OBJREC_ENROLL_EXE, "--db", runs.target, "import", "--dataset", dataset}, log);
    ASSERT_GT(pid, 0);
    int status = 0;
    pid_t done = 0;
    const auto exited = [&] { return done != 0 || (done = ::waitpid(pid, &status, WNOHANG)) != 0; };
    if (!kill) waitForVersion(runs.target, ~0ull, exited, 120s);
    else if (at.by_time) waitForVersion(runs.target, ~0ull, exited, std::chrono::milliseconds(at.delay_ms));
    else waitForVersion(runs.target, at.at_version, exited, 60s);
    if (!exited()) {
      ::kill(pid, SIGKILL);
      ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    }
    const bool killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    ASSERT_TRUE(killed || (WIFEXITED(status) && WEXITSTATUS(status) == 0)) << "run " << run << ": " << readFile(log);
    runs.record(run, killed);
    if (!kill) {
      finished = !killed;
      break;
    }
    runs.startOverIfComplete();
  }
  ASSERT_TRUE(finished) << "the last import did not finish within the bound";
  runs.expectEnd("of objrec-enroll during", full_ms);
}

// The same with the service: kill -9 of objrec-service while it imports a dataset for a client over DDS, a
// restart, and the import asked for again; the client's call always returns. A last run left alone is answered
// OK and ends with the views of SetUp's (library) import of the same dataset.
TEST_F(DatabaseFaults, KillNineOfTheServiceDuringAnImportLeavesWholeViewsAndTheImportResumes) {
  ImportRuns runs{viewsIn(db), tmp / "service_import.db", tmp.path()};
  ASSERT_GE(runs.all.size(), 6u);
  // How long the import takes when nothing happens, into a scratch file: the kill points lie within it.
  long import_ms = 0;
  {
    ServiceProcess timing(ServiceOptions{tmp / "timing.db", domain, 2, 16, {"--create"}, tmp / "timing.log"});
    Client client(clientOptions(domain));
    ASSERT_TRUE(client.waitForService(20s)) << timing.log();
    const auto t0 = Clock::now();
    const EnrolmentReply r = client.importDataset(dataset, {}, std::chrono::milliseconds(120'000));
    import_ms = long(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count());
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_EQ(r.imported, runs.all.size());
    EXPECT_EQ(timing.stop(SIGTERM, 30s), 0) << timing.log();
  }
  ServiceProcess service(ServiceOptions{runs.target, domain, 2, 16, {"--create"}, tmp / "service.log"});
  std::mt19937 rng(47);
  bool finished = false;
  const auto budget = Clock::now() + 240s;
  for (int run = 0; run < 14 && Clock::now() < budget && !HasFailure(); ++run) {
    if (run > 0) service.start();
    const bool kill = run < 10 && !runs.enough();
    const auto at = runs.killPoint(run, import_ms, rng);
    Client client(clientOptions(domain));
    ASSERT_TRUE(client.waitForService(20s)) << service.log();
    std::future<EnrolmentReply> reply =
        std::async(std::launch::async, [&] { return client.importDataset(dataset, {}, std::chrono::milliseconds(120'000)); });
    if (kill) {
      const auto answered = [&] { return reply.wait_for(0s) == std::future_status::ready; };
      if (at.by_time) std::this_thread::sleep_for(std::chrono::milliseconds(at.delay_ms));
      else waitForVersion(runs.target, at.at_version, answered, 60s);
      EXPECT_EQ(service.stop(SIGKILL, 10s), 128 + SIGKILL);
    }
    ASSERT_EQ(reply.wait_for(150s), std::future_status::ready) << "the import call did not return";
    const EnrolmentReply r = reply.get();
    if (r.ok()) {  // left alone, or answered before the kill landed
      EXPECT_EQ(r.failed, 0u) << r.message;
      EXPECT_EQ(r.imported + r.skipped, runs.all.size());
    } else {
      ASSERT_TRUE(kill) << toString(r.status) << ": " << r.message;
      // Lost with the service, or not sent because it was already gone.
      EXPECT_TRUE(r.status == ReplyStatus::ServiceLost || r.status == ReplyStatus::Timeout ||
                  r.status == ReplyStatus::NoService)
          << toString(r.status) << ": " << r.message;
    }
    if (!kill) EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();
    runs.record(run, kill);
    std::printf("run %d: %s, %s, %zu views stored\n", run, kill ? at.str().c_str() : "no kill", toString(r.status),
                runs.stored);
    if (!kill) {
      finished = r.ok();
      break;
    }
    runs.startOverIfComplete();
  }
  ASSERT_TRUE(finished) << "the last import was not answered OK within the bound";
  runs.expectEnd("of the service during", import_ms);
}

// A database that cannot grow (enrolment.db_max_mib at its present size: SQLite's max_page_count, the same
// SQLITE_FULL a full disk gives): the enrolment is refused with a message naming the problem, the file is
// unchanged and sound, and recognition goes on.
TEST_F(DatabaseFaults, AFullDatabaseRefusesTheEnrolmentClearlyAndChangesNothing) {
  const double mib = double(fs::file_size(db)) / (1024.0 * 1024.0);
  const DbState before = readState(db, "probe");
  char limit[64];
  std::snprintf(limit, sizeof limit, "  db_max_mib: %.6f\n", mib);
  ServiceProcess service(serviceOptions({"--config", writeConfig(limit)}));
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  const PointCloud query = loadCloud(firstQuery().file);
  const RecognitionReply first = client.recognize(query, {}, 30s);
  ASSERT_TRUE(first.ok()) << first.message;

  const auto frames = viewFrames(dataset, smallSpec().objects.front(), 0);
  for (int attempt = 0; attempt < 2; ++attempt) {  // a second attempt fails the same way: nothing was left open
    const EnrolmentReply r = client.addView("probe", "full_" + std::to_string(attempt), frames, {}, 60s);
    EXPECT_EQ(r.status, ReplyStatus::DatabaseError) << toString(r.status) << ": " << r.message;
    EXPECT_NE(r.message.find("disk is full"), std::string::npos) << r.message;
    EXPECT_EQ(r.catalogue_version, before.version);
  }
  // Recognition goes on, with the same catalogue.
  const RecognitionReply during = client.recognize(query, {}, 30s);
  ASSERT_TRUE(during.ok()) << during.message;
  EXPECT_EQ(during.output.catalogue_version, before.version);
  ASSERT_EQ(during.output.clusters.size(), first.output.clusters.size());
  EXPECT_EQ(during.output.clusters[0].object, first.output.clusters[0].object);
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();

  const DbState after = readState(db, "probe");
  EXPECT_EQ(after.version, before.version);
  EXPECT_TRUE(after.probe_views.empty());
  const ProcessResult c = check();
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

// Another process holds the write lock (BEGIN EXCLUSIVE through the SQLite C API): an enrolment waits
// enrolment.db_busy_timeout_ms, then is answered BUSY; recognitions meanwhile are answered as usual; once the
// lock is released the same enrolment succeeds.
TEST_F(DatabaseFaults, ALockedDatabaseAnswersBusyAfterTheTimeoutAndRecognitionGoesOn) {
  ServiceProcess service(serviceOptions({"--config", writeConfig("  db_busy_timeout_ms: 1500\n")}));
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  const PointCloud query = loadCloud(firstQuery().file);
  const std::uint64_t v0 = readState(db, "probe").version;

  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &other, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(other);

  const auto frames = viewFrames(dataset, smallSpec().objects.front(), 0);
  std::future<EnrolmentReply> enrolment = std::async(std::launch::async, [&] {
    return client.addView("probe", "locked", frames, {}, 60s);
  });
  // Recognition is not held up by the lock (the service reads through its own connection, WAL mode).
  int recognised = 0;
  while (enrolment.wait_for(0s) != std::future_status::ready && recognised < 3) {
    const RecognitionReply r = client.recognize(query, {}, 30s);
    EXPECT_TRUE(r.ok()) << toString(r.status) << ": " << r.message;
    EXPECT_EQ(r.output.catalogue_version, v0);
    ++recognised;
  }
  ASSERT_EQ(enrolment.wait_for(60s), std::future_status::ready);
  const EnrolmentReply busy = enrolment.get();
  EXPECT_EQ(busy.status, ReplyStatus::Busy) << toString(busy.status) << ": " << busy.message;
  EXPECT_NE(busy.message.find("locked by another process"), std::string::npos) << busy.message;
  EXPECT_NE(busy.message.find("1500 ms"), std::string::npos) << busy.message;
  EXPECT_EQ(busy.catalogue_version, v0);
  EXPECT_GE(recognised, 1);

  ASSERT_EQ(sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  const EnrolmentReply ok = client.addView("probe", "locked", frames, {}, 60s);
  EXPECT_EQ(ok.status, ReplyStatus::Ok) << toString(ok.status) << ": " << ok.message;
  EXPECT_EQ(ok.catalogue_version, v0 + 1);
  const std::string log = service.log();
  EXPECT_NE(log.find("status=BUSY"), std::string::npos) << log;
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();
  const ProcessResult c = check();
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
}

}  // namespace
}  // namespace objrec::itest
