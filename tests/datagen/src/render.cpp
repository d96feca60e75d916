#include "objrec/datagen/render.hpp"

#include "objrec/datagen/random.hpp"
#include "objrec/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace objrec::datagen {

std::size_t RenderResult::countObject(int item) const {
  return static_cast<std::size_t>(std::count(object.begin(), object.end(), item));
}

float proceduralTexture(const Eigen::Vector3f& p, int texture_id, float cell_m) {
  const std::uint64_t h = mix64(static_cast<std::uint64_t>(texture_id));
  const float ax = float(h & 0xff) / 255.f - 0.5f, ay = float((h >> 8) & 0xff) / 255.f - 0.5f,
              az = float((h >> 16) & 0xff) / 255.f - 0.5f;
  const long ix = std::lround(std::floor(p.x() / cell_m)), iy = std::lround(std::floor(p.y() / cell_m)),
             iz = std::lround(std::floor(p.z() / cell_m));
  const float checker = ((ix + iy + iz) & 1) ? 1.f : 0.f;
  const float stripes = 0.5f + 0.5f * std::sin((ax * p.x() + ay * p.y() + az * p.z()) * 6.2831853f / (0.37f * cell_m));
  return 0.15f + 0.8f * (0.6f * checker + 0.4f * stripes);
}

RenderResult render(const CameraIntrinsics& cam, const std::vector<RenderItem>& items, const ShadingParams& shading) {
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 8192 || cam.height > 8192 || !(cam.fx > 0) || !(cam.fy > 0))
    throw Error(ErrorCode::InvalidInput, "render: bad camera intrinsics");
  if (!(shading.texture_cell_m > 0)) throw Error(ErrorCode::InvalidInput, "render: texture_cell_m must be positive");
  const int W = cam.width, H = cam.height;
  const std::size_t N = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  RenderResult out;
  out.width = W;
  out.height = H;
  out.depth.assign(N, std::numeric_limits<float>::infinity());
  out.object.assign(N, -1);
  std::vector<int> face(N, -1);

  // Pass 1: z-buffer. Depth is interpolated as 1/z, which is linear in image coordinates for a planar triangle.
  std::vector<std::vector<Eigen::Vector3f>> cam_vertices(items.size());
  for (std::size_t it = 0; it < items.size(); ++it) {
    if (!items[it].mesh) throw Error(ErrorCode::InvalidInput, "render: item without a mesh");
    const Mesh& mesh = *items[it].mesh;
    auto& cv = cam_vertices[it];
    cv.resize(mesh.vertices.size());
    std::vector<Eigen::Vector3f> proj(mesh.vertices.size());  // (u, v, 1/z)
    for (std::size_t i = 0; i < cv.size(); ++i) {
      cv[i] = items[it].T_camera_object * mesh.vertices[i];
      const float iz = 1.f / cv[i].z();
      proj[i] = {cam.fx * cv[i].x() * iz + cam.cx, cam.fy * cv[i].y() * iz + cam.cy, iz};
    }
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      const auto& t = mesh.triangles[f];
      if (cv[t[0]].z() < cam.near_m || cv[t[1]].z() < cam.near_m || cv[t[2]].z() < cam.near_m) continue;
      const Eigen::Vector3f &a = proj[t[0]], &b = proj[t[1]], &c = proj[t[2]];
      const float area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
      if (std::abs(area) < 1e-9f) continue;
      const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
      const int u1 = std::min(W - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
      const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
      const int v1 = std::min(H - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
      if (u0 > u1 || v0 > v1) continue;
      const float inv_area = 1.f / area;
      // Barycentric weights as affine functions of (u, v): w_i = A_i u + B_i v + C_i.
      const float A0 = (b.y() - c.y()) * inv_area, B0 = (c.x() - b.x()) * inv_area;
      const float A1 = (c.y() - a.y()) * inv_area, B1 = (a.x() - c.x()) * inv_area;
      const float C0 = (b.x() * c.y() - c.x() * b.y()) * inv_area, C1 = (c.x() * a.y() - a.x() * c.y()) * inv_area;
      const float eps = -1e-6f;
      for (int v = v0; v <= v1; ++v) {
        const float fv = static_cast<float>(v);
        float* drow = &out.depth[static_cast<std::size_t>(v) * W];
        for (int u = u0; u <= u1; ++u) {
          const float fu = static_cast<float>(u);
          const float w0 = A0 * fu + B0 * fv + C0, w1 = A1 * fu + B1 * fv + C1, w2 = 1.f - w0 - w1;
          if (w0 < eps || w1 < eps || w2 < eps) continue;
          const float z = 1.f / (w0 * a.z() + w1 * b.z() + w2 * c.z());
          if (z < drow[u]) {
            drow[u] = z;
            const std::size_t i = static_cast<std::size_t>(v) * W + u;
            out.object[i] = static_cast<int>(it);
            face[i] = static_cast<int>(f);
          }
        }
      }
    }
  }

  // Pass 2: per-pixel attributes from the winning face.
  out.normal_camera.assign(N, Eigen::Vector3f::Constant(nan));
  out.point_object.assign(N, Eigen::Vector3f::Constant(nan));
  out.intensity.assign(N, 0.f);
  std::vector<Eigen::Isometry3f> T_object_camera(items.size());
  for (std::size_t it = 0; it < items.size(); ++it) T_object_camera[it] = items[it].T_camera_object.inverse();
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const int it = out.object[i];
      if (it < 0) {
        out.depth[i] = nan;
        continue;
      }
      const auto& t = items[it].mesh->triangles[face[i]];
      const auto& cv = cam_vertices[it];
      Eigen::Vector3f n = (cv[t[1]] - cv[t[0]]).cross(cv[t[2]] - cv[t[0]]).normalized();
      const Eigen::Vector3f ray = cam.ray(static_cast<float>(u), static_cast<float>(v));
      const Eigen::Vector3f p_cam = ray * out.depth[i];
      if (n.dot(ray) > 0) n = -n;  // face the camera
      out.normal_camera[i] = n;
      out.point_object[i] = T_object_camera[it] * p_cam;
      const float lambert = std::abs(n.dot(ray.normalized()));
      const float albedo = proceduralTexture(out.point_object[i], items[it].texture_id, shading.texture_cell_m);
      out.intensity[i] = albedo * (shading.ambient + (1.f - shading.ambient) * lambert);
    }
  return out;
}

}  // namespace objrec::datagen
