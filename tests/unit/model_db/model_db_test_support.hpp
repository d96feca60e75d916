// Shared by the model_db tests, the helper process and the benchmark: temp directories, deterministic test views,
// exact comparison, raw SQLite access for tampering, and a child process with pipes.
#pragma once

#include "objrec/model_db.hpp"

#include "../../support/files_and_processes.hpp"

#include <sqlite3.h>

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace objrec::test {

// ---- temp directory ---------------------------------------------------------------------------------------

using testsupport::TempDir;

// ---- deterministic views ----------------------------------------------------------------------------------

/// splitmix64: a tiny deterministic generator, identical in every build (unlike std distributions).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [lo, hi).
  float uniform(float lo, float hi) { return lo + (hi - lo) * static_cast<float>(next() >> 40) / float(1 << 24); }

 private:
  std::uint64_t state_;
};

/// Descriptors as enrolment would compute them: FPFH at every 10th point for each radius, and a global descriptor.
inline void fillDescriptors(ModelViewData& view, std::uint64_t seed, const std::vector<float>& radii = {0.015f, 0.025f},
                            std::size_t global_dim = 32) {
  Rng rng(seed ^ 0xD5C0FFEEull);
  view.fpfh.clear();
  for (float radius : radii) {
    FpfhSet set;
    set.radius = radius;
    for (std::uint32_t i = 0; i < view.cloud.size(); i += 10) set.keypoints.push_back(i);
    set.values.resize(set.keypoints.size() * kFpfhSize);
    for (auto& v : set.values) v = rng.uniform(0.f, 100.f);
    view.fpfh.push_back(std::move(set));
  }
  view.global_descriptor.resize(global_dim);
  for (auto& v : view.global_descriptor) v = rng.uniform(-1.f, 1.f);
}

/// A view of `n_points` random points with unit normals and descriptors, all determined by `seed`.
inline ModelViewData makeView(const std::string& object, const std::string& name, std::uint64_t seed,
                              std::size_t n_points = 500) {
  ModelViewData view;
  view.object = object;
  view.name = name;
  view.source = "test:seed=" + std::to_string(seed);
  view.voxel_size = 0.003f;
  view.frames = 1 + static_cast<int>(seed % 3);
  view.added_at = "2024-01-02T03:04:05Z";
  Rng rng(seed);
  view.cloud.points.resize(n_points);
  view.cloud.normals.resize(n_points);
  for (std::size_t i = 0; i < n_points; ++i) {
    view.cloud.points[i] = {rng.uniform(-0.1f, 0.1f), rng.uniform(-0.1f, 0.1f), rng.uniform(0.f, 0.2f)};
    Eigen::Vector3f n(rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), rng.uniform(0.1f, 1.f));
    view.cloud.normals[i] = n.normalized();
  }
  view.viewpoint = {rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), 0.5f};
  fillDescriptors(view, seed);
  return view;
}

template <typename T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// Exact (bit-for-bit) equality of everything a view stores, except `id`. Returns "" or the first difference.
inline std::string differenceBetween(const ModelViewData& a, const ModelViewData& b) {
  if (a.object != b.object) return "object " + a.object + " vs " + b.object;
  if (a.name != b.name) return "name " + a.name + " vs " + b.name;
  if (a.source != b.source) return "source";
  if (std::memcmp(&a.voxel_size, &b.voxel_size, sizeof(float)) != 0) return "voxel_size";
  if (a.frames != b.frames) return "frames";
  if (a.added_at != b.added_at) return "added_at " + a.added_at + " vs " + b.added_at;
  if (!sameBytes(a.cloud.points, b.cloud.points)) {
    return "points (" + std::to_string(a.cloud.size()) + " vs " + std::to_string(b.cloud.size()) + ")";
  }
  if (!sameBytes(a.cloud.normals, b.cloud.normals)) return "normals";
  const bool a_nan = a.viewpoint.array().isNaN().all(), b_nan = b.viewpoint.array().isNaN().all();
  if (a_nan != b_nan || (!a_nan && a.viewpoint != b.viewpoint)) return "viewpoint";
  if (a.fpfh.size() != b.fpfh.size()) return "number of FPFH sets";
  for (std::size_t i = 0; i < a.fpfh.size(); ++i) {
    if (a.fpfh[i].radius != b.fpfh[i].radius) return "FPFH radius " + std::to_string(i);
    if (!sameBytes(a.fpfh[i].keypoints, b.fpfh[i].keypoints)) return "FPFH keypoints " + std::to_string(i);
    if (!sameBytes(a.fpfh[i].values, b.fpfh[i].values)) return "FPFH values " + std::to_string(i);
  }
  if (!sameBytes(a.global_descriptor, b.global_descriptor)) return "global descriptor";
  return "";
}

