#include "objrec/scansim/sensor.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <cmath>

namespace objrec::scansim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kDegToRad = float(M_PI / 180.0);

/// Pixels within `margin` (square neighbourhood) of a pixel labelled `label`.
std::vector<std::uint8_t> dilatedSilhouette(const RangeImage& img, int label, int margin) {
  const int w = img.width, h = img.height;
  std::vector<std::uint8_t> rows(img.label.size(), 0), out(img.label.size(), 0);
  for (int v = 0; v < h; ++v) {
    int last = -1000000;  // column of the last silhouette pixel seen, left to right, then right to left
    for (int u = 0; u < w; ++u) {
      if (img.label[img.index(u, v)] == label) last = u;
      if (u - last <= margin) rows[img.index(u, v)] = 1;
    }
    last = 1000000;
    for (int u = w - 1; u >= 0; --u) {
      if (img.label[img.index(u, v)] == label) last = u;
      if (last - u <= margin) rows[img.index(u, v)] = 1;
    }
  }
  for (int u = 0; u < w; ++u) {
    int last = -1000000;
    for (int v = 0; v < h; ++v) {
      if (rows[img.index(u, v)]) last = v;
      if (v - last <= margin) out[img.index(u, v)] = 1;
    }
    last = 1000000;
    for (int v = h - 1; v >= 0; --v) {
      if (rows[img.index(u, v)]) last = v;
      if (last - v <= margin) out[img.index(u, v)] = 1;
    }
  }
  return out;
}

float cosIncidence(const RangeImage& img, std::size_t i, const Eigen::Vector3f& ray) {
  return std::clamp(-img.normal[i].dot(ray), 0.f, 1.f);
}

/// Keep probability of a return at depth z through the water (1 in clear water).
float waterKeep(const WaterLevel& water, float z) {
  if (!(water.attenuation_m < kInf)) return 1.f;
  return std::min(1.f, std::exp(-2.f * (z - water.reference_depth_m) / water.attenuation_m));
}

/// Structured light: depth from a quantised disparity (no noise when sigma is 0). Returns 0 for no depth.
float quantisedDepth(const SensorModel& s, float z, float sigma_px, Random& rng) {
  const float f = s.camera.fx;
  float d = f * s.baseline_m / z;
  if (sigma_px > 0) d += float(rng.normal(sigma_px));
  const float dq = std::round(d / s.disparity_step_px) * s.disparity_step_px;
  if (!(dq > 0)) return 0.f;
  return f * s.baseline_m / dq;
}

float quantisedRange(const SensorModel& s, float r) { return std::round(r / s.range_step_m) * s.range_step_m; }

void addBackscatter(std::vector<SensorReturn>& out, const RangeImage& img, const SensorModel& s, const WaterLevel& water,
                    int silhouette_label, Random& rng) {
  if (!(water.backscatter_share > 0)) return;
  const std::vector<std::uint8_t> area = dilatedSilhouette(img, silhouette_label, water.backscatter_margin_px);
  // A backscattered pixel returns the water in front of the surface instead of the surface.
  std::vector<SensorReturn> scatter;
  for (std::size_t i = 0; i < area.size(); ++i) {
    if (!area[i] || !rng.chance(water.backscatter_share)) continue;
    const float r = water.backscatter_start_m + float(rng.exponential(water.backscatter_mean_m));
    if (!(r < img.range[i])) continue;  // behind the surface: the surface answers first
    const int u = int(i % std::size_t(img.width)), v = int(i / std::size_t(img.width));
    const Eigen::Vector3f ray = s.camera.rayDirection(u, v);
    Eigen::Vector3f p;
    if (s.kind == SensorKind::TimeOfFlight) {
      p = ray * quantisedRange(s, r);
    } else {
      const float z = quantisedDepth(s, r * ray.z(), 0.f, rng);
      if (!(z > 0)) continue;
      p = ray * (z / ray.z());
    }
    scatter.push_back({p, std::uint32_t(i), std::int8_t(silhouette_label), ReturnKind::Backscatter});
  }
  if (scatter.empty()) return;
  // Merge in pixel order, the backscatter replacing the pixel's other return.
  std::vector<SensorReturn> merged;
  merged.reserve(out.size() + scatter.size());
  std::size_t a = 0, b = 0;
  while (a < out.size() || b < scatter.size()) {
    if (b == scatter.size() || (a < out.size() && out[a].pixel < scatter[b].pixel)) {
      merged.push_back(out[a++]);
    } else {
      if (a < out.size() && out[a].pixel == scatter[b].pixel) ++a;
      merged.push_back(scatter[b++]);
    }
  }
  out.swap(merged);
}

