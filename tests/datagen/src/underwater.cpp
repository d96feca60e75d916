// Underwater image sets: scene layout -> z-buffer renders of the left and right cameras -> albedo and lamp
// lighting -> water (attenuation, forward scatter, backscatter, marine snow) -> camera (vignetting, exposure,
// noise) -> PNG files and objects.csv. See underwater.hpp for the image-formation model.
#include "objrec/datagen/underwater.hpp"

#include "objrec/datagen/random.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/views.hpp"
#include "objrec/error.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

namespace fs = std::filesystem;

namespace objrec::datagen {

namespace {

constexpr float kPi = 3.14159265358979f;

// ---- Procedural albedo ------------------------------------------------------------------------------------

float lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  const std::uint64_t h = mix64(seed ^ mix64(std::uint64_t(x) * 0x9E3779B1ull ^ mix64(std::uint64_t(y) * 0x85EBCA77ull ^
                                                                                      std::uint64_t(z) * 0xC2B2AE3Dull)));
  return float(h >> 40) / float(1ull << 24);
}

/// Trilinear value noise in [0, 1] with smoothstep weights.
float valueNoise(const Eigen::Vector3f& p, std::uint64_t seed) {
  const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = std::int64_t(fx), iy = std::int64_t(fy), iz = std::int64_t(fz);
  auto s = [](float t) { return t * t * (3 - 2 * t); };
  const float tx = s(p.x() - fx), ty = s(p.y() - fy), tz = s(p.z() - fz);
  float v[2];
  for (int k = 0; k < 2; ++k) {
    const float a = lattice(ix, iy, iz + k, seed) * (1 - tx) + lattice(ix + 1, iy, iz + k, seed) * tx;
    const float b = lattice(ix, iy + 1, iz + k, seed) * (1 - tx) + lattice(ix + 1, iy + 1, iz + k, seed) * tx;
    v[k] = a * (1 - ty) + b * ty;
  }
  return v[0] * (1 - tz) + v[1] * tz;
}

float fbm(const Eigen::Vector3f& p, std::uint64_t seed, int octaves = 4) {
  float sum = 0, amp = 0.5f, norm = 0;
  Eigen::Vector3f q = p;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(q, seed + std::uint64_t(o));
    norm += amp;
    amp *= 0.5f;
    q *= 2.03f;
  }
  return sum / norm;
}

enum class Material { Seabed, Pipe, Box, Stone, Debris };

struct Item {
  Mesh mesh;
  Eigen::Isometry3f T_world_object = Eigen::Isometry3f::Identity();
  Material material = Material::Seabed;
  Eigen::Vector3f colour{0.5f, 0.5f, 0.5f};  // linear RGB albedo
  std::uint64_t texture = 0;
  float radius = 0, length = 0;  // pipes: for smooth normals
};

Eigen::Vector3f albedo(const Item& it, const Eigen::Vector3f& p) {
  switch (it.material) {
    case Material::Seabed: {
      // Sand with ripples and grain, darker sediment patches at the metre scale, scattered pebbles.
      const Eigen::Vector3f q(p.x(), p.y(), 0.f);
      const float grain = fbm(q / 0.03f, it.texture, 3);
      const float patches = fbm(q / 0.8f, it.texture + 17, 3);
      const float ripple = 0.5f + 0.5f * std::sin((p.x() * 0.8f + p.y() * 0.6f) * 2 * kPi / 0.09f + 6.f * fbm(q / 0.3f, it.texture + 5, 2));
      const float fine = valueNoise(q / 0.004f, it.texture + 41);  // sand grains, a few pixels at 1-2 m
      Eigen::Vector3f c = it.colour * (0.52f + 0.3f * grain + 0.12f * ripple + 0.2f * fine);
      c = c.cwiseProduct(Eigen::Vector3f(1.f, 1.f, 1.f) * (1.f - 0.35f * std::max(0.f, patches - 0.45f) / 0.55f) +
                         Eigen::Vector3f(-0.08f, 0.02f, -0.04f) * std::max(0.f, patches - 0.5f));
      if (valueNoise(q / 0.008f, it.texture + 31) > 0.88f) c = Eigen::Vector3f(0.22f, 0.21f, 0.19f) * (0.7f + 0.6f * grain);
      return c;
    }
    case Material::Pipe: {
      // Paint wear at the centimetre scale and fine pitting / growth at a few millimetres (matchable texture).
      const float n = 0.6f * fbm(p / 0.05f, it.texture, 3) + 0.4f * valueNoise(p / 0.006f, it.texture + 3);
      const float fouling = std::max(0.f, fbm(p / 0.25f, it.texture + 9, 2) - 0.62f) * 2.2f;  // brown-green growth
      return it.colour * (0.78f + 0.35f * n) * (1 - fouling) + Eigen::Vector3f(0.25f, 0.27f, 0.15f) * fouling;
    }
    case Material::Box: return it.colour * (0.8f + 0.15f * fbm(p / 0.04f, it.texture, 3) + 0.15f * valueNoise(p / 0.005f, it.texture + 3));
    case Material::Stone:
    case Material::Debris: return it.colour * (0.6f + 0.6f * fbm(p / 0.02f, it.texture, 3));
  }
  return it.colour;
}

