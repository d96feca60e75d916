// World frame from an ArUco marker (paper 003: the ARToolKit marker on the table) or a fixed extrinsic.
#include "objrec/stereo/world_frame.hpp"

#include "objrec/error.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <sstream>

namespace objrec::stereo {

namespace {
struct DictName {
  const char* name;
  int id;
};
const DictName kDicts[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},       {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},     {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},       {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},     {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},       {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},     {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},       {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},     {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5}, {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10}, {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
};

Eigen::Isometry3d fromRvecTvec(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  cv::cv2eigen(cv::Mat(R), Re);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Re;
  T.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return T;
}
}  // namespace

int arucoDictionaryId(const std::string& name) {
  for (const auto& d : kDicts)
    if (name == d.name) return d.id;
  std::string all;
  for (const auto& d : kDicts) all += (all.empty() ? "" : ", ") + std::string(d.name);
  throw Error(ErrorCode::Config, "unknown ArUco dictionary '" + name + "' (known: " + all + ")");
}

MarkerDetection detectMarker(const cv::Mat& image, const cv::Matx33d& K, const cv::Mat& D, const MarkerParams& params) {
  if (!(params.side_length > 0)) throw Error(ErrorCode::Config, "marker side length must be positive");
  const auto dict = cv::aruco::getPredefinedDictionary(arucoDictionaryId(params.dictionary));
  MarkerDetection out;
  if (image.empty()) {
    out.reason = "no image to look for the marker in";
    return out;
  }
  cv::Mat gray = image;
  if (gray.depth() == CV_16U) gray.convertTo(gray, CV_8U, 1.0 / 256);
  if (gray.channels() == 3) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
  else if (gray.channels() == 4) cv::cvtColor(gray, gray, cv::COLOR_BGRA2GRAY);
  auto det = cv::aruco::DetectorParameters::create();
  if (params.refine_corners) det->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, dict, corners, ids, det);
  int found = -1;
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == params.marker_id) found = int(i);
  if (found < 0) {
    std::ostringstream s;
    s << "marker " << params.marker_id << " of " << params.dictionary << " not found";
    if (ids.empty()) s << " (no marker detected)";
    else {
      s << " (detected ids:";
      for (int id : ids) s << " " << id;
      s << ")";
    }
    out.reason = s.str();
    return out;
  }
  out.id = params.marker_id;
  for (int k = 0; k < 4; ++k) out.corners[std::size_t(k)] = corners[std::size_t(found)][std::size_t(k)];
  // Marker corners in its own frame: top-left, top-right, bottom-right, bottom-left, z = 0 (IPPE_SQUARE's order).
  const float h = float(params.side_length / 2);
  const std::vector<cv::Point3f> obj{{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  const std::vector<cv::Point2f> img(out.corners.begin(), out.corners.end());
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(obj, img, cv::Mat(K), D, rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE)) {
    out.reason = "marker found but its pose could not be solved";
    return out;
  }
  cv::solvePnPRefineLM(obj, img, cv::Mat(K), D, rvec, tvec);
  std::vector<cv::Point2f> proj;
  cv::projectPoints(obj, rvec, tvec, cv::Mat(K), D, proj);
  double sq = 0;
  for (int k = 0; k < 4; ++k) {
    const cv::Point2f e = proj[std::size_t(k)] - img[std::size_t(k)];
    sq += e.dot(e);
  }
  out.reprojection_error_px = std::sqrt(sq / 4);
  out.T_camera_marker = fromRvecTvec(rvec, tvec);
  out.found = true;
  return out;
}

WorldFrame resolveWorldFrame(const cv::Mat& image, const cv::Matx33d& K, const cv::Mat& D, const WorldFrameParams& params) {
  WorldFrame w;
  w.source = params.source;
  switch (params.source) {
    case WorldSource::None:
      w.reason = "no world frame configured";
      return w;
    case WorldSource::Fixed:
      w.valid = true;
      w.T_world_camera = params.T_world_camera;
      return w;
    case WorldSource::Marker: {
      w.marker = detectMarker(image, K, D, params.marker);
      if (!w.marker.found) {
        if (params.required) throw Error(ErrorCode::InvalidInput, "world frame: " + w.marker.reason);
        w.reason = w.marker.reason;
        return w;
      }
      w.valid = true;
      w.T_world_camera = params.T_world_marker * w.marker.T_camera_marker.inverse();
      return w;
    }
  }
  return w;
}

cv::Rect projectBoxToImage(const Eigen::Vector3f& box_min, const Eigen::Vector3f& box_max, const Eigen::Isometry3d& T_world_camera,
                           const cv::Matx33d& K, cv::Size size, int margin) {
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  const cv::Rect full(0, 0, size.width, size.height);
  double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d pw((i & 1) ? box_max.x() : box_min.x(), (i & 2) ? box_max.y() : box_min.y(), (i & 4) ? box_max.z() : box_min.z());
    const Eigen::Vector3d pc = T_camera_world * pw;
    if (pc.z() <= 1e-6) return full;  // the box reaches behind the camera: no useful bound
    const double u = K(0, 0) * pc.x() / pc.z() + K(0, 2), v = K(1, 1) * pc.y() / pc.z() + K(1, 2);
    u0 = std::min(u0, u); u1 = std::max(u1, u);
    v0 = std::min(v0, v); v1 = std::max(v1, v);
  }
  const int x0 = int(std::floor(std::max(-1e6, u0))) - margin, y0 = int(std::floor(std::max(-1e6, v0))) - margin;
  const int x1 = int(std::ceil(std::min(1e6, u1))) + margin + 1, y1 = int(std::ceil(std::min(1e6, v1))) + margin + 1;
  return cv::Rect(cv::Point(x0, y0), cv::Point(x1, y1)) & full;
}

}  // namespace objrec::stereo
