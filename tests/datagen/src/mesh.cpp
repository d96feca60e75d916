#include "objrec/datagen/mesh.hpp"
#include "objrec/datagen/random.hpp"

#include "objrec/error.hpp"

#include <cmath>

namespace objrec::datagen {

Aabb meshBounds(const Mesh& mesh) { return bounds(mesh.vertices); }

void appendMesh(Mesh& mesh, const Mesh& part, const Eigen::Isometry3f& T_mesh_part) {
  const int offset = static_cast<int>(mesh.vertices.size());
  mesh.vertices.reserve(mesh.vertices.size() + part.vertices.size());
  for (const auto& v : part.vertices) mesh.vertices.push_back(T_mesh_part * v);
  mesh.triangles.reserve(mesh.triangles.size() + part.triangles.size());
  for (const auto& t : part.triangles) mesh.triangles.push_back(t.array() + offset);
}

void transformMesh(Mesh& mesh, const Eigen::Affine3f& T) {
  for (auto& v : mesh.vertices) v = T * v;
}

void centreMesh(Mesh& mesh) {
  const Aabb box = meshBounds(mesh);
  if (!box.valid()) return;
  const Eigen::Vector3f c = box.center();
  for (auto& v : mesh.vertices) v -= c;
}

void normalizeMesh(Mesh& mesh, float largest_extent_m) {
  if (!(largest_extent_m > 0)) throw Error(ErrorCode::InvalidInput, "mesh size must be positive");
  const Aabb box = meshBounds(mesh);
  if (mesh.empty() || !box.valid()) throw Error(ErrorCode::InvalidInput, "mesh is empty");
  const float extent = box.size().maxCoeff();
  if (!(extent > 0) || !std::isfinite(extent)) throw Error(ErrorCode::InvalidInput, "mesh has zero extent");
  const Eigen::Vector3f c = box.center();
  const float s = largest_extent_m / extent;
  for (auto& v : mesh.vertices) v = (v - c) * s;
}

void validateMesh(const Mesh& mesh, const std::string& what) {
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& v : mesh.vertices)
    if (!v.allFinite()) throw Error(ErrorCode::InvalidInput, what + ": vertex with non-finite coordinates");
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    if ((t.array() < 0).any() || (t.array() >= n).any())
      throw Error(ErrorCode::InvalidInput, what + ": face " + std::to_string(i) + " refers to a vertex out of range (" +
                                               std::to_string(n) + " vertices)");
  }
}

double meshArea(const Mesh& mesh) {
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

namespace {

/// A uniform value in [0, 1) from (seed, index), by the SplitMix64 finaliser.
double unitHash(std::uint64_t seed, std::uint64_t index) {
  return double(mix64((seed - 1) * 0x9E3779B97F4A7C15ull + index + 0x632BE59BD9B4E019ull) >> 11) *
         (1.0 / 9007199254740992.0);
}

}  // namespace

std::vector<Eigen::Vector3f> sampleMeshSurface(const Mesh& mesh, std::size_t count, std::uint64_t seed) {
  std::vector<Eigen::Vector3f> out;
  const double total = meshArea(mesh);
  if (count == 0 || !(total > 0)) return out;
  out.reserve(count + mesh.triangles.size());
  // Each triangle's quota is its share of `count`; the fractional parts carry over, so the total is `count`.
  double carry = 0;
  std::uint64_t k = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    carry += double(count) * 0.5 * (b - a).cross(c - a).norm() / total;
    for (; carry >= 1.0; carry -= 1.0, ++k) {
      double u = unitHash(seed, 2 * k), v = unitHash(seed, 2 * k + 1);
      if (u + v > 1) {  // fold the square onto the triangle: uniform barycentric coordinates
        u = 1 - u;
        v = 1 - v;
      }
      out.push_back((a + u * (b - a) + v * (c - a)).cast<float>());
    }
  }
  return out;
}

}  // namespace objrec::datagen
