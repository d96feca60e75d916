// Every conversion between objrec's types (objrec_core: PointCloud, RequestOptions, RecognitionOutput) and the
// DDS wire types (idl/) lives here, for the service and the client library alike.
//
// Reading (wire -> objrec) never copies a cloud's bytes: viewOf() gives the core's PointCloud2View over the
// received sample, which fromPointCloud2 parses (and validates) once.
// Writing (objrec -> wire) fills a generated C struct whose strings and sequences point into an Arena that
// the caller keeps alive until dds_write returns; large buffers (a cloud's data) are borrowed, not copied.
#pragma once

#include "objrec/cloud_io.hpp"
#include "objrec/dds/service_status.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/result.hpp"

#include <chrono>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace objrec::dds {

/// Storage for the strings and arrays an outgoing C message points into. Blocks never move, so a message
/// filled from an arena stays valid for the arena's lifetime (moving the arena included).
class Arena {
 public:
  /// A NUL-terminated copy of `s`.
  char* str(const std::string& s);
  /// `n` zero-initialised elements of a generated C struct (plain data).
  template <class T>
  T* array(std::size_t n) {
    if (n == 0) return nullptr;
    blocks_.emplace_back(new unsigned char[n * sizeof(T)]());
    return reinterpret_cast<T*>(blocks_.back().get());
  }

 private:
  std::vector<std::unique_ptr<unsigned char[]>> blocks_;
};

/// Points a generated sequence at `n` elements at `buffer` (not owned: _release = false).
template <class Seq, class Elem>
void setSequence(Seq& seq, Elem* buffer, std::size_t n) {
  seq._maximum = std::uint32_t(n);
  seq._length = std::uint32_t(n);
  seq._buffer = n ? buffer : nullptr;
  seq._release = false;
}

/// A string member as std::string ("" for NULL).
inline std::string str(const char* s) { return s ? std::string(s) : std::string(); }

// ---- clouds ------------------------------------------------------------------------------------------------

/// The core's non-owning view of a received PointCloud2 (frame_id from its header).
PointCloud2View viewOf(const PointCloud2Msg& msg);

/// Fills `out` from `cloud`, borrowing cloud.data (keep it alive until the write); strings go to `arena`.
void fillCloud(PointCloud2Msg& out, const PointCloud2Buffer& cloud, const HeaderMsg& header, Arena& arena);

/// Copies a received PointCloud2 into an owning buffer (for recording, replaying, re-sending).
PointCloud2Buffer toBuffer(const PointCloud2Msg& msg);

// ---- headers, poses ----------------------------------------------------------------------------------------

/// A header with the current wall-clock time and `frame_id` (strings in `arena`).
HeaderMsg makeHeader(const std::string& frame_id, Arena& arena);
/// A copy of `h` whose strings live in `arena`.
HeaderMsg copyHeader(const HeaderMsg& h, Arena& arena);

PoseMsg toPose(const Eigen::Isometry3d& T);
/// Throws Error(InvalidInput) for non-finite numbers or a quaternion far from unit length (it is normalised).
Eigen::Isometry3d toIsometry(const PoseMsg& pose, const char* what);

// ---- recognition requests ----------------------------------------------------------------------------------

/// The request options on the wire. `deadline_ms` 0 = none.
void fillOptions(RequestOptionsMsg& out, const RequestOptions& options, std::uint32_t deadline_ms, Arena& arena);

/// RequestOptions from the wire, validated; Error(InvalidInput) names the bad field. The deadline, when given,
/// counts from `received`.
RequestOptions fromWire(const RequestOptionsMsg& msg, std::chrono::steady_clock::time_point received);

// ---- recognition results -----------------------------------------------------------------------------------

/// OK when some cluster is a recognised object, else NO_MATCH.
WireStatus statusOf(const RecognitionOutput& output);

/// The detections and figures of `output` (all clusters, the unknown ones too) into `out`; ids, header,
/// status and message are the caller's.
void fillResult(RecognitionResultMsg& out, const RecognitionOutput& output, Arena& arena);

/// The RecognitionOutput a result carries (frame_id from its header).
RecognitionOutput fromWire(const RecognitionResultMsg& msg);

/// vision_msgs/Detection3DArray for ROS 2: one Detection3D per recognised cluster (valid, not "unknown"), with
/// `header` copied into it and into every detection; class_id = object name, score = recognition score,
/// pose = T_sensor_object, bbox = the cluster's axis-aligned box (sensor frame). An empty array when `output`
/// is null (a cloud the service could not use).
void fillDetections(Detection3DArrayMsg& out, const HeaderMsg& header, const RecognitionOutput* output, Arena& arena);

// ---- service status ----------------------------------------------------------------------------------------

/// A status sample as plain values: the one conversion objrec-service's membership and objrec::Client share.
ServiceStatus statusFromWire(const ServiceStatusMsg& msg);

// ---- status codes ------------------------------------------------------------------------------------------

const char* toString(WireStatus status);
/// The wire status for an objrec::Error of a recognition (InvalidInput/NotFound -> INVALID_INPUT,
/// Timeout -> DEADLINE_EXCEEDED, others -> INTERNAL_ERROR).
WireStatus recognitionStatusFor(ErrorCode code);
/// The wire status for an objrec::Error of an enrolment (NotFound -> NOT_FOUND, Database -> DATABASE_ERROR, ...).
WireStatus enrolmentStatusFor(ErrorCode code);
/// The ErrorCode a client reports for a wire status (the CLIs' exit codes follow from it).
ErrorCode errorCodeFor(WireStatus status);

}  // namespace objrec::dds