// ---- Scene layout -----------------------------------------------------------------------------------------

enum class Kind { Negative, Pipe, Box };

struct Scene {
  Kind kind = Kind::Negative;
  std::vector<Item> items;  // [0] seabed, [1] the target when there is one, then stones and debris
  Eigen::Isometry3f T_world_camera = Eigen::Isometry3f::Identity();
  float radius = 0, length = 0;
  Eigen::Vector3f sides = Eigen::Vector3f::Zero();
  std::vector<Eigen::Vector4f> snow;  // x, y, z (left camera frame) and radius [m]
};

Mesh quad(float half) {
  Mesh m;
  m.vertices = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

Eigen::Isometry3f placed(const Eigen::Vector3f& t, float yaw) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  T.translation() = t;
  return T;
}

Scene layoutScene(const UnderwaterSpec& s, Rng& rng, Kind kind) {
  Scene sc;
  sc.kind = kind;
  const float yaw = uniform(rng, 0, 2 * kPi);
  Item seabed;
  seabed.mesh = quad(25.f);
  seabed.material = Material::Seabed;
  seabed.colour = Eigen::Vector3f(0.62f, 0.55f, 0.42f) * uniform(rng, 0.8f, 1.1f);
  seabed.texture = rng();
  sc.items.push_back(std::move(seabed));
  Eigen::Vector3f middle = Eigen::Vector3f::Zero();
  if (kind == Kind::Pipe) {
    Item pipe;
    pipe.radius = sc.radius = uniform(rng, s.radius_min_m, s.radius_max_m);
    pipe.length = sc.length = uniform(rng, s.length_min_m, s.length_max_m);
    pipe.mesh = makeCylinder(pipe.radius, pipe.length, 96);
    // Object z along the axis, lying on the seabed along the yaw direction.
    Eigen::Isometry3f T = placed(Eigen::Vector3f(0, 0, pipe.radius), yaw);
    T.linear() = T.linear() * Eigen::AngleAxisf(kPi / 2, Eigen::Vector3f::UnitY()).toRotationMatrix();
    pipe.T_world_object = T;
    pipe.material = Material::Pipe;
    const bool orange = rng() % 2 == 0;  // the seed's grey and orange pipes
    pipe.colour = orange ? Eigen::Vector3f(0.85f, 0.30f, 0.05f) : Eigen::Vector3f(0.42f, 0.42f, 0.44f);
    pipe.colour *= uniform(rng, 0.85f, 1.1f);
    pipe.texture = rng();
    middle = T.translation();
    sc.items.push_back(std::move(pipe));
  } else if (kind == Kind::Box) {
    Item box;
    const float a = uniform(rng, s.box_side_min_m, s.box_side_max_m), b = uniform(rng, s.box_side_min_m, s.box_side_max_m);
    const float h = std::min(a, b) * uniform(rng, 0.5f, 1.0f);
    sc.sides = Eigen::Vector3f(a, b, h);
    box.mesh = makeBox(a, b, h);
    box.T_world_object = placed(Eigen::Vector3f(0, 0, h / 2), yaw);
    box.material = Material::Box;
    static const Eigen::Vector3f colours[] = {{0.80f, 0.62f, 0.08f}, {0.45f, 0.47f, 0.50f}, {0.55f, 0.14f, 0.08f}, {0.12f, 0.12f, 0.13f}};
    box.colour = colours[rng() % 4] * uniform(rng, 0.85f, 1.1f);
    box.texture = rng();
    middle = box.T_world_object.translation();
    sc.items.push_back(std::move(box));
  }

  // Camera: at `distance` from the target's middle, `elevation` above the seabed, seeing the pipe from the side
  // (azimuth 40-140 degrees from its axis), aimed at a point near the middle, with a little roll.
  const float d = uniform(rng, s.distance_min_m, s.distance_max_m);
  const float e = uniform(rng, s.elevation_min_deg, s.elevation_max_deg) * kPi / 180;
  const float az = yaw + (kPi / 2 + uniform(rng, -50, 50) * kPi / 180) + (rng() % 2 ? kPi : 0.f);
  const Eigen::Vector3f eye = middle + d * Eigen::Vector3f(std::cos(e) * std::cos(az), std::cos(e) * std::sin(az), std::sin(e));
  const Eigen::Vector3f aim = middle + Eigen::Vector3f(uniform(rng, -0.12f, 0.12f) * d, uniform(rng, -0.12f, 0.12f) * d, 0.f);
  sc.T_world_camera = lookAt(eye, aim, Eigen::Vector3f::UnitZ());
  sc.T_world_camera.linear() =
      sc.T_world_camera.linear() * Eigen::AngleAxisf(uniform(rng, -10, 10) * kPi / 180, Eigen::Vector3f::UnitZ()).toRotationMatrix();

  // Stones and debris around the aim point, clear of the target's footprint.
  const Eigen::Vector2f axis(std::cos(yaw), std::sin(yaw));
  auto clear = [&](const Eigen::Vector2f& c, float r) {
    if (kind == Kind::Pipe) {
      const Eigen::Vector2f rel = c - middle.head<2>();
      const float t = std::clamp(rel.dot(axis), -sc.length / 2, sc.length / 2);
      return (rel - t * axis).norm() > sc.radius + r + 0.05f;
    }
    if (kind == Kind::Box) return (c - middle.head<2>()).norm() > 0.5f * sc.sides.head<2>().norm() + r + 0.05f;
    return true;
  };
  const int stones = s.stones_min + int(rng() % std::uint64_t(s.stones_max - s.stones_min + 1));
  const int debris = s.clutter_max > 0 ? int(rng() % std::uint64_t(s.clutter_max + 1)) : 0;
  const float spread = 0.6f * d + 0.5f;
  for (int k = 0; k < stones + debris; ++k) {
    const bool stone = k < stones;
    Item it;
    it.texture = rng();
    it.material = stone ? Material::Stone : Material::Debris;
    const float size = stone ? uniform(rng, 0.03f, 0.12f) : uniform(rng, 0.04f, 0.15f);
    Eigen::Vector2f c;
    int tries = 0;
    do c = aim.head<2>() + Eigen::Vector2f(uniform(rng, -spread, spread), uniform(rng, -spread, spread));
    while (!clear(c, size) && ++tries < 20);
    if (tries >= 20) continue;
    if (stone) {
      it.mesh = makeSphere(1.f, 24);
      const Eigen::Vector3f scale(size, size * uniform(rng, 0.6f, 1.f), size * uniform(rng, 0.35f, 0.7f));
      for (auto& v : it.mesh.vertices) v = v.cwiseProduct(scale);
      it.T_world_object = placed(Eigen::Vector3f(c.x(), c.y(), scale.z() * 0.3f), uniform(rng, 0, 2 * kPi));
      const float g = uniform(rng, 0.22f, 0.45f);
      it.colour = Eigen::Vector3f(g * uniform(rng, 0.95f, 1.15f), g, g * uniform(rng, 0.8f, 1.f));
    } else {
      const float h = uniform(rng, 0.008f, 0.025f);
      it.mesh = makeBox(size, size * uniform(rng, 0.2f, 0.6f), h);
      it.T_world_object = placed(Eigen::Vector3f(c.x(), c.y(), h / 2), uniform(rng, 0, 2 * kPi));
      it.colour = Eigen::Vector3f(uniform(rng, 0.2f, 0.6f), uniform(rng, 0.2f, 0.5f), uniform(rng, 0.15f, 0.4f));
    }
    sc.items.push_back(std::move(it));
  }
  return sc;
}

