// Helpers of the scansim tests: small meshes written as OFF files (the tests need no --meshes folder), CSV reading.
#pragma once

#include "objrec/scansim/primitives.hpp"

#include "../../support/files_and_processes.hpp"

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace objrec::scansim::test {

using testsupport::readFile;
using testsupport::TempDir;

inline void writeOff(const std::filesystem::path& path, const Mesh& mesh) {
  std::ofstream out(path);
  out << "OFF\n" << mesh.vertices.size() << " " << mesh.triangles.size() << " 0\n";
  for (const auto& v : mesh.vertices) out << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : mesh.triangles) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

inline Mesh scaled(Mesh m, const Eigen::Vector3f& s) {
  for (auto& v : m.vertices) v = v.cwiseProduct(s);
  return m;
}

/// A folder of four small meshes: cube, slab and ball (enrolled in the tests) and rod (the unknown one).
inline void writeTestMeshes(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  writeOff(dir / "cube.off", unitBox());
  writeOff(dir / "slab.off", scaled(unitBox(), {1.f, 0.6f, 0.25f}));
  writeOff(dir / "ball.off", unitSphere(3));
  writeOff(dir / "rod.off", scaled(unitCylinder(32), {0.3f, 0.3f, 1.f}));
}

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

}  // namespace objrec::scansim::test
