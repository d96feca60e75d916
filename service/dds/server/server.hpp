// objrec-service's DDS adapter: requests in -> bounded queue -> worker pool (one shared Recognizer) -> replies out,
// plus live enrolment, the catalogue and status topics, and the ROS 2 points / images -> detections path.
//
// Topics (objrec/dds/topics.hpp, types in idl/objrec/objrec_msgs.idl):
//   in   objrec/request                 RecognitionRequest_   -> reply on objrec/result/<client_id>; read in partition
//                                       objrec.instance.<service_id>, and in the default one while this instance
//                                       has the smallest live id (request_intake.hpp, membership.hpp)
//   in   objrec/enrolment/request       EnrolmentRequest_     -> reply on objrec/enrolment/reply/<client_id>
//   in   rt/objrec/points               sensor_msgs PointCloud2 (ROS 2 /objrec/points)
//   in   rt/objrec/{left,right}/{image_raw,camera_info}     sensor_msgs Image / CameraInfo: a stereo set per stamp
//   in   rt/objrec/depth/{image,camera_info,intensity}      sensor_msgs Image / CameraInfo: a depth set per stamp
//                                       (the ROS 2 topics: read by every instance, recognised only by the one that
//                                       serves the unaddressed request path, membership.hpp)
//   in   rt/objrec/{image,camera_info}  sensor_msgs Image (+ CameraInfo of the same stamp while one is published):
//                                       the underwater 2-D detectors (ROI_shape), mono poses of enrolled primitives
//   out  rt/objrec/detections           vision_msgs Detection3DArray (ROS 2 /objrec/detections), one per cloud or set
//   out  rt/objrec/detections_2d        vision_msgs Detection2DArray (ROS 2 /objrec/detections_2d), one per image
//   out  objrec/image_result/<client_id>  ImageResult_: IMAGE requests' answers (every status), and the raw left
//                                       image's 2-D detections of STEREO requests to a client that reads this topic
//                                       (written before the request's RecognitionResult_)
//   out  objrec/catalogue               Catalogue_ per object (TRANSIENT_LOCAL)
//   out  objrec/status                  ServiceStatus_ every status_period and at least every fleet.heartbeat_ms
//                                       (TRANSIENT_LOCAL, depth 1); the other instances' statuses are read too
//                                       (membership.hpp)
//
// Guarantees:
//  - Every request is answered exactly once: OK / NO_MATCH with the detections, INVALID_INPUT with the core's
//    message, OVERLOADED at once when the queue is full (or the service is shutting down), DEADLINE_EXCEEDED
//    instead of a late answer, INTERNAL_ERROR for anything unexpected. A request whose client_id cannot name a
//    topic cannot be answered; it is logged and counted as failed.
//  - Memory is bounded: `queue_capacity` requests wait at most, the DDS reader holds at most 64 more.
//  - requestStop() (e.g. from SIGINT/SIGTERM) ends run() gracefully: running requests finish and are answered,
//    waiting ones get OVERLOADED ("shutting down"), replies are acknowledged, then the participant and the
//    database are closed.
#pragma once

#include "objrec/dds/fleet.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/params.hpp"
#include "objrec/stereo/params.hpp"
#include "objrec/underwater/params.hpp"

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

namespace objrec::service {

struct ServerOptions {
  std::string db_path;             ///< model database (SQLite)
  bool create_db = false;          ///< create an empty database when the file does not exist
  Config config;                   ///< recognition and enrolment parameters (config.hpp)
  stereo::StereoParams stereo;     ///< STEREO / DEPTH requests and the ROS 2 image topics (stereo_config.hpp)
  underwater::UnderwaterParams underwater;  ///< IMAGE requests, STEREO requests' left image, /objrec/image (the config's underwater:)
  dds::DdsSettings dds;            ///< domain, network interface, Cyclone buffers
  int workers = 0;                 ///< recognition threads; 0 = one per hardware thread
  std::size_t queue_capacity = 16; ///< requests waiting for a worker, at most
  int threads_per_request = 1;     ///< recognition.threads of each request (1: requests run side by side)
  bool ros = true;                 ///< serve the ROS 2 topics (points, stereo pair, depth image -> detections)
  std::size_t ros_pending_sets = 8; ///< image sets waiting for their last message, per kind, at most
  std::string service_id;          ///< in the status topic and its request partition; "" = host:pid
  dds::fleet::FleetParams fleet;   ///< several instances on one domain (the config's dds.fleet)
  std::chrono::milliseconds status_period{1000};
  std::chrono::milliseconds db_poll_period{2000};  ///< how often the file is checked for outside changes
  std::size_t max_clients = 256;   ///< reply writers per kind, at most
  std::chrono::seconds client_idle{60};  ///< a client's reply writer is deleted after this long unmatched
  /// While other requests wait, one with a deadline is not started when less time is left than 90 % of the
  /// last `admission_window` recognitions of its input kind took: it is answered DEADLINE_EXCEEDED at once, and
  /// the worker goes to a request that can still be answered in time (under overload, requests that aborted
  /// half-way took every worker and almost none finished). With nobody waiting every request is tried.
  /// 0 = start every request whose deadline has not passed yet.
  std::size_t admission_window = 32;
};

class Server {
 public:
  /// Opens the database, builds the library, creates every DDS entity. Throws objrec::Error (database,
  /// config) or dds::DdsError.
  explicit Server(ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Serves until requestStop(), then shuts down gracefully and returns.
  void run();
  /// Thread-safe; wakes run() through a guard condition.
  void requestStop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace objrec::service
