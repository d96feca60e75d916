// The `underwater:` section of the config file: every UnderwaterParams field once, with its key, unit, valid
// range and meaning. Reading, printing and validation walk this table with the core's config visitors
// (objrec/config_table.hpp), as the `stereo:` section does.
#pragma once

#include "objrec/underwater/params.hpp"

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace objrec::underwater {

template <class E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

/// Visits every field of `p`. `Range` is the visitor's {lo, hi} aggregate.
template <class Range, class V>
void visitUnderwaterParams(UnderwaterParams& p, V& v) {
  auto& e = p.enhance;
  v.begin("enhance", "Seed 000 section 3.1: colour restoration, contrast mask on CIELAB L, CLAHE.");
  v.enumeration("colour", e.colour.method,
                EnumNames<ColourMethod>{{"none", ColourMethod::None}, {"gray_world", ColourMethod::GrayWorld},
                                        {"red_compensation", ColourMethod::RedCompensation}},
                "colour restoration first: none | gray_world | red_compensation");
  v.field("red_alpha", e.colour.red_alpha, "", Range{0, 5}, "red_compensation strength");
  v.field("contrast_mask", e.contrast_mask.enabled, "", Range{0, 1}, "L_out = gain L_in - (gain - 1) median(L_in) on CIELAB L");
  v.field("contrast_gain", e.contrast_mask.gain, "", Range{1, 4}, "the contrast mask's gain (seed 1.5)");
  v.field("median_size", e.contrast_mask.median_size, "px", Range{3, 255}, "the contrast mask's median aperture, odd");
  v.field("clahe", e.clahe.enabled, "", Range{0, 1}, "CLAHE on CIELAB L after the contrast mask");
  v.field("clahe_clip", e.clahe.clip_limit, "", Range{0.1, 40}, "CLAHE clip limit");
  v.field("clahe_tiles", e.clahe.tiles, "", Range{1, 64}, "CLAHE tiles per side");
  v.end();

  auto& a = p.area;
  v.begin("area", "ROI_area: hue levels whose convex hull covers less than max_area of the image.");
  v.field("hue_levels", a.hue_levels, "", Range{2, 180}, "hue quantisation levels (seed 16)");
  v.field("max_area", a.max_area, "", Range{0, 1}, "a level covering this share of the image or more is background (seed 0.5)");
  v.field("min_saturation", a.min_saturation, "", Range{0, 1}, "less saturated pixels have no hue and join no level");
  v.field("open_size", a.open_size, "px", Range{0, 255}, "opening of each level before its hull; 0 = off");
  v.field("min_pixels", a.min_pixels, "", Range{0, 1}, "a level with fewer pixels than this share of the image is noise");
  v.end();

  auto& c = p.colour;
  v.begin("colour", "ROI_colour: weighted HSV distance to a target colour below a threshold.");
  v.field("hue", c.hue, "deg", Range{0, 360}, "target hue");
  v.field("saturation", c.saturation, "", Range{0, 1}, "target saturation");
  v.field("value", c.value, "", Range{0, 1}, "target value");
  v.field("hue_weight", c.hue_weight, "", Range{0, 10}, "weight of the hue difference (1 = half a turn)");
  v.field("sat_weight", c.sat_weight, "", Range{0, 10}, "weight of the saturation difference");
  v.field("value_weight", c.value_weight, "", Range{0, 10}, "weight of the value difference");
  v.field("threshold", c.threshold, "", Range{0, 3}, "pixels nearer than this are the target");
  v.end();

  auto& s = p.shape;
  v.begin("shape", "ROI_shape (seed 3.2): k-means on [h, s, v, |Sobel|], closing, components, contour segments, eq. 1-3.");
  v.field("working_width", s.working_width, "px", Range{0, 1e5}, "downscale to this width first; 0 = full size");
  v.field("clusters", s.clusters, "", Range{2, 16}, "k of k-means (seed 3)");
  v.field("kmeans_iterations", s.kmeans_iterations, "", Range{1, 1000}, "k-means iteration cap");
  v.field("weight_hue", s.weight_hue, "", Range{0, 10}, "feature weight of hue");
  v.field("weight_saturation", s.weight_saturation, "", Range{0, 10}, "feature weight of saturation");
  v.field("weight_value", s.weight_value, "", Range{0, 10}, "feature weight of value");
  v.field("weight_gradient", s.weight_gradient, "", Range{0, 10}, "feature weight of the Sobel magnitude");
  v.field("close_size", s.close_size, "px", Range{0, 255}, "dilation then erosion kernel, odd; 0 = off");
  v.field("min_area", s.min_area, "", Range{0, 1}, "smaller components (share of the image) are dropped");
  v.field("max_area", s.max_area, "", Range{0, 1}, "larger components (share of the image) are background");
  v.field("segment_tolerance", s.segment_tolerance, "px", Range{0.1, 100}, "Douglas-Peucker tolerance of the straight segments");
  v.field("min_segment_length", s.min_segment_length, "px", Range{0, 1e4}, "shorter segments do not count towards min_segments");
  v.field("min_segments", s.min_segments, "", Range{0, 1000}, "a contour needs this many counted segments");
  v.field("histogram_bins", s.histogram_bins, "", Range{2, 3600}, "n_h of eq. 1 over a quarter turn");
  v.field("sigma_th", s.sigma_th, "", Range{0, 1}, "eq. 3: valid when mean(h) < sigma_th max(h)");
  v.field("border_margin", s.border_margin, "px", Range{0, 100}, "contour points this close to the border are the border");
  v.field("reject_border", s.reject_border, "", Range{0, 1}, "drop regions that touch the image border (not in the seed)");
  v.field("reject_overlay", s.reject_overlay, "", Range{0, 1}, "drop axis-aligned box-filling regions: text overlays, bars (not in the seed)");
  v.field("overlay_fill", s.overlay_fill, "", Range{0, 1}, "region / bounding box area at which an axis-aligned region is an overlay");
  v.field("overlay_angle", s.overlay_angle, "deg", Range{0, 45}, "how close to the image axes counts as axis-aligned");
  v.field("reject_text", s.reject_text, "", Range{0, 1}, "drop regions made mostly of white strokes: burnt-in text, logos (not in the seed)");
  v.field("text_value", s.text_value, "", Range{0, 1}, "with reject_text: a pixel whose three channels all reach this is white");
  v.field("text_share", s.text_share, "", Range{0, 1}, "with reject_text: a region with this share of white pixels is text");
  v.field("suppress_overlap", s.suppress_overlap, "", Range{0, 1}, "of two validated regions overlapping more (box IoU), the smaller is dropped");
  v.enumeration("select", s.select,
                EnumNames<Selection>{{"largest", Selection::Largest}, {"best", Selection::Best}, {"all", Selection::All}},
                "largest (seed) | best (highest score) | all validated regions");
  v.field("exclusion_overlap", s.exclusion_overlap, "", Range{0, 1}, "a region this much inside the exclusion mask is dropped");
  v.end();

  v.begin("cylinder", "Mono pose of a cylinder of known radius (seed eq. 4-5).");
  v.field("radius", p.cylinder.radius, "m", Range{1e-4, 100}, "the cylinder's radius");
  v.field("min_angle_deg", p.cylinder.min_angle_deg, "deg", Range{0, 90}, "tangent planes closer than this give no distance");
  v.end();
  auto& f = p.cylinder_fit;
  v.begin("cylinder_fit", "Stereo cylinder fits (seed 3.4): RANSAC, PSO, DE with the distance of eq. 6-8, then least squares.");
  v.field("weight", f.common.weight, "", Range{0, 1}, "w of eq. 8: w d_E [m] + (1 - w) d_N [rad]; 1 = no normals");
  v.field("threshold", f.common.threshold, "", Range{1e-6, 10}, "inlier threshold on eq. 8");
  v.field("normal_radius", f.common.normal_radius, "m", Range{1e-4, 10}, "PCA normal neighbourhood when the cloud has none");
  v.field("radius_min", f.common.radius_min, "m", Range{0, 100}, "smallest radius searched");
  v.field("radius_max", f.common.radius_max, "m", Range{1e-4, 100}, "largest radius searched");
  v.field("radius_tolerance", f.common.radius_tolerance, "m", Range{0, 100}, "known radius: search window +- this, and the check");
  v.field("score_points", f.common.score_points, "", Range{0, 1e8}, "candidates are scored on this many points (seeded draw); 0 = all");
  v.field("min_points", f.common.min_points, "", Range{3, 1e8}, "fewer finite points is an error");
  v.field("refine_rounds", f.common.refine_rounds, "", Range{0, 100}, "least-squares rounds on the inliers; 0 = none");
  v.field("refine_iterations", f.common.refine_iterations, "", Range{1, 1000}, "Levenberg-Marquardt iterations per round");
  v.field("seed", f.common.seed, "", Range{0, 1e9}, "random seed");
  v.field("sample_init", f.common.sample_init, "", Range{0, 1}, "PSO / DE start from cylinders of random oriented point pairs, not uniform draws");
  v.begin("ransac", "RANSAC on pairs of oriented points.");
  v.field("max_iterations", f.ransac.max_iterations, "", Range{1, 1e6}, "hypotheses at most");
  v.field("min_iterations", f.ransac.min_iterations, "", Range{1, 1e6}, "hypotheses at least");
  v.field("confidence", f.ransac.confidence, "", Range{0, 1}, "stop once an all-inlier sample was drawn with this probability");
  v.end();
  v.begin("pso", "Particle swarm over axis point, axis angles and radius.");
  v.field("particles", f.pso.particles, "", Range{2, 10000}, "swarm size");
  v.field("iterations", f.pso.iterations, "", Range{1, 100000}, "swarm updates");
  v.field("inertia", f.pso.inertia, "", Range{0, 2}, "velocity kept per update");
  v.field("cognitive", f.pso.cognitive, "", Range{0, 5}, "pull towards a particle's own best");
  v.field("social", f.pso.social, "", Range{0, 5}, "pull towards the swarm's best");
  v.end();
  v.begin("de", "Differential evolution DE/rand/1/bin over the same parameters.");
  v.field("population", f.de.population, "", Range{4, 10000}, "members");
  v.field("generations", f.de.generations, "", Range{1, 100000}, "generations");
  v.field("differential", f.de.differential, "", Range{0, 2}, "F: scale of the difference vector");
  v.field("crossover", f.de.crossover, "", Range{0, 1}, "CR: share of coordinates from the mutant");
  v.end();
  v.end();
  auto& sc = p.stereo_cylinder;
  v.begin("stereo_cylinder", "A cylinder from a rectified pair and a mask: matching, the masked cloud, a cylinder_fit method, photometric refinement.");
  v.enumeration("matcher", sc.matcher,
                EnumNames<StereoCylinderMatcher>{{"bm", StereoCylinderMatcher::BlockMatching},
                                                 {"sgbm", StereoCylinderMatcher::SemiGlobal},
                                                 {"accurate", StereoCylinderMatcher::Accurate}},
                "service/stereo's matcher: bm | sgbm | accurate (census + SGM)");
  v.field("window", sc.window, "px", Range{1, 255}, "bm / sgbm matching window, odd");
  v.field("disparity_range", sc.disparity_range, "px", Range{16, 2048}, "disparities searched, a multiple of 16");
  v.field("roi_margin", sc.roi_margin, "px", Range{0, 1000}, "the matched rectangle is the mask's box grown by this");
  v.field("erode_px", sc.erode_px, "px", Range{0, 100}, "the mask is eroded by this before its points are fitted");
  v.field("fit_threshold", sc.fit_threshold, "", Range{0, 10}, "eq. 8 inlier threshold of this stage's fits; 0 = cylinder_fit.threshold");
  v.field("fit_normal_radius", sc.fit_normal_radius, "m", Range{0, 10}, "PCA normal neighbourhood of this stage's cloud; 0 = cylinder_fit.normal_radius");
  v.field("refine", sc.refine, "", Range{0, 1}, "photometric refinement of the fitted cylinder against the two images (not in the seed)");
  v.field("refine_sigma_px", sc.refine_sigma_px, "px", Range{0.1, 20}, "Gaussian blur before the band-pass; a first pass runs at twice this");
  v.field("refine_highpass_px", sc.refine_highpass_px, "px", Range{3, 255}, "band-pass: blurred image minus its box mean over this square, odd");
  v.field("refine_max_pixels", sc.refine_max_pixels, "", Range{100, 1e7}, "mask pixels used at most (regular subsample)");
  v.field("refine_iterations", sc.refine_iterations, "", Range{1, 100000}, "Levenberg-Marquardt iterations per pass (two passes per start)");
  v.field("refine_max_change", sc.refine_max_change, "m", Range{1e-4, 10}, "a refinement moving the radius or axis more than this is rejected");
  v.field("refine_silhouette_weight", sc.refine_silhouette_weight, "", Range{0, 1000},
          "weight of a mask boundary pixel's silhouette residual (ray to surface [px]) against a masked pixel's photometric one; 0 = none");
  v.field("refine_silhouette_px", sc.refine_silhouette_px, "px", Range{0.01, 100}, "scale of the silhouette residuals (Cauchy)");
  v.field("refine_start_offset", sc.refine_start_offset, "m", Range{0, 1}, "a second start: radius + this, axis as far away (front kept); 0 = one start");
  v.field("refine_miss_cost", sc.refine_miss_cost, "", Range{0, 100}, "a masked pixel whose ray misses the cylinder costs as a difference of this many scales");
  v.end();
  v.text("exclusion_mask", p.exclusion_mask, "optional mask image (255 = the vehicle's own arm) ROI_shape ignores; empty = none");
  v.field("stereo_left_detections", p.stereo_left_detections, "", Range{0, 1},
          "objrec-service: stereo pairs (STEREO requests, the ROS 2 stereo topics) also get their left image's 2-D detections (objrec/image_result/<client>, /objrec/detections_2d); costs enhancement + ROI_shape per pair");
}

/// Parses a YAML text holding the section's keys under a top-level `underwater:` key (a whole objrec config
/// file) or at its top level. Missing keys keep their defaults; unknown keys and out-of-range values are
/// Error(Config) naming the key. `overrides` are "key.path=value" pairs applied on top (e.g. "shape.clusters=4").
UnderwaterParams parseUnderwaterParams(const std::string& yaml, const std::string& source = "underwater config",
                                       const std::vector<std::string>& overrides = {});
/// Loads parseUnderwaterParams from a file: Error(NotFound) for a missing file.
UnderwaterParams loadUnderwaterParams(const std::string& path, const std::vector<std::string>& overrides = {});
/// The section as YAML (under `underwater:`), with a comment per key when `documented`.
std::string underwaterParamsToYaml(const UnderwaterParams& params, bool documented = true);
/// Checks ranges and the cross-field rules (odd apertures, min_area < max_area). Throws Error(Config).
void validateUnderwaterParams(const UnderwaterParams& params);

}  // namespace objrec::underwater