/// Marine snow in the left camera's frustum (widened by the baseline), uniform in volume between 0.2 and 4 m.
std::vector<Eigen::Vector4f> drawSnow(const UnderwaterSpec& s, const WaterParams& w, Rng& rng) {
  const float z0 = 0.2f, z1 = 4.f;
  const float half_w = (s.camera.width / 2.f) / s.camera.fx, half_h = (s.camera.height / 2.f) / s.camera.fy;
  const float volume = 4 * half_w * half_h * (z1 * z1 * z1 - z0 * z0 * z0) / 3 + s.baseline_m * 2 * half_h * (z1 * z1 - z0 * z0) / 2;
  const int n = int(std::lround(w.snow_density * volume));
  std::vector<Eigen::Vector4f> out;
  out.reserve(std::size_t(n));
  for (int i = 0; i < n; ++i) {
    const float z = std::cbrt(z0 * z0 * z0 + uniform(rng, 0, 1) * (z1 * z1 * z1 - z0 * z0 * z0));
    const float x = uniform(rng, -half_w * z, half_w * z + s.baseline_m), y = uniform(rng, -half_h * z, half_h * z);
    const float r = std::min(0.003f, 0.0005f / std::sqrt(std::max(1e-3f, uniform(rng, 0, 1))));
    out.emplace_back(x, y, z, r);
  }
  return out;
}

// ---- Image formation --------------------------------------------------------------------------------------

struct Lamp {
  Eigen::Vector3f position;  // rig (left camera) frame
  Eigen::Vector3f axis;
  float sigma_rad = 16.f * kPi / 180;
  float intensity = 1.f;
  /// Irradiance per channel at rig-frame point p (before the surface's cosine), and the unit direction lamp -> p.
  Eigen::Vector3f at(const Eigen::Vector3f& p, const WaterParams& w, Eigen::Vector3f* dir = nullptr) const {
    const Eigen::Vector3f v = p - position;
    const float dl = v.norm();
    const Eigen::Vector3f l = v / std::max(dl, 1e-6f);
    if (dir) *dir = l;
    const float ang = std::acos(std::clamp(l.dot(axis), -1.f, 1.f));
    const float spot = intensity * std::exp(-0.5f * (ang / sigma_rad) * (ang / sigma_rad)) / std::max(dl * dl, 0.09f);
    return {spot * std::exp(-w.attenuation[0] * dl), spot * std::exp(-w.attenuation[1] * dl), spot * std::exp(-w.attenuation[2] * dl)};
  }
};

