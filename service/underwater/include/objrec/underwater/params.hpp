// One parameter struct per stage of the underwater image pipeline (seed paper 000, sections 3.1-3.2), with
// in-class defaults, in the style of objrec/params.hpp. Every field's key, unit, valid range and meaning is written
// once more in visitUnderwaterParams() (underwater_config.hpp), which reads, prints and validates the
// `underwater:` section of the one config file. Defaults are the seed's where it gives one, except where the
// TrashCan frames measured better (the field says so: colour restoration, k = 4, min_area, the text and overlay
// rejections); README "Underwater" gives the --set list that restores the seed's detector, and both figures.
#pragma once

#include "objrec/cylinder_fit.hpp"  // CylinderFitConfig (the stereo cylinder fits live in objrec_core)

#include <string>

namespace objrec::underwater {

/// Colour restoration before contrast enhancement (not in the seed, which only strengthens contrast).
enum class ColourMethod {
  None,            ///< leave the colours as they are
  GrayWorld,       ///< scale each channel so that its mean equals the mean of the three
  RedCompensation  ///< Ancuti et al. 2018: add green to red where red is weak, I_r += a (mean_g - mean_r)(1 - I_r) I_g
};

struct ColourRestoreParams {
  ColourMethod method = ColourMethod::RedCompensation;  ///< which restoration; red compensation measured best on TrashCan (README)
  float red_alpha = 1.0f;                    ///< red compensation strength a, 0..5
};

/// Seed 3.1: L_out = gain L_in - (gain - 1) median(L_in) on CIELAB L (an unsharp mask with a median blur).
struct ContrastMaskParams {
  bool enabled = true;   ///< the seed applies it before CLAHE (and says CLAHE alone looks the same)
  float gain = 1.5f;     ///< 1.5 in the seed: L_out = 1.5 L_in - 0.5 L_blur, 1..4
  int median_size = 15;  ///< [px] median filter aperture, odd, 3..255 (the seed gives none)
};

/// Seed 3.1: contrast-limited adaptive histogram equalisation of CIELAB L.
struct ClaheParams {
  bool enabled = true;       ///< equalise L after the contrast mask
  double clip_limit = 2.0;   ///< OpenCV's clip limit (2 = its usual choice), 0.1..40
  int tiles = 8;             ///< tiles per side of the grid, 1..64
};

/// The enhancement stage: colour restoration, contrast mask, CLAHE, in that order.
struct EnhanceParams {
  ColourRestoreParams colour;
  ContrastMaskParams contrast_mask;
  ClaheParams clahe;
};

/// Seed 3.2 ROI_area: 16 hue levels, the convex hull of each level's pixels, levels under 50 % of the image kept.
struct RoiAreaParams {
  int hue_levels = 16;            ///< hue quantisation levels (seed 16), 2..180
  double max_area = 0.5;          ///< a level's hull covering this share of the image or more is background (seed 0.5)
  double min_saturation = 0.1;    ///< pixels with less saturation have no reliable hue and join no level, 0..1
  int open_size = 3;              ///< [px] morphological opening of each level before its hull (drops lone pixels); 0 = off
  double min_pixels = 0.001;      ///< a level with fewer pixels than this share of the image is noise, 0..1
};

/// Seed 3.2 ROI_colour: pixels within a threshold of the target colour in HSV.
struct RoiColourParams {
  float hue = 25.f;          ///< [deg] target hue, 0..360 (orange pipe of the seed's Garda/Portofino sets)
  float saturation = 0.6f;   ///< target saturation, 0..1
  float value = 0.6f;        ///< target value, 0..1
  float hue_weight = 1.f;    ///< weight of the hue difference (in units of half a turn), 0..10
  float sat_weight = 1.f;    ///< weight of the saturation difference, 0..10
  float value_weight = 0.5f; ///< weight of the value difference (illumination varies most), 0..10
  float threshold = 0.3f;    ///< a pixel is target when the weighted distance is below this, 0..3
};

/// How ROI_shape picks among the regions that pass the shape test (seed 3.2, last paragraph).
enum class Selection {
  Largest,  ///< the largest validated region (the seed's rule for one target per frame)
  Best,     ///< the validated region with the highest score
  All       ///< every validated region
};

/// Seed 3.2 ROI_shape: k-means on [h, s, v, |Sobel|], closing, connected components, straight contour segments,
/// the angular histogram of eq. 1-2 and the peak test of eq. 3. Lengths are in pixels of the working image.
struct RoiShapeParams {
  int working_width = 320;     ///< [px] the image is downscaled to this width first (a low-pass filter); 0 = full size
  int clusters = 4;            ///< k of k-means (seed 3; 4 measured best on TrashCan: thin pipes get a cluster), 2..16
  int kmeans_iterations = 20;  ///< k-means stops after this many iterations, 1..1000
  float weight_hue = 1.f;      ///< feature weight of hue (scaled to 0..1), 0..10
  float weight_saturation = 1.f;  ///< feature weight of saturation (0..1), 0..10
  float weight_value = 1.f;    ///< feature weight of value (0..1), 0..10
  float weight_gradient = 1.f; ///< feature weight of the Sobel magnitude (scaled to 0..1 by its 99th percentile), 0..10
  int close_size = 5;          ///< [px] dilation then erosion (seed) with this elliptic kernel, odd; 0 = off
  double min_area = 0.005;     ///< a component smaller than this share of the image is dropped (issue's seed run: 0.001), 0..1
  double max_area = 0.2;       ///< a component larger than this share of the image is background, 0..1
  double segment_tolerance = 2.0;  ///< [px] Douglas-Peucker tolerance that splits a contour into straight segments
  double min_segment_length = 8.0; ///< [px] shorter segments do not count towards min_segments
  int min_segments = 2;        ///< a contour needs this many counted segments (off the border) to be tested, 0..1000
  int histogram_bins = 90;     ///< n_h of eq. 1 (bins over a quarter turn: 90 = 1 degree), 2..3600
  double sigma_th = 0.03;      ///< eq. 3: valid when mean(h) < sigma_th max(h); 0..1
  int border_margin = 2;       ///< [px] contour points this close to the image border are the border, not the object
  bool reject_border = false;  ///< improvement: drop components that touch the image border (ROV frames cut objects)
  bool reject_overlay = true;  ///< improvement: drop axis-aligned, box-filling regions (burnt-in text, letterbox bars)
  double overlay_fill = 0.85;  ///< with reject_overlay: region / bounding-box area at which an axis-aligned region is an overlay
  double overlay_angle = 3.0;  ///< [deg] with reject_overlay: how close to the image axes "axis-aligned" is
  bool reject_text = true;     ///< improvement: drop regions made mostly of white strokes (burnt-in text, logos)
  double text_value = 0.8;     ///< with reject_text: a pixel whose three channels all reach this (0..1) is white
  double text_share = 0.25;    ///< with reject_text: a region (grown by 2 px) with this share of white pixels is text
  double suppress_overlap = 0.5;  ///< of two validated regions whose boxes overlap more (IoU), the smaller is dropped
  Selection select = Selection::Largest;  ///< largest | best | all
  double exclusion_overlap = 0.5;  ///< with an exclusion mask: a region with this share inside it is dropped, 0..1
};

/// Seed eq. 4-5: a cylinder of known radius from its two contour lines.
struct MonoCylinderParams {
  double radius = 0.05;          ///< [m] the cylinder's radius (seed: 45-50 mm pipes), > 0
  double min_angle_deg = 0.05;   ///< [deg] two tangent planes closer than this give no distance (parallel lines)
};

/// The matcher of a stereo cylinder's cloud (service/stereo's DisparityMatcher).
enum class StereoCylinderMatcher { BlockMatching, SemiGlobal, Accurate };

/// A cylinder from a rectified stereo pair and a mask (seed 3.3-3.4; stereo_cylinder.hpp): matching inside the
/// mask's box, the cloud of the eroded mask, a cylinder_fit method, then (not in the seed) a photometric refinement
/// of that cylinder against the two images. Block matching takes the farther, more textured seabed's disparity near
/// a pipe's edges and averages the disparity of the curved surface over its window (both make the pipe too far and
/// its radius wrong, README "Generated underwater image sets"); the refinement instead predicts each masked pixel's
/// disparity from the cylinder itself (ray-cylinder intersection, d = f b / z) and minimises the robust difference
/// of the band-passed left image and the right image sampled there (Nelder-Mead over axis direction, axis offset
/// and radius; Levenberg-Marquardt on Cauchy-weighted residuals), with the mask's boundary pixels held to the
/// silhouette. Defaults chosen on generated seed 1 (README).
struct StereoCylinderParams {
  StereoCylinderMatcher matcher = StereoCylinderMatcher::BlockMatching;  ///< bm | sgbm | accurate
  int window = 9;               ///< [px] bm / sgbm matching window, odd, 1..255
  int disparity_range = 192;    ///< [px] disparities searched, multiple of 16 (192: 0.5 m and farther at f 800 px, b 0.12 m)
  int roi_margin = 8;           ///< [px] the matched rectangle is the mask's box grown by this, 0..1000
  int erode_px = 2;             ///< [px] the mask is eroded by this before its points are fitted (windows straddle its edge), 0..100
  double fit_threshold = 0.02;  ///< eq. 8 inlier threshold of this stage's fits (replaces cylinder_fit.threshold here); 0 = cylinder_fit's
  double fit_normal_radius = 0.03;  ///< [m] PCA normal neighbourhood of this stage's cloud; 0 = cylinder_fit's
  bool refine = true;           ///< photometric refinement of the fitted cylinder against the pair
  double refine_sigma_px = 1.0;      ///< [px] Gaussian blur of both images before the band-pass; a first pass runs at twice this, > 0
  int refine_highpass_px = 9;        ///< [px] band-pass: the blurred image minus its box mean over this square, odd, 3..255
  int refine_max_pixels = 6000;      ///< mask pixels used at most (a regular subsample), 100..1e7
  int refine_iterations = 50;        ///< Levenberg-Marquardt iterations per pass (two passes per start), 1..100000
  double refine_max_change = 0.1;    ///< [m] a refinement that moves the radius or the axis by more than this is rejected, > 0
  double refine_miss_cost = 3.0;     ///< a masked pixel whose ray misses the cylinder costs as a difference of this many scales, 0..100
  double refine_silhouette_weight = 1.0;  ///< weight of a mask boundary pixel's silhouette residual (its ray's distance to the
                                          ///< surface [px]) against a masked pixel's photometric one; 0 = none, 0..1000
  double refine_silhouette_px = 3.0;      ///< [px] scale of the silhouette residuals (Cauchy), > 0
  double refine_start_offset = 0.01;      ///< [m] a second start: radius + this, axis as far away (front surface kept); 0 = one start
};

/// The whole `underwater:` section.
struct UnderwaterParams {
  EnhanceParams enhance;
  RoiAreaParams area;
  RoiColourParams colour;
  RoiShapeParams shape;
  MonoCylinderParams cylinder;
  CylinderFitConfig cylinder_fit;
  StereoCylinderParams stereo_cylinder;
  std::string exclusion_mask;  ///< optional mask image (255 = the vehicle's own arm) excluded from ROI_shape
  /// objrec-service: STEREO requests also get the 2-D detections of their raw left image (on the client's
  /// objrec/image_result/<client_id>, for clients that read it), and so do pairs on the ROS 2 stereo topics (on
  /// /objrec/detections_2d). Off by default: it adds enhancement + ROI_shape to every stereo pair (README
  /// "Underwater images", the figures).
  bool stereo_left_detections = false;
};

const char* toString(ColourMethod m);
const char* toString(Selection s);

}  // namespace objrec::underwater
