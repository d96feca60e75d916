// Sensor models of objrec-scansim: what a time-of-flight or a structured-light depth camera returns for a cast
// range image, optionally through water. These are on purpose other formulas than objrec-datagen's stereo and
// turbid levels (see README.md for the formulas and the reasons).
#pragma once

#include "objrec/scansim/random.hpp"
#include "objrec/scansim/raycaster.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace objrec::scansim {

enum class SensorKind { TimeOfFlight, StructuredLight };

/// One depth camera. The fields of the kind not in use are ignored.
struct SensorModel {
  std::string name;
  SensorKind kind = SensorKind::TimeOfFlight;
  Camera camera;
  float max_incidence_deg = 80;  ///< no return beyond this angle between ray and surface normal

  // Time of flight: range sigma = (sigma_base + sigma_z2 z^2) / sqrt(max(cos(incidence), min_cos)), range
  // quantised to range_step along the ray.
  float sigma_base_m = 0.001f;
  float sigma_z2_per_m = 0.0015f;  ///< metres of sigma per m^2 of depth
  float min_cos = 0.1f;
  float range_step_m = 0.001f;
  float random_dropout = 0.01f;
  float mixed_span_m = 0.03f;      ///< a 3x3 neighbourhood spanning more than this in range makes a mixed pixel
  float mixed_prob = 0.5f;
  float mixed_empty_m = 0.3f;      ///< behind the foreground where the far side is empty: up to this far

  // Structured light: disparity d = f b / z with Gaussian noise, quantised to disparity_step; the projector sits at
  // (baseline, 0, 0) in the camera frame and must see the point too.
  float baseline_m = 0.075f;
  float disparity_sigma_px = 0.08f;
  float disparity_step_px = 0.125f;
  int speckle_window = 5;          ///< odd; pixels whose window holds fewer valid pixels than this share drop out
  float speckle_min_valid = 0.6f;

  Eigen::Vector3f projector() const { return {baseline_m, 0.f, 0.f}; }
};

/// "tof" or "structured"; Error(InvalidInput) for anything else.
SensorModel sensorModel(const std::string& name);
std::vector<std::string> sensorNames();

/// The water between camera and object: range-dependent drop-out, more noise, and backscatter.
struct WaterLevel {
  std::string name = "none";
  float attenuation_m = std::numeric_limits<float>::infinity();  ///< keep p = exp(-2 z / L) / exp(-2 z_ref / L)
  float reference_depth_m = 0.4f;                                 ///< z_ref: no extra drop-out up to this depth
  float sigma_factor = 1.f;                                        ///< multiplies the sensor's noise
  float backscatter_share = 0.f;        ///< of the pixels over the silhouette and its margin
  int backscatter_margin_px = 10;
  float backscatter_start_m = 0.1f;     ///< range = start + exponential(mean)
  float backscatter_mean_m = 0.3f;
  bool clear() const { return !(attenuation_m < std::numeric_limits<float>::infinity()) && backscatter_share == 0 && sigma_factor == 1; }
};

/// "none", "water1", "water2", "water3"; Error(InvalidInput) for anything else.
WaterLevel waterLevel(const std::string& name);
std::vector<std::string> waterNames();

/// Whether each pixel's hit point is lit by the structured-light projector (a second ray from the projector to
/// the hit point finds nothing in between). Empty for a time-of-flight sensor, which lights from the camera.
std::vector<std::uint8_t> projectorVisibility(const Scene& scene, const RangeImage& image, const SensorModel& sensor);

enum class ReturnKind : std::uint8_t { Surface, Mixed, Backscatter };

/// One measured point (camera frame).
struct SensorReturn {
  Eigen::Vector3f point;
  std::uint32_t pixel = 0;
  std::int8_t label = -1;  ///< the placement the point belongs to (for a mixed pixel: its foreground)
  ReturnKind kind = ReturnKind::Surface;
};

/// One noisy frame of `sensor` through `water` for the cast `image` (and, for structured light, its projector
/// visibility). Backscatter falls over the pixels of `silhouette_label` and a margin around them; it gets that
/// label. The result is unorganized, in pixel order.
std::vector<SensorReturn> captureFrame(const RangeImage& image, const std::vector<std::uint8_t>& lit,
                                       const SensorModel& sensor, const WaterLevel& water, int silhouette_label,
                                       Random& rng);

/// A depth-edge filter as a camera driver or an enrolment station applies it (not part of the sensor model): keeps a
/// return only when at least `min_neighbours` of its 8 neighbours returned too and the measured ranges of its 3x3
/// neighbourhood span at most `max_span_m`. Removes mixed pixels (and a one-pixel rim of true edges).
std::vector<SensorReturn> dropDepthEdges(const std::vector<SensorReturn>& frame, const Camera& camera,
                                         float max_span_m = 0.03f, int min_neighbours = 5);

}  // namespace objrec::scansim
