#include "objrec/datagen/noise.hpp"

#include "objrec/error.hpp"

#include <cmath>

namespace objrec::datagen {
namespace {

constexpr float kRadToDeg = 57.2957795f;

NoiseParams cleanLevel() {
  NoiseParams p;
  p.name = "clean";
  p.depth_sigma_k = 0;
  p.grazing_max_prob = 0;
  p.flying_pixel_prob = 0;
  p.outlier_fraction = 0;
  return p;
}

/// Turbid water: the stereo model plus attenuation, more drop-outs, outliers and backscatter.
NoiseParams turbidLevel(const std::string& name, float attenuation_m, float dropout, float outliers, float backscatter,
                        float sigma_scale) {
  NoiseParams p;
  p.name = name;
  p.depth_sigma_k *= sigma_scale;
  p.attenuation_length_m = attenuation_m;
  p.grazing_start_deg = 50.f;
  p.random_dropout = dropout;
  p.flying_pixel_prob = 0.5f;
  p.outlier_fraction = outliers;
  p.backscatter_fraction = backscatter;
  return p;
}

}  // namespace

bool NoiseParams::isClean() const {
  return depth_sigma_k == 0 && grazing_max_prob == 0 && random_dropout == 0 && flying_pixel_prob == 0 &&
         outlier_fraction == 0 && backscatter_fraction == 0;
}

std::vector<std::string> noiseLevelNames() { return {"clean", "stereo", "turbid1", "turbid2", "turbid3"}; }

NoiseParams noiseLevel(const std::string& name) {
  if (name == "clean") return cleanLevel();
  if (name == "stereo") return NoiseParams{};
  if (name == "turbid1") return turbidLevel(name, 6.0f, 0.03f, 0.005f, 0.004f, 1.5f);
  if (name == "turbid2") return turbidLevel(name, 3.5f, 0.08f, 0.01f, 0.015f, 2.5f);
  if (name == "turbid3") return turbidLevel(name, 2.2f, 0.15f, 0.02f, 0.04f, 4.0f);
  std::string all;
  for (const auto& n : noiseLevelNames()) all += (all.empty() ? "" : ", ") + n;
  throw Error(ErrorCode::InvalidInput, "unknown noise level '" + name + "' (valid: " + all + ")");
}

void validateNoise(const NoiseParams& p) {
  auto check = [&](bool ok, const char* field) {
    if (!ok) throw Error(ErrorCode::InvalidInput, std::string("noise level '") + p.name + "': " + field + " out of range");
  };
  auto prob = [](float x) { return x >= 0 && x <= 1; };
  check(p.depth_sigma_k >= 0, "depth_sigma_k");
  check(p.attenuation_length_m > 0, "attenuation_length_m");
  check(p.grazing_start_deg >= 0 && p.grazing_start_deg < 90, "grazing_start_deg");
  check(p.grazing_exponent > 0, "grazing_exponent");
  check(prob(p.grazing_max_prob), "grazing_max_prob");
  check(prob(p.random_dropout), "random_dropout");
  check(prob(p.flying_pixel_prob), "flying_pixel_prob");
  check(p.discontinuity_m > 0, "discontinuity_m");
  check(p.empty_background_m > 0, "empty_background_m");
  check(prob(p.outlier_fraction), "outlier_fraction");
  check(p.outlier_min_m > 0 && p.outlier_max_m > p.outlier_min_m, "outlier_min_m/outlier_max_m");
  check(prob(p.backscatter_fraction), "backscatter_fraction");
  check(p.backscatter_mean_m > 0, "backscatter_mean_m");
}

void setNoiseField(NoiseParams& p, const std::string& field, float value) {
  const std::pair<const char*, float*> fields[] = {
      {"depth_sigma_k", &p.depth_sigma_k},           {"attenuation_length_m", &p.attenuation_length_m},
      {"grazing_start_deg", &p.grazing_start_deg},   {"grazing_exponent", &p.grazing_exponent},
      {"grazing_max_prob", &p.grazing_max_prob},     {"random_dropout", &p.random_dropout},
      {"flying_pixel_prob", &p.flying_pixel_prob},   {"discontinuity_m", &p.discontinuity_m},
      {"empty_background_m", &p.empty_background_m}, {"outlier_fraction", &p.outlier_fraction},
      {"outlier_min_m", &p.outlier_min_m},           {"outlier_max_m", &p.outlier_max_m},
      {"backscatter_fraction", &p.backscatter_fraction}, {"backscatter_mean_m", &p.backscatter_mean_m}};
  std::string all;
  for (const auto& [name, ptr] : fields) {
    if (field == name) {
      *ptr = value;
      return;
    }
    all += (all.empty() ? "" : ", ") + std::string(name);
  }
  throw Error(ErrorCode::InvalidInput, "unknown noise parameter '" + field + "' (valid: " + all + ")");
}

NoisyCloud applyNoise(const RenderResult& frame, const CameraIntrinsics& cam, const NoiseParams& p, Rng& rng) {
  validateNoise(p);
  NoisyCloud out;
  const int W = frame.width, H = frame.height;
  std::uniform_real_distribution<float> u01(0.f, 1.f);
  std::normal_distribution<float> gauss(0.f, 1.f);
  std::exponential_distribution<float> expo(1.f / p.backscatter_mean_m);
  const bool clean = p.isClean();
  const float inv_grazing_span = 1.f / (90.f - p.grazing_start_deg);
  const float cos_grazing_start = std::cos(p.grazing_start_deg / kRadToDeg);
  auto sigmaAt = [&](float z) { return p.depth_sigma_k * z * z * std::exp(2.f * z / p.attenuation_length_m); };
  auto emit = [&](const Eigen::Vector3f& ray, float z, int label, PointKind kind) {
    if (!clean && p.depth_sigma_k > 0) z += sigmaAt(z) * gauss(rng);
    if (!(z > cam.near_m)) return;
    out.points.push_back(ray * z);
    out.label.push_back(label);
    out.kind.push_back(kind);
  };
  out.points.reserve(frame.size() / 4);

  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const Eigen::Vector3f ray = cam.ray(static_cast<float>(u), static_cast<float>(v));
      const bool valid = frame.hit(i);
      const float z = frame.depth[i];

      // 1. Flying pixel: this pixel lies behind (or beside) a nearer 4-neighbour.
      if (p.flying_pixel_prob > 0) {
        float z_fg = std::numeric_limits<float>::infinity();
        int fg_label = -1;
        const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
        for (int k = 0; k < 4; ++k) {
          const int uu = u + du[k], vv = v + dv[k];
          if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
          const std::size_t j = static_cast<std::size_t>(vv) * W + uu;
          if (!frame.hit(j)) continue;
          const float zj = frame.depth[j];
          if ((!valid || z - zj > p.discontinuity_m) && zj < z_fg) {
            z_fg = zj;
            fg_label = frame.object[j];
          }
        }
        if (fg_label >= 0 && u01(rng) < p.flying_pixel_prob) {
          const float z_bg = valid ? z : z_fg + p.empty_background_m;
          emit(ray, z_fg + (0.1f + 0.8f * u01(rng)) * (z_bg - z_fg), fg_label, PointKind::Flying);
          continue;
        }
      }

      if (valid) {
        bool keep = true;
        // 2. Drop-outs: grazing angle between the view ray and the normal, then random loss.
        if (p.grazing_max_prob > 0) {
          const float c = std::abs(frame.normal_camera[i].dot(ray)) / ray.norm();
          if (c < cos_grazing_start) {
            const float theta = std::acos(c) * kRadToDeg;
            const float s = (theta - p.grazing_start_deg) * inv_grazing_span;
            if (u01(rng) < p.grazing_max_prob * std::pow(s, p.grazing_exponent)) keep = false;
          }
        }
        if (keep && p.random_dropout > 0 && u01(rng) < p.random_dropout) keep = false;
        if (keep) {
          // 3. Outlier: a wrong match puts the point anywhere on the ray. 4. Otherwise depth noise.
          if (p.outlier_fraction > 0 && u01(rng) < p.outlier_fraction)
            emit(ray, p.outlier_min_m + (p.outlier_max_m - p.outlier_min_m) * u01(rng), frame.object[i], PointKind::Outlier);
          else
            emit(ray, z, frame.object[i], PointKind::Surface);
        }
      }

      // 5. Backscatter from particles in the water between the camera and the surface.
      if (p.backscatter_fraction > 0 && u01(rng) < p.backscatter_fraction) {
        const float zb = cam.near_m + expo(rng);
        if (!valid || zb < z) emit(ray, zb, valid ? frame.object[i] : -1, PointKind::Backscatter);
      }
    }
  return out;
}

}  // namespace objrec::datagen
