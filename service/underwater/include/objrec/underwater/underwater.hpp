// objrec_underwater: seed paper 000's image pipeline for murky colour images (sections 3.1-3.2) and the
// monocular pose of a cylinder of known radius (eq. 4-5) and of a box of known sides. OpenCV only: no DDS, no PCL.
//
// Every step is a function taking its own parameter struct (params.hpp). Images are 8-bit BGR (CV_8UC3) as
// cv::imread gives them; masks are CV_8UC1 with 255 = inside, 0 = outside, of the input image's size. Every
// function throws objrec::Error(InvalidInput) naming the problem for an empty image or one of another type.
#pragma once

#include "objrec/underwater/params.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace objrec::underwater {

// ---- Enhancement (seed 3.1) -------------------------------------------------------------------------------

/// Colour restoration (gray-world or red-channel compensation); `none` returns a copy.
cv::Mat restoreColour(const cv::Mat& bgr, const ColourRestoreParams& p);
/// Seed 3.1's contrast mask on CIELAB L: L_out = gain L_in - (gain - 1) median(L_in), saturated to 0..255.
/// a and b are kept. Disabled: a copy.
cv::Mat contrastMask(const cv::Mat& bgr, const ContrastMaskParams& p);
/// The L-channel arithmetic of contrastMask on an 8-bit single-channel image (exposed for tests).
cv::Mat contrastMaskL(const cv::Mat& l, const ContrastMaskParams& p);
/// CLAHE on CIELAB L. Disabled: a copy.
cv::Mat clahe(const cv::Mat& bgr, const ClaheParams& p);
/// The whole stage: restoreColour, contrastMask, clahe.
cv::Mat enhance(const cv::Mat& bgr, const EnhanceParams& p);

// ---- Regions of interest (seed 3.2) -----------------------------------------------------------------------

/// ROI_area: the union of the convex hulls of the hue levels that cover less than max_area of the image.
cv::Mat roiArea(const cv::Mat& bgr, const RoiAreaParams& p);
/// ROI_colour: pixels whose weighted HSV distance to the target colour is below the threshold.
cv::Mat roiColour(const cv::Mat& bgr, const RoiColourParams& p);

/// One straight piece of a region's contour, in input-image pixels.
struct Segment {
  cv::Point2f a, b;
  double length = 0;  ///< [px]
  double angle = 0;   ///< [rad] direction of a->b folded to [0, pi)
};

/// A region that ROI_shape examined. Coordinates are pixels of the input image.
struct Detection {
  cv::Mat mask;                         ///< CV_8UC1, input size, 255 = the region
  cv::Rect box;                         ///< bounding box of the mask (x0 = box.x, x1 = box.x + box.width - 1)
  std::vector<cv::Point> contour;       ///< outer contour
  std::vector<Segment> segments;        ///< the contour's straight segments, border segments excluded
  std::vector<double> histogram;        ///< eq. 1-2: h_s over histogram_bins bins of a quarter turn
  double peak_ratio = 1;                ///< eq. 3's mean(h) / max(h): small = peaked; valid below sigma_th
  double score = 0;                     ///< 1 - peak_ratio: higher = more regular (what PR curves sweep)
  std::vector<double> dominant_directions;  ///< [rad, 0..pi) length^2-weighted directions of the peak (1 or 2)
  int cluster = -1;                     ///< k-means cluster the region came from
  double area = 0;                      ///< [px] of the input image
  bool valid = false;                   ///< passed every test
  std::string reason;                   ///< why not, when !valid ("peak test", "too few segments", ...)
};

/// What ROI_shape returns: the selected detections and, for inspection, every candidate it rejected.
struct RoiShapeResult {
  std::vector<Detection> detections;  ///< by the selection rule (one at most unless select = all)
  std::vector<Detection> rejected;    ///< candidates that failed a test, with `reason`
  cv::Mat labels;                     ///< CV_32S k-means labels at working size
};

/// Per-pixel features [h, s, v, |Sobel|] (CV_32FC4, each scaled to 0..1 and weighted) of an 8-bit BGR image.
cv::Mat shapeFeatures(const cv::Mat& bgr, const RoiShapeParams& p);
/// Lloyd's k-means over the rows of `samples` (CV_32F, one feature vector per row) with a deterministic start:
/// the rows are ranked by the sum of their features and cut into k equal-count groups, whose means are the first
/// centres; an emptied cluster takes the row farthest from its centre. No random numbers, so the same input
/// always gives the same labels (cv::kmeans draws from cv::theRNG()). Returns CV_32S labels (rows x 1).
cv::Mat kmeansDeterministic(const cv::Mat& samples, int k, int iterations, cv::Mat* centres = nullptr);
/// Contour -> straight segments by Douglas-Peucker with `tolerance` [px]; segments whose both ends lie within
/// `border_margin` of the same side of an image of `size` are dropped (they are the frame's edge, not the object's).
std::vector<Segment> contourSegments(const std::vector<cv::Point>& contour, double tolerance, cv::Size size, int border_margin);
/// Eq. 1-2: s = floor(((alpha + pi) mod pi/2) / dtheta), h_s += (l / max l)^2, dtheta = pi / (2 bins).
std::vector<double> angularHistogram(const std::vector<Segment>& segments, int bins);
/// Eq. 3's ratio mean(h) / max(h) (1 for an empty histogram).
double peakRatio(const std::vector<double>& histogram);
/// ROI_shape on an (enhanced) image. `exclusion` (optional, CV_8UC1 of the image's size, 255 = excluded) is the
/// vehicle's own arm: regions mostly inside it are dropped.
RoiShapeResult roiShape(const cv::Mat& bgr, const RoiShapeParams& p, const cv::Mat& exclusion = cv::Mat());
/// ROI_shape's steps 5-6 on regions that passed every test: of two whose boxes overlap by more than
/// suppress_overlap the smaller is dropped (into `rejected`, when given), then the selection rule.
std::vector<Detection> selectRegions(std::vector<Detection> valid, const RoiShapeParams& p, std::vector<Detection>* rejected = nullptr);
/// ROI_shape at every threshold of `sigma_th` (seed Figures 8-9) for the cost of one run: element i holds the
/// detections roiShape would give with p.sigma_th = sigma_th[i].
std::vector<std::vector<Detection>> roiShapeSweep(const cv::Mat& bgr, const RoiShapeParams& p, const std::vector<double>& sigma_th,
                                                  const cv::Mat& exclusion = cv::Mat());

