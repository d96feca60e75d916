// A z-buffer rasterizer for a pinhole camera: renders meshes placed at poses T_camera_object and returns, per
// pixel, depth, the object hit, the surface normal, the hit point in the object's frame and a shaded, textured
// intensity. Camera frame: x right, y down, z forward (optical axis), metres.
#pragma once

#include "objrec/datagen/mesh.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace objrec::datagen {

/// Pinhole intrinsics; the defaults are a Kinect-like 640x480 sensor. Pixel (u, v) samples the ray through
/// image coordinates (u, v), so with cx = 319.5 the optical axis passes between the two middle columns.
struct CameraIntrinsics {
  int width = 640;       ///< [px], 1..8192
  int height = 480;      ///< [px], 1..8192
  float fx = 525.f;      ///< focal length [px]
  float fy = 525.f;      ///< focal length [px]
  float cx = 319.5f;     ///< principal point [px]
  float cy = 239.5f;     ///< principal point [px]
  float near_m = 0.05f;  ///< [m] near clipping plane: surfaces nearer than this are not drawn

  /// Ray through pixel (u, v), scaled so that its z is 1 (point = ray * depth).
  Eigen::Vector3f ray(float u, float v) const { return {(u - cx) / fx, (v - cy) / fy, 1.f}; }
  /// Image coordinates of a camera-frame point with z > 0.
  Eigen::Vector2f project(const Eigen::Vector3f& p) const { return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy}; }
};

/// One mesh to draw. `mesh` must outlive the render call.
struct RenderItem {
  const Mesh* mesh = nullptr;
  Eigen::Isometry3f T_camera_object = Eigen::Isometry3f::Identity();
  int texture_id = 0;  ///< selects the procedural texture pattern (any int)
};

/// What to compute besides depth, object and normal, and how to shade the intensity image (a headlight at the
/// camera times a procedural albedo).
struct RenderOptions {
  bool object_points = true;     ///< fill RenderResult::point_object (else it is left empty)
  bool intensity = true;         ///< fill RenderResult::intensity (else it is left empty)
  float texture_cell_m = 0.02f;  ///< [m] size of the procedural texture's cells, > 0
  float ambient = 0.25f;         ///< [0, 1] share of light that does not depend on the surface orientation
};

/// Per-pixel output, row-major (index = v * width + u).
struct RenderResult {
  int width = 0;
  int height = 0;
  std::vector<float> depth;                    ///< z [m], NaN where no surface was hit
  std::vector<int> object;                     ///< index into the render items, -1 where nothing was hit
  std::vector<Eigen::Vector3f> normal_camera;  ///< unit face normal in the camera frame, facing the camera; NaN where nothing
  std::vector<Eigen::Vector3f> point_object;   ///< hit point in the hit object's own frame [m]; NaN where nothing
  std::vector<float> intensity;                ///< shaded, textured grey value in [0, 1], 0 where nothing was hit

  std::size_t size() const { return depth.size(); }
  bool hit(std::size_t i) const { return object[i] >= 0; }
  /// Number of pixels showing item `item`.
  std::size_t countObject(int item) const;
};

/// Renders the items. Faces are drawn from both sides; surfaces nearer than camera.near_m are clipped. Throws
/// Error(InvalidInput) for a null mesh or bad intrinsics. Cost: linear in triangles plus covered pixels (a
/// 640x480 frame with a few 10k-triangle meshes takes a few milliseconds).
RenderResult render(const CameraIntrinsics& camera, const std::vector<RenderItem>& items, const RenderOptions& options = {});

/// As render(), into `out`, reusing its buffers (no allocation when called again with the same image size).
void renderInto(const CameraIntrinsics& camera, const std::vector<RenderItem>& items, RenderResult& out,
                const RenderOptions& options = {});

/// The procedural albedo in [0.15, 0.95] at object-frame point `p_object`: a 3-D checker of `cell_m` cells mixed
/// with stripes whose direction depends on `texture_id`. Deterministic.
float proceduralTexture(const Eigen::Vector3f& p_object, int texture_id, float cell_m);

}  // namespace objrec::datagen