// ---- raw SQLite access (for tampering and for checks that must not go through the code under test) --------

/// Runs `sql` on `path` with a plain sqlite3 connection; throws with sqlite3_errmsg on failure.
inline void rawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  std::string error;
  if (rc == SQLITE_OK) {
    sqlite3_busy_timeout(db, 5000);
    char* message = nullptr;
    rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
    if (rc != SQLITE_OK) error = message ? message : sqlite3_errmsg(db);
    sqlite3_free(message);
  } else {
    error = sqlite3_errmsg(db);
  }
  sqlite3_close_v2(db);
  if (rc != SQLITE_OK) throw std::runtime_error("rawExec(" + sql + "): " + error);
}

/// The first column of the first row of `sql` as text ("" when no row, "error: ..." on failure).
inline std::string rawQuery(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  std::string result;
  const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK ? sqlite3_step(stmt) : SQLITE_ERROR;
  if (rc == SQLITE_ROW) {
    const auto* text = sqlite3_column_text(stmt, 0);
    result = text ? reinterpret_cast<const char*>(text) : "";
  } else if (rc != SQLITE_DONE) {
    result = "error: " + std::string(sqlite3_errmsg(db));
  }
  sqlite3_finalize(stmt);
  sqlite3_close_v2(db);
  return result;
}

/// Runs `sql` with one blob parameter (?1) bound to `bytes`.
inline void rawExecWithBlob(const std::string& path, const std::string& sql, const std::vector<unsigned char>& bytes) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr);
  sqlite3_busy_timeout(db, 5000);
  sqlite3_stmt* stmt = nullptr;
  int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr);
  if (rc == SQLITE_OK) rc = sqlite3_bind_blob(stmt, 1, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
  if (rc == SQLITE_OK) rc = sqlite3_step(stmt);
  const std::string error = sqlite3_errmsg(db);
  sqlite3_finalize(stmt);
  sqlite3_close_v2(db);
  if (rc != SQLITE_DONE) throw std::runtime_error("rawExecWithBlob(" + sql + "): " + error);
}

// ---- child processes ----------------------------------------------------------------------------------------

/// A child process (posix_spawn: a fresh process image, so no SQLite state is inherited from the test) with its
/// stdin and stdout connected to pipes. Killed with SIGKILL and reaped at the end if still running.
class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> argv) {
    int to_child[2], from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) throw std::runtime_error("pipe failed");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, to_child[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, from_child[1], STDOUT_FILENO);
    for (int fd : {to_child[0], to_child[1], from_child[0], from_child[1]}) {
      posix_spawn_file_actions_addclose(&actions, fd);
    }
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(to_child[0]);
    close(from_child[1]);
    stdin_ = to_child[1];
    stdout_ = from_child[0];
    if (rc != 0) {
      pid_ = -1;
      throw std::runtime_error("posix_spawn " + argv[0] + ": " + std::strerror(rc));
    }
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (stdin_ >= 0) close(stdin_);
    close(stdout_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// The next line the child wrote (without '\n'), or nullopt on EOF or when `timeout` passes first.
  std::optional<std::string> readLine(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      pollfd p{stdout_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(std::max<long long>(left.count(), 0))) <= 0) {
        if (left.count() <= 0) return std::nullopt;
        continue;
      }
      char chunk[4096];
      const ssize_t n = read(stdout_, chunk, sizeof chunk);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  /// Everything the child writes until it closes stdout (e.g. after it died).
  std::string readRest() {
    std::string all = std::move(buffer_);
    buffer_.clear();
    char chunk[4096];
    ssize_t n;
    while ((n = read(stdout_, chunk, sizeof chunk)) > 0) all.append(chunk, static_cast<std::size_t>(n));
    return all;
  }

  void writeLine(const std::string& line) {
    const std::string data = line + "\n";
    if (write(stdin_, data.data(), data.size()) != static_cast<ssize_t>(data.size())) {
      throw std::runtime_error("write to child failed");
    }
  }
  void closeStdin() {
    close(stdin_);
    stdin_ = -1;
  }

  void killHard() { kill(pid_, SIGKILL); }

  /// Waits for the child to end; returns its exit status as from waitpid.
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    exited_ = true;
    return status;
  }

  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int stdin_ = -1;
  int stdout_ = -1;
  bool exited_ = false;
  std::string buffer_;
};

}  // namespace objrec::test