/// Linear RGB radiance (CV_32FC3, channels R, G, B) of one camera of the rig whose centre is at `centre` (rig
/// frame; both cameras share the rig's orientation). `render` holds that camera's geometry.
cv::Mat formImage(const UnderwaterSpec& s, const WaterParams& w, const Scene& sc, const std::vector<RenderItem>& items,
                  const RenderResult& r, const Eigen::Vector3f& centre, const Lamp& lamp, const Eigen::Vector3f& up_camera) {
  const CameraIntrinsics& cam = s.camera;
  const int W = cam.width, H = cam.height;
  cv::Mat direct(H, W, CV_32FC3), back(H, W, CV_32FC3);
  cv::Mat1f dist(H, W);

  // Backscatter: the cumulative in-scattered lamp light along rays of a coarse grid, at log-spaced distances,
  // interpolated per pixel at its own distance (sharp at depth edges, smooth across rays).
  constexpr int kStep = 8, kSamples = 40;
  const float s0 = 0.05f, s1 = 25.f;
  const int GW = W / kStep + 2, GH = H / kStep + 2;
  std::vector<float> table(std::size_t(GW) * GH * kSamples * 3);
  std::vector<float> dists(kSamples);
  for (int k = 0; k < kSamples; ++k) dists[std::size_t(k)] = s0 * std::pow(s1 / s0, float(k) / (kSamples - 1));
  for (int gy = 0; gy < GH; ++gy)
    for (int gx = 0; gx < GW; ++gx) {
      const Eigen::Vector3f ray = cam.ray(float(gx * kStep), float(gy * kStep)).normalized();
      float* t = &table[(std::size_t(gy) * GW + gx) * kSamples * 3];
      float acc[3] = {0, 0, 0};
      float prev = 0;
      for (int k = 0; k < kSamples; ++k) {
        const float sk = dists[std::size_t(k)];
        // Midpoint rule over [prev, sk] in 2 sub-steps.
        for (int sub = 0; sub < 2; ++sub) {
          const float a = prev + (sk - prev) * (sub + 0.5f) / 2, ds = (sk - prev) / 2;
          const Eigen::Vector3f E = lamp.at(centre + ray * a, w);
          for (int c = 0; c < 3; ++c) acc[c] += w.scattering * E[c] * std::exp(-w.attenuation[std::size_t(c)] * a) * ds;
        }
        prev = sk;
        for (int c = 0; c < 3; ++c) t[k * 3 + c] = acc[c];
      }
    }
  auto backAt = [&](int u, int v, float d) {
    const float fx = float(u) / kStep, fy = float(v) / kStep;
    const int gx = std::min(int(fx), GW - 2), gy = std::min(int(fy), GH - 2);
    const float tx = fx - gx, ty = fy - gy;
    const float lk = std::clamp(std::log(std::max(d, s0) / s0) / std::log(s1 / s0) * (kSamples - 1), 0.f, float(kSamples - 1));
    const int k0 = std::min(int(lk), kSamples - 2);
    const float tk = lk - k0;
    Eigen::Vector3f out = Eigen::Vector3f::Zero();
    const float wts[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
    const int gxs[4] = {gx, gx + 1, gx, gx + 1}, gys[4] = {gy, gy, gy + 1, gy + 1};
    for (int q = 0; q < 4; ++q) {
      const float* t = &table[(std::size_t(gys[q]) * GW + gxs[q]) * kSamples * 3];
      for (int c = 0; c < 3; ++c) out[c] += wts[q] * (t[k0 * 3 + c] * (1 - tk) + t[(k0 + 1) * 3 + c] * tk);
    }
    return out;
  };

  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = std::size_t(v) * W + u;
      const Eigen::Vector3f ray = cam.ray(float(u), float(v));
      float d = s1;
      Eigen::Vector3f D = Eigen::Vector3f::Zero();
      if (r.hit(i)) {
        const Eigen::Vector3f p_cam = ray * r.depth[i];
        d = p_cam.norm();
        const Item& it = sc.items[std::size_t(r.object[i])];
        const Eigen::Vector3f& p_obj = r.point_object[i];
        Eigen::Vector3f n = r.normal_camera[i];
        if (it.material == Material::Pipe && std::abs(p_obj.z()) < it.length / 2 - 1e-3f) {
          // Smooth normal of the cylinder's side (the mesh is faceted).
          const Eigen::Vector3f n_obj = Eigen::Vector3f(p_obj.x(), p_obj.y(), 0).normalized();
          n = (items[std::size_t(r.object[i])].T_camera_object.linear() * n_obj).normalized();
        }
        Eigen::Vector3f l;
        const Eigen::Vector3f E = lamp.at(centre + p_cam, w, &l);
        const float cos_in = std::max(0.f, -n.dot(l));
        const float sky = 0.5f + 0.5f * n.dot(up_camera);
        const Eigen::Vector3f a = albedo(it, p_obj);
        for (int c = 0; c < 3; ++c)
          D[c] = a[c] / kPi * (cos_in * E[c] + w.ambient[std::size_t(c)] * sky) * std::exp(-w.attenuation[std::size_t(c)] * d);
      }
      dist(v, u) = d;
      const Eigen::Vector3f B = backAt(u, v, d);
      cv::Vec3f& bo = back.at<cv::Vec3f>(v, u);
      for (int c = 0; c < 3; ++c)
        bo[c] = B[c] + w.ambient[std::size_t(c)] * (w.scattering / w.attenuation[std::size_t(c)]) *
                           (1 - std::exp(-w.attenuation[std::size_t(c)] * d));
      direct.at<cv::Vec3f>(v, u) = cv::Vec3f(D[0], D[1], D[2]);
    }

  // Forward scatter: the direct light blurred in the share w(d) = 1 - exp(-forward_scatter d).
  cv::Mat blurred;
  cv::GaussianBlur(direct, blurred, cv::Size(0, 0), w.forward_sigma_px);
  cv::Mat img(H, W, CV_32FC3);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const float wf = 1 - std::exp(-w.forward_scatter * dist(v, u));
      img.at<cv::Vec3f>(v, u) = direct.at<cv::Vec3f>(v, u) * (1 - wf) + blurred.at<cv::Vec3f>(v, u) * wf + back.at<cv::Vec3f>(v, u);
    }

  // Marine snow: lit particles, defocused around the focus distance, behind nothing nearer.
  const float focus = 0.5f * (s.distance_min_m + s.distance_max_m);
  for (const auto& q : sc.snow) {
    const Eigen::Vector3f p_rig = q.head<3>(), p = p_rig - centre;
    if (p.z() < 0.1f) continue;
    const Eigen::Vector2f px = cam.project(p);
    const int cu = int(std::lround(px.x())), cv_ = int(std::lround(px.y()));
    if (cu < -20 || cv_ < -20 || cu >= W + 20 || cv_ >= H + 20) continue;
    if (cu >= 0 && cv_ >= 0 && cu < W && cv_ < H) {
      const std::size_t i = std::size_t(cv_) * W + cu;
      if (r.hit(i) && r.depth[i] < p.z()) continue;
    }
    const float dd = p.norm();
    const Eigen::Vector3f E = lamp.at(p_rig, w);
    const float rp = cam.fx * q.w() / p.z();
    const float sigma = std::sqrt(0.25f * rp * rp + 0.3f + std::pow(3.f * std::abs(1 / p.z() - 1 / focus), 2.f));
    const float energy = 0.8f * kPi * rp * rp;
    const float peak = energy / (2 * kPi * sigma * sigma);
    const int rad = int(std::ceil(3 * sigma));
    for (int v = std::max(0, cv_ - rad); v <= std::min(H - 1, cv_ + rad); ++v)
      for (int u = std::max(0, cu - rad); u <= std::min(W - 1, cu + rad); ++u) {
        const float g = peak * std::exp(-0.5f * (float((u - px.x()) * (u - px.x()) + (v - px.y()) * (v - px.y()))) / (sigma * sigma));
        cv::Vec3f& o = img.at<cv::Vec3f>(v, u);
        for (int c = 0; c < 3; ++c) o[c] += g * E[c] * std::exp(-w.attenuation[std::size_t(c)] * dd);
      }
  }

  // Vignetting: cos^4 of the angle off the optical axis.
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3f ray = cam.ray(float(u), float(v));
      const float c2 = 1.f / ray.squaredNorm();
      img.at<cv::Vec3f>(v, u) *= c2 * c2;
    }
  return img;
}

