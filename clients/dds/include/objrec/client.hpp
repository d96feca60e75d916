// objrec::Client -- ask a running objrec-service for recognitions, and enrol objects into it, over DDS.
//
// No DDS type appears here: the client takes objrec::PointCloud (or a PointCloud2-layout buffer) and
// objrec::RequestOptions, and returns objrec::RecognitionOutput with a status.
//
// Example (link objrec_client):
//
//   #include "objrec/client.hpp"
//   #include "objrec/cloud_io.hpp"
//
//   objrec::ClientOptions opts;
//   opts.domain = 0;                                       // the service's --domain
//   objrec::Client client(opts);
//
//   objrec::PointCloud cloud = objrec::loadCloud("scene.pcd");   // sensor frame, metres
//   objrec::RequestOptions request;
//   request.candidate_objects = {"mug"};                   // optional, as objrec-recognize's options
//   objrec::RecognitionReply r = client.recognize(cloud, request, std::chrono::milliseconds(2000));
//   if (!r.ok()) {                                         // NO_SERVICE, TIMEOUT, OVERLOADED, INVALID_INPUT, ...
//     std::cerr << objrec::toString(r.status) << ": " << r.message << "\n";
//     return 1;
//   }
//   for (const objrec::ClusterResult& c : r.output.clusters)
//     if (c.valid) std::cout << c.object << " at " << c.T_sensor_object.translation().transpose() << "\n";
//
//   // Asynchronous: a future, or a callback run on the client's own thread.
//   std::future<objrec::RecognitionReply> f = client.recognizeAsync(cloud, request, std::chrono::seconds(2));
//   client.recognizeAsync(cloud, request, std::chrono::seconds(2),
//                         [](objrec::RecognitionReply r) { /* keep it short: replies wait meanwhile */ });
//
// Contracts:
//  - Discovery: a request is sent only once a service's request reader and the reply writer it made for this
//    client are both matched (so the reply cannot be lost). recognize() waits for that up to
//    min(discovery_timeout, timeout); if no service appears it returns NoService with the message
//    "no objrec-service found on domain N within T ms". waitForService() waits for it explicitly.
//  - Deadlines: the request carries options.deadline if given, else the call's timeout (nobody reads a later
//    answer); the service answers DEADLINE_EXCEEDED rather than late. The client waits timeout + 250 ms for
//    that answer before it reports Timeout itself.
//  - A service that goes away while requests are in flight fails them at once with ServiceLost; a service that
//    comes back (a restart) is found again by the next call: the client recovers by itself.
//  - Every call returns (or completes its future / callback) exactly once, with a status. The constructor
//    throws objrec::Error (ErrorCode::Io) when DDS cannot be set up; the calls themselves never throw.
//  - Thread-safe: any number of threads may call recognize() on one Client concurrently.
//  - Several instances (FleetClientOptions): each request goes to one instance; when that instance goes (its
//    status writer leaves, or it is silent for fleet.member_timeout) or does not answer within
//    fleet.resend_after, the request is sent, with the same id, to another one. Instances answer a request id
//    they have seen once; the client hands the caller the first answer only.
//  - Shards (objrec-enroll split, objrec-service --shard K/N): when no live instance serves the whole database and
//    the live ones announce shards (objrec/member), a request goes to one instance of every shard (the least
//    loaded of that shard, with the same resend per shard), and the answers are merged into the one the whole
//    database gives (objrec/shard_merge.hpp). An answer that misses a shard within the timeout is not Ok: its
//    status is Partial, `missing_shards` names the shards, `output` holds what the others answered.
//  - Enrolment calls (addView, removeView, removeObject, importDataset) are applied by the service one at a
//    time, atomically; a recognition sent after the reply sees the change.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/dds/service_status.hpp"  // plain values, no DDS types
#include "objrec/error.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/result.hpp"
#include "objrec/shard_merge.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/underwater/image_recognition.hpp"

#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