/// The Detection of a given region (`mask`: CV_8UC1, nonzero = inside; e.g. a ground-truth mask), described as
/// roiShape describes its regions, at full size: the largest outer contour, its straight segments (tolerance
/// p.segment_tolerance scaled from the working width to the mask's), the eq. 1-3 histogram and peak ratio, the
/// dominant directions, box and area. No test is applied (valid = true when there is a contour). Lets the mono
/// pose be measured from a region the detector did not have to find. Error(InvalidInput) for another mask type.
Detection regionFromMask(const cv::Mat& mask, const RoiShapeParams& p);

// ---- Mono cylinder pose (seed eq. 4-5) --------------------------------------------------------------------

/// An image line a x + b y + c = 0 in pixels (homogeneous, any scale).
using Line2 = Eigen::Vector3d;

struct CylinderPose {
  Eigen::Vector3d axis_direction = Eigen::Vector3d::UnitZ();  ///< c_d, unit, camera frame
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();       ///< c_p: the axis point nearest the camera centre [m]
  double distance = 0;                                        ///< [m] eq. 5: |c_p|
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();  ///< object z along the axis, x from camera to axis
  bool valid = false;
  std::string reason;
};

/// Eq. 4-5: the tangent planes n_i = K^T l_i of the two contour lines give the axis direction n_1 x n_2 and the
/// distance d = r / sin(acos(|n_1 . n_2|) / 2); c_p = d u with u the direction, normal to the axis, between the
/// planes (the seed's c_d x n_0 with n_0 the plane through the axis), in front of the camera. K is 3x3 [px].
CylinderPose monoCylinderPose(const Line2& l1, const Line2& l2, const Eigen::Matrix3d& K, const MonoCylinderParams& p);
/// The two contour lines of a cylinder-like detection: the segments along its first dominant direction, split by
/// the side of the region they lie on, each side fitted by a robust line. With `image` (the one the detection
/// came from) and `search` > 0 [px], each side is then moved to the strongest image edge within `search` pixels
/// along its normal (sub-pixel) and fitted again: the region's contour lies inside the object's true edge.
/// Empty when a side has no segment.
std::optional<std::pair<Line2, Line2>> cylinderContourLines(const Detection& d, const cv::Mat& image = cv::Mat(), int search = 4);

// ---- Mono box pose (issue 11 section 2; seed 000 only suggests it) ----------------------------------------

struct BoxPose {
  /// Object frame: origin at the box centre, x, y, z along the sides given as sides[0], [1], [2]. A box's pose is
  /// defined up to its symmetries (turns by 180 degrees about an axis, and more for equal sides).
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  double distance = 0;  ///< [m] camera centre to box centre
  double rms_px = 0;    ///< reprojection RMS of the silhouette corners
  int corners = 0;      ///< silhouette corners used: 6 (two or three faces seen) or 4 (one face square on)
  bool valid = false;
  std::string reason;
};

/// The corners of a box-like detection's silhouette, in order around it: the sides are the 4 or 6 long straight
/// runs of its contour's convex hull (pieces under 6 % of the perimeter dropped: the region's corners are cut
/// and rounded; neighbours within 4 degrees merged), or failing that the hull simplified to 4 or 6 vertices;
/// each side is fitted by a robust line through the contour points along its middle 70 %, and neighbouring
/// lines are intersected (sub-pixel). With `image` (the one the
/// detection came from) and `search` > 0 [px], each side's points first move to the strongest image edge within
/// `search` px along its normal, as for the cylinder's contour lines. Empty for another count.
std::optional<std::vector<cv::Point2d>> boxSilhouetteCorners(const Detection& d, const cv::Mat& image = cv::Mat(),
                                                             int search = 4);
/// The pose of a box of known `sides` [m] from its silhouette corners (in order, either direction) and K [px]:
/// every correspondence a convex box silhouette allows (240 for a hexagon, 24 for a quadrilateral) solved by
/// PnP, the best reprojection among poses that see the box from outside. Invalid (with the pose found) when its
/// RMS is above `max_rms_px`.
BoxPose monoBoxPose(const std::vector<cv::Point2d>& corners, const Eigen::Matrix3d& K, const Eigen::Vector3d& sides,
                    double max_rms_px = 3.0);

}  // namespace objrec::underwater
