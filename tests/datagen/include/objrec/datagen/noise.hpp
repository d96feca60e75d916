// Sensor noise on a rendered frame: a stereo-like model (depth noise growing with z^2, drop-outs at grazing
// angles, flying pixels at depth discontinuities, sparse outliers) and stronger "turbid water" levels with
// backscatter points floating between the camera and the surface (the subsea seed paper 002's turbidity levels,
// attenuation lengths 8.3 m down to 2.2 m). Deterministic for a given generator state.
#pragma once

#include "objrec/datagen/random.hpp"
#include "objrec/datagen/render.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace objrec::datagen {

/// One noise level. Defaults are the `stereo` level; `clean` sets every effect to zero.
struct NoiseParams {
  std::string name = "stereo";
  /// Depth noise sigma = depth_sigma_k * z^2 [m] (stereo disparity noise); 0.00306 /m gives 1.5 mm at 0.7 m. >= 0.
  float depth_sigma_k = 0.0015f / (0.7f * 0.7f);
  /// [m] Water attenuation length L (infinite in air): sigma is multiplied by exp(2 z / L) (round trip, lower SNR).
  float attenuation_length_m = std::numeric_limits<float>::infinity();
  /// [deg] angle between view ray and surface normal above which pixels start to drop out, in [0, 90).
  float grazing_start_deg = 60.f;
  /// Drop-out probability at angle theta > start: grazing_max_prob * ((theta - start) / (90 - start))^exponent.
  float grazing_exponent = 1.5f;
  float grazing_max_prob = 1.f;  ///< [0, 1] drop-out probability at 90 deg
  float random_dropout = 0.f;    ///< [0, 1] probability that any valid pixel is lost (weak texture, low SNR)
  /// [0, 1] probability that a pixel on the far side of a depth discontinuity (or next to the silhouette) returns a
  /// flying pixel: a point on its ray between the foreground and the background depth, labelled foreground.
  float flying_pixel_prob = 0.3f;
  float discontinuity_m = 0.02f;     ///< [m] depth jump between 4-neighbours that counts as a discontinuity
  float empty_background_m = 0.2f;   ///< [m] background assumed this far behind a silhouette with nothing behind it
  float outlier_fraction = 0.002f;   ///< [0, 1] share of valid pixels whose depth is replaced by a random one
  float outlier_min_m = 0.3f;        ///< [m] outlier depths are uniform in [outlier_min_m, outlier_max_m]
  float outlier_max_m = 1.6f;
  float backscatter_fraction = 0.f;  ///< [0, 1] share of all pixels that also return a point from the water
  float backscatter_mean_m = 0.25f;  ///< [m] backscatter depth = near + exponential(mean), kept only in front of the surface

  bool isClean() const;
};

/// Named levels: "clean", "stereo" (the default), "turbid1" (L = 6 m), "turbid2" (L = 3.5 m), "turbid3" (L = 2.2 m).
/// Throws Error(InvalidInput) for another name (the message lists the valid ones).
NoiseParams noiseLevel(const std::string& name);
std::vector<std::string> noiseLevelNames();

/// Where a noisy point came from.
enum class PointKind : std::uint8_t { Surface, Flying, Outlier, Backscatter };

/// Unorganized noisy points in the camera frame; label[i] is the render item the point belongs to (-1: none,
/// e.g. backscatter in front of empty pixels).
struct NoisyCloud {
  Points3f points;
  std::vector<int> label;
  std::vector<PointKind> kind;
  std::size_t size() const { return points.size(); }
};

/// Turns a rendered frame into measured points, pixel by pixel in row-major order:
///  1. flying pixels on the background side of discontinuities (foreground label);
///  2. drop-outs: grazing angle, then random;
///  3. outliers: random depth on the pixel's ray;
///  4. depth noise N(0, sigma(z)) along the ray;
///  5. backscatter points in front of the surface (turbid levels).
/// With isClean() params the output is exactly the rendered surface points. Throws Error(InvalidInput) for params out
/// of range.
NoisyCloud applyNoise(const RenderResult& frame, const CameraIntrinsics& camera, const NoiseParams& noise, Rng& rng);

/// Throws Error(InvalidInput) naming the first field out of its documented range.
void validateNoise(const NoiseParams& noise);

/// Sets one field by its name as written above ("outlier_fraction", "depth_sigma_k", ...), for config files and
/// the CLI's --noise-param. Throws Error(InvalidInput) for an unknown name (the message lists the valid ones).
void setNoiseField(NoiseParams& noise, const std::string& field, float value);

}  // namespace objrec::datagen
