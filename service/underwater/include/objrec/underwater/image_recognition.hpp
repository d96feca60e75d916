// One underwater colour image to the answer every path gives: objrec-recognize --image offline, the service's
// IMAGE requests (and the left image of STEREO requests) over DDS, and the ROS 2 image topic. The detections with
// their inclusive boxes, scores and masks as COCO run-length code, and for each enrolled primitive the mono pose of
// each detection (a cylinder's eq. 4-5 pose, a box's silhouette pose). Plain values, so that the DDS adapters
// convert them field by field and the tools print them in one JSON format.
#pragma once

#include "objrec/primitive.hpp"
#include "objrec/underwater/frame.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace objrec::underwater {

/// The mono pose of one detection taken for one enrolled primitive.
struct MonoPose {
  std::string object;                 ///< the primitive's object name
  PrimitiveShape shape = PrimitiveShape::Cylinder;
  double radius_m = 0;                ///< cylinder: the enrolled radius [m]
  Eigen::Vector3d sides_m = Eigen::Vector3d::Zero();  ///< box: the enrolled sides [m]
  bool valid = false;
  std::string reason;                 ///< why not valid ("" when valid)
  bool has_pose = false;              ///< the numbers below mean something (valid, or a box's pose that missed a test)
  double distance_m = 0;              ///< cylinder: eq. 5, camera centre to axis; box: camera centre to box centre [m]
  Eigen::Vector3d axis_direction = Eigen::Vector3d::UnitZ();  ///< cylinder: unit, camera frame
  Eigen::Vector3d axis_point_m = Eigen::Vector3d::Zero();     ///< cylinder: the axis point nearest the camera [m]
  double rms_px = 0;                  ///< box: reprojection RMS of the silhouette corners [px]
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
};

/// One detection as the outputs carry it.
struct ImageDetection {
  cv::Rect box;                 ///< x0 = box.x, x1 = box.x + box.width - 1 (inclusive), input image pixels
  double score = 0;             ///< 1 - peak_ratio (ROI_shape), 1 for ROI_area / ROI_colour components
  double peak_ratio = 1;        ///< eq. 3's mean(h) / max(h)
  double area_px = 0;
  int segments = 0;             ///< the contour's straight segments
  std::vector<double> dominant_directions_deg;  ///< [deg, 0..180)
  std::vector<int> mask_rle;    ///< COCO run-length counts of the mask, image size (maskToRle)
  std::vector<MonoPose> poses;  ///< one per primitive, when a camera matrix was given
};

struct ImageRecognition {
  int width = 0, height = 0;
  DetectorKind detector = DetectorKind::Shape;
  std::vector<ImageDetection> detections;
  double ms_enhance = 0, ms_detect = 0, ms_poses = 0;  ///< the stages' times
};

/// Checks a camera matrix's image size against the image's: Error(InvalidInput) "camera_info WHAT is for WxH
/// images, IMAGE is wxh" when they differ.
void checkCameraSize(int camera_width, int camera_height, cv::Size image, const std::string& camera_what,
                     const std::string& image_what);

/// detectFrame() on `bgr` (8-bit, 3 channels), then, with `K` [px], the mono pose of every detection for every
/// primitive of `primitives`. `frame` (optional) gets the detector's own output (masks, contours), e.g. for an
/// overlay. Error(InvalidInput) as detectFrame for an unusable image.
ImageRecognition recognizeImage(const cv::Mat& bgr, const UnderwaterParams& params, DetectorKind detector,
                                const cv::Mat& exclusion, const std::vector<NamedPrimitive>& primitives,
                                const std::optional<Eigen::Matrix3d>& K, FrameOutput* frame = nullptr);

/// The detections as drawDetections takes them (mask from the run-length code, box, score): the overlay of an
/// answer that came over DDS. Error(InvalidInput) for counts that do not fit the image size.
std::vector<Detection> toDetections(const ImageRecognition& r);

}  // namespace objrec::underwater
