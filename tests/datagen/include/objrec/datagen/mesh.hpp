// Triangle meshes for the test-data generator: the procedural catalogue (shapes.hpp) builds them, the mesh
// readers (mesh_io.hpp) load them, the rasterizer (render.hpp) draws them.
#pragma once

#include "objrec/cloud.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace objrec::datagen {

/// An indexed triangle mesh in metres, in the object's own frame.
/// Contract for catalogue and loaded meshes: the origin is the centre of the axis-aligned bounding box and z is
/// "up" (the axis a model view's elevation is measured from). Winding need not be consistent: the rasterizer
/// orients every face normal towards the camera. Parts of a composite may overlap; the z-buffer hides the
/// inner surfaces.
struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  ///< vertex indices, each in [0, vertices.size())

  std::size_t triangleCount() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
};

/// Bounds of the vertices (invalid Aabb for an empty mesh).
Aabb meshBounds(const Mesh& mesh);

/// Appends `part`, after applying `T_mesh_part` to its vertices.
void appendMesh(Mesh& mesh, const Mesh& part, const Eigen::Isometry3f& T_mesh_part = Eigen::Isometry3f::Identity());

/// Applies a rigid or affine transform to every vertex.
void transformMesh(Mesh& mesh, const Eigen::Affine3f& T);

/// Moves the mesh so that its bounding-box centre is the origin.
void centreMesh(Mesh& mesh);

/// Centres the mesh and scales it uniformly so that its largest bounding-box extent is `largest_extent_m`.
/// Throws Error(InvalidInput) for an empty or degenerate (zero-extent) mesh or a non-positive size.
void normalizeMesh(Mesh& mesh, float largest_extent_m);

/// Throws Error(InvalidInput) naming `what` when an index is out of range or a vertex is not finite.
void validateMesh(const Mesh& mesh, const std::string& what);

/// Surface area [m^2].
double meshArea(const Mesh& mesh);

/// `count` points spread over the mesh's surface, each triangle getting a share of them proportional to its area
/// (stratified, so that no triangle is skipped by chance), placed by a hash of (`seed`, index): the same mesh and
/// seed give the same points. The ground truth of an object's shape for evaluators (diameter, symmetries), free of
/// any sensor's artefacts.
std::vector<Eigen::Vector3f> sampleMeshSurface(const Mesh& mesh, std::size_t count, std::uint64_t seed = 1);

}  // namespace objrec::datagen
