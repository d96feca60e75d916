// One parameter struct per stage of the image front end (stereo pair or depth image -> organized cloud -> world
// frame), with in-class defaults, in the style of objrec/params.hpp. Every field's unit, valid range and meaning
// is written once in visitStereoParams() (stereo_config.hpp), which reads, prints and validates the YAML section.
//
// Matching defaults are paper 003's Table I, with the parameter names and meanings of ROS stereo_image_proc's
// disparity node (which wraps OpenCV's StereoBM / StereoSGBM the same way).
#pragma once

#include <Eigen/Geometry>

#include <string>

namespace objrec::stereo {

/// bm and sgbm are OpenCV's matchers; accurate and fast are objrec's census + semi-global matcher (census_sgm.hpp)
/// with the settings of StereoParams::accurate and StereoParams::fast.
enum class MatcherKind { BlockMatching, SemiGlobal, Accurate, Fast };
/// OpenCV StereoSGBM modes (stereo_image_proc's sgbm_mode / fullDP).
enum class SgbmMode { Sgbm, HH, Sgbm3Way, HH4 };

/// Dense matching of a rectified pair (stereo_image_proc disparity node; paper 003 Table I).
struct MatcherParams {
  MatcherKind algorithm = MatcherKind::BlockMatching;  ///< stereo_algorithm: block matching or semi-global
  int prefilter_size = 9;            ///< [px] BM: normalisation window of the x-Sobel prefilter, odd, 5..255
  int prefilter_cap = 31;            ///< BM and SGBM: prefiltered values are clipped to [-cap, cap], 1..63
  int correlation_window_size = 15;  ///< [px] matching window (SAD block), odd; BM 5..255, SGBM 1..255
  int min_disparity = 0;             ///< [px] smallest disparity searched, -2048..2048
  int disparity_range = 128;         ///< [px] number of disparities searched, multiple of 16, 16..2048
  int uniqueness_ratio = 15;         ///< [%] best cost must beat the second best by this margin, 0..100
  int texture_threshold = 9;         ///< BM: windows with less prefiltered texture (sum |I'|) are invalid, 0..10000
  int speckle_size = 90;             ///< [px] connected disparity blobs smaller than this are removed; 0 disables
  int speckle_range = 4;             ///< [px] disparity step that still joins a blob, 0..31
  int disp12_max_diff = -1;          ///< [px] OpenCV's own left-right check; < 0 disables (BM), SGBM treats <= 0 as 1
  SgbmMode sgbm_mode = SgbmMode::Sgbm;  ///< SGBM: 5 directions (sgbm), full 8 (hh), sgbm_3way or hh4
  int P1 = 200;                      ///< SGBM: penalty of a disparity step of 1 between neighbours (stereo_image_proc 200)
  int P2 = 400;                      ///< SGBM: penalty of larger steps, > P1 (stereo_image_proc 400)
};

/// objrec's census + semi-global matcher (census_sgm.hpp), used by `algorithm: accurate` and `algorithm: fast`.
/// The search range is the matcher's (min_disparity, disparity_range); the post filters of PostFilterParams
/// do not apply (it has its own left-right check, sub-pixel step and hole filling). The defaults are the
/// accurate mode's, chosen on the 4 Middlebury 2014 scenes (docs/stereo.md); StereoParams::fast overrides some.
struct CensusSgmParams {
  int census_width = 9;       ///< [px] census window width, odd, 3..9 (width x height <= 65)
  int census_height = 7;      ///< [px] census window height, odd, 3..9
  int cost_window = 3;        ///< [px] Hamming costs are averaged over this square, odd, 1..9 (1 = none)
  int paths = 8;              ///< aggregation directions: 4 (horizontal, vertical) or 8 (and diagonals)
  int P1 = 14;                ///< penalty of a disparity step of 1 between neighbours [census bits], 0..500
  int P2 = 80;                ///< penalty of larger steps [census bits], P1 < P2 <= 500
  int p2_edge = 16;           ///< [grey levels] P2 shrinks as P2 * e / (e + |dI|) across an intensity step dI
                              ///< (never below P1 + 1), so depth may jump at image edges; 0 = constant P2
  int uniqueness_ratio = 5;   ///< [%] best aggregated cost must beat every non-neighbouring one by this margin, 0..100
  int lr_max_diff = 1;        ///< [px] left-right check from the same cost volume; < 0 disables
  bool subpixel = true;       ///< parabola through the aggregated costs around the winner
  int speckle_size = 100;     ///< [px] disparity blobs smaller than this are removed before filling; 0 disables
  float speckle_range = 2.f;  ///< [px] disparity step that still joins a speckle blob
  bool fill_holes = true;     ///< fill every hole (background of the row, then an image-guided weighted median)
  int fill_median_radius = 7;       ///< [px] radius of the weighted median over filled pixels, 0..50 (0 = none)
  double fill_median_sigma = 25.5;  ///< colour sensitivity of that median (ximgproc WMF_EXP), > 0
  int downscale = 1;          ///< 1 = match at full resolution, 2 = at half (a quarter of the pixels, half the range)
};

/// The `fast` mode's defaults: half resolution, 4 paths, a smaller census window, no cost averaging and no
/// weighted median (each of these costs time out of proportion to what it gains; docs/stereo.md).
inline CensusSgmParams fastCensusSgmDefaults() {
  CensusSgmParams p;
  p.downscale = 2;
  p.paths = 4;
  p.census_width = 7;
  p.census_height = 5;
  p.cost_window = 1;
  p.fill_median_radius = 0;
  return p;
}

/// What is done to the matcher's disparity before reprojection. None of it is in the seed; each option's
/// effect on the Middlebury pairs is measured in docs/stereo.md.
struct PostFilterParams {
  bool lr_check = false;       ///< match right-to-left too; invalidate pixels whose two disparities disagree
  float lr_max_diff = 1.0f;    ///< [px] largest disagreement the left-right check accepts, 0..64
  bool wls = false;            ///< edge-aware weighted-least-squares filter (ximgproc), guided by the left
                               ///< image with the left-right confidence; fills holes
  double wls_lambda = 8000.0;  ///< WLS smoothness, 0..1e6 (ximgproc's recommended 8000)
  double wls_sigma = 1.5;      ///< WLS colour sensitivity, 0.1..10
  float min_confidence = 0.f;  ///< with wls: pixels whose confidence (0..1) is below this become invalid, 0..1
  bool subpixel = false;       ///< re-fit each disparity's sub-pixel offset on the ZNCC cost (3-point parabola)
};

/// Matching restricted to a region of interest of the rectified left image (paper 003 measured about 15 % saved).
struct RoiParams {
  bool enabled = false;  ///< match only inside the rectangle; outside the disparity is invalid
  int x = 0;             ///< [px] left column, >= 0
  int y = 0;             ///< [px] top row, >= 0
  int width = 0;         ///< [px] 0 = to the right border
  int height = 0;        ///< [px] 0 = to the bottom border
  bool from_crop_box = false;  ///< instead: the bounding rectangle of the world crop box projected into the
                               ///< image (needs a world frame and a crop box)
  int margin = 8;        ///< [px] added around the projected crop box, 0..1000
};

/// Disparity -> organized cloud through Q (cv::reprojectImageTo3D semantics).
struct ReprojectParams {
  float min_depth = 0.0f;    ///< [m] points nearer than this become NaN, >= 0
  float max_depth = 100.0f;  ///< [m] points farther than this become NaN, > min_depth
  bool colour = true;        ///< colour points from the rectified left image
};

/// Depth image (+ intensity or colour) -> organized cloud.
struct DepthImageParams {
  double depth_unit_16u = 0.001;  ///< [m] per count of a 16UC1 depth image (millimetres), (0, 1]
  float min_depth = 0.0f;         ///< [m] nearer depths are invalid, >= 0
  float max_depth = 100.0f;       ///< [m] farther depths are invalid
  bool undistort = false;         ///< the depth image is raw: undistort it (nearest neighbour) with K, D, R, P
                                  ///< first; false = it is already rectified (ROS depth_image_proc's image_rect)
};

/// An ArUco marker that defines the world frame (its centre, x right, y up on the printed marker, z out of it).
struct MarkerParams {
  std::string dictionary = "DICT_4X4_50";  ///< any cv::aruco predefined dictionary name
  int marker_id = 0;                       ///< the marker that defines the world frame, >= 0
  double side_length = 0.10;               ///< [m] printed side of the black square, > 0
  bool refine_corners = true;              ///< sub-pixel corner refinement before the pose
};

enum class WorldSource { None, Marker, Fixed };

/// Where T_world_camera comes from. The crop box of the recogniser (recognition.preprocess) is given in this
/// world frame, as in paper 003 (a marker on the table).
struct WorldFrameParams {
  WorldSource source = WorldSource::None;  ///< none (camera frame is the world), marker, or fixed
  /// fixed: the camera's pose in the world (for stereo: of the left rectified camera)
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  /// marker: the marker's pose in the world (identity = the marker frame is the world)
  Eigen::Isometry3d T_world_marker = Eigen::Isometry3d::Identity();
  MarkerParams marker;
  bool required = true;  ///< marker: a frame where the marker is not found is an error (else: no world frame)
};

/// The whole image front end.
struct StereoParams {
  MatcherParams matcher;
  CensusSgmParams accurate;                         ///< algorithm: accurate
  CensusSgmParams fast = fastCensusSgmDefaults();   ///< algorithm: fast
  PostFilterParams post;
  RoiParams roi;
  ReprojectParams reproject;
  DepthImageParams depth;
  WorldFrameParams world;
};

const char* toString(MatcherKind k);
const char* toString(SgbmMode m);
const char* toString(WorldSource s);

}  // namespace objrec::stereo
