#include "objrec/dds/image_convert.hpp"

#include "objrec/error.hpp"

#include "objrec/result.hpp"

#include <algorithm>

namespace objrec::dds {

stereo::ImageView viewOf(const ImageMsg& msg) {
  stereo::ImageView v;
  v.width = msg.width;
  v.height = msg.height;
  v.encoding = str(msg.encoding);
  v.is_bigendian = msg.is_bigendian != 0;
  v.step = msg.step;
  v.data = msg.data._buffer;
  v.data_size = msg.data._buffer ? msg.data._length : 0;
  return v;
}

stereo::CameraInfo fromWire(const CameraInfoMsg& msg) {
  stereo::CameraInfo c;
  c.frame_id = str(msg.header.frame_id);
  c.width = msg.width;
  c.height = msg.height;
  c.distortion_model = str(msg.distortion_model);
  if (msg.d._buffer) c.D.assign(msg.d._buffer, msg.d._buffer + msg.d._length);
  std::copy(msg.k, msg.k + 9, c.K.begin());
  std::copy(msg.r, msg.r + 9, c.R.begin());
  std::copy(msg.p, msg.p + 12, c.P.begin());
  return c;
}

void fillImage(ImageMsg& out, const stereo::Image& image, const HeaderMsg& header, Arena& arena) {
  if (image.empty()) throw Error(ErrorCode::InvalidInput, "cannot send an empty image");
  out.header = copyHeader(header, arena);
  out.width = std::uint32_t(image.mat.cols);
  out.height = std::uint32_t(image.mat.rows);
  out.encoding = arena.str(stereo::toString(image.encoding));
  out.is_bigendian = 0;
  const std::size_t row = std::size_t(image.mat.cols) * image.mat.elemSize();
  out.step = std::uint32_t(row);
  const std::size_t n = row * std::size_t(image.mat.rows);
  if (image.mat.isContinuous()) {
    // The wire type's buffer is non-const, but a borrowed sequence is only read by dds_write.
    setSequence(out.data, const_cast<std::uint8_t*>(image.mat.ptr<std::uint8_t>()), n);
  } else {
    auto* buf = arena.array<std::uint8_t>(n);
    for (int r = 0; r < image.mat.rows; ++r) std::copy(image.mat.ptr<std::uint8_t>(r), image.mat.ptr<std::uint8_t>(r) + row, buf + std::size_t(r) * row);
    setSequence(out.data, buf, n);
  }
}

void fillCameraInfo(CameraInfoMsg& out, const stereo::CameraInfo& info, const HeaderMsg& header, Arena& arena) {
  out = CameraInfoMsg{};
  out.header = copyHeader(header, arena);
  out.width = info.width;
  out.height = info.height;
  out.distortion_model = arena.str(info.distortion_model);
  auto* d = arena.array<double>(info.D.size());
  std::copy(info.D.begin(), info.D.end(), d);
  setSequence(out.d, d, info.D.size());
  std::copy(info.K.begin(), info.K.end(), out.k);
  std::copy(info.R.begin(), info.R.end(), out.r);
  std::copy(info.P.begin(), info.P.end(), out.p);
}

cv::Mat colourImageOf(const ImageMsg& msg, const std::string& what) {
  const stereo::Image image = stereo::toImage(viewOf(msg), what);
  if (image.encoding == stereo::Encoding::Depth16U || image.encoding == stereo::Encoding::Depth32F)
    throw Error(ErrorCode::InvalidInput, what + ": encoding '" + stereo::toString(image.encoding) +
                                             "' is a depth image; the 2-D detectors take mono8, mono16, rgb8, bgr8, rgba8 or bgra8");
  return stereo::toBgr8(image).clone();  // owned: the sample goes back to DDS before the work is done
}

Eigen::Matrix3d cameraMatrixOf(const CameraInfoMsg& msg, cv::Size image_size, const std::string& what,
                               const std::string& image_what) {
  const stereo::CameraInfo info = fromWire(msg);
  stereo::validateCameraInfo(info, what);
  underwater::checkCameraSize(int(info.width), int(info.height), image_size, what, image_what);
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = info.K[std::size_t(r * 3 + c)];
  return K;
}

namespace {

geometry_msgs_msg_dds__Vector3_ vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d vec3(const geometry_msgs_msg_dds__Vector3_& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

PrimitiveShape shapeOf(const std::string& name) {
  if (name == "cylinder") return PrimitiveShape::Cylinder;
  if (name == "box") return PrimitiveShape::Box;
  throw Error(ErrorCode::InvalidInput, "image result: unknown primitive shape '" + name + "' (cylinder, box)");
}

}  // namespace

void fillImageResult(ImageResultMsg& out, const underwater::ImageRecognition& r, Arena& arena) {
  out.width = std::uint32_t(r.width);
  out.height = std::uint32_t(r.height);
  out.detector = arena.str(underwater::toString(r.detector));
  auto* dets = arena.array<ImageDetectionMsg>(r.detections.size());
  for (std::size_t i = 0; i < r.detections.size(); ++i) {
    const underwater::ImageDetection& d = r.detections[i];
    ImageDetectionMsg& m = dets[i];
    m.x0 = d.box.x;
    m.y0 = d.box.y;
    m.x1 = d.box.x + d.box.width - 1;
    m.y1 = d.box.y + d.box.height - 1;
    m.score = d.score;
    m.peak_ratio = d.peak_ratio;
    m.area_px = d.area_px;
    m.segments = d.segments;
    auto* dirs = arena.array<double>(d.dominant_directions_deg.size());
    std::copy(d.dominant_directions_deg.begin(), d.dominant_directions_deg.end(), dirs);
    setSequence(m.dominant_directions_deg, dirs, d.dominant_directions_deg.size());
    auto* rle = arena.array<std::int32_t>(d.mask_rle.size());
    std::copy(d.mask_rle.begin(), d.mask_rle.end(), rle);
    setSequence(m.mask_rle, rle, d.mask_rle.size());
    auto* poses = arena.array<MonoPoseMsg>(d.poses.size());
    for (std::size_t j = 0; j < d.poses.size(); ++j) {
      const underwater::MonoPose& p = d.poses[j];
      MonoPoseMsg& q = poses[j];
      q.object = arena.str(p.object);
      q.shape = arena.str(objrec::toString(p.shape));
      q.radius_m = p.radius_m;
      q.sides_m = vec3(p.sides_m);
      q.valid = p.valid;
      q.reason = arena.str(p.reason);
      q.has_pose = p.has_pose;
      q.distance_m = p.distance_m;
      q.axis_direction = vec3(p.axis_direction);
      q.axis_point_m = {p.axis_point_m.x(), p.axis_point_m.y(), p.axis_point_m.z()};
      q.rms_px = p.rms_px;
      q.T_camera_object = toPose(p.T_camera_object);
    }
    setSequence(m.poses, poses, d.poses.size());
  }
  setSequence(out.detections, dets, r.detections.size());
  out.timings.enhance_ms = r.ms_enhance;
  out.timings.detect_ms = r.ms_detect;
  out.timings.poses_ms = r.ms_poses;
  out.timings.total_ms = r.ms_enhance + r.ms_detect + r.ms_poses;
}

underwater::ImageRecognition fromWire(const ImageResultMsg& msg) {
  underwater::ImageRecognition r;
  r.width = int(msg.width);
  r.height = int(msg.height);
  r.detector = underwater::parseDetector(str(msg.detector));
  for (std::uint32_t i = 0; i < msg.detections._length; ++i) {
    const ImageDetectionMsg& m = msg.detections._buffer[i];
    underwater::ImageDetection d;
    d.box = cv::Rect(m.x0, m.y0, m.x1 - m.x0 + 1, m.y1 - m.y0 + 1);
    d.score = m.score;
    d.peak_ratio = m.peak_ratio;
    d.area_px = m.area_px;
    d.segments = m.segments;
    if (m.dominant_directions_deg._buffer)
      d.dominant_directions_deg.assign(m.dominant_directions_deg._buffer, m.dominant_directions_deg._buffer + m.dominant_directions_deg._length);
    if (m.mask_rle._buffer) d.mask_rle.assign(m.mask_rle._buffer, m.mask_rle._buffer + m.mask_rle._length);
    for (std::uint32_t j = 0; j < m.poses._length; ++j) {
      const MonoPoseMsg& q = m.poses._buffer[j];
      underwater::MonoPose p;
      p.object = str(q.object);
      p.shape = shapeOf(str(q.shape));
      p.radius_m = q.radius_m;
      p.sides_m = vec3(q.sides_m);
      p.valid = q.valid;
      p.reason = str(q.reason);
      p.has_pose = q.has_pose;
      p.distance_m = q.distance_m;
      p.axis_direction = vec3(q.axis_direction);
      p.axis_point_m = Eigen::Vector3d(q.axis_point_m.x, q.axis_point_m.y, q.axis_point_m.z);
      p.rms_px = q.rms_px;
      p.T_camera_object = p.has_pose ? toIsometry(q.T_camera_object, "T_camera_object") : Eigen::Isometry3d::Identity();
      d.poses.push_back(std::move(p));
    }
    r.detections.push_back(std::move(d));
  }
  r.ms_enhance = msg.timings.enhance_ms;
  r.ms_detect = msg.timings.detect_ms;
  r.ms_poses = msg.timings.poses_ms;
  return r;
}

void fillDetections2D(Detection2DArrayMsg& out, const HeaderMsg& header, const underwater::ImageRecognition* r, Arena& arena) {
  out = Detection2DArrayMsg{};
  out.header = copyHeader(header, arena);
  if (!r) return;
  auto* dets = arena.array<Detection2DMsg>(r->detections.size());
  for (std::size_t i = 0; i < r->detections.size(); ++i) {
    const underwater::ImageDetection& d = r->detections[i];
    Detection2DMsg& m = dets[i];
    m.header = out.header;  // the same strings, in the same arena
    auto* hyp = arena.array<HypothesisWithPoseMsg>(1);
    const underwater::MonoPose* posed = nullptr;
    for (const auto& p : d.poses)
      if (p.valid) {
        posed = &p;
        break;
      }
    hyp[0].hypothesis.class_id = arena.str(posed ? posed->object : kUnknownObject);
    hyp[0].hypothesis.score = d.score;
    hyp[0].pose.pose = toPose(posed ? posed->T_camera_object : Eigen::Isometry3d::Identity());
    setSequence(m.results, hyp, 1);
    const int x1 = d.box.x + d.box.width - 1, y1 = d.box.y + d.box.height - 1;
    m.bbox.center.position.x = 0.5 * (d.box.x + x1);
    m.bbox.center.position.y = 0.5 * (d.box.y + y1);
    m.bbox.center.theta = 0;
    m.bbox.size_x = d.box.width;
    m.bbox.size_y = d.box.height;
    m.id = arena.str(std::to_string(i));
  }
  setSequence(out.detections, dets, r->detections.size());
}

void fillDetections3D(Detection3DArrayMsg& out, const HeaderMsg& header, const underwater::ImageRecognition* r, Arena& arena) {
  out = Detection3DArrayMsg{};
  out.header = copyHeader(header, arena);
  if (!r) return;
  auto firstValid = [](const underwater::ImageDetection& d) -> const underwater::MonoPose* {
    for (const auto& p : d.poses)
      if (p.valid) return &p;
    return nullptr;
  };
  std::size_t n = 0;
  for (const auto& d : r->detections) n += firstValid(d) ? 1 : 0;
  auto* dets = arena.array<Detection3DMsg>(n);
  std::size_t k = 0;
  for (std::size_t i = 0; i < r->detections.size(); ++i) {
    const underwater::MonoPose* posed = firstValid(r->detections[i]);
    if (!posed) continue;
    Detection3DMsg& m = dets[k++];
    m.header = out.header;  // the same strings, in the same arena
    auto* hyp = arena.array<HypothesisWithPoseMsg>(1);
    hyp->hypothesis.class_id = arena.str(posed->object);
    hyp->hypothesis.score = r->detections[i].score;
    hyp->pose.pose = toPose(posed->T_camera_object);  // covariance stays 0, as on the cloud path
    setSequence(m.results, hyp, 1);
    m.bbox.center = toPose(posed->T_camera_object);
    if (posed->shape == PrimitiveShape::Box)
      m.bbox.size = {posed->sides_m.x(), posed->sides_m.y(), posed->sides_m.z()};
    else
      m.bbox.size = {2 * posed->radius_m, 2 * posed->radius_m, 0.0};  // the axis point is the nearest, not the middle
    m.id = arena.str(std::to_string(i));
  }
  setSequence(out.detections, dets, n);
}

}  // namespace objrec::dds
