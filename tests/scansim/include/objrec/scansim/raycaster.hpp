// Ray casting with Embree 3: one ray per pixel through the pixel centre of a pinhole camera; the nearest hit gives
// the range along the ray, the geometric normal and which placed shape (instance) was hit.
//
// A Shape is a mesh with its own bounding-volume hierarchy, built once in the mesh's frame. A Scene places shapes
// (rigid or scaled) in the camera frame as Embree instances, so a query with a new pose or an occluder costs
// only a two-instance top-level build, never a rebuild of a mesh.
#pragma once

#include "objrec/datagen/mesh.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace objrec::scansim {

using Mesh = objrec::datagen::Mesh;

/// Pinhole camera: x right, y down, z forward; pixel (u, v) has its centre at integer coordinates.
struct Camera {
  int width = 512, height = 424;
  float fx = 365, fy = 365, cx = 255.5f, cy = 211.5f;

  /// Unit direction of the ray through the centre of pixel (u, v).
  Eigen::Vector3f rayDirection(int u, int v) const {
    return Eigen::Vector3f((float(u) - cx) / fx, (float(v) - cy) / fy, 1.f).normalized();
  }
  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
  /// Full horizontal and vertical fields of view [rad].
  float fovX() const;
  float fovY() const;
};

/// One Embree device per process (Embree's own thread pool is shared by all scenes).
class Device {
 public:
  static Device& instance();
  void* handle() const { return device_; }
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

 private:
  Device();
  void* device_ = nullptr;
};

/// A mesh with its acceleration structure, in the mesh's own frame. Immutable after construction, so one Shape
/// serves every thread.
class Shape {
 public:
  explicit Shape(Mesh mesh);
  ~Shape();
  Shape(const Shape&) = delete;
  Shape& operator=(const Shape&) = delete;
  const Mesh& mesh() const { return mesh_; }
  void* handle() const { return scene_; }

 private:
  Mesh mesh_;
  void* scene_ = nullptr;
};

/// A shape placed in the camera frame (p_camera = T_camera_shape p_shape; T may scale), with a label that hits
/// report (>= 0).
struct Placement {
  const Shape* shape = nullptr;
  Eigen::Affine3f T_camera_shape = Eigen::Affine3f::Identity();
  int label = 0;
};

/// The nearest hit along a ray.
struct Hit {
  float range = std::numeric_limits<float>::infinity();  ///< distance along the (unit) ray; inf = no hit
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();        ///< unit geometric normal, camera frame, facing the ray origin
  int label = -1;                                          ///< Placement::label, -1 = no hit
  bool valid() const { return label >= 0; }
};

/// Placed shapes, ready for rays. Not copyable; cast from any number of threads.
class Scene {
 public:
  explicit Scene(std::vector<Placement> placements);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// Nearest hit of the ray origin + t dir (dir unit length), t in (t_min, t_max).
  Hit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min = 0.f,
           float t_max = std::numeric_limits<float>::infinity()) const;
  /// True when anything lies on the open segment from `from` to `to`, shortened by `margin` metres at the `to`
  /// end (so that the surface holding `to` does not count).
  bool blocked(const Eigen::Vector3f& from, const Eigen::Vector3f& to, float margin = 1e-4f) const;
  const std::vector<Placement>& placements() const { return placements_; }

 private:
  std::vector<Placement> placements_;
  void* scene_ = nullptr;
};

/// Per-pixel result of casting one ray per pixel (row-major, index v * width + u).
struct RangeImage {
  int width = 0, height = 0;
  std::vector<float> range;              ///< metres along the ray; inf where nothing was hit
  std::vector<Eigen::Vector3f> normal;   ///< camera frame, facing the camera
  std::vector<std::int8_t> label;        ///< Placement::label or -1
  std::size_t index(int u, int v) const { return std::size_t(v) * std::size_t(width) + std::size_t(u); }
  std::size_t count(int label) const;
};

/// Casts one ray per pixel from the camera centre (origin of the camera frame).
RangeImage castImage(const Scene& scene, const Camera& camera);

/// Casts only the rays of the pixels in `pixels` (indices into the image); the others stay empty.
RangeImage castPixels(const Scene& scene, const Camera& camera, const std::vector<std::uint32_t>& pixels);

}  // namespace objrec::scansim
