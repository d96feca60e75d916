// Shapes and temporary folders for the objrec_eval tests.
#pragma once

#include "objrec/cloud.hpp"

#include "../../support/files_and_processes.hpp"

#include <Eigen/Geometry>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <unistd.h>

namespace objrec::eval::test {

/// Random points on the surface of an axis-aligned box of size (a, b, c) centred at the origin,
/// about one point per spacing^2 of area.
inline Points3f boxSurface(double a, double b, double c, double spacing, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  Points3f pts;
  const Eigen::Vector3d size(a, b, c);
  for (int axis = 0; axis < 3; ++axis) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    const int n = static_cast<int>(size[i] * size[j] / (spacing * spacing));
    for (int side = -1; side <= 1; side += 2)
      for (int k = 0; k < n; ++k) {
        Eigen::Vector3d p;
        p[axis] = side * size[axis] / 2;
        p[i] = u(rng) * size[i];
        p[j] = u(rng) * size[j];
        pts.push_back(p.cast<float>());
      }
  }
  return pts;
}

/// Random points on a closed cylinder (radius r, height h) about the z axis, centred at the origin.
inline Points3f cylinderSurface(double r, double h, double spacing, unsigned seed = 2) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Points3f pts;
  const int side = static_cast<int>(2 * M_PI * r * h / (spacing * spacing));
  for (int k = 0; k < side; ++k) {
    const double phi = 2 * M_PI * u(rng);
    pts.emplace_back(r * std::cos(phi), r * std::sin(phi), (u(rng) - 0.5) * h);
  }
  const int cap = static_cast<int>(M_PI * r * r / (spacing * spacing));
  for (int s = -1; s <= 1; s += 2)
    for (int k = 0; k < cap; ++k) {
      const double rho = r * std::sqrt(u(rng)), phi = 2 * M_PI * u(rng);
      pts.emplace_back(rho * std::cos(phi), rho * std::sin(phi), s * h / 2);
    }
  return pts;
}

/// Points filling the surface of an L-shaped prism: arms of length `la` (along x) and `lb` (along y), width w,
/// thickness t (along z), sampled on a grid (spacing) over the union of the two boxes' surfaces.
inline Points3f lShape(double la, double lb, double w, double t, double spacing) {
  Points3f pts;
  auto addBox = [&](Eigen::Vector3d lo, Eigen::Vector3d hi) {
    for (double x = lo.x(); x <= hi.x() + 1e-9; x += spacing)
      for (double y = lo.y(); y <= hi.y() + 1e-9; y += spacing)
        for (double z = lo.z(); z <= hi.z() + 1e-9; z += spacing) {
          const bool surface = std::abs(x - lo.x()) < 1e-9 || std::abs(x - hi.x()) < spacing * 0.99 ||
                               std::abs(y - lo.y()) < 1e-9 || std::abs(y - hi.y()) < spacing * 0.99 ||
                               std::abs(z - lo.z()) < 1e-9 || std::abs(z - hi.z()) < spacing * 0.99;
          if (surface) pts.emplace_back(x, y, z);
        }
  };
  addBox({0, 0, 0}, {la, w, t});
  addBox({0, w, 0}, {w, lb, t});
  return pts;
}

inline Points3f transformed(const Points3f& pts, const Eigen::Isometry3d& T) {
  Points3f out;
  for (const auto& p : pts) out.push_back((T * p.cast<double>()).cast<float>());
  return out;
}

using testsupport::TempDir;

}  // namespace objrec::eval::test
