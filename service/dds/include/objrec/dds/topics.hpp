// The one place that names objrec's DDS topics and their QoS. See idl/objrec/objrec_msgs.idl for the types.
//
// Reply routing: a reply reaches only the client that asked because each client has its own reply topics,
// objrec/result/<client_id> and objrec/enrolment/reply/<client_id>. A DDS writer sends only to readers of its own
// topic, so no other client's participant ever receives those bytes (a content filter would not do: Cyclone 0.10
// filters at the reader, after the bytes crossed the network). The service creates a reply writer per client id
// as soon as it discovers the client's reply reader (the built-in DCPSSubscription topic) or, at the latest,
// when the client's first request arrives.
#pragma once

#include "objrec/dds/dds.hpp"

#include <cstdint>
#include <string>

namespace objrec::dds::topics {

inline const std::string kRequest = "objrec/request";
inline const std::string kResultPrefix = "objrec/result/";
/// IMAGE requests' answers (ImageResult_), and the left image's 2-D detections of STEREO requests.
inline const std::string kImageResultPrefix = "objrec/image_result/";
inline const std::string kEnrolmentRequest = "objrec/enrolment/request";
inline const std::string kEnrolmentReplyPrefix = "objrec/enrolment/reply/";
inline const std::string kCatalogue = "objrec/catalogue";
inline const std::string kStatus = "objrec/status";
/// ServiceMember_: each instance's shard (keyed by service id).
inline const std::string kMember = "objrec/member";
/// ROS 2 topics /objrec/points and /objrec/detections (ROS prefixes topic names with "rt/" on the wire).
inline const std::string kRosPoints = "rt/objrec/points";
inline const std::string kRosDetections = "rt/objrec/detections";
/// ROS 2 image inputs (sensor_msgs Image / CameraInfo), grouped by identical header stamp. The stereo images are
/// raw: the service rectifies them with their camera_infos' K, D, R, P (rectified images with D = 0, R = I work too).
inline const std::string kRosLeftImage = "rt/objrec/left/image_raw";
inline const std::string kRosLeftInfo = "rt/objrec/left/camera_info";
inline const std::string kRosRightImage = "rt/objrec/right/image_raw";
inline const std::string kRosRightInfo = "rt/objrec/right/camera_info";
inline const std::string kRosDepthImage = "rt/objrec/depth/image";            ///< 16UC1 (mm) or 32FC1 (m)
inline const std::string kRosDepthInfo = "rt/objrec/depth/camera_info";
inline const std::string kRosDepthIntensity = "rt/objrec/depth/intensity";    ///< optional, registered to the depth
/// ROS 2 /objrec/image + /objrec/camera_info (optional: without a matched camera_info publisher an image is taken
/// alone) -> /objrec/detections_2d (vision_msgs Detection2DArray): the underwater 2-D detectors.
inline const std::string kRosImage = "rt/objrec/image";
inline const std::string kRosCameraInfo = "rt/objrec/camera_info";
inline const std::string kRosDetections2d = "rt/objrec/detections_2d";

inline std::string resultTopic(const std::string& client_id) { return kResultPrefix + client_id; }
inline std::string imageResultTopic(const std::string& client_id) { return kImageResultPrefix + client_id; }
inline std::string enrolmentReplyTopic(const std::string& client_id) { return kEnrolmentReplyPrefix + client_id; }

/// A client id usable in a topic name: 1..64 characters of [A-Za-z0-9_] (Cyclone refuses "-" in topic names).
bool validClientId(const std::string& id);

// ---- QoS profiles ------------------------------------------------------------------------------------------
// Every reader's history is bounded (KEEP_LAST, or KEEP_ALL with a sample limit), so that what a remote writer
// can make a reader hold is at most (limit x Internal/MaxSampleSize).

inline constexpr std::int32_t kMaxPendingReplies = 256;      ///< a client's reply readers [samples]
inline constexpr std::int32_t kMaxCatalogueObjects = 100000; ///< catalogue instances (objects)

/// Requests (recognition and enrolment), both ends: RELIABLE, VOLATILE, KEEP_ALL. The service's reader takes
/// every sample at once into its bounded queue (or answers OVERLOADED), so its history stays short; a resource
/// limit on the reader bounds memory even then: a full reader stops acknowledging and the writers wait.
void requestWriterQos(Qos& q);
void requestReaderQos(Qos& q);
/// Replies: RELIABLE and TRANSIENT_LOCAL; the writer keeps its last 32 replies, the reader KEEP_ALL. A client
/// sends its first request only once its reply reader has matched the service's writer (Client does), but a
/// client that does not wait -- or a request that arrives before the service discovered the client's reader --
/// still gets its reply: the reader receives it as history when it matches. Unacknowledged replies are kept
/// regardless of the depth (reliable writer history), the depth only bounds what a late joiner may receive.
void replyWriterQos(Qos& q);
void replyReaderQos(Qos& q);
/// Catalogue: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per object, no autodispose (the service disposes removed
/// objects itself): a late joiner receives the current catalogue.
void catalogueQos(Qos& q);
/// Status: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1: a late joiner receives the latest status.
void statusQos(Qos& q);
/// Member: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per service id, disposed when the instance stops.
void memberQos(Qos& q);
/// ROS 2 default topic QoS: RELIABLE, VOLATILE, KEEP_LAST 10.
void rosDefaultQos(Qos& q);

}  // namespace objrec::dds::topics
