// Helpers of the enrolment and CLI tests: generated datasets (objrec_datagen), file and CSV reading; temporary
// folders and processes come from tests/support.
#pragma once

#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"

#include "../../support/files_and_processes.hpp"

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
using testsupport::lines;
using testsupport::ProcessResult;
using testsupport::q;
using testsupport::readFile;
using testsupport::runProcess;
using testsupport::TempDir;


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


/// A PLY file of `n` NaN points.
inline void writeNanPly(const fs::path& p, int n) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < n; ++i) s << "nan nan nan\n";
  writeFile(p, s.str());
}


}  // namespace objrec::test
