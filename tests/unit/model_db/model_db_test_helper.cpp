// A separate process for the model_db tests: a real "other process" (fresh SQLite state, its own locks) that
// enrols views, holds locks, or opens a file with other privileges. Driven by model_db_process_test.cpp.
//
//   model_db_test_helper enrol <db> <max_version> <min_points> <max_points>
//       Opens (creating) <db>, continues the ChangePlan from the file's catalogue version and prints
//       "ready <version>", then for every change "writing <version>" right before the ModelDatabase call and
//       "committed <version>" after it returned, until the catalogue is at <max_version>.
//   model_db_test_helper hold-write-lock <db>        BEGIN IMMEDIATE + an uncommitted insert; prints "locked",
//   model_db_test_helper hold-exclusive-lock <db>    or an EXCLUSIVE locking-mode transaction (blocks readers);
//       both hold the lock until stdin gets a line or closes, then roll back.
//   model_db_test_helper try-open <db> <rw|ro> <as_nobody: 0|1>
//       Optionally drops to uid/gid 65534 first (only when root), prints "uid <n>", then opens <db> (read-write
//       also tries a change) and prints "ok <views>" or "error <code> <message>".
#include "model_db_change_plan.hpp"

#include <grp.h>

#include <iostream>

namespace {

using namespace objrec;
using namespace objrec::test;

void say(const std::string& line) {
  const std::string data = line + "\n";
  if (write(STDOUT_FILENO, data.data(), data.size()) < 0) std::_Exit(3);  // unbuffered: survives SIGKILL
}

int enrol(const std::string& path, std::uint64_t max_version, std::size_t min_points, std::size_t max_points) {
  auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
  ChangePlan plan(min_points, max_points);
  plan.advanceTo(db.catalogueVersion());
  say("ready " + std::to_string(plan.version()));
  while (plan.version() < max_version) {
    const auto change = plan.next();
    ChangePlan::perform(db, change, [&] { say("writing " + std::to_string(plan.version() + 1)); });
    plan.apply(change);
    say("committed " + std::to_string(plan.version()));
  }
  return 0;
}

int holdLock(const std::string& path, bool exclusive) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    say(std::string("error open ") + sqlite3_errmsg(db));
    return 2;
  }
  const char* sql = exclusive ? "PRAGMA locking_mode = EXCLUSIVE; BEGIN EXCLUSIVE; SELECT count(*) FROM views;"
                              : "BEGIN IMMEDIATE; INSERT INTO objects (name, created_at) VALUES ('uncommitted', 'x');";
  char* message = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    say(std::string("error lock ") + (message ? message : ""));
    return 2;
  }
  say("locked");
  std::string line;
  std::getline(std::cin, line);
  sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close_v2(db);
  return 0;
}

int tryOpen(const std::string& path, bool read_write, bool as_nobody) {
  if (as_nobody && geteuid() == 0) {
    const gid_t nobody = 65534;
    if (setgroups(0, nullptr) != 0 || setgid(nobody) != 0 || setuid(nobody) != 0) {
      say("error setuid " + std::string(std::strerror(errno)));
      return 2;
    }
  }
  say("uid " + std::to_string(geteuid()));
  try {
    auto db = ModelDatabase::open(path, read_write ? OpenMode::ReadWrite : OpenMode::ReadOnly, false,
                                  std::chrono::milliseconds(500));
    const auto views = db.loadAllViews();
    if (read_write) db.addView(makeView("helper", "written_by_helper", 1, 50));
    say("ok " + std::to_string(views.size()));
  } catch (const Error& e) {
    say(std::string("error ") + toString(e.code()) + ": " + e.what());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.size() == 5 && args[0] == "enrol") {
      return enrol(args[1], std::stoull(args[2]), std::stoul(args[3]), std::stoul(args[4]));
    }
    if (args.size() == 2 && args[0] == "hold-write-lock") return holdLock(args[1], false);
    if (args.size() == 2 && args[0] == "hold-exclusive-lock") return holdLock(args[1], true);
    if (args.size() == 4 && args[0] == "try-open") return tryOpen(args[1], args[2] == "rw", args[3] == "1");
  } catch (const std::exception& e) {
    say(std::string("error ") + e.what());
    return 2;
  }
  std::cerr << "usage: see the comment at the top of model_db_test_helper.cpp\n";
  return 64;
}