std::vector<SensorReturn> timeOfFlight(const RangeImage& img, const SensorModel& s, const WaterLevel& water, Random& rng) {
  const int w = img.width, h = img.height;
  const float cos_max = std::cos(s.max_incidence_deg * kDegToRad);
  const float sigma_factor = water.sigma_factor;
  std::vector<SensorReturn> out;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = img.index(u, v);
      // The 3x3 neighbourhood's nearest and farthest range (nothing = infinitely far).
      float near_r = kInf, far_r = 0;
      std::int8_t near_label = -1;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const std::size_t j = img.index(uu, vv);
          if (img.range[j] < near_r) near_r = img.range[j], near_label = img.label[j];
          far_r = std::max(far_r, img.range[j]);
        }
      if (!(near_r < kInf)) continue;  // nothing near this pixel
      const Eigen::Vector3f ray = s.camera.rayDirection(u, v);
      const bool own = img.label[i] >= 0;
      float r = own ? img.range[i] : kInf;
      float cos_inc = 1.f;
      std::int8_t label = img.label[i];
      ReturnKind kind = ReturnKind::Surface;
      if (far_r - near_r > s.mixed_span_m && rng.chance(s.mixed_prob)) {
        // Mixed pixel: the light of the near and the far surface (or of the near one and nothing) is averaged.
        r = far_r < kInf ? near_r + float(rng.uniform()) * (far_r - near_r) : near_r + float(rng.uniform()) * s.mixed_empty_m;
        label = near_label;
        kind = ReturnKind::Mixed;
      } else {
        if (!own) continue;
        cos_inc = cosIncidence(img, i, ray);
        if (cos_inc < cos_max) continue;  // grazing: too little light comes back
      }
      if (rng.chance(s.random_dropout)) continue;
      const float z = r * ray.z();
      if (!rng.chance(waterKeep(water, z))) continue;
      const float sigma = sigma_factor * (s.sigma_base_m + s.sigma_z2_per_m * z * z) / std::sqrt(std::max(cos_inc, s.min_cos));
      const float measured = quantisedRange(s, r + float(rng.normal(sigma)));
      if (!(measured > 0)) continue;
      out.push_back({ray * measured, std::uint32_t(i), label, kind});
    }
  return out;
}

std::vector<SensorReturn> structuredLight(const RangeImage& img, const std::vector<std::uint8_t>& lit, const SensorModel& s,
                                          const WaterLevel& water, Random& rng) {
  const int w = img.width, h = img.height;
  const float cos_max = std::cos(s.max_incidence_deg * kDegToRad);
  std::vector<std::uint8_t> valid(img.label.size(), 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = img.index(u, v);
      if (img.label[i] < 0 || !lit[i]) continue;  // nothing there, or in the projector's shadow
      const Eigen::Vector3f ray = s.camera.rayDirection(u, v);
      if (cosIncidence(img, i, ray) < cos_max) continue;
      if (!rng.chance(waterKeep(water, img.range[i] * ray.z()))) continue;
      valid[i] = 1;
    }
  // Speckle: the pattern cannot be decoded where too few neighbours are valid.
  const int half = s.speckle_window / 2;
  std::vector<int> integral(std::size_t(w + 1) * std::size_t(h + 1), 0);
  auto at = [&](int u, int v) -> int& { return integral[std::size_t(v) * std::size_t(w + 1) + std::size_t(u)]; };
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) at(u + 1, v + 1) = valid[img.index(u, v)] + at(u, v + 1) + at(u + 1, v) - at(u, v);
  const float sigma = s.disparity_sigma_px * water.sigma_factor;
  std::vector<SensorReturn> out;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = img.index(u, v);
      if (!valid[i]) continue;
      const int u0 = std::max(0, u - half), v0 = std::max(0, v - half), u1 = std::min(w, u + half + 1), v1 = std::min(h, v + half + 1);
      const int n = at(u1, v1) - at(u0, v1) - at(u1, v0) + at(u0, v0);
      // The window is clipped at the image border; the share counts the pixels inside the image.
      if (float(n) < s.speckle_min_valid * float((u1 - u0) * (v1 - v0)) - 1e-4f) continue;
      const Eigen::Vector3f ray = s.camera.rayDirection(u, v);
      const float z = quantisedDepth(s, img.range[i] * ray.z(), sigma, rng);
      if (!(z > 0)) continue;
      out.push_back({ray * (z / ray.z()), std::uint32_t(i), img.label[i], ReturnKind::Surface});
    }
  return out;
}

}  // namespace

