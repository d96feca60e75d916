// Helpers of the integration tests: a generated dataset enrolled into a real SQLite database, the real
// objrec-service started as a separate process on a private DDS domain on loopback, and a process watchdog.
//
// Domains: every test executable has its own base domain id (kDomainBase, 16 apart), and every test in it adds
// its index, so that tests run in parallel by `ctest -j` never see each other's services.
#pragma once

#include "objrec/client.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/model_db.hpp"

#include "../../support/files_and_processes.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifndef OBJREC_SERVICE_EXE
#error "OBJREC_SERVICE_EXE must name the objrec-service executable"
#endif

namespace objrec::itest {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testsupport::lines;
using testsupport::ProcessResult;
using testsupport::q;
using testsupport::readFile;
using testsupport::runProcess;
using testsupport::TempDir;


/// The index of the running test among every test of this executable (stable: registration order).
inline int testIndex() {
  const auto* u = ::testing::UnitTest::GetInstance();
  const auto* current = u->current_test_info();
  int index = 0;
  for (int s = 0; s < u->total_test_suite_count(); ++s) {
    const auto* suite = u->GetTestSuite(s);
    for (int t = 0; t < suite->total_test_count(); ++t) {
      const auto* info = suite->GetTestInfo(t);
      if (current && std::string(info->test_suite_name()) == current->test_suite_name() &&
          std::string(info->name()) == current->name())
        return index;
      ++index;
    }
  }
  return index;
}

/// This test's private domain: the executable's base + the test's index (at most 15 tests per executable).
inline int testDomain(int base) { return base + testIndex() % 16; }

/// Kills this process (and, through PR_SET_PDEATHSIG, the service it started) if a test hangs.
class Watchdog {
 public:
  explicit Watchdog(std::chrono::seconds limit) {
    std::thread([limit] {
      std::this_thread::sleep_for(limit);
      std::fprintf(stderr, "integration test watchdog: still running after %lld s, aborting\n", (long long)limit.count());
      std::fflush(stderr);
      std::_Exit(124);
    }).detach();
  }
};

// ---- data ------------------------------------------------------------------------------------------------

/// A small dataset: the test-small preset (3 objects x 4 views, 2 frames; 8 queries), or `objects` of it.
inline datagen::DatasetSpec smallSpec(std::vector<std::string> objects = {}, int queries = 8) {
  datagen::DatasetSpec s = datagen::presetSpec("test-small");
  if (!objects.empty()) s.objects = std::move(objects);
  s.unknown.clear();
  s.unknown_fraction = 0.f;
  s.queries = queries;
  s.scenes = 0;
  return s;
}

/// A query of the generated dataset with its ground truth (queries.csv).
struct Query {
  std::string id, object, file;
  Eigen::Vector3d t_sensor_object = Eigen::Vector3d::Zero();
};

inline std::vector<Query> readQueries(const std::string& dataset_dir) {
  std::vector<Query> out;
  std::istringstream in(readFile(fs::path(dataset_dir) / "queries.csv"));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (c.size() < 5) continue;
    Query q;
    q.id = c[0];
    q.object = c[1];
    q.file = (fs::path(dataset_dir) / "queries" / (c[0] + ".pcd")).string();
    q.t_sensor_object = Eigen::Vector3d(std::stod(c[2]), std::stod(c[3]), std::stod(c[4]));
    out.push_back(q);
  }
  return out;
}

/// The dataset's query with the most points, loaded: the longest recognition, so that requests pile up behind it.
inline PointCloud largestQueryCloud(const std::string& dataset_dir) {
  PointCloud big;
  for (const Query& q : readQueries(dataset_dir)) {
    PointCloud c = loadCloud(q.file);
    if (c.size() > big.size()) big = std::move(c);
  }
  return big;
}