float exposureGain(const cv::Mat& linear) {
  std::vector<float> m;
  m.reserve(linear.total() / 4 + 1);
  for (int v = 0; v < linear.rows; v += 2)
    for (int u = 0; u < linear.cols; u += 2) {
      const cv::Vec3f p = linear.at<cv::Vec3f>(v, u);
      m.push_back(std::max({p[0], p[1], p[2]}));
    }
  std::nth_element(m.begin(), m.begin() + std::ptrdiff_t(m.size() * 99 / 100), m.end());
  const float p99 = m[m.size() * 99 / 100];
  return p99 > 0 ? 0.85f / p99 : 1.f;
}

/// Exposure, shot and read noise, gamma, 8-bit BGR.
cv::Mat toSensor(const cv::Mat& linear, float gain, Rng& rng) {
  std::normal_distribution<float> n01(0.f, 1.f);
  const float shot = 0.0015f, read = 0.004f;
  cv::Mat out(linear.size(), CV_8UC3);
  for (int v = 0; v < linear.rows; ++v)
    for (int u = 0; u < linear.cols; ++u) {
      const cv::Vec3f p = linear.at<cv::Vec3f>(v, u);
      cv::Vec3b& o = out.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        float x = std::max(0.f, gain * p[c]);
        x += std::sqrt(shot * x + read * read) * n01(rng);
        x = std::pow(std::clamp(x, 0.f, 1.f), 1 / 2.2f);
        o[2 - c] = cv::saturate_cast<uchar>(x * 255.f + 0.5f);  // RGB -> BGR
      }
    }
  return out;
}

