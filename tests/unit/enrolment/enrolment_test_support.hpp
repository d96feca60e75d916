// Helpers of the enrolment and CLI tests: temporary folders, generated datasets (objrec_datagen), file and CSV
// reading, and running a tool as a separate process.
#pragma once

#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace objrec::test {

namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed with everything in it when the object goes out of scope.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("objrec-enrolment-" + tag + "-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& sub) const { return (path_ / sub).string(); }

 private:
  fs::path path_;
};

/// A small dataset spec: `objects` from the catalogue, `views` views of `frames` frames each, `queries`
/// isolated queries of enrolled objects, no unknown objects and no scenes. Generates in well under a second.
inline datagen::DatasetSpec smallSpec(std::vector<std::string> objects, int views, int frames = 1, int queries = 0) {
  datagen::DatasetSpec s = datagen::presetSpec("test-small");
  s.objects = std::move(objects);
  s.unknown.clear();
  s.unknown_fraction = 0.f;
  s.views = views;
  s.frames = frames;
  s.queries = queries;
  s.scenes = 0;
  return s;
}

/// Generates `spec` into `dir` and returns `dir`.
inline std::string makeDataset(const datagen::DatasetSpec& spec, const std::string& dir) {
  datagen::generateDataset(spec, dir);
  return dir;
}

inline std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void writeFile(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// Rows of a CSV file (first row = header), split at commas; no quoting.
inline std::vector<std::vector<std::string>> readCsv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(readFile(p));
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(std::move(cells));
  }
  return rows;
}

/// Non-empty lines of a text.
inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

/// A PLY file of `n` NaN points.
inline void writeNanPly(const fs::path& p, int n) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < n; ++i) s << "nan nan nan\n";
  writeFile(p, s.str());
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
  const std::string full = command + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(full.c_str());
  ProcessResult r;
  if (status != -1 && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.out = readFile(out);
  r.err = readFile(err);
  return r;
}

/// `s` quoted for the shell.
inline std::string q(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace objrec::test
