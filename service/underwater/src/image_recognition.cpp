#include "objrec/underwater/image_recognition.hpp"

#include "objrec/error.hpp"

#include <chrono>
#include <cmath>

namespace objrec::underwater {

namespace {

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

MonoPose poseOf(const Detection& d, const cv::Mat& image, const Eigen::Matrix3d& K, const NamedPrimitive& np,
                const UnderwaterParams& params) {
  MonoPose m;
  m.object = np.object;
  m.shape = np.primitive.shape;
  if (np.primitive.shape == PrimitiveShape::Cylinder) {
    MonoCylinderParams cyl = params.cylinder;
    cyl.radius = np.primitive.radius;
    const CylinderPose pose = cylinderPoseOf(d, image, K, cyl);
    m.radius_m = cyl.radius;
    m.valid = pose.valid;
    m.reason = pose.reason;
    m.has_pose = pose.valid;
    if (pose.valid) {
      m.distance_m = pose.distance;
      m.axis_direction = pose.axis_direction;
      m.axis_point_m = pose.axis_point;
      m.T_camera_object = pose.T_camera_object;
    }
  } else {
    const BoxPose pose = boxPoseOf(d, image, K, np.primitive.sides);
    m.sides_m = np.primitive.sides;
    m.valid = pose.valid;
    m.reason = pose.reason;
    m.has_pose = pose.valid || pose.rms_px > 0;
    if (m.has_pose) {
      m.distance_m = pose.distance;
      m.rms_px = pose.rms_px;
      m.T_camera_object = pose.T_camera_object;
    }
  }
  return m;
}

}  // namespace

void checkCameraSize(int camera_width, int camera_height, cv::Size image, const std::string& camera_what,
                     const std::string& image_what) {
  if (camera_width != image.width || camera_height != image.height)
    throw Error(ErrorCode::InvalidInput, "camera_info " + camera_what + " is for " + std::to_string(camera_width) + "x" +
                                             std::to_string(camera_height) + " images, " + image_what + " is " +
                                             std::to_string(image.width) + "x" + std::to_string(image.height));
}

ImageRecognition recognizeImage(const cv::Mat& bgr, const UnderwaterParams& params, DetectorKind detector,
                                const cv::Mat& exclusion, const std::vector<NamedPrimitive>& primitives,
                                const std::optional<Eigen::Matrix3d>& K, FrameOutput* frame) {
  // 1. Enhancement (seed 3.1) and the detector (seed 3.2, or ROI_area / ROI_colour).
  FrameOutput out = detectFrame(bgr, params, detector, exclusion);
  ImageRecognition r;
  r.width = bgr.cols;
  r.height = bgr.rows;
  r.detector = detector;
  r.ms_enhance = out.ms_enhance;
  r.ms_detect = out.ms_detect;
  // 2. Per detection its figures, its mask as run-length code and, with K, the mono pose for each primitive
  //    (eq. 4-5 for a cylinder, the silhouette for a box).
  const auto t0 = std::chrono::steady_clock::now();
  for (const Detection& d : out.detections) {
    ImageDetection x;
    x.box = d.box;
    x.score = d.score;
    x.peak_ratio = d.peak_ratio;
    x.area_px = d.area;
    x.segments = int(d.segments.size());
    for (double a : d.dominant_directions) x.dominant_directions_deg.push_back(a * 180.0 / M_PI);
    x.mask_rle = maskToRle(d.mask);
    if (K)
      for (const NamedPrimitive& np : primitives) x.poses.push_back(poseOf(d, bgr, *K, np, params));
    r.detections.push_back(std::move(x));
  }
  r.ms_poses = msSince(t0);
  if (frame) *frame = std::move(out);
  return r;
}

std::vector<Detection> toDetections(const ImageRecognition& r) {
  std::vector<Detection> out;
  for (const ImageDetection& x : r.detections) {
    Detection d;
    d.mask = rleToMask(x.mask_rle, cv::Size(r.width, r.height));
    d.box = x.box;
    d.score = x.score;
    d.peak_ratio = x.peak_ratio;
    d.area = x.area_px;
    d.valid = true;
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace objrec::underwater