std::string cameraYaml(const CameraIntrinsics& c, const std::string& name, float tx, const std::string& indent) {
  std::ostringstream o;
  o.precision(10);
  o << indent << "image_width: " << c.width << "\n" << indent << "image_height: " << c.height << "\n";
  o << indent << "camera_name: " << name << "\n" << indent << "frame_id: " << name << "_optical\n";
  o << indent << "camera_matrix:\n" << indent << "  rows: 3\n" << indent << "  cols: 3\n" << indent << "  data: [" << c.fx
    << ", 0, " << c.cx << ", 0, " << c.fy << ", " << c.cy << ", 0, 0, 1]\n";
  o << indent << "distortion_model: plumb_bob\n" << indent << "distortion_coefficients:\n" << indent << "  rows: 1\n" << indent
    << "  cols: 5\n" << indent << "  data: [0, 0, 0, 0, 0]\n";
  o << indent << "rectification_matrix:\n" << indent << "  rows: 3\n" << indent << "  cols: 3\n" << indent
    << "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n";
  o << indent << "projection_matrix:\n" << indent << "  rows: 3\n" << indent << "  cols: 4\n" << indent << "  data: [" << c.fx
    << ", 0, " << c.cx << ", " << (tx == 0 ? 0.f : -c.fx * tx) << ", 0, " << c.fy << ", " << c.cy << ", 0, 0, 0, 1, 0]\n";
  return o.str();
}

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  if (!f || !(f << text) || !f.flush()) throw Error(ErrorCode::Io, "cannot write '" + p.string() + "'");
}

void writePng(const fs::path& p, const cv::Mat& img) {
  if (!cv::imwrite(p.string(), img)) throw Error(ErrorCode::Io, "cannot write '" + p.string() + "'");
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

}  // namespace

WaterParams waterLevel(const std::string& name_in) {
  std::string name = name_in;
  if (name == "1" || name == "2" || name == "3") name = "turbid" + name;
  WaterParams w;
  w.name = name;
  // Attenuation after Jerlov's oceanic (clear) to coastal (turbid) waters: red goes first; scattering and marine
  // snow grow with turbidity. The forward-scatter blur widens with it.
  if (name == "clear") {
    w.attenuation = {0.45f, 0.12f, 0.10f}, w.scattering = 0.002f, w.forward_scatter = 0.05f, w.forward_sigma_px = 1.5f, w.snow_density = 15;
  } else if (name == "turbid1") {
    w.attenuation = {0.60f, 0.25f, 0.22f}, w.scattering = 0.008f, w.forward_scatter = 0.15f, w.forward_sigma_px = 2.0f, w.snow_density = 50;
  } else if (name == "turbid2") {
    w.attenuation = {0.80f, 0.42f, 0.40f}, w.scattering = 0.02f, w.forward_scatter = 0.30f, w.forward_sigma_px = 2.5f, w.snow_density = 120;
  } else if (name == "turbid3") {
    w.attenuation = {1.05f, 0.65f, 0.62f}, w.scattering = 0.04f, w.forward_scatter = 0.50f, w.forward_sigma_px = 3.0f, w.snow_density = 250;
  } else {
    throw Error(ErrorCode::InvalidInput, "unknown turbidity '" + name_in + "' (clear, turbid1|1, turbid2|2, turbid3|3)");
  }
  return w;
}

std::vector<std::string> waterLevelNames() { return {"clear", "turbid1", "turbid2", "turbid3"}; }

void validateUnderwaterSpec(const UnderwaterSpec& s) {
  auto bad = [](const std::string& what) { throw Error(ErrorCode::InvalidInput, "underwater spec: " + what); };
  waterLevel(s.water);
  if (s.images < 1) bad("images must be >= 1");
  if (!(s.negative_fraction >= 0 && s.negative_fraction <= 1)) bad("negative_fraction must be in [0, 1]");
  if (!(s.box_fraction >= 0 && s.box_fraction <= 1) || s.negative_fraction + s.box_fraction > 1)
    bad("box_fraction must be in [0, 1 - negative_fraction]");
  if (s.camera.width < 16 || s.camera.height < 16 || s.camera.width > 8192 || s.camera.height > 8192 || !(s.camera.fx > 0) ||
      !(s.camera.fy > 0))
    bad("camera: size 16..8192 px and positive focal lengths");
  if (!(s.baseline_m > 0 && s.baseline_m < 2)) bad("baseline must be in (0, 2) m");
  if (!(s.distance_min_m > 0.2f && s.distance_min_m <= s.distance_max_m && s.distance_max_m <= 20)) bad("distance: 0.2 < MIN <= MAX <= 20 m");
  if (!(s.elevation_min_deg >= 15 && s.elevation_min_deg <= s.elevation_max_deg && s.elevation_max_deg <= 90))
    bad("elevation: 15 <= MIN <= MAX <= 90 deg");
  if (!(s.radius_min_m > 0.005f && s.radius_min_m <= s.radius_max_m && s.radius_max_m <= 0.5f)) bad("radius: 0.005 < MIN <= MAX <= 0.5 m");
  if (!(s.length_min_m > 0.1f && s.length_min_m <= s.length_max_m && s.length_max_m <= 20)) bad("length: 0.1 < MIN <= MAX <= 20 m");
  if (!(s.box_side_min_m > 0.02f && s.box_side_min_m <= s.box_side_max_m && s.box_side_max_m <= 3)) bad("box sides: 0.02 < MIN <= MAX <= 3 m");
  if (s.stones_min < 0 || s.stones_max < s.stones_min || s.stones_max > 500) bad("stones: 0 <= MIN <= MAX <= 500");
  if (s.clutter_max < 0 || s.clutter_max > 100) bad("clutter_max must be in 0..100");
  if (!(s.min_target_pixels >= 0 && s.min_target_pixels < 0.5f)) bad("min_target_pixels must be in [0, 0.5)");
}

