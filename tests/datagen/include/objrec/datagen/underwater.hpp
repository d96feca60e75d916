// Underwater colour image sets with ground truth (issue 11, "Generated data"): pipes and boxes on a textured seabed
// seen by a stereo rig with its own lamp, through water. Written in the image-dataset format of
// docs/dataset-format.md ("Image datasets"): <frame>.png (left), <frame>.mask.png, <frame>.right.png, camera.yaml,
// stereo.yaml and objects.csv with the true cylinder (or box) pose.
//
// Image formation (linear RGB, left camera frame = rig frame, per channel c = R, G, B):
//   direct     D_c = albedo_c / pi (max(0, n . -l) E_c + A_c (0.5 + 0.5 n . up)) exp(-a_c d)   (Lambertian)
//              E_c = lamp spot(angle to the lamp's axis) exp(-a_c d_l) / max(d_l, 0.3)^2      (lamp at d_l)
//   forward    D'_c = (1 - w) D_c + w (D_c * Gaussian(forward_sigma_px)),  w = 1 - exp(-forward_scatter d)
//   backscatter B_c = int_0^d scattering E_c(s) exp(-a_c s) ds + A_c (scattering / a_c) (1 - exp(-a_c d))
//              (E_c(s): the lamp's light at distance s along the pixel's ray; grows with d, saturates at A_c b / a_c)
//   marine snow: bright particles (radius 0.5-3 mm, uniform in volume at snow_density per m^3) lit by the lamp,
//              defocused by |1/z - 1/focus| (near ones are large, soft discs), hidden behind surfaces
//   camera     vignetting cos^4, one exposure for both images (99th percentile of the left at 0.85), shot and
//              read noise, gamma 1/2.2, 8 bits.
// `a` is the attenuation coefficient (red largest: red goes first), `d` the distance along the pixel's ray.
#pragma once

#include "objrec/datagen/render.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace objrec::datagen {

/// One turbidity level of the water. Coefficients per metre; channels R, G, B.
struct WaterParams {
  std::string name;
  std::array<float, 3> attenuation{0.45f, 0.12f, 0.10f};  ///< a_c [1/m], > 0: light lost per metre of path
  float scattering = 0.002f;      ///< [1/(m sr)] >= 0: volume scattering towards the camera (beta(pi)): the veiling light
  float forward_scatter = 0.05f;  ///< [1/m] >= 0: w = 1 - exp(-forward_scatter d) of the direct light is blurred
  float forward_sigma_px = 2.0f;  ///< [px] > 0: the blur of forward scatter
  float snow_density = 15.f;      ///< [particles / m^3] >= 0 of marine snow between 0.2 and 4 m
  std::array<float, 3> ambient{0.010f, 0.045f, 0.060f};  ///< A_c: daylight from above (blue-green), relative to the lamp
};

/// The levels: `clear`, `turbid1`, `turbid2`, `turbid3` (also accepted as 1, 2, 3). Error(InvalidInput) otherwise.
WaterParams waterLevel(const std::string& name);
std::vector<std::string> waterLevelNames();

/// Everything an underwater image set is drawn from, with defaults.
struct UnderwaterSpec {
  std::string water = "clear";        ///< turbidity level (waterLevel)
  int images = 100;                   ///< frames, >= 1
  float negative_fraction = 0.15f;    ///< share of frames without a target (seabed, stones and clutter only), 0..1
  float box_fraction = 0.25f;         ///< share of frames whose target is a box (the rest: a pipe), 0..1
  std::uint64_t seed = 1;             ///< the same seed gives the same files; the scenes do not depend on the water
  CameraIntrinsics camera{640, 480, 800.f, 800.f, 319.5f, 239.5f, 0.05f};  ///< left camera (the right one is the same)
  float baseline_m = 0.12f;           ///< [m] > 0: right camera at +x of the left one, rectified pair
  bool stereo = true;                 ///< also write <frame>.right.png and stereo.yaml
  bool depth = false;                 ///< also write <frame>.depth.tiff: the left camera's true z [m], float32, 0 = nothing
  float distance_min_m = 1.0f, distance_max_m = 2.0f;  ///< camera centre to the target's middle [m]
  float elevation_min_deg = 35.f, elevation_max_deg = 75.f;  ///< viewing angle above the seabed [deg]
  float radius_min_m = 0.04f, radius_max_m = 0.06f;    ///< pipe radius [m] (the seed's pipes: 45-50 mm)
  float length_min_m = 1.0f, length_max_m = 3.0f;      ///< pipe length [m]
  float box_side_min_m = 0.15f, box_side_max_m = 0.35f;  ///< box sides [m] (height: 0.5-1 of the smaller side)
  int stones_min = 6, stones_max = 20;  ///< stones (flattened ellipsoids, 3-12 cm) per frame
  int clutter_max = 2;                  ///< small flat debris (4-15 cm boards) per frame, 0..clutter_max
  float min_target_pixels = 0.002f;     ///< re-draw a frame whose target covers less than this share of the image
};

/// Throws Error(InvalidInput) naming the first field out of range.
void validateUnderwaterSpec(const UnderwaterSpec& spec);

struct UnderwaterSummary {
  std::size_t frames = 0, pipes = 0, boxes = 0, negatives = 0;
  double seconds = 0;
};

/// Writes the image set into `out_dir` (created; Error(InvalidInput) when not empty unless `overwrite`,
/// Error(Io) when not writable): per frame f%04d.png, .mask.png (255 = the target, 0 elsewhere), .right.png;
/// camera.yaml (ROS camera_info of the left camera), stereo.yaml (left: / right:), generator.json (the spec and
/// the water coefficients) and objects.csv with the header
///   image,instance,x0,y0,x1,y1,pixels,cpx,cpy,cpz,cdx,cdy,cdz,radius,length,distance,tx,ty,tz,qx,qy,qz,qw,sx,sy,sz
/// (cp = the pipe's middle, camera frame [m]; cd = its unit axis; distance = |nearest axis point| for a pipe
/// (seed eq. 5's), |centre| for a box; T_camera_object as t + quaternion, object z along the pipe's axis, box
/// frame at its centre with x, y, z along the sides sx, sy, sz). Frames are drawn in parallel; the output does
/// not depend on the number of threads.
UnderwaterSummary generateUnderwaterDataset(const UnderwaterSpec& spec, const std::string& out_dir, bool overwrite = false,
                                            const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace objrec::datagen