/// The outcome of a call: the service's status codes, plus three the client gives itself.
enum class ReplyStatus {
  Ok,                ///< recognition: at least one object recognised; enrolment: change applied
  NoMatch,           ///< the cloud was fine, nothing matched an enrolled object
  InvalidInput,      ///< the service refused the input; `message` says why
  Overloaded,        ///< the service's queue was full (or it is shutting down): retry later
  DeadlineExceeded,  ///< the deadline passed before the service had an answer
  InternalError,     ///< the service failed unexpectedly
  NotFound,          ///< enrolment: unknown object, view or dataset folder
  DatabaseError,     ///< enrolment: the service's database refused the change (read-only, full: `message` says)
  Busy,              ///< enrolment: another writer held the database's lock past enrolment.db_busy_timeout_ms: retry
  NoService,         ///< client: no objrec-service was found on the domain in time
  Timeout,           ///< client: no reply arrived in time
  ServiceLost,       ///< client: the service went away while the request was in flight
  NotPermitted,      ///< client: this DDS Security identity may not do that (a recognizer enrolling)
  Partial,           ///< client: a sharded database and some shard did not answer; `missing_shards` names them
};
const char* toString(ReplyStatus status);

/// The exit-code class of a status, for command-line tools (ErrorCode::InvalidInput for Ok/NoMatch).
ErrorCode errorCodeOf(ReplyStatus status);

/// Several objrec-service instances on one domain (issue 15 section 1; the config's dds.fleet keys give them).
/// Each request goes to one instance, the least loaded (ties broken deterministically), through that instance's
/// own DDS partition, so that its bytes reach no other; a service that predates this (no instance partition)
/// gets it on the unaddressed path as before.
struct FleetClientOptions {
  bool address_instances = true;                   ///< false: the unaddressed path only (as clients before the fleet)
  std::chrono::milliseconds member_timeout{3000};  ///< dds.fleet.member_timeout_ms: an instance silent this long is gone
  std::chrono::milliseconds resend_after{0};       ///< dds.fleet.resend_after_ms: unanswered this long, send elsewhere too; 0 = only when its instance is gone
  int max_attempts = 3;                            ///< dds.fleet.max_attempts: instances one request goes to at most
};

/// The dds.fleet section of the config file `config_path` as client options (the defaults for "").
/// Throws objrec::Error (Config, NotFound) as the config loaders do.
FleetClientOptions fleetOptionsFromConfig(const std::string& config_path);

/// One instance as its last status showed it (Client::instances()).
struct InstanceInfo {
  std::string service_id;
  std::uint32_t workers = 0, queue_depth = 0, in_flight = 0;
  std::uint64_t catalogue_version = 0;
  bool addressable = false;  ///< its partition's request reader is matched: requests can be sent to it alone
  std::string shard;         ///< "K/N" it announced on objrec/member; "" = the whole database
};

struct ClientOptions {
  int domain = 0;                  ///< DDS domain of the service, 0..232
  std::string network_interface;   ///< "" = Cyclone's choice; "lo" = loopback only (as the service's --interface)
  std::string client_id;           ///< 1..64 of [A-Za-z0-9_]; "" = generated (host_pid_n_random)
  std::chrono::milliseconds discovery_timeout{3000};  ///< how long a call waits for a service to appear
  /// DDS Security identity folder (scripts/make-security.sh DIR: DIR/recognizer or DIR/enroller); "" = none.
  /// A secured service is invisible without one. Calls the identity's permissions do not cover (enrolment
  /// with a recognizer's) answer NotPermitted.
  std::string security_folder;
  FleetClientOptions fleet;  ///< several instances on the domain
  /// Sharded databases: what the merged answer's decision is computed with. Give the config's recognition.scoring
  /// and recognition.acceptance (the services' own), as objrec-recognize does with --config.
  ShardMergeParams shard_merge;
};

/// One shard's part of an answer (RecognitionReply::shards).
struct ShardReply {
  std::string shard;       ///< "K/N"
  std::string service_id;  ///< the instance that answered it last ("" when none was live)
  ReplyStatus status = ReplyStatus::InternalError;
  std::string message;
  double round_trip_ms = 0, service_ms = 0, queue_ms = 0;
  std::uint64_t catalogue_version = 0;
};

/// The answer to an IMAGE request (recognizeImage), or the left image's 2-D detections of a STEREO one.
struct ImageReply {
  ReplyStatus status = ReplyStatus::InternalError;  ///< Ok: some detection; NoMatch: none; InvalidInput, Timeout, ...
  std::string message;                   ///< "" when ok; otherwise what went wrong
  underwater::ImageRecognition output;   ///< detections, masks (run-length), mono poses, stage times (Ok, NoMatch)
  std::string poses_note;                ///< why there are no poses ("" when there are)
  std::uint64_t catalogue_version = 0;   ///< the catalogue whose primitives were posed
  std::string request_id;
  double round_trip_ms = 0;              ///< measured by the client: send to reply
  double service_ms = 0;                 ///< measured by the service: receipt to reply
  double queue_ms = 0;                   ///< of which the request waited for a worker
  bool ok() const { return status == ReplyStatus::Ok || status == ReplyStatus::NoMatch; }
};

