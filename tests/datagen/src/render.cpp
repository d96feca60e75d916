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

RenderResult render(const CameraIntrinsics& cam, const std::vector<RenderItem>& items, const RenderOptions& options) {
  RenderResult out;
  renderInto(cam, items, out, options);
  return out;
}

void renderInto(const CameraIntrinsics& cam, const std::vector<RenderItem>& items, RenderResult& out,
                const RenderOptions& shading) {
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 8192 || cam.height > 8192 || !(cam.fx > 0) || !(cam.fy > 0))
    throw Error(ErrorCode::InvalidInput, "render: bad camera intrinsics");
  if (!(shading.texture_cell_m > 0)) throw Error(ErrorCode::InvalidInput, "render: texture_cell_m must be positive");
  const int W = cam.width, H = cam.height;
  const std::size_t N = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.width = W;
  out.height = H;
  out.depth.assign(N, std::numeric_limits<float>::infinity());
  out.object.assign(N, -1);
  thread_local std::vector<int> face;  // winning triangle per pixel, reused between calls
  face.assign(N, -1);

  // Pass 1: z-buffer. Depth is interpolated as 1/z, which is linear in image coordinates for a planar triangle.
  // Triangles crossing the near plane are clipped against it (Sutherland-Hodgman), so large planes that reach
  // behind the camera still draw their visible part.
  std::vector<std::vector<Eigen::Vector3f>> cam_vertices(items.size());
  auto rasterize = [&](const Eigen::Vector3f& pa, const Eigen::Vector3f& pb, const Eigen::Vector3f& pc, int item, int f) {
    auto proj = [&](const Eigen::Vector3f& p) {
      const float iz = 1.f / p.z();
      return Eigen::Vector3f(cam.fx * p.x() * iz + cam.cx, cam.fy * p.y() * iz + cam.cy, iz);
    };
    const Eigen::Vector3f a = proj(pa), b = proj(pb), c = proj(pc);
    const float area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (!(std::abs(area) >= 1e-9f)) return;
    const float fu0 = std::max(0.f, std::ceil(std::min({a.x(), b.x(), c.x()})));
    const float fu1 = std::min(float(W - 1), std::floor(std::max({a.x(), b.x(), c.x()})));
    const float fv0 = std::max(0.f, std::ceil(std::min({a.y(), b.y(), c.y()})));
    const float fv1 = std::min(float(H - 1), std::floor(std::max({a.y(), b.y(), c.y()})));
    if (!(fu0 <= fu1 && fv0 <= fv1)) return;
    const int u0 = int(fu0), u1 = int(fu1), v0 = int(fv0), v1 = int(fv1);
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
          out.object[i] = item;
          face[i] = f;
        }
      }
    }
  };
  for (std::size_t it = 0; it < items.size(); ++it) {
    if (!items[it].mesh) throw Error(ErrorCode::InvalidInput, "render: item without a mesh");
    const Mesh& mesh = *items[it].mesh;
    auto& cv = cam_vertices[it];
    cv.resize(mesh.vertices.size());
    for (std::size_t i = 0; i < cv.size(); ++i) cv[i] = items[it].T_camera_object * mesh.vertices[i];
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      const auto& t = mesh.triangles[f];
      const Eigen::Vector3f* p[3] = {&cv[t[0]], &cv[t[1]], &cv[t[2]]};
      const int in_front = (p[0]->z() >= cam.near_m) + (p[1]->z() >= cam.near_m) + (p[2]->z() >= cam.near_m);
      if (in_front == 3) {
        rasterize(*p[0], *p[1], *p[2], int(it), int(f));
      } else if (in_front > 0) {
        Eigen::Vector3f poly[4];
        int n = 0;
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3f &s = *p[k], &e = *p[(k + 1) % 3];
          const bool s_in = s.z() >= cam.near_m, e_in = e.z() >= cam.near_m;
          if (s_in) poly[n++] = s;
          if (s_in != e_in) poly[n++] = s + (e - s) * ((cam.near_m - s.z()) / (e.z() - s.z()));
        }
        for (int k = 1; k + 1 < n; ++k) rasterize(poly[0], poly[k], poly[k + 1], int(it), int(f));
      }
    }
  }

  // Pass 2: per-pixel attributes from the winning face.
  out.normal_camera.assign(N, Eigen::Vector3f::Constant(nan));
  if (shading.object_points) out.point_object.assign(N, Eigen::Vector3f::Constant(nan));
  else out.point_object.clear();
  if (shading.intensity) out.intensity.assign(N, 0.f);
  else out.intensity.clear();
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
      if (!shading.object_points && !shading.intensity) continue;
      const Eigen::Vector3f p_object = T_object_camera[it] * p_cam;
      if (shading.object_points) out.point_object[i] = p_object;
      if (shading.intensity) {
        const float lambert = std::abs(n.dot(ray.normalized()));
        const float albedo = proceduralTexture(p_object, items[it].texture_id, shading.texture_cell_m);
        out.intensity[i] = albedo * (shading.ambient + (1.f - shading.ambient) * lambert);
      }
    }
}

}  // namespace objrec::datagen
