// One underwater frame from file to detections, as every tool runs it (objrec-underwater detect and eval,
// objrec-recognize --image, objrec-eval --images): reading the image and masks with the checks that make bad
// input a clear error, enhancement + the chosen detector, the mono pose of a known cylinder or box of a
// detection, masks as run-length code, and an overlay image a person can look at.
#pragma once

#include "objrec/underwater/underwater.hpp"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace objrec::underwater {

/// Which detector turns the enhanced image into detections.
enum class DetectorKind {
  Shape,   ///< ROI_shape (seed 3.2): regions with a peaked angular histogram, score 1 - peak ratio
  Area,    ///< ROI_area: each connected component of the mask above shape.min_area, score 1
  Colour,  ///< ROI_colour: likewise
};
/// "shape", "area", "colour".
const char* toString(DetectorKind d);
/// The inverse of toString; Error(InvalidInput) naming the choices for another name.
DetectorKind parseDetector(const std::string& name);

/// An 8-bit BGR image from a file. Error(NotFound) for a missing file, Error(InvalidInput) for an empty,
/// undecodable or truncated one (a JPEG must end with its end-of-image marker: libjpeg decodes a cut file with
/// grey rows and only a warning).
cv::Mat readColourImage(const std::string& path);
/// A mask image (255 = inside, from > 127) that must have `size`; `what` names it in the messages ("exclusion
/// mask"). Error(NotFound), or Error(InvalidInput) for an undecodable mask or one of another size.
cv::Mat readMaskImage(const std::string& path, cv::Size size, const std::string& what);

/// What one frame gives.
struct FrameOutput {
  std::vector<Detection> detections;
  cv::Mat mask;  ///< union of the detections' masks, input size (CV_8UC1)
  double ms_enhance = 0, ms_detect = 0;
};

/// ROI_area / ROI_colour give a mask, not objects: each component of at least `min_area` of the image becomes
/// a detection (score 1, its own mask and box).
std::vector<Detection> componentsAsDetections(const cv::Mat& roi, double min_area);

/// The smallest image side the detectors take [px].
constexpr int kMinImageSide = 8;

/// enhance() then the detector, timed. `exclusion` (optional, 255 = excluded) goes to ROI_shape. An image with a
/// side under kMinImageSide, or an OpenCV refusal of the input, is Error(InvalidInput) naming it.
FrameOutput detectFrame(const cv::Mat& image, const UnderwaterParams& p, DetectorKind detector, const cv::Mat& exclusion = cv::Mat());

/// The mono pose (eq. 4-5) of a detection taken for a cylinder of `p.radius`, from its two contour lines in
/// `image` (the one it came from) and K [px]. Invalid with a reason when the region has no two contour lines.
CylinderPose cylinderPoseOf(const Detection& d, const cv::Mat& image, const Eigen::Matrix3d& K, const MonoCylinderParams& p);
/// The mono pose of a detection taken for a box of `sides` [m]; `corners` (optional) gets the silhouette
/// corners used. Invalid with a reason when the silhouette has no 4 or 6 corners.
BoxPose boxPoseOf(const Detection& d, const cv::Mat& image, const Eigen::Matrix3d& K, const Eigen::Vector3d& sides,
                  std::optional<std::vector<cv::Point2d>>* corners = nullptr);

/// COCO's uncompressed run-length code of a mask (non-zero = inside): pixels in column-major order, counts of
/// alternating runs starting with a run of outside pixels (possibly 0).
std::vector<int> maskToRle(const cv::Mat& mask);
/// The inverse: a CV_8UC1 mask of `size` (255 inside). Error(InvalidInput) when the counts do not add up.
cv::Mat rleToMask(const std::vector<int>& counts, cv::Size size);

/// The image with each detection's mask tinted in its own colour, its contour, box and "#i score" drawn.
cv::Mat drawDetections(const cv::Mat& image, const std::vector<Detection>& detections);

}  // namespace objrec::underwater