SensorModel sensorModel(const std::string& name) {
  SensorModel s;
  s.name = name;
  if (name == "tof") {
    s.kind = SensorKind::TimeOfFlight;
    s.camera = Camera{512, 424, 365.f, 365.f, 255.5f, 211.5f};
    s.max_incidence_deg = 80;
  } else if (name == "structured") {
    s.kind = SensorKind::StructuredLight;
    s.camera = Camera{640, 480, 570.f, 570.f, 319.5f, 239.5f};
    s.max_incidence_deg = 75;
  } else {
    throw Error(ErrorCode::InvalidInput, "unknown sensor '" + name + "' (tof or structured)");
  }
  return s;
}

std::vector<std::string> sensorNames() { return {"tof", "structured"}; }

WaterLevel waterLevel(const std::string& name) {
  WaterLevel w;
  w.name = name;
  if (name == "none") return w;
  if (name == "water1") {
    w.attenuation_m = 6.f, w.sigma_factor = 1.5f, w.backscatter_share = 0.01f;
  } else if (name == "water2") {
    w.attenuation_m = 3.5f, w.sigma_factor = 2.f, w.backscatter_share = 0.03f;
  } else if (name == "water3") {
    w.attenuation_m = 2.2f, w.sigma_factor = 3.f, w.backscatter_share = 0.06f;
  } else {
    throw Error(ErrorCode::InvalidInput, "unknown water level '" + name + "' (none, water1, water2 or water3)");
  }
  return w;
}

std::vector<std::string> waterNames() { return {"none", "water1", "water2", "water3"}; }

std::vector<std::uint8_t> projectorVisibility(const Scene& scene, const RangeImage& img, const SensorModel& s) {
  if (s.kind != SensorKind::StructuredLight) return {};
  std::vector<std::uint8_t> lit(img.label.size(), 0);
  const Eigen::Vector3f projector = s.projector();
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const std::size_t i = img.index(u, v);
      if (img.label[i] < 0) continue;
      const Eigen::Vector3f p = s.camera.rayDirection(u, v) * img.range[i];
      lit[i] = scene.blocked(projector, p, 2e-4f) ? 0 : 1;
    }
  return lit;
}

std::vector<SensorReturn> dropDepthEdges(const std::vector<SensorReturn>& frame, const Camera& camera, float max_span_m,
                                         int min_neighbours) {
  const int w = camera.width, h = camera.height;
  std::vector<float> range(camera.pixels(), kInf);
  for (const SensorReturn& r : frame)
    if (r.pixel < range.size()) range[r.pixel] = r.point.norm();
  std::vector<SensorReturn> out;
  for (const SensorReturn& r : frame) {
    const int u = int(r.pixel % std::uint32_t(w)), v = int(r.pixel / std::uint32_t(w));
    const float own = range[r.pixel];
    float lo = own, hi = own;
    int neighbours = 0;
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int uu = u + du, vv = v + dv;
        if ((du == 0 && dv == 0) || uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const float x = range[std::size_t(vv) * std::size_t(w) + std::size_t(uu)];
        if (!(x < kInf)) continue;
        ++neighbours;
        lo = std::min(lo, x), hi = std::max(hi, x);
      }
    if (neighbours >= min_neighbours && hi - lo <= max_span_m) out.push_back(r);
  }
  return out;
}

std::vector<SensorReturn> captureFrame(const RangeImage& image, const std::vector<std::uint8_t>& lit, const SensorModel& sensor,
                                       const WaterLevel& water, int silhouette_label, Random& rng) {
  std::vector<SensorReturn> out;
  if (sensor.kind == SensorKind::TimeOfFlight) {
    out = timeOfFlight(image, sensor, water, rng);
  } else {
    if (lit.size() != image.label.size())
      throw Error(ErrorCode::Internal, "structured light needs the projector visibility of every pixel");
    out = structuredLight(image, lit, sensor, water, rng);
  }
  addBackscatter(out, image, sensor, water, silhouette_label, rng);
  return out;
}

}  // namespace objrec::scansim
