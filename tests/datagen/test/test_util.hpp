// Small helpers shared by the datagen tests: temporary folders, file and CSV reading, nearest-neighbour distances.
#pragma once

#include "objrec/cloud.hpp"

#include "../../support/files_and_processes.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

namespace objrec::datagen::test {

using testsupport::TempDir;

using testsupport::readFile;

inline void writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// Rows of a CSV file (first row = header), split at commas; no quoting (the generator writes none).
inline std::vector<std::vector<std::string>> readCsv(const std::filesystem::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(readFile(p));
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

/// For each point of `query`, the distance to its nearest point of `reference`, capped at `cap` (grid search).
inline std::vector<float> nearestDistances(const Points3f& query, const Points3f& reference, float cap = 0.01f) {
  auto key = [cap](const Eigen::Vector3f& p) {
    return std::array<std::int64_t, 3>{std::int64_t(std::floor(p.x() / cap)), std::int64_t(std::floor(p.y() / cap)),
                                       std::int64_t(std::floor(p.z() / cap))};
  };
  struct Hash {
    std::size_t operator()(const std::array<std::int64_t, 3>& k) const {
      return std::size_t(k[0] * 73856093 ^ k[1] * 19349663 ^ k[2] * 83492791);
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<int>, Hash> grid;
  for (int i = 0; i < int(reference.size()); ++i) grid[key(reference[i])].push_back(i);
  std::vector<float> d;
  d.reserve(query.size());
  for (const auto& q : query) {
    const auto k = key(q);
    float best = cap;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int i : it->second) best = std::min(best, (reference[i] - q).norm());
        }
    d.push_back(best);
  }
  return d;
}

inline float median(std::vector<float> v) {
  if (v.empty()) return std::nanf("");
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace objrec::datagen::test