UnderwaterSummary generateUnderwaterDataset(const UnderwaterSpec& spec, const std::string& out_dir, bool overwrite,
                                            const std::function<void(std::size_t, std::size_t)>& progress) {
  validateUnderwaterSpec(spec);
  const auto t0 = std::chrono::steady_clock::now();
  const WaterParams water = waterLevel(spec.water);
  const fs::path out(out_dir);
  std::error_code ec;
  if (fs::exists(out) && !fs::is_empty(out)) {
    if (!overwrite) throw Error(ErrorCode::InvalidInput, "output folder '" + out_dir + "' is not empty (use --force to replace it)");
    fs::remove_all(out, ec);
  }
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error(ErrorCode::Io, "cannot create output folder '" + out_dir + "'");

  const std::size_t n = std::size_t(spec.images);
  std::vector<std::string> rows(n);
  std::vector<Kind> kinds(n);
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  const Lamp lamp{Eigen::Vector3f(spec.baseline_m / 2, -0.25f, 0.f), Eigen::Vector3f(0.f, 0.15f, 1.f).normalized()};
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t f) {
    // The scene depends on the seed and the frame only (not on the water), so every level shows the same scenes.
    Rng rng(seedFor(spec.seed ^ hashName("underwater-scene"), f));
    const float u = uniform(rng, 0, 1);
    const Kind kind = u < spec.negative_fraction ? Kind::Negative : u < spec.negative_fraction + spec.box_fraction ? Kind::Box : Kind::Pipe;
    Scene sc;
    RenderResult left;
    std::vector<RenderItem> items;
    cv::Mat mask;
    for (int attempt = 0;; ++attempt) {
      sc = layoutScene(spec, rng, kind);
      items.clear();
      const Eigen::Isometry3f T_camera_world = sc.T_world_camera.inverse();
      for (std::size_t k = 0; k < sc.items.size(); ++k)
        items.push_back({&sc.items[k].mesh, T_camera_world * sc.items[k].T_world_object, int(k)});
      renderInto(spec.camera, items, left, RenderOptions{true, false});
      mask = cv::Mat::zeros(spec.camera.height, spec.camera.width, CV_8UC1);
      if (kind == Kind::Negative) break;
      for (std::size_t i = 0; i < left.size(); ++i)
        if (left.object[i] == 1) mask.data[i] = 255;
      if (cv::countNonZero(mask) >= spec.min_target_pixels * double(mask.total()) || attempt >= 50) break;
    }
    Rng snow_rng(seedFor(spec.seed ^ hashName("underwater-snow-" + water.name), f));
    sc.snow = drawSnow(spec, water, snow_rng);
    const Eigen::Vector3f up_camera = sc.T_world_camera.linear().transpose() * Eigen::Vector3f::UnitZ();
    const cv::Mat lin_left = formImage(spec, water, sc, items, left, Eigen::Vector3f::Zero(), lamp, up_camera);
    const float gain = exposureGain(lin_left);
    Rng noise_rng(seedFor(spec.seed ^ hashName("underwater-noise-" + water.name), f));
    char id[32];
    std::snprintf(id, sizeof id, "f%04zu", f);
    writePng(out / (std::string(id) + ".png"), toSensor(lin_left, gain, noise_rng));
    writePng(out / (std::string(id) + ".mask.png"), mask);
    if (spec.depth) {
      cv::Mat1f z(spec.camera.height, spec.camera.width, 0.f);
      for (std::size_t i = 0; i < left.size(); ++i)
        if (left.hit(i)) z(int(i / std::size_t(spec.camera.width)), int(i % std::size_t(spec.camera.width))) = left.depth[i];
      writePng(out / (std::string(id) + ".depth.tiff"), z);
    }
    if (spec.stereo) {
      // Right camera at +baseline along the left camera's x, the same orientation (a rectified pair).
      Eigen::Isometry3f T_right_left = Eigen::Isometry3f::Identity();
      T_right_left.translation() = Eigen::Vector3f(-spec.baseline_m, 0, 0);
      std::vector<RenderItem> right_items = items;
      for (auto& it : right_items) it.T_camera_object = T_right_left * it.T_camera_object;
      RenderResult right;
      renderInto(spec.camera, right_items, right, RenderOptions{true, false});
      const cv::Mat lin_right = formImage(spec, water, sc, right_items, right, Eigen::Vector3f(spec.baseline_m, 0, 0), lamp, up_camera);
      writePng(out / (std::string(id) + ".right.png"), toSensor(lin_right, gain, noise_rng));
    }

    // objects.csv row.
    std::ostringstream row;
    if (kind == Kind::Negative) {
      row << id << ",none,,,,,,,,,,,,,,,,,,,,,,,,\n";
    } else {
      const cv::Rect bb = cv::boundingRect(mask);
      const Eigen::Isometry3f T = items[1].T_camera_object;
      const Eigen::Quaternionf q(T.linear());
      const Eigen::Vector4f qc = q.w() < 0 ? Eigen::Vector4f(-q.x(), -q.y(), -q.z(), -q.w()) : Eigen::Vector4f(q.x(), q.y(), q.z(), q.w());
      const Eigen::Vector3f t = T.translation();
      row << id << "," << (kind == Kind::Pipe ? "pipe" : "box") << "," << bb.x << "," << bb.y << "," << bb.x + bb.width - 1 << ","
          << bb.y + bb.height - 1 << "," << cv::countNonZero(mask) << ",";
      if (kind == Kind::Pipe) {
        const Eigen::Vector3f dir = T.linear().col(2).normalized();
        const Eigen::Vector3f nearest = t - dir * t.dot(dir);
        row << num(t.x()) << "," << num(t.y()) << "," << num(t.z()) << "," << num(dir.x()) << "," << num(dir.y()) << "," << num(dir.z())
            << "," << num(sc.radius) << "," << num(sc.length) << "," << num(nearest.norm()) << ",";
      } else {
        row << ",,,,,,,," << num(t.norm()) << ",";
      }
      row << num(t.x()) << "," << num(t.y()) << "," << num(t.z()) << "," << num(qc[0]) << "," << num(qc[1]) << "," << num(qc[2]) << ","
          << num(qc[3]) << ",";
      if (kind == Kind::Box) row << num(sc.sides.x()) << "," << num(sc.sides.y()) << "," << num(sc.sides.z()) << "\n";
      else row << ",,\n";
    }
    rows[f] = row.str();
    kinds[f] = kind;
    const std::size_t k = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(k, n);
    }
  });

  std::string csv = "image,instance,x0,y0,x1,y1,pixels,cpx,cpy,cpz,cdx,cdy,cdz,radius,length,distance,tx,ty,tz,qx,qy,qz,qw,sx,sy,sz\n";
  UnderwaterSummary sum;
  for (std::size_t f = 0; f < n; ++f) {
    csv += rows[f];
    sum.pipes += kinds[f] == Kind::Pipe;
    sum.boxes += kinds[f] == Kind::Box;
    sum.negatives += kinds[f] == Kind::Negative;
  }
  sum.frames = n;
  writeText(out / "objects.csv", csv);
  writeText(out / "camera.yaml", cameraYaml(spec.camera, "left", 0.f, ""));
  if (spec.stereo)
    writeText(out / "stereo.yaml", "# rectified stereo pair of the generated underwater set\nleft:\n" +
                                       cameraYaml(spec.camera, "left", 0.f, "  ") + "right:\n" +
                                       cameraYaml(spec.camera, "right", spec.baseline_m, "  "));
  nlohmann::json j;
  j["generator"] = "objrec-datagen --preset underwater";
  j["seed"] = spec.seed;
  j["images"] = spec.images;
  j["negative_fraction"] = spec.negative_fraction;
  j["box_fraction"] = spec.box_fraction;
  j["camera"] = {spec.camera.width, spec.camera.height, spec.camera.fx, spec.camera.fy, spec.camera.cx, spec.camera.cy};
  j["baseline_m"] = spec.baseline_m;
  j["distance_m"] = {spec.distance_min_m, spec.distance_max_m};
  j["elevation_deg"] = {spec.elevation_min_deg, spec.elevation_max_deg};
  j["radius_m"] = {spec.radius_min_m, spec.radius_max_m};
  j["length_m"] = {spec.length_min_m, spec.length_max_m};
  j["box_side_m"] = {spec.box_side_min_m, spec.box_side_max_m};
  j["water"] = {{"name", water.name},
                {"attenuation_rgb_per_m", water.attenuation},
                {"scattering_per_m", water.scattering},
                {"forward_scatter_per_m", water.forward_scatter},
                {"forward_sigma_px", water.forward_sigma_px},
                {"snow_per_m3", water.snow_density},
                {"ambient_rgb", water.ambient}};
  writeText(out / "generator.json", j.dump(2) + "\n");
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace objrec::datagen
