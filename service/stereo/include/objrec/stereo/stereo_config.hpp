// The `stereo:` section of the config file: every StereoParams field once, with its key, unit, valid range and
// meaning. Reading, printing and validation walk this table (visitStereoParams) with the same visitors as the
// core's visitConfig (objrec/config_table.hpp), so the section can be merged into the main table later:
//
//   v.begin("stereo", doc); visitStereoParams<Range>(config.stereo, v); v.end();
//
// Besides begin/end/field/transform it uses the visitors' `enumeration(key, E&, names, doc)` (an enum spelled as
// one of `names`) and `text(key, std::string&, doc)` (a free string).
#pragma once

#include "objrec/stereo/params.hpp"

#include <initializer_list>
#include <string>
#include <utility>

namespace objrec::stereo {

template <class E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

/// One census + SGM section (`accurate:` or `fast:`).
template <class Range, class V>
void visitCensusSgm(const char* name, const char* doc, CensusSgmParams& c, V& v) {
  v.begin(name, doc);
  v.field("census_width", c.census_width, "px", Range{3, 9}, "census window width, odd (width x height <= 65)");
  v.field("census_height", c.census_height, "px", Range{3, 9}, "census window height, odd");
  v.field("cost_window", c.cost_window, "px", Range{1, 9}, "Hamming costs averaged over this square, odd (1 = none)");
  v.field("paths", c.paths, "", Range{4, 8}, "aggregation directions: 4 or 8");
  v.field("P1", c.P1, "bits", Range{0, 500}, "penalty of a disparity step of 1, in census bits");
  v.field("P2", c.P2, "bits", Range{0, 500}, "penalty of larger steps, in census bits, > P1");
  v.field("p2_edge", c.p2_edge, "grey", Range{0, 255}, "P2 shrinks as P2 * e / (e + |dI|) across intensity steps; 0 = constant");
  v.field("uniqueness_ratio", c.uniqueness_ratio, "%", Range{0, 100}, "best cost must beat every non-neighbouring cost by this margin");
  v.field("lr_max_diff", c.lr_max_diff, "px", Range{-1, 64}, "left-right check tolerance; < 0 disables");
  v.field("subpixel", c.subpixel, "", Range{0, 1}, "parabola through the aggregated costs around the winner");
  v.field("speckle_size", c.speckle_size, "px", Range{0, 100000}, "disparity blobs smaller than this are removed; 0 disables");
  v.field("speckle_range", c.speckle_range, "px", Range{0, 64}, "disparity step that still joins a speckle blob");
  v.field("fill_holes", c.fill_holes, "", Range{0, 1}, "fill holes: background of the row, then an image-guided weighted median");
  v.field("fill_median_radius", c.fill_median_radius, "px", Range{0, 50}, "radius of that weighted median; 0 = none");
  v.field("fill_median_sigma", c.fill_median_sigma, "", Range{0.1, 1000}, "colour sensitivity of that median");
  v.field("downscale", c.downscale, "", Range{1, 2}, "1 = match at full resolution, 2 = at half resolution");
  v.end();
}

/// Visits every field of `p`. `Range` is the visitor's {lo, hi} aggregate.
template <class Range, class V>
void visitStereoParams(StereoParams& p, V& v) {
  auto& m = p.matcher;
  v.begin("matcher", "Dense matching of the rectified pair (ROS stereo_image_proc names; paper 003 Table I).");
  v.enumeration("algorithm", m.algorithm,
                EnumNames<MatcherKind>{{"bm", MatcherKind::BlockMatching}, {"sgbm", MatcherKind::SemiGlobal}, {"accurate", MatcherKind::Accurate},
                                       {"fast", MatcherKind::Fast}},
                "bm = block matching (cv::StereoBM), sgbm = semi-global (cv::StereoSGBM), accurate / fast = objrec's census + "
                "semi-global matcher with the `accurate:` / `fast:` settings");
  v.field("prefilter_size", m.prefilter_size, "px", Range{5, 255}, "BM: x-Sobel prefilter normalisation window, odd");
  v.field("prefilter_cap", m.prefilter_cap, "", Range{1, 63}, "prefiltered values are clipped to [-cap, cap]");
  v.field("correlation_window_size", m.correlation_window_size, "px", Range{1, 255}, "matching window, odd (BM: >= 5)");
  v.field("min_disparity", m.min_disparity, "px", Range{-2048, 2048}, "smallest disparity searched");
  v.field("disparity_range", m.disparity_range, "px", Range{16, 2048}, "number of disparities searched, a multiple of 16");
  v.field("uniqueness_ratio", m.uniqueness_ratio, "%", Range{0, 100}, "best cost must beat the second best by this margin");
  v.field("texture_threshold", m.texture_threshold, "", Range{0, 10000}, "BM: windows with less texture are invalid");
  v.field("speckle_size", m.speckle_size, "px", Range{0, 10000}, "disparity blobs smaller than this are removed; 0 disables");
  v.field("speckle_range", m.speckle_range, "px", Range{0, 31}, "disparity step that still joins a speckle blob");
  v.field("disp12_max_diff", m.disp12_max_diff, "px", Range{-1, 1000}, "OpenCV's internal left-right check; < 0 disables (BM)");
  v.enumeration("sgbm_mode", m.sgbm_mode,
                EnumNames<SgbmMode>{{"sgbm", SgbmMode::Sgbm}, {"hh", SgbmMode::HH}, {"sgbm_3way", SgbmMode::Sgbm3Way}, {"hh4", SgbmMode::HH4}},
                "SGBM: sgbm (5 paths) | hh (8 paths, full DP) | sgbm_3way | hh4");
  v.field("P1", m.P1, "", Range{0, 1e7}, "SGBM: penalty of a disparity change of 1 between neighbours");
  v.field("P2", m.P2, "", Range{0, 1e7}, "SGBM: penalty of larger disparity changes, > P1");
  v.end();

  visitCensusSgm<Range>("accurate", "algorithm: accurate: census cost, semi-global aggregation, left-right check, sub-pixel, hole filling.",
                        p.accurate, v);
  visitCensusSgm<Range>("fast", "algorithm: fast: the same matcher at half resolution with 4 paths (the robot's mode).", p.fast, v);

  auto& f = p.post;
  v.begin("post", "Disparity post-processing beyond the seed (figures in docs/stereo.md).");
  v.field("lr_check", f.lr_check, "", Range{0, 1}, "match right-to-left too and drop pixels whose disparities disagree");
  v.field("lr_max_diff", f.lr_max_diff, "px", Range{0, 64}, "largest left-right disagreement accepted");
  v.field("wls", f.wls, "", Range{0, 1}, "edge-aware WLS filter guided by the left image (fills holes)");
  v.field("wls_lambda", f.wls_lambda, "", Range{0, 1e6}, "WLS smoothness");
  v.field("wls_sigma", f.wls_sigma, "", Range{0.1, 10}, "WLS colour sensitivity");
  v.field("min_confidence", f.min_confidence, "", Range{0, 1}, "with wls: pixels of lower left-right confidence become invalid");
  v.field("subpixel", f.subpixel, "", Range{0, 1}, "re-fit sub-pixel disparities on the ZNCC cost");
  v.end();

  auto& r = p.roi;
  v.begin("roi", "Matching restricted to a rectangle of the rectified left image.");
  v.field("enabled", r.enabled, "", Range{0, 1}, "match only inside the rectangle");
  v.field("x", r.x, "px", Range{0, 1e5}, "left column");
  v.field("y", r.y, "px", Range{0, 1e5}, "top row");
  v.field("width", r.width, "px", Range{0, 1e5}, "0 = to the right border");
  v.field("height", r.height, "px", Range{0, 1e5}, "0 = to the bottom border");
  v.field("from_crop_box", r.from_crop_box, "", Range{0, 1}, "use the world crop box projected into the image instead");
  v.field("margin", r.margin, "px", Range{0, 1000}, "added around the projected crop box");
  v.end();

  auto& q = p.reproject;
  v.begin("reproject", "Disparity -> organized cloud through Q.");
  v.field("min_depth", q.min_depth, "m", Range{0, 1e4}, "nearer points become NaN");
  v.field("max_depth", q.max_depth, "m", Range{0, 1e4}, "farther points become NaN");
  v.field("colour", q.colour, "", Range{0, 1}, "colour the points from the rectified left image");
  v.end();

  auto& d = p.depth;
  v.begin("depth", "Depth image (+ intensity or colour) -> organized cloud.");
  v.field("depth_unit_16u", d.depth_unit_16u, "m", Range{1e-6, 1}, "metres per count of a 16UC1 depth image");
  v.field("min_depth", d.min_depth, "m", Range{0, 1e4}, "nearer depths are invalid");
  v.field("max_depth", d.max_depth, "m", Range{0, 1e4}, "farther depths are invalid");
  v.field("undistort", d.undistort, "", Range{0, 1}, "the depth image is raw: undistort it first (else it is rectified)");
  v.end();

  auto& w = p.world;
  v.begin("world", "World frame of the crop box: from an ArUco marker or a fixed extrinsic.");
  v.enumeration("source", w.source, EnumNames<WorldSource>{{"none", WorldSource::None}, {"marker", WorldSource::Marker}, {"fixed", WorldSource::Fixed}},
                "none (camera frame) | marker | fixed");
  v.transform("T_world_camera", w.T_world_camera, "fixed: pose of the (left rectified) camera in the world, [tx, ty, tz, qx, qy, qz, qw]");
  v.transform("T_world_marker", w.T_world_marker, "marker: pose of the marker in the world, [tx, ty, tz, qx, qy, qz, qw]");
  v.text("marker_dictionary", w.marker.dictionary, "cv::aruco predefined dictionary, e.g. DICT_4X4_50, DICT_6X6_250, DICT_ARUCO_ORIGINAL");
  v.field("marker_id", w.marker.marker_id, "", Range{0, 1e5}, "id of the marker that defines the world");
  v.field("marker_side_length", w.marker.side_length, "m", Range{1e-3, 10}, "printed side of the marker's black square");
  v.field("marker_refine_corners", w.marker.refine_corners, "", Range{0, 1}, "sub-pixel corner refinement");
  v.field("required", w.required, "", Range{0, 1}, "marker: a frame without the marker is an error");
  v.end();
}

/// Parses a YAML text holding the section's keys at its top level (or under a top-level `stereo:` key).
/// Missing keys keep their defaults; unknown keys and out-of-range values are Error(Config) naming the key.
StereoParams parseStereoParams(const std::string& yaml, const std::string& source = "stereo config");
/// Loads parseStereoParams from a file: Error(NotFound) for a missing file.
StereoParams loadStereoParams(const std::string& path);
/// The section as YAML (under `stereo:`), with a comment per key when `documented`.
std::string stereoParamsToYaml(const StereoParams& params, bool documented = true);
/// Checks ranges and the cross-field rules (odd windows, disparity_range % 16, P2 > P1, max_depth > min_depth,
/// a known marker dictionary). Throws Error(Config) naming the first bad key.
void validateStereoParams(const StereoParams& params);

}  // namespace objrec::stereo