struct RecognitionReply {
  ReplyStatus status = ReplyStatus::InternalError;
  std::string message;        ///< "" when ok; otherwise what went wrong
  RecognitionOutput output;   ///< the answer (Ok, NoMatch); frame_id is the request's
  std::string request_id;
  double round_trip_ms = 0;   ///< measured by the client: send to reply
  double service_ms = 0;      ///< measured by the service: receipt to reply
  double queue_ms = 0;        ///< of which the request waited for a worker
  /// recognizeStereo: the raw left image's 2-D detections (the service's underwater detector), when they came
  /// (the service writes them before the result; a service from before IMAGE requests sends none).
  std::optional<ImageReply> left_detections_2d;
  /// A sharded database: every shard's part (by K), and the shards that did not answer OK / NO_MATCH in time.
  /// service_ms and queue_ms are then the slowest shard's.
  std::vector<ShardReply> shards;
  std::vector<std::string> missing_shards;
  bool ok() const { return status == ReplyStatus::Ok || status == ReplyStatus::NoMatch; }
};

/// Options of an added view (objrec-enroll add's).
struct AddViewOptions {
  std::optional<Eigen::Vector3f> viewpoint;  ///< sensor origin in the frames' frame [m]
  bool replace = false;                      ///< replace a view of that name
  bool register_view = false;                ///< register the view to the object's enrolled views first
  std::string source;                        ///< recorded with the view ("" = "dds:<client_id>")
};

/// Options of a dataset import on the service's host (objrec-enroll import's).
struct ImportDatasetOptions {
  bool replace = false;
  bool stop_on_error = false;
  int jobs = 0;  ///< threads building views on the service host; 0 = all cores
};

struct EnrolmentReply {
  ReplyStatus status = ReplyStatus::InternalError;
  std::string message;
  std::uint64_t catalogue_version = 0;  ///< after the change
  // add
  std::int64_t view_id = 0;
  std::size_t points = 0;
  bool replaced = false;
  bool registered = false;
  double registration_fitness = 0, registration_coverage = 0;
  Eigen::Isometry3d T_object_input = Eigen::Isometry3d::Identity();
  // import
  std::size_t files = 0, imported = 0, skipped = 0, failed = 0;
  std::vector<std::string> errors;
  double seconds = 0;  ///< as measured by the service
  bool ok() const { return status == ReplyStatus::Ok; }
};

/// One object of the service's catalogue (the objrec/catalogue topic).
struct CatalogueEntry {
  struct View {
    std::int64_t id = 0;
    std::string name;
    std::size_t points = 0;
    int frames = 1;
    std::string added_at;
  };
  std::string object;
  std::uint64_t catalogue_version = 0;
  std::size_t total_points = 0;
  std::string created_at;
  std::vector<View> views;
};

/// The service's latest status (the objrec/status topic).
using ServiceStatusInfo = dds::ServiceStatus;

