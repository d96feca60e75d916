// Small helpers shared by the datagen tests: temporary folders, file and CSV reading, nearest-neighbour distances.
#pragma once

#include "objrec/cloud.hpp"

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

/// A fresh folder under the system temp dir, removed when the object goes out of scope.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("objrec-datagen-" + tag + "-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& sub) const { return (path_ / sub).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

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