/// Generates `spec` into `dir`/dataset and enrols its models with the real Enroller into `dir`/models.db.
/// Returns the dataset folder.
inline std::string makeDatabase(const datagen::DatasetSpec& spec, const TempDir& dir, const std::string& db_name = "models.db") {
  const std::string dataset = dir / "dataset";
  if (!fs::exists(dataset)) datagen::generateDataset(spec, dataset);
  auto db = ModelDatabase::open(dir / db_name, OpenMode::ReadWrite, true);
  Enroller enroller(db, Config{});
  const ImportReport report = enroller.importDataset(dataset);
  if (!report.errors.empty()) throw std::runtime_error("import failed: " + report.errors.front().message);
  return dataset;
}

// ---- the service process ---------------------------------------------------------------------------------

struct ServiceOptions {
  std::string db;
  int domain = 0;
  int workers = 2;
  int queue = 16;
  std::vector<std::string> extra;  ///< more command-line arguments
  std::string log;                 ///< stderr and stdout of the service (appended)
};

/// The real objrec-service, started with --interface lo. Killed (SIGKILL) when destroyed while still running.
class ServiceProcess {
 public:
  /// `wrapper`: a command the service runs under (absolute path first), e.g. valgrind.
  explicit ServiceProcess(ServiceOptions o, std::vector<std::string> wrapper = {})
      : o_(std::move(o)), wrapper_(std::move(wrapper)) {
    start();
  }
  ~ServiceProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  void start() {
    std::vector<std::string> args = {OBJREC_SERVICE_EXE, "--db", o_.db, "--domain", std::to_string(o_.domain),
                                     "--interface", "lo", "--workers", std::to_string(o_.workers), "--queue",
                                     std::to_string(o_.queue)};
    args.insert(args.end(), o_.extra.begin(), o_.extra.end());
    args.insert(args.begin(), wrapper_.begin(), wrapper_.end());
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the service dies with the test (a crash, the watchdog)
      if (::getppid() != parent) std::_Exit(127);
      const int fd = ::open(o_.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      std::_Exit(127);
    }
  }

  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_status_ = status;
      pid_ = 0;
      return false;
    }
    return true;
  }

  /// Sends `sig` and waits up to `timeout` for the exit. Returns the exit code, 128+signal if killed by one,
  /// or -1 if it did not exit in time (it is then killed).
  int stop(int sig = SIGTERM, std::chrono::milliseconds timeout = 20s) {
    if (pid_ <= 0) return decode(exit_status_);
    ::kill(pid_, sig);
    return waitExit(timeout);
  }

  int waitExit(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (!running()) return decode(exit_status_);
      std::this_thread::sleep_for(10ms);
    }
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = 0;
    return -1;
  }

  std::string log() const { return readFile(o_.log); }
  const ServiceOptions& options() const { return o_; }

 private:
  static int decode(int status) {
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
    return -1;
  }
  ServiceOptions o_;
  std::vector<std::string> wrapper_;
  pid_t pid_ = 0;
  int exit_status_ = 0;
};

/// For a fixture's TearDown: a service still running at the end of a test must stop cleanly on SIGTERM.
inline void expectCleanStop(const std::unique_ptr<ServiceProcess>& service) {
  if (!service || !service->running()) return;
  EXPECT_EQ(service->stop(), 0) << service->log();
}

/// Client options for a service on `domain` on loopback.
inline ClientOptions clientOptions(int domain, const std::string& client_id = "") {
  ClientOptions c;
  c.domain = domain;
  c.network_interface = "lo";
  c.client_id = client_id;
  c.discovery_timeout = std::chrono::milliseconds(15000);
  return c;
}

/// What a finished command left behind.



/// The request ids of every reply line of a service log (objrec-service's `event=reply request_id=...`), with how
/// often each was answered.
inline std::map<std::string, int> replies(const std::string& log) {
  std::map<std::string, int> ids;
  const std::string key = "event=reply request_id=";
  for (std::size_t p = log.find(key); p != std::string::npos; p = log.find(key, p + 1)) {
    const std::size_t b = p + key.size();
    ++ids[log.substr(b, log.find(' ', b) - b)];
  }
  return ids;
}

/// Counts the occurrences of `needle` in `text`.
inline std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + needle.size())) ++n;
  return n;
}

}  // namespace objrec::itest