class Client {
 public:
  /// Joins the domain and creates this client's topics (no waiting). Throws objrec::Error when DDS fails.
  explicit Client(ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// True once a service is matched for requests and for this client's replies; waits up to `timeout`.
  bool waitForService(std::chrono::milliseconds timeout);

  /// Recognises the objects in `cloud` (sensor frame, metres). Blocks up to about `timeout`.
  RecognitionReply recognize(const PointCloud& cloud, const RequestOptions& options = {},
                             std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  /// The same for a buffer in ROS 2 PointCloud2 layout (sent as it is, no conversion: the service validates it).
  RecognitionReply recognize(const PointCloud2Buffer& cloud, const RequestOptions& options = {},
                             std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

  /// Sends the request and returns at once with a future of the reply. If no service is matched yet it first
  /// waits for one (up to the discovery timeout) in the calling thread.
  std::future<RecognitionReply> recognizeAsync(const PointCloud2Buffer& cloud, const RequestOptions& options = {},
                                               std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  std::future<RecognitionReply> recognizeAsync(const PointCloud& cloud, const RequestOptions& options = {},
                                               std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  /// As above, but `done` is called with the reply, on the client's thread (keep it short).
  void recognizeAsync(const PointCloud2Buffer& cloud, const RequestOptions& options, std::chrono::milliseconds timeout,
                      std::function<void(RecognitionReply)> done);
  void recognizeAsync(const PointCloud& cloud, const RequestOptions& options, std::chrono::milliseconds timeout,
                      std::function<void(RecognitionReply)> done);

  // ---- stereo pairs and depth images (input_kind STEREO / DEPTH) ---------------------------------------------
  /// Recognises the objects in a stereo pair. The service rectifies it with the two camera_infos (K, D, R, P as
  /// in sensor_msgs/CameraInfo), matches it with its stereo settings (paper 003 Table I by default) and answers in
  /// the left rectified camera frame (frame_id = left_info.frame_id). Images: mono8, mono16, rgb8, bgr8, rgba8,
  /// bgra8, sent as they are; the service checks them (INVALID_INPUT names the problem: sizes, encodings,
  /// calibration). A world frame found by the service (marker, fixed extrinsic) is used unless `options` has one.
  RecognitionReply recognizeStereo(const stereo::Image& left, const stereo::Image& right, const stereo::CameraInfo& left_info,
                                   const stereo::CameraInfo& right_info, const RequestOptions& options = {},
                                   std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  /// Recognises the objects in a depth image (16UC1 in mm or 32FC1 in m) with its camera_info and an optional
  /// registered intensity or colour image of the same size (empty = none; a marker world frame needs it).
  RecognitionReply recognizeDepth(const stereo::Image& depth, const stereo::CameraInfo& info, const stereo::Image& image = {},
                                  const RequestOptions& options = {},
                                  std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

  // ---- one underwater colour image (input_kind IMAGE) ------------------------------------------------------
  /// The 2-D detections in one colour image (mono8, mono16, rgb8, bgr8, rgba8, bgra8), by the service's
  /// underwater detector (enhancement + ROI_shape with its config's `underwater:` section): boxes, scores, masks as
  /// run-length code and, with `camera` (same size as the image), the mono pose of each detection for each
  /// primitive of the service's database (or of options.candidate_objects, which must be primitives). Same
  /// discovery, deadline, timeout and ServiceLost behaviour as recognize(); INVALID_INPUT names an empty,
  /// truncated or wrong-size image or a camera_info that does not match. Blocks up to about `timeout`.
  ImageReply recognizeImage(const stereo::Image& image, const std::optional<stereo::CameraInfo>& camera = std::nullopt,
                            const RequestOptions& options = {},
                            std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

  // ---- live enrolment ------------------------------------------------------------------------------------
  EnrolmentReply addView(const std::string& object, const std::string& view, const std::vector<PointCloud>& frames,
                         const AddViewOptions& options = {},
                         std::chrono::milliseconds timeout = std::chrono::milliseconds(60000));
  EnrolmentReply removeView(const std::string& object, const std::string& view,
                            std::chrono::milliseconds timeout = std::chrono::milliseconds(30000));
  EnrolmentReply removeObject(const std::string& object, std::chrono::milliseconds timeout = std::chrono::milliseconds(30000));
  /// Imports a dataset folder that lies on the service's host (its path there).
  EnrolmentReply importDataset(const std::string& dir_on_service_host, const ImportDatasetOptions& options = {},
                               std::chrono::milliseconds timeout = std::chrono::milliseconds(600000));

  // ---- catalogue and status ------------------------------------------------------------------------------
  /// The catalogue as last published by the service, ordered by object name. The first call subscribes and
  /// waits up to `wait` for the service's (TRANSIENT_LOCAL) catalogue to arrive.
  std::vector<CatalogueEntry> catalogue(std::chrono::milliseconds wait = std::chrono::milliseconds(1000));
  /// The service's latest status; waits up to `wait` for one (the service publishes every second). With several
  /// instances, whichever published last: instances() lists them all.
  std::optional<ServiceStatusInfo> status(std::chrono::milliseconds wait = std::chrono::milliseconds(1500));

  /// The instances this client knows of (their statuses), ordered by service id; empty with
  /// fleet.address_instances false.
  std::vector<InstanceInfo> instances() const;

  const std::string& clientId() const;
  int domain() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace objrec
