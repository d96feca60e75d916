#include "objrec/dds/convert.hpp"

#include "objrec/error.hpp"
#include "objrec/pose.hpp"

#include <chrono>
#include <cmath>
#include <limits>

namespace objrec::dds {

char* Arena::str(const std::string& s) {
  blocks_.emplace_back(new unsigned char[s.size() + 1]);
  char* p = reinterpret_cast<char*>(blocks_.back().get());
  std::memcpy(p, s.c_str(), s.size() + 1);
  return p;
}

// ---- clouds ------------------------------------------------------------------------------------------------

PointCloud2View viewOf(const PointCloud2Msg& msg) {
  PointCloud2View v;
  v.height = msg.height;
  v.width = msg.width;
  v.fields.reserve(msg.fields._length);
  for (std::uint32_t i = 0; i < msg.fields._length; ++i) {
    const PointFieldMsg& f = msg.fields._buffer[i];
    v.fields.push_back(PointFieldDesc{str(f.name), f.offset, f.datatype, f.count});
  }
  v.is_bigendian = msg.is_bigendian;
  v.point_step = msg.point_step;
  v.row_step = msg.row_step;
  v.data = msg.data._buffer;
  v.data_size = msg.data._length;
  v.frame_id = str(msg.header.frame_id);
  return v;
}

void fillCloud(PointCloud2Msg& out, const PointCloud2Buffer& cloud, const HeaderMsg& header, Arena& arena) {
  out.header = copyHeader(header, arena);
  out.height = cloud.height;
  out.width = cloud.width;
  auto* fields = arena.array<PointFieldMsg>(cloud.fields.size());
  for (std::size_t i = 0; i < cloud.fields.size(); ++i) {
    fields[i].name = arena.str(cloud.fields[i].name);
    fields[i].offset = cloud.fields[i].offset;
    fields[i].datatype = cloud.fields[i].datatype;
    fields[i].count = cloud.fields[i].count;
  }
  setSequence(out.fields, fields, cloud.fields.size());
  out.is_bigendian = false;
  out.point_step = cloud.point_step;
  out.row_step = cloud.row_step;
  setSequence(out.data, const_cast<std::uint8_t*>(cloud.data.data()), cloud.data.size());
  out.is_dense = cloud.is_dense;
}

PointCloud2Buffer toBuffer(const PointCloud2Msg& msg) {
  PointCloud2Buffer b;
  const PointCloud2View v = viewOf(msg);
  b.height = v.height;
  b.width = v.width;
  b.fields = v.fields;
  b.point_step = v.point_step;
  b.row_step = v.row_step;
  b.data.assign(v.data, v.data + v.data_size);
  b.is_dense = msg.is_dense;
  b.frame_id = v.frame_id;
  return b;
}

// ---- headers, poses ----------------------------------------------------------------------------------------

HeaderMsg makeHeader(const std::string& frame_id, Arena& arena) {
  HeaderMsg h{};
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
  h.stamp.sec = std::int32_t(ns / 1000000000);
  h.stamp.nanosec = std::uint32_t(ns % 1000000000);
  h.frame_id = arena.str(frame_id);
  return h;
}

HeaderMsg copyHeader(const HeaderMsg& h, Arena& arena) {
  HeaderMsg out = h;
  out.frame_id = arena.str(str(h.frame_id));
  return out;
}

PoseMsg toPose(const Eigen::Isometry3d& T) {
  const PoseTQ p = toPoseTQ(T);
  PoseMsg m{};
  m.position = {p.t.x(), p.t.y(), p.t.z()};
  m.orientation = {p.q.x(), p.q.y(), p.q.z(), p.q.w()};
  return m;
}

Eigen::Isometry3d toIsometry(const PoseMsg& pose, const char* what) {
  const Eigen::Vector3d t(pose.position.x, pose.position.y, pose.position.z);
  Eigen::Quaterniond q(pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z);
  if (!t.allFinite() || !q.coeffs().allFinite())
    throw Error(ErrorCode::InvalidInput, std::string(what) + ": pose has non-finite numbers");
  const double n = q.norm();
  if (std::abs(n - 1.0) > 1e-3)
    throw Error(ErrorCode::InvalidInput,
                std::string(what) + ": orientation is not a unit quaternion (norm " + std::to_string(n) + ")");
  PoseTQ p;
  p.t = t;
  p.q = q.normalized();
  return objrec::toIsometry(p);
}

// ---- recognition requests ----------------------------------------------------------------------------------

void fillOptions(RequestOptionsMsg& out, const RequestOptions& o, std::uint32_t deadline_ms, Arena& arena) {
  out = RequestOptionsMsg{};
  if (o.crop_box) {
    out.crop_box.enabled = true;
    out.crop_box.min = {o.crop_box->min.x(), o.crop_box->min.y(), o.crop_box->min.z()};
    out.crop_box.max = {o.crop_box->max.x(), o.crop_box->max.y(), o.crop_box->max.z()};
  }
  if (o.T_world_sensor) {
    out.world_transform.enabled = true;
    out.world_transform.T_world_sensor = toPose(*o.T_world_sensor);
  }
  char** names = arena.array<char*>(o.candidate_objects.size());
  for (std::size_t i = 0; i < o.candidate_objects.size(); ++i) names[i] = arena.str(o.candidate_objects[i]);
  setSequence(out.candidate_objects, names, o.candidate_objects.size());
  out.accept_threshold = o.accept_threshold ? *o.accept_threshold : -1.f;
  out.remove_plane = !o.remove_plane ? objrec_msg_dds__Tristate_Constants_UNSET
                     : *o.remove_plane ? objrec_msg_dds__Tristate_Constants_ON
                                       : objrec_msg_dds__Tristate_Constants_OFF;
  out.deadline_ms = deadline_ms;
}

RequestOptions fromWire(const RequestOptionsMsg& m, std::chrono::steady_clock::time_point received) {
  RequestOptions o;
  if (m.crop_box.enabled) {
    // Checked as double before the cast to float (a double beyond float's range would make the cast undefined).
    const Eigen::Vector3d mn(m.crop_box.min.x, m.crop_box.min.y, m.crop_box.min.z);
    const Eigen::Vector3d mx(m.crop_box.max.x, m.crop_box.max.y, m.crop_box.max.z);
    const double flt_max = std::numeric_limits<float>::max();
    if (!(mn.cwiseAbs().maxCoeff() <= flt_max) || !(mx.cwiseAbs().maxCoeff() <= flt_max) || !(mn.array() <= mx.array()).all())
      throw Error(ErrorCode::InvalidInput, "options.crop_box: min and max must be finite with min <= max");
    Aabb box;
    box.min = mn.cast<float>();
    box.max = mx.cast<float>();
    o.crop_box = box;
  }
  if (m.world_transform.enabled) o.T_world_sensor = toIsometry(m.world_transform.T_world_sensor, "options.world_transform");
  for (std::uint32_t i = 0; i < m.candidate_objects._length; ++i) {
    std::string name = str(m.candidate_objects._buffer[i]);
    if (name.empty()) throw Error(ErrorCode::InvalidInput, "options.candidate_objects: empty object name");
    o.candidate_objects.push_back(std::move(name));
  }
  if (std::isnan(m.accept_threshold) || m.accept_threshold > 1.f)
    throw Error(ErrorCode::InvalidInput,
                "options.accept_threshold must be in [0, 1] (or < 0 for the default), got " + std::to_string(m.accept_threshold));
  if (m.accept_threshold >= 0.f) o.accept_threshold = m.accept_threshold;
  switch (m.remove_plane) {
    case objrec_msg_dds__Tristate_Constants_UNSET: break;
    case objrec_msg_dds__Tristate_Constants_OFF: o.remove_plane = false; break;
    case objrec_msg_dds__Tristate_Constants_ON: o.remove_plane = true; break;
    default:
      throw Error(ErrorCode::InvalidInput,
                  "options.remove_plane must be 0 (default), 1 (off) or 2 (on), got " + std::to_string(m.remove_plane));
  }
  if (m.deadline_ms > 0) o.deadline = received + std::chrono::milliseconds(m.deadline_ms);
  return o;
}

// ---- recognition results -----------------------------------------------------------------------------------

namespace {

StageTimingsMsg toMsg(const StageTimings& t) {
  return {t.preprocess_ms, t.features_ms, t.shortlist_ms, t.ransac_ms, t.icp_ms, t.verify_ms, t.total_ms};
}

EvidenceMsg toMsg(const Evidence& e) {
  return {e.noise_m, e.inlier_distance_m, e.cluster_explained, e.residual_m, e.explained, e.occluded,
          e.contradicted, e.unobserved, e.free_space, e.margin, e.acceptance};
}

Evidence fromMsg(const EvidenceMsg& m) {
  Evidence e;
  e.noise_m = m.noise_m;
  e.inlier_distance_m = m.inlier_distance_m;
  e.cluster_explained = m.cluster_explained;
  e.residual_m = m.residual_m;
  e.explained = m.explained;
  e.occluded = m.occluded;
  e.contradicted = m.contradicted;
  e.unobserved = m.unobserved;
  e.free_space = m.free_space;
  e.margin = m.margin;
  e.acceptance = m.acceptance;
  return e;
}

StageTimings fromMsg(const StageTimingsMsg& m) {
  StageTimings t;
  t.preprocess_ms = m.preprocess_ms;
  t.features_ms = m.features_ms;
  t.shortlist_ms = m.shortlist_ms;
  t.ransac_ms = m.ransac_ms;
  t.icp_ms = m.icp_ms;
  t.verify_ms = m.verify_ms;
  t.total_ms = m.total_ms;
  return t;
}

PointMsg toPoint(const Eigen::Vector3f& v) { return {double(v.x()), double(v.y()), double(v.z())}; }
Eigen::Vector3f fromPoint(const PointMsg& p) { return Eigen::Vector3d(p.x, p.y, p.z).cast<float>(); }

// Poses in results were produced by the service (unit quaternions); no validation needed, but a NaN pose must
// not throw on the client: it is passed through as is.
Eigen::Isometry3d poseFromWire(const PoseMsg& m) {
  PoseTQ p;
  p.t = Eigen::Vector3d(m.position.x, m.position.y, m.position.z);
  p.q = Eigen::Quaterniond(m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z);
  if (p.q.coeffs().allFinite() && p.q.norm() > 0) p.q.normalize();
  return objrec::toIsometry(p);
}

}  // namespace

WireStatus statusOf(const RecognitionOutput& output) {
  for (const auto& c : output.clusters)
    if (c.valid && c.object != kUnknownObject) return WireStatus::Ok;
  return WireStatus::NoMatch;
}

void fillResult(RecognitionResultMsg& out, const RecognitionOutput& o, Arena& arena) {
  auto* dets = arena.array<DetectionMsg>(o.clusters.size());
  for (std::size_t i = 0; i < o.clusters.size(); ++i) {
    const ClusterResult& c = o.clusters[i];
    DetectionMsg& d = dets[i];
    d.valid = c.valid;
    d.reason = arena.str(c.reason);
    d.object = arena.str(c.object);
    d.best_candidate = arena.str(c.best_candidate);
    d.view_id = c.view_id;
    d.view_name = arena.str(c.view_name);
    d.T_sensor_object = toPose(c.T_sensor_object);
    d.fitness = c.fitness;
    d.coverage = c.coverage;
    d.score = c.score;
    d.inliers = c.inliers;
    d.rmse = c.rmse;
    d.radius = c.radius;
    d.cluster_size = c.cluster_size;
    d.cluster_centroid = toPoint(c.cluster_centroid);
    d.cluster_box.min = toPoint(c.cluster_box.min);
    d.cluster_box.max = toPoint(c.cluster_box.max);
    d.shortlist_size = c.shortlist_size;
    char** shortlist = arena.array<char*>(c.shortlist_objects.size());
    for (std::size_t k = 0; k < c.shortlist_objects.size(); ++k) shortlist[k] = arena.str(c.shortlist_objects[k]);
    setSequence(d.shortlist_objects, shortlist, c.shortlist_objects.size());
    d.timings = toMsg(c.timings);
    auto* cands = arena.array<CandidateMsg>(c.candidates.size());
    for (std::size_t k = 0; k < c.candidates.size(); ++k) {
      const CandidateScore& s = c.candidates[k];
      cands[k].object = arena.str(s.object);
      cands[k].view_id = s.view_id;
      cands[k].view_name = arena.str(s.view_name);
      cands[k].radius = s.radius;
      cands[k].fitness = s.fitness;
      cands[k].coverage = s.coverage;
      cands[k].score = s.score;
      cands[k].identity_score = s.identity_score;
      cands[k].T_sensor_object = toPose(s.T_sensor_object);
      cands[k].evidence = toMsg(s.evidence);
    }
    setSequence(d.candidates, cands, c.candidates.size());
    d.combined_score = c.combined_score;
    d.identity_score = c.identity_score;
    d.evidence = toMsg(c.evidence);
  }
  setSequence(out.detections, dets, o.clusters.size());
  out.input_points = o.input_points;
  out.finite_points = o.finite_points;
  out.dropped_clusters = o.dropped_clusters;
  out.merged_clusters = o.merged_clusters;
  out.catalogue_version = o.catalogue_version;
  out.timings = toMsg(o.timings);
  out.depth_noise_m = o.depth_noise_m;
  out.smoothed = o.smoothed;
}

RecognitionOutput fromWire(const RecognitionResultMsg& m) {
  RecognitionOutput o;
  o.clusters.reserve(m.detections._length);
  for (std::uint32_t i = 0; i < m.detections._length; ++i) {
    const DetectionMsg& d = m.detections._buffer[i];
    ClusterResult c;
    c.valid = d.valid;
    c.reason = str(d.reason);
    c.object = str(d.object);
    c.best_candidate = str(d.best_candidate);
    c.view_id = d.view_id;
    c.view_name = str(d.view_name);
    c.T_sensor_object = poseFromWire(d.T_sensor_object);
    c.fitness = d.fitness;
    c.coverage = d.coverage;
    c.score = d.score;
    c.inliers = d.inliers;
    c.rmse = d.rmse;
    c.radius = d.radius;
    c.cluster_size = std::size_t(d.cluster_size);
    c.cluster_centroid = fromPoint(d.cluster_centroid);
    c.cluster_box.min = fromPoint(d.cluster_box.min);
    c.cluster_box.max = fromPoint(d.cluster_box.max);
    c.shortlist_size = d.shortlist_size;
    for (std::uint32_t k = 0; k < d.shortlist_objects._length; ++k) c.shortlist_objects.push_back(str(d.shortlist_objects._buffer[k]));
    c.timings = fromMsg(d.timings);
    for (std::uint32_t k = 0; k < d.candidates._length; ++k) {
      const CandidateMsg& s = d.candidates._buffer[k];
      CandidateScore cs;
      cs.object = str(s.object);
      cs.view_id = s.view_id;
      cs.view_name = str(s.view_name);
      cs.radius = s.radius;
      cs.fitness = s.fitness;
      cs.coverage = s.coverage;
      cs.score = s.score;
      cs.identity_score = s.identity_score;
      cs.T_sensor_object = poseFromWire(s.T_sensor_object);
      cs.evidence = fromMsg(s.evidence);
      c.candidates.push_back(std::move(cs));
    }
    c.combined_score = d.combined_score;
    c.identity_score = d.identity_score;
    c.evidence = fromMsg(d.evidence);
    o.clusters.push_back(std::move(c));
  }
  o.input_points = std::size_t(m.input_points);
  o.finite_points = std::size_t(m.finite_points);
  o.dropped_clusters = std::size_t(m.dropped_clusters);
  o.merged_clusters = std::size_t(m.merged_clusters);
  o.catalogue_version = m.catalogue_version;
  o.timings = fromMsg(m.timings);
  o.depth_noise_m = m.depth_noise_m;
  o.smoothed = m.smoothed;
  o.frame_id = str(m.header.frame_id);
  return o;
}

void fillDetections(Detection3DArrayMsg& out, const HeaderMsg& header, const RecognitionOutput* output, Arena& arena) {
  out = Detection3DArrayMsg{};
  out.header = copyHeader(header, arena);
  if (!output) return;
  std::size_t n = 0;
  for (const auto& c : output->clusters) n += (c.valid && c.object != kUnknownObject) ? 1 : 0;
  auto* dets = arena.array<Detection3DMsg>(n);
  std::size_t k = 0;
  for (std::size_t i = 0; i < output->clusters.size(); ++i) {
    const ClusterResult& c = output->clusters[i];
    if (!(c.valid && c.object != kUnknownObject)) continue;
    Detection3DMsg& d = dets[k++];
    d.header = out.header;  // the strings are the arena's, shared by the array and every detection
    auto* hyp = arena.array<HypothesisWithPoseMsg>(1);
    hyp->hypothesis.class_id = arena.str(c.object);
    hyp->hypothesis.score = c.score;
    hyp->pose.pose = toPose(c.T_sensor_object);  // covariance stays 0: objrec does not estimate one
    setSequence(d.results, hyp, 1);
    const Eigen::Vector3f center = c.cluster_box.center(), size = c.cluster_box.size();
    d.bbox.center.position = toPoint(center);
    d.bbox.center.orientation = {0, 0, 0, 1};
    d.bbox.size = {double(size.x()), double(size.y()), double(size.z())};
    d.id = arena.str(std::to_string(i));  // the cluster's index in objrec's answer
  }
  setSequence(out.detections, dets, n);
}

// ---- service status ----------------------------------------------------------------------------------------

ServiceStatus statusFromWire(const ServiceStatusMsg& m) {
  ServiceStatus s;
  s.service_id = str(m.service_id);
  s.workers = m.workers;
  s.queue_capacity = m.queue_capacity;
  s.queue_depth = m.queue_depth;
  s.in_flight = m.in_flight;
  s.served = m.served;
  s.failed = m.failed;
  s.overloaded = m.overloaded;
  s.deadline_exceeded = m.deadline_exceeded;
  s.invalid_input = m.invalid_input;
  s.ros_clouds = m.ros_clouds;
  s.ros_image_sets = m.ros_image_sets;
  s.ros_image_sets_dropped = m.ros_image_sets_dropped;
  s.latency_p50_ms = m.latency_p50_ms;
  s.latency_p95_ms = m.latency_p95_ms;
  s.latency_p99_ms = m.latency_p99_ms;
  s.catalogue_version = m.catalogue_version;
  s.objects = m.objects;
  s.views = m.views;
  s.clients = m.clients;
  s.uptime_s = m.uptime_s;
  return s;
}

// ---- status codes ------------------------------------------------------------------------------------------

const char* toString(WireStatus s) {
  switch (s) {
    case WireStatus::Ok: return "OK";
    case WireStatus::NoMatch: return "NO_MATCH";
    case WireStatus::InvalidInput: return "INVALID_INPUT";
    case WireStatus::Overloaded: return "OVERLOADED";
    case WireStatus::DeadlineExceeded: return "DEADLINE_EXCEEDED";
    case WireStatus::InternalError: return "INTERNAL_ERROR";
    case WireStatus::NotFound: return "NOT_FOUND";
    case WireStatus::DatabaseError: return "DATABASE_ERROR";
    case WireStatus::Busy: return "BUSY";
  }
  return "UNKNOWN_STATUS";
}

WireStatus recognitionStatusFor(ErrorCode code) {
  switch (code) {
    case ErrorCode::InvalidInput:
    case ErrorCode::NotFound: return WireStatus::InvalidInput;
    case ErrorCode::Timeout: return WireStatus::DeadlineExceeded;
    default: return WireStatus::InternalError;
  }
}

WireStatus enrolmentStatusFor(ErrorCode code) {
  switch (code) {
    case ErrorCode::InvalidInput: return WireStatus::InvalidInput;
    case ErrorCode::NotFound: return WireStatus::NotFound;
    case ErrorCode::Database:
    case ErrorCode::Io: return WireStatus::DatabaseError;
    case ErrorCode::Busy: return WireStatus::Busy;
    case ErrorCode::Timeout: return WireStatus::DeadlineExceeded;
    default: return WireStatus::InternalError;
  }
}

ErrorCode errorCodeFor(WireStatus s) {
  switch (s) {
    case WireStatus::Ok:
    case WireStatus::NoMatch:
    case WireStatus::InvalidInput: return ErrorCode::InvalidInput;
    case WireStatus::Overloaded:
    case WireStatus::DeadlineExceeded: return ErrorCode::Timeout;
    case WireStatus::NotFound: return ErrorCode::NotFound;
    case WireStatus::DatabaseError: return ErrorCode::Database;
    case WireStatus::Busy: return ErrorCode::Busy;
    case WireStatus::InternalError: return ErrorCode::Internal;
  }
  return ErrorCode::Internal;
}

}  // namespace objrec::dds
