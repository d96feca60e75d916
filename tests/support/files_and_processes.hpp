// Helpers shared by the integration and enrolment tests: temporary folders, reading files and lines, and running
// a tool as a separate process with its output captured.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace objrec::testsupport {

namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed with everything in it when the object goes out of scope
/// (write permission is restored first: tests make it read-only).
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "tmp") {
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("objrec-test-" + tag + "-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string str() const { return path_.string(); }
  /// The path of `name` inside the folder.
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string operator/(const std::string& name) const { return file(name); }

 private:
  fs::path path_;
};

inline std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Non-empty lines of a text.
inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

/// `s` quoted for the shell.
inline std::string q(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// What a finished process left behind.
struct ProcessResult {
  int exit_code = -1;  ///< -1: killed by a signal (a crash)
  std::string out, err;
};

/// Runs `command` (a shell command line) with stdout and stderr captured in files of `dir`.
inline ProcessResult runProcess(const std::string& command, const fs::path& dir) {
  static int counter = 0;
  const fs::path out = dir / ("stdout-" + std::to_string(++counter) + ".txt");
  const fs::path err = dir / ("stderr-" + std::to_string(counter) + ".txt");
  const std::string full = command + " >" + q(out.string()) + " 2>" + q(err.string()) + " </dev/null";
  const int status = std::system(full.c_str());
  ProcessResult r;
  if (status != -1 && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.out = readFile(out);
  r.err = readFile(err);
  return r;
}

}  // namespace objrec::testsupport
