#include "server.hpp"

#include "enrolment_request.hpp"
#include "exact_time_sync.hpp"
#include "image_input.hpp"
#include "latency_stats.hpp"
#include "membership.hpp"
#include "model_store.hpp"
#include "reply_router.hpp"
#include "request_intake.hpp"
#include "wire_failure.hpp"
#include "work_queue.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/error.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/underwater/image_recognition.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

namespace objrec::dds {
// The ROS 2 image topics' types (only the service reads them as topics; requests carry them as members).
OBJREC_DDS_TYPE_SUPPORT(sensor_msgs_msg_dds__Image_)
OBJREC_DDS_TYPE_SUPPORT(sensor_msgs_msg_dds__CameraInfo_)
}  // namespace objrec::dds

namespace objrec::service {

namespace {

using Clock = std::chrono::steady_clock;
using dds::WireStatus;

double msBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

std::string hostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "host";
  return buf;
}

// How often the dispatcher re-checks which instance serves the unaddressed path and the ROS 2 topics [ms]: a
// fraction of fleet.takeover_ms, so that a takeover is not delayed by the check.
constexpr int kMembershipCheck = 100;
// ROS 2 messages an instance keeps while it listens for the others at start (ROS 2's default depth).
constexpr std::size_t kHeldRosJobs = 10;

// Waitset tags.
enum Tag : dds_attach_t { kStopTag = 1, kRequestTag, kEnrolmentTag, kRosTag, kSubscriptionTag, kRosImageTag, kStatusTag };

// The ROS 2 image topics, in the order of RosImageSet's slots.
enum ImageSlot { kLeftImage, kRightImage, kDepthImage, kIntensityImage, kMonoImage, kImageSlots };
enum InfoSlot { kLeftInfo, kRightInfo, kDepthInfo, kMonoInfo, kInfoSlots };
const std::string* const kImageTopics[kImageSlots] = {&dds::topics::kRosLeftImage, &dds::topics::kRosRightImage,
                                                      &dds::topics::kRosDepthImage, &dds::topics::kRosDepthIntensity,
                                                      &dds::topics::kRosImage};
const std::string* const kInfoTopics[kInfoSlots] = {&dds::topics::kRosLeftInfo, &dds::topics::kRosRightInfo,
                                                    &dds::topics::kRosDepthInfo, &dds::topics::kRosCameraInfo};

/// The messages of one stamp from the ROS 2 image topics: a stereo set (left, right and their camera_infos), a
/// depth set (depth, its camera_info and, while an intensity publisher is matched, the intensity image) or a mono
/// set (/objrec/image and, while a camera_info publisher is matched, its camera_info: the 2-D detectors).
struct RosImageSet {
  bool stereo = true;
  bool mono = false;             // /objrec/image (stereo is false then)
  bool needs_intensity = false;  // depth: decided when the set completes
  bool needs_info = false;       // mono: decided when the set completes
  std::optional<dds::Sample<dds::ImageMsg>> images[kImageSlots];
  std::optional<dds::Sample<dds::CameraInfoMsg>> infos[kInfoSlots];

  const char* kind() const { return mono ? "image" : stereo ? "stereo" : "depth"; }
  bool complete() const {
    if (mono) return images[kMonoImage] && (!needs_info || infos[kMonoInfo]);
    if (stereo) return images[kLeftImage] && images[kRightImage] && infos[kLeftInfo] && infos[kRightInfo];
    return images[kDepthImage] && infos[kDepthInfo] && (!needs_intensity || images[kIntensityImage]);
  }
  std::string missing() const {
    std::string m;
    auto add = [&](bool have, const std::string& topic) {
      if (!have) m += (m.empty() ? "" : ",") + topic;
    };
    if (mono) {
      add(bool(images[kMonoImage]), dds::topics::kRosImage);
      if (needs_info) add(bool(infos[kMonoInfo]), dds::topics::kRosCameraInfo);
    } else if (stereo) {
      add(bool(images[kLeftImage]), dds::topics::kRosLeftImage);
      add(bool(infos[kLeftInfo]), dds::topics::kRosLeftInfo);
      add(bool(images[kRightImage]), dds::topics::kRosRightImage);
      add(bool(infos[kRightInfo]), dds::topics::kRosRightInfo);
    } else {
      add(bool(images[kDepthImage]), dds::topics::kRosDepthImage);
      add(bool(infos[kDepthInfo]), dds::topics::kRosDepthInfo);
      if (needs_intensity) add(bool(images[kIntensityImage]), dds::topics::kRosDepthIntensity);
    }
    return m;
  }
  /// A depth set pushed out without its intensity image (a driver that advertises intensity but does not send
  /// it): recognised from the depth image alone rather than dropped; likewise an image without its camera_info.
  bool usableWithoutIntensity() const {
    if (mono) return bool(images[kMonoImage]);
    return !stereo && images[kDepthImage] && infos[kDepthInfo];
  }
  /// The header of the output: the left, the depth or the mono image's.
  const dds::HeaderMsg& header() const { return (*images[mono ? kMonoImage : stereo ? kLeftImage : kDepthImage])->header; }
};

/// A recognition to run: a request from objrec's topic, a cloud from the ROS 2 points topic, or a complete set
/// from the ROS 2 image topics.
struct Job {
  std::optional<dds::Sample<dds::RecognitionRequestMsg>> request;
  std::optional<dds::Sample<dds::PointCloud2Msg>> ros_cloud;
  std::optional<RosImageSet> ros_images;
  Clock::time_point received;
};

std::optional<stereo::WorldBox> worldCropBox(const Config& c) {
  const auto& p = c.recognition.preprocess;
  if (!p.crop_enabled) return std::nullopt;
  stereo::WorldBox b;
  b.min = p.crop_min;
  b.max = p.crop_max;
  return b;
}

struct EnrolmentJob {
  dds::Sample<dds::EnrolmentRequestMsg> request;
  Clock::time_point received;
};

const char* opName(std::uint8_t op) {
  switch (op) {
    case objrec_msg_dds__EnrolmentOp_Constants_ADD_VIEW: return "add_view";
    case objrec_msg_dds__EnrolmentOp_Constants_REMOVE_VIEW: return "remove_view";
    case objrec_msg_dds__EnrolmentOp_Constants_REMOVE_OBJECT: return "remove_object";
    case objrec_msg_dds__EnrolmentOp_Constants_IMPORT_DATASET: return "import_dataset";
  }
  return "unknown";
}

std::string detectionsSummary(const RecognitionOutput& out) {
  std::string s;
  for (const auto& c : out.clusters) {
    if (!c.valid || c.object == kUnknownObject) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s(%.3f)", s.empty() ? "" : ",", c.object.c_str(), c.score);
    s += buf;
  }
  return s.empty() ? "-" : s;
}

}  // namespace

struct Server::Impl {
  // ---- state, in the order it is created (and destroyed in reverse) ----------------------------------------
  ServerOptions options;
  RecognitionParams params;               // the recogniser's, with threads = threads_per_request
  ModelStore store;                       // the database: opened first, closed last
  std::unique_ptr<Recognizer> recognizer; // shared by every worker
  ImageInput image_input;                 // STEREO / DEPTH requests and ROS 2 image sets -> cloud
  Clock::time_point started = Clock::now();

  // DDS entities. Lifecycle: domain -> participant -> topics -> readers / writers -> conditions -> waitset;
  // all of them are deleted by dds_delete(participant) at the end of run() (participant.reset()).
  std::shared_ptr<dds::Domain> domain;
  dds::Participant participant;
  dds::Topic<dds::RecognitionRequestMsg> request_topic;
  dds::Topic<dds::EnrolmentRequestMsg> enrolment_topic;
  dds::Topic<dds::CatalogueMsg> catalogue_topic;
  dds::Topic<dds::PointCloud2Msg> ros_points_topic;
  dds::Topic<dds::Detection3DArrayMsg> ros_detections_topic;
  dds::Topic<dds::Detection2DArrayMsg> ros_detections_2d_topic;
  dds::Topic<dds::ImageMsg> ros_image_topics[kImageSlots];
  dds::Topic<dds::CameraInfoMsg> ros_info_topics[kInfoSlots];
  dds::Reader<dds::EnrolmentRequestMsg> enrolment_reader;
  dds::Reader<dds::PointCloud2Msg> ros_reader;
  dds::Reader<dds::ImageMsg> ros_image_readers[kImageSlots];
  dds::Reader<dds::CameraInfoMsg> ros_info_readers[kInfoSlots];
  dds::Entity subscription_reader;  // built-in DCPSSubscription: discovers the clients' reply readers
  dds::Writer<dds::CatalogueMsg> catalogue_writer;
  Membership membership;  // objrec/status: this instance's announcement, the others' (membership.hpp)
  dds::Writer<dds::Detection3DArrayMsg> ros_writer;
  dds::Writer<dds::Detection2DArrayMsg> ros_writer_2d;
  ReplyWriters<dds::RecognitionResultMsg> results;
  ReplyWriters<dds::ImageResultMsg> image_results;  // IMAGE requests; STEREO requests' 2-D detections
  ReplyWriters<dds::EnrolmentReplyMsg> enrolment_replies;
  std::mutex stop_mutex;  // guards stop_condition between requestStop() and its deletion at shutdown
  dds::GuardCondition stop_condition;
  dds::ReadCondition enrolment_condition, ros_condition, subscription_condition, status_condition;
  dds::ReadCondition ros_image_conditions[kImageSlots + kInfoSlots];
  dds::WaitSet waitset;
  RequestIntake intake;  // objrec/request, addressed and (when this instance holds it) unaddressed (request_intake.hpp)

  // ---- work ------------------------------------------------------------------------------------------------
  WorkQueue<Job> jobs;
  WorkQueue<EnrolmentJob> enrolment_jobs{8};
  std::vector<std::thread> workers;
  std::thread enrolment_thread;
  std::map<std::string, std::string> published_catalogue;  // object -> signature of what was published
  // The ROS 2 image sets waiting for their last message (dispatcher thread only).
  ExactTimeSync<RosImageSet> stereo_sync{options.ros_pending_sets, [this](const Stamp& t, const RosImageSet& s) { onDrop(t, s); }};
  ExactTimeSync<RosImageSet> depth_sync{options.ros_pending_sets, [this](const Stamp& t, const RosImageSet& s) { onDrop(t, s); }};
  ExactTimeSync<RosImageSet> mono_sync{options.ros_pending_sets, [this](const Stamp& t, const RosImageSet& s) { onDrop(t, s); }};
  // ROS 2 clouds and image sets that came during fleet.join_wait_ms: recognised once it ends if no other instance
  // showed up (a lone instance answers its first messages late rather than not at all), dropped otherwise.
  std::vector<Job> held_ros;

  // ---- figures for the status topic ------------------------------------------------------------------------
  std::atomic<std::uint64_t> served{0}, failed{0}, overloaded{0}, deadline_exceeded{0}, invalid_input{0}, ros_clouds{0},
      ros_image_sets{0}, ros_image_sets_dropped{0};
  std::atomic<std::uint32_t> in_flight{0};
  LatencyStats latency;
  // How long recent recognitions took once started, per input kind (POINT_CLOUD, STEREO, DEPTH, IMAGE): admission.
  LatencyStats work_ms[4] = {LatencyStats(std::max<std::size_t>(1, options.admission_window)),
                             LatencyStats(std::max<std::size_t>(1, options.admission_window)),
                             LatencyStats(std::max<std::size_t>(1, options.admission_window)),
                             LatencyStats(std::max<std::size_t>(1, options.admission_window))};

  explicit Impl(ServerOptions o)
      : options(std::move(o)),
        params(options.config.recognition),
        store(options.db_path, options.config, options.create_db),
        image_input(options.stereo, worldCropBox(options.config)),
        results(participant, dds::topics::kResultPrefix, options.max_clients),
        image_results(participant, dds::topics::kImageResultPrefix, options.max_clients),
        enrolment_replies(participant, dds::topics::kEnrolmentReplyPrefix, options.max_clients),
        jobs(options.queue_capacity) {}

  // The participant is created in start() (after the library is built), so the reply writer caches refer to
  // it by reference and only use it from then on.
  void start();
  void run();
  void shutdown();

  // dispatcher
  void onRequests();
  void onEnrolmentRequests();
  void onRosClouds();
  void onRosImages();
  void queueRosImages(RosImageSet set);
  void routeRosJob(Job job);
  void releaseHeldRos(Clock::time_point now);
  void queueRosJob(Job job);
  void onDrop(const Stamp& t, const RosImageSet& s) {
    ++ros_image_sets_dropped;
    spdlog::warn("event=ros_images_dropped kind={} stamp={}.{:09d} missing={}: incomplete set, newer sets arrived",
                 s.kind(), t.sec, t.nanosec, s.missing());
  }
  void onSubscriptions();
  void publishStatus();
  // workers
  void workerLoop();
  void process(Job& job);
  void processRequest(const dds::RecognitionRequestMsg& req, Clock::time_point received);
  void processRosCloud(const dds::PointCloud2Msg& cloud);
  void processRosImages(const RosImageSet& set);
  void reply(const dds::RecognitionRequestMsg& req, WireStatus status, const std::string& message,
             const RecognitionOutput* output, Clock::time_point received, double queue_ms);
  void publishDetections(const dds::HeaderMsg& header, const RecognitionOutput* output);
  // 2-D detections in one colour image (IMAGE requests, STEREO requests' left image, the ROS 2 image topic)
  underwater::ImageRecognition recognizeImage(const dds::ImageMsg& image, const dds::CameraInfoMsg* info,
                                              const std::vector<std::string>& candidates, std::string& poses_note) const;
  void processImageRequest(const dds::RecognitionRequestMsg& req, Clock::time_point received);
  void stereoDetections2d(const dds::RecognitionRequestMsg& req, Clock::time_point received, double queue_ms);
  void imageReply(const dds::RecognitionRequestMsg& req, std::uint8_t kind, WireStatus status, const std::string& message,
                  const underwater::ImageRecognition* output, const std::string& poses_note, Clock::time_point received,
                  double queue_ms, bool count = true);
  void processRosMono(const RosImageSet& set);
  void publishDetections2d(const dds::HeaderMsg& header, const underwater::ImageRecognition* output);
  // enrolment
  void enrolmentLoop();
  void processEnrolment(const dds::EnrolmentRequestMsg& req, Clock::time_point received);
  void enrolmentReply(const dds::EnrolmentRequestMsg& req, WireStatus status, const std::string& message,
                      const EnrolmentOutcome* outcome, Clock::time_point received);
  void publishCatalogue();
};

// =============================================================================================================
// Start-up: library first (so that a discovered service is a ready one), then the DDS entities in lifecycle order.
// =============================================================================================================

void Server::Impl::start() {
  if (options.threads_per_request < 0) throw Error(ErrorCode::InvalidInput, "--threads-per-request must be >= 0");
  params.threads = options.threads_per_request;
  if (options.workers <= 0) options.workers = int(std::max(1u, std::thread::hardware_concurrency()));
  if (options.queue_capacity == 0) throw Error(ErrorCode::InvalidInput, "--queue must be >= 1");
  if (options.service_id.empty()) options.service_id = hostName() + ":" + std::to_string(getpid());

  // 1. The model library from the database.
  store.load();
  recognizer = std::make_unique<Recognizer>(params, store.library());

  // 2. Domain (objrec's Cyclone configuration) and participant. Samples above what the input limits allow are
  // dropped by Cyclone at their first fragment, so that a huge request is never allocated (dds::maxSampleBytes:
  // the largest legitimate cloud or stereo pair plus a margin).
  if (options.dds.max_sample_bytes == 0) {
    dds::SampleLimits limits;
    limits.max_points = params.input.max_points;
    options.dds.max_sample_bytes = dds::maxSampleBytes(limits);
  }
  domain = dds::Domain::acquire(options.dds);
  spdlog::info("event=limits max_sample_mib={:.1f} (larger samples are dropped unread)",
               double(options.dds.max_sample_bytes) / (1024.0 * 1024.0));
  participant = dds::Participant(domain);

  // 3. Topics.
  // Topics the service reads from others accept XCDR1 samples only (xcdr1_guard.hpp: Cyclone 0.10.2 can write
  // past its buffer normalising an XCDR2 sample).
  const auto xcdr1 = dds::TopicEncoding::Xcdr1Only;
  request_topic = dds::Topic<dds::RecognitionRequestMsg>(participant, dds::topics::kRequest, xcdr1);
  enrolment_topic = dds::Topic<dds::EnrolmentRequestMsg>(participant, dds::topics::kEnrolmentRequest, xcdr1);
  catalogue_topic = dds::Topic<dds::CatalogueMsg>(participant, dds::topics::kCatalogue);

  // 4. Writers before readers: the catalogue is published before the first request can arrive.
  {
    dds::Qos q;
    dds::topics::catalogueQos(q);
    catalogue_writer = dds::Writer<dds::CatalogueMsg>(participant, catalogue_topic, q);
  }
  membership = Membership(participant, options.service_id, options.fleet, started);
  {
    dds::Arena arena;
    membership.announce(arena);  // objrec/member: the shard this instance serves, and its request partition
  }
  publishCatalogue();
  {
    dds::Qos q;
    dds::topics::requestReaderQos(q);
    enrolment_reader = dds::Reader<dds::EnrolmentRequestMsg>(participant, enrolment_topic, q);
  }
  if (options.ros) {
    ros_points_topic = dds::Topic<dds::PointCloud2Msg>(participant, dds::topics::kRosPoints, xcdr1);
    ros_detections_topic = dds::Topic<dds::Detection3DArrayMsg>(participant, dds::topics::kRosDetections);
    ros_detections_2d_topic = dds::Topic<dds::Detection2DArrayMsg>(participant, dds::topics::kRosDetections2d);
    dds::Qos q;
    dds::topics::rosDefaultQos(q);
    ros_writer = dds::Writer<dds::Detection3DArrayMsg>(participant, ros_detections_topic, q);
    ros_writer_2d = dds::Writer<dds::Detection2DArrayMsg>(participant, ros_detections_2d_topic, q);
    // rmw_cyclonedds writes XCDR1: the readers say so, and match no writer that announces XCDR2.
    dds::Qos rq;
    dds::topics::rosDefaultQos(rq);
    rq.xcdr1Only();
    ros_reader = dds::Reader<dds::PointCloud2Msg>(participant, ros_points_topic, rq);
    for (int i = 0; i < kImageSlots; ++i) {
      ros_image_topics[i] = dds::Topic<dds::ImageMsg>(participant, *kImageTopics[i], xcdr1);
      ros_image_readers[i] = dds::Reader<dds::ImageMsg>(participant, ros_image_topics[i], rq);
    }
    for (int i = 0; i < kInfoSlots; ++i) {
      ros_info_topics[i] = dds::Topic<dds::CameraInfoMsg>(participant, *kInfoTopics[i], xcdr1);
      ros_info_readers[i] = dds::Reader<dds::CameraInfoMsg>(participant, ros_info_topics[i], rq);
    }
  }
  {
    dds::Qos q;
    q.reliable().transientLocal().keepLast(1);  // the built-in topics' own QoS
    subscription_reader = dds::Entity(dds::check(dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION,
                                                                   q.get(), nullptr),
                                                 "dds_create_reader", "DCPSSubscription"),
                                      "DCPSSubscription reader");
  }

  // 5. Conditions and the waitset the dispatcher loop waits on.
  stop_condition = dds::GuardCondition(participant);
  enrolment_condition = dds::ReadCondition(enrolment_reader.get(), dds::topics::kEnrolmentRequest);
  subscription_condition = dds::ReadCondition(subscription_reader.get(), "DCPSSubscription");
  waitset = dds::WaitSet(participant);
  waitset.attach(stop_condition.get(), kStopTag, "stop guard condition");
  // The request readers: this instance's partition now, the unaddressed path once fleet.join_wait_ms showed
  // that no instance with a smaller id is live (run() applies the role).
  intake = RequestIntake(participant, request_topic, membership.requestPartition(),
                         std::size_t(std::max(1, options.fleet.dedup_window)), waitset, kRequestTag);
  status_condition = dds::ReadCondition(membership.statusReader(), dds::topics::kStatus);
  waitset.attach(status_condition.get(), kStatusTag, dds::topics::kStatus);
  waitset.attach(enrolment_condition.get(), kEnrolmentTag, dds::topics::kEnrolmentRequest);
  waitset.attach(subscription_condition.get(), kSubscriptionTag, "DCPSSubscription");
  if (options.ros) {
    ros_condition = dds::ReadCondition(ros_reader.get(), dds::topics::kRosPoints);
    waitset.attach(ros_condition.get(), kRosTag, dds::topics::kRosPoints);
    for (int i = 0; i < kImageSlots; ++i) {
      ros_image_conditions[i] = dds::ReadCondition(ros_image_readers[i].get(), *kImageTopics[i]);
      waitset.attach(ros_image_conditions[i].get(), kRosImageTag, *kImageTopics[i]);
    }
    for (int i = 0; i < kInfoSlots; ++i) {
      ros_image_conditions[kImageSlots + i] = dds::ReadCondition(ros_info_readers[i].get(), *kInfoTopics[i]);
      waitset.attach(ros_image_conditions[kImageSlots + i].get(), kRosImageTag, *kInfoTopics[i]);
    }
  }

  // 6. Threads.
  for (int i = 0; i < options.workers; ++i) workers.emplace_back([this] { workerLoop(); });
  enrolment_thread = std::thread([this] { enrolmentLoop(); });

  spdlog::info("event=ready service_id={} shard={} partition={} domain={} db={} catalogue_version={} objects={} workers={} queue={} "
               "threads_per_request={} ros={}",
               options.service_id, membership.shard().sharded() ? membership.shard().str() : "whole",
               membership.requestPartition(), options.dds.domain_id, options.db_path, store.library()->catalogueVersion(),
               store.library()->objects().size(), options.workers, options.queue_capacity, params.threads,
               options.ros ? "rt/objrec/points,rt/objrec/{left,right}/{image_raw,camera_info},"
                             "rt/objrec/depth/{image,camera_info,intensity}->rt/objrec/detections;"
                             "rt/objrec/{image,camera_info}->rt/objrec/detections_2d"
                           : "off");
}

// =============================================================================================================
// The dispatcher loop: takes every sample as it arrives, queues work or answers OVERLOADED, publishes status.
// =============================================================================================================

void Server::Impl::run() {
  auto next_status = Clock::now();
  for (;;) {
    const auto now = Clock::now();
    if (now >= next_status) {
      publishStatus();
      results.sweep(options.client_idle);
      image_results.sweep(options.client_idle);
      enrolment_replies.sweep(options.client_idle);
      // At least every fleet.heartbeat_ms: the others take a silent instance's paths over after takeover_ms.
      next_status = now + std::min(options.status_period, std::chrono::milliseconds(std::max(1, options.fleet.heartbeat_ms)));
    }
    // Whether this instance serves the unaddressed path and the ROS 2 topics follows the live members
    // (membership.hpp).
    try {
      membership.poll(now);
      intake.serveDefaultPath(membership.servesDefaultPath(now));
      releaseHeldRos(now);
    } catch (const std::exception& e) {
      spdlog::error("event=membership_error what=\"{}\"", e.what());  // tried again on the next turn
    }
    const auto wait = std::min(std::chrono::duration_cast<std::chrono::milliseconds>(next_status - Clock::now()),
                               std::chrono::milliseconds(kMembershipCheck));
    bool stop = false;
    for (dds_attach_t tag : waitset.wait(std::max(wait, std::chrono::milliseconds(0)))) {
      try {
        switch (tag) {
          case kStopTag:
            stop_condition.take();
            stop = true;
            break;
          case kRequestTag: onRequests(); break;
          case kEnrolmentTag: onEnrolmentRequests(); break;
          case kRosTag: onRosClouds(); break;
          case kRosImageTag: onRosImages(); break;
          case kSubscriptionTag: onSubscriptions(); break;
          case kStatusTag: membership.poll(Clock::now()); break;
          default: break;
        }
      } catch (const std::exception& e) {
        // A failed take or write must not stop the service; the next trigger tries again.
        spdlog::error("event=dispatch_error what=\"{}\"", e.what());
      }
    }
    if (stop) break;
  }
  shutdown();
}

void Server::Impl::onRequests() {
  for (;;) {
    Job job;
    job.request.emplace();
    if (!intake.take(*job.request)) return;
    job.received = Clock::now();
    const auto& req = **job.request;
    spdlog::debug("event=request request_id={} client_id={} width={} height={} bytes={} deadline_ms={}",
                  dds::str(req.request_id), dds::str(req.client_id), req.cloud.width, req.cloud.height,
                  req.cloud.data._length, req.options.deadline_ms);
    // So that the reply writer exists before the worker needs it.
    if (req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE) image_results.ensure(dds::str(req.client_id));
    else results.ensure(dds::str(req.client_id));
    if (!jobs.tryPush(job)) {
      const auto& r = **job.request;
      reply(r, WireStatus::Overloaded,
            "objrec-service is overloaded: " + std::to_string(jobs.capacity()) + " requests already wait for " +
                std::to_string(options.workers) + " workers; retry later",
            nullptr, job.received, 0.0);
    }
  }
}

void Server::Impl::onEnrolmentRequests() {
  for (;;) {
    EnrolmentJob job;
    if (!enrolment_reader.takeValid(job.request)) return;
    job.received = Clock::now();
    enrolment_replies.ensure(dds::str(job.request->client_id));
    if (!enrolment_jobs.tryPush(job))
      enrolmentReply(*job.request, WireStatus::Overloaded,
                     "objrec-service has " + std::to_string(enrolment_jobs.capacity()) +
                         " enrolment requests waiting already; retry later",
                     nullptr, job.received);
  }
}

void Server::Impl::onRosClouds() {
  for (;;) {
    Job job;
    job.ros_cloud.emplace();
    if (!ros_reader.takeValid(*job.ros_cloud)) return;
    job.received = Clock::now();
    routeRosJob(std::move(job));
  }
}

void Server::Impl::onRosImages() {
  auto stampOf = [](const dds::HeaderMsg& h) { return Stamp{h.stamp.sec, h.stamp.nanosec}; };
  const bool intensity_matched = ros_image_readers[kIntensityImage].matched().current > 0;
  const bool mono_info_matched = ros_info_readers[kMonoInfo].matched().current > 0;
  auto complete = [&](RosImageSet& s) {
    if (s.mono) s.needs_info = mono_info_matched;
    else if (!s.stereo) s.needs_intensity = intensity_matched;
    return s.complete();
  };
  auto usable = [](const RosImageSet& s) { return s.usableWithoutIntensity(); };
  for (int i = 0; i < kImageSlots; ++i) {
    const bool stereo = i == kLeftImage || i == kRightImage, mono = i == kMonoImage;
    auto& sync = mono ? mono_sync : stereo ? stereo_sync : depth_sync;
    for (;;) {
      dds::Sample<dds::ImageMsg> m;
      if (!ros_image_readers[i].takeValid(m)) break;
      const Stamp t = stampOf(m->header);
      auto fill = [&](RosImageSet& s) {
        s.stereo = stereo;
        s.mono = mono;
        s.images[i] = std::move(m);  // a repeated stamp replaces the earlier message
      };
      for (RosImageSet& set : sync.add(t, fill, complete, usable))
        queueRosImages(std::move(set));
    }
  }
  for (int i = 0; i < kInfoSlots; ++i) {
    const bool mono = i == kMonoInfo, stereo = i == kLeftInfo || i == kRightInfo;
    auto& sync = mono ? mono_sync : stereo ? stereo_sync : depth_sync;
    for (;;) {
      dds::Sample<dds::CameraInfoMsg> m;
      if (!ros_info_readers[i].takeValid(m)) break;
      const Stamp t = stampOf(m->header);
      auto fill = [&](RosImageSet& s) {
        s.stereo = stereo;
        s.mono = mono;
        s.infos[i] = std::move(m);
      };
      for (RosImageSet& set : sync.add(t, fill, complete, usable))
        queueRosImages(std::move(set));
    }
  }
}

void Server::Impl::queueRosImages(RosImageSet set) {
  if (!set.complete() && set.mono) {
    const auto& h = set.header();
    spdlog::warn("event=ros_image_without_camera_info stamp={}.{:09d}: its {} never came, detecting without poses",
                 h.stamp.sec, h.stamp.nanosec, dds::topics::kRosCameraInfo);
  } else if (!set.complete()) {
    const auto& h = set.header();
    spdlog::warn("event=ros_depth_without_intensity stamp={}.{:09d}: its {} image never came, recognising the depth "
                 "image alone", h.stamp.sec, h.stamp.nanosec, dds::topics::kRosDepthIntensity);
  }
  Job job;
  job.ros_images.emplace(std::move(set));
  job.received = Clock::now();
  routeRosJob(std::move(job));
}

// The ROS 2 topics have no addressing: every instance reads them (so that a takeover needs no new match), and only
// the one that holds the unaddressed path recognises what arrives, so that each message is answered once.
void Server::Impl::routeRosJob(Job job) {
  const auto now = Clock::now();
  membership.poll(now);  // the freshest statuses decide, not those of the last loop turn
  if (membership.servesDefaultPath(now)) return queueRosJob(std::move(job));
  if (membership.joining(now)) {
    if (held_ros.size() >= kHeldRosJobs) held_ros.erase(held_ros.begin());  // KEEP_LAST, as the ROS 2 reader
    held_ros.push_back(std::move(job));
    return;
  }
  spdlog::debug("event=ros_skipped: another instance serves the ROS 2 topics");
}

void Server::Impl::releaseHeldRos(Clock::time_point now) {
  if (held_ros.empty() || membership.joining(now)) return;
  std::vector<Job> held = std::move(held_ros);
  held_ros.clear();
  // Another instance may have answered these already: only a lone instance recognises them.
  const bool mine = membership.servesDefaultPath(now) && membership.alone(now);
  spdlog::info("event=ros_held count={} {}", held.size(),
               mine ? "recognised now (no other instance during the join wait)" : "dropped (another instance serves the ROS 2 topics)");
  if (mine)
    for (auto& job : held) queueRosJob(std::move(job));
}

void Server::Impl::queueRosJob(Job job) {
  if (jobs.tryPush(job)) return;
  const dds::HeaderMsg& h = job.ros_cloud ? (*job.ros_cloud)->header : job.ros_images->header();
  const char* kind = job.ros_cloud ? "cloud" : job.ros_images->kind();
  spdlog::warn("event=ros_overloaded kind={} frame_id={} stamp={}.{:09d}: queue full, answering with no detections", kind,
               dds::str(h.frame_id), h.stamp.sec, h.stamp.nanosec);
  if (job.ros_images && job.ros_images->mono) publishDetections2d(h, nullptr);
  else publishDetections(h, nullptr);
}

void Server::Impl::onSubscriptions() {
  // Loaned samples of the built-in topic: the readers other participants created, with their topic names.
  constexpr int kMax = 32;
  for (;;) {
    void* buf[kMax] = {nullptr};
    dds_sample_info_t info[kMax];
    const dds_return_t n = dds::check(dds_take(subscription_reader.get(), buf, info, kMax, kMax), "dds_take", "DCPSSubscription");
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      if (!info[i].valid_data || info[i].instance_state != DDS_IST_ALIVE) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
      const std::string topic = dds::str(ep->topic_name);
      if (topic.rfind(dds::topics::kResultPrefix, 0) == 0) results.ensure(topic.substr(dds::topics::kResultPrefix.size()));
      else if (topic.rfind(dds::topics::kImageResultPrefix, 0) == 0)
        image_results.ensure(topic.substr(dds::topics::kImageResultPrefix.size()));
      else if (topic.rfind(dds::topics::kEnrolmentReplyPrefix, 0) == 0)
        enrolment_replies.ensure(topic.substr(dds::topics::kEnrolmentReplyPrefix.size()));
    }
    dds::check(dds_return_loan(subscription_reader.get(), buf, n), "dds_return_loan", "DCPSSubscription");
  }
}

void Server::Impl::publishStatus() {
  dds::Arena arena;
  dds::ServiceStatusMsg s{};
  s.workers = std::uint32_t(options.workers);
  s.queue_capacity = std::uint32_t(jobs.capacity());
  s.queue_depth = std::uint32_t(jobs.size());
  s.in_flight = in_flight.load();
  s.served = served.load();
  s.failed = failed.load();
  s.overloaded = overloaded.load();
  s.deadline_exceeded = deadline_exceeded.load();
  s.invalid_input = invalid_input.load();
  s.ros_clouds = ros_clouds.load();
  s.ros_image_sets = ros_image_sets.load();
  s.ros_image_sets_dropped = ros_image_sets_dropped.load();
  const auto p = latency.percentiles();
  s.latency_p50_ms = p.p50;
  s.latency_p95_ms = p.p95;
  s.latency_p99_ms = p.p99;
  const auto lib = store.library();
  s.catalogue_version = lib->catalogueVersion();
  s.objects = std::uint32_t(lib->objects().size());
  s.views = std::uint32_t(lib->views().size());
  s.clients = std::uint32_t(results.size());
  s.uptime_s = msBetween(started, Clock::now()) / 1000.0;
  membership.publish(s, arena);  // with the id and the stamp
}

// =============================================================================================================
// Workers: one job at a time each, all on the one Recognizer.
// =============================================================================================================

void Server::Impl::workerLoop() {
  while (auto job = jobs.pop()) {
    ++in_flight;
    process(*job);
    --in_flight;
  }
}

void Server::Impl::process(Job& job) {
  try {
    if (job.request) processRequest(**job.request, job.received);
    else if (job.ros_cloud) processRosCloud(**job.ros_cloud);
    else if (job.ros_images && job.ros_images->mono) processRosMono(*job.ros_images);
    else if (job.ros_images) processRosImages(*job.ros_images);
  } catch (const std::exception& e) {
    // Only a failed reply write gets here (processRequest answers every error itself): log it and go on.
    spdlog::error("event=reply_failed what=\"{}\"", e.what());
  }
}

void Server::Impl::processRequest(const dds::RecognitionRequestMsg& req, Clock::time_point received) {
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE) return processImageRequest(req, received);
  const auto started_at = Clock::now();
  const double queue_ms = msBetween(received, started_at);
  WireStatus status = WireStatus::InternalError;
  std::string message;
  std::optional<RecognitionOutput> output;
  try {
    RequestOptions options = dds::fromWire(req.options, received);
    // Honour the deadline: a request that waited too long is not started.
    if (options.deadline && started_at >= *options.deadline)
      throw Error(ErrorCode::Timeout, "deadline of " + std::to_string(req.options.deadline_ms) +
                                          " ms passed before a worker was free (queued " + std::to_string(int(queue_ms)) + " ms)");
    // ... nor, while others wait, one with less time left than a recognition takes (ServerOptions::
    // admission_window): its worker goes to a request that can still be answered in time. The 90th percentile,
    // not the median: a request started with the median left aborts half-way about as often as it finishes.
    LatencyStats* kind_ms = req.input_kind < 4 ? &work_ms[req.input_kind] : nullptr;
    if (options.deadline && kind_ms && this->options.admission_window > 0 && jobs.size() > 0 && kind_ms->size() >= 4) {
      const double typical = kind_ms->quantile(0.9), left = msBetween(started_at, *options.deadline);
      if (left < typical)
        throw Error(ErrorCode::Timeout, "deadline of " + std::to_string(req.options.deadline_ms) + " ms: " +
                                            std::to_string(int(left)) + " ms left after " + std::to_string(int(queue_ms)) +
                                            " ms queued, less than recent recognitions take (p90 " +
                                            std::to_string(int(typical)) + " ms) while others wait; not started");
    }
    PointCloud cloud;
    if (req.input_kind == objrec_msg_dds__InputKind_Constants_POINT_CLOUD) {
      cloud = fromPointCloud2(dds::viewOf(req.cloud), params.input);
    } else {
      // STEREO / DEPTH: images -> cloud through objrec_stereo; its world frame (marker, fixed) unless the request
      // brings one.
      ImageCloud images = image_input.toCloud(req);
      cloud = std::move(images.cloud);
      if (images.T_world_sensor && !options.T_world_sensor) options.T_world_sensor = images.T_world_sensor;
    }
    output = recognizer->recognize(cloud, options);
    // A result that comes too late is not sent: the deadline's answer is DEADLINE_EXCEEDED.
    if (options.deadline && Clock::now() > *options.deadline)
      throw Error(ErrorCode::Timeout, "recognition finished " +
                                          std::to_string(int(msBetween(*options.deadline, Clock::now()))) +
                                          " ms after the deadline of " + std::to_string(req.options.deadline_ms) + " ms");
    status = dds::statusOf(*output);
    if (kind_ms) kind_ms->add(msBetween(started_at, Clock::now()));
  } catch (...) {
    const WireFailure failure = currentFailure(dds::recognitionStatusFor);
    status = failure.status;
    message = failure.message;
    output.reset();
  }
  // With underwater.stereo_left_detections, the left image's 2-D detections go first, to a client that listens
  // for them (objrec::Client does; clients from before IMAGE requests do not, and cost nothing).
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_STEREO && output && this->options.underwater.stereo_left_detections &&
      image_results.listening(dds::str(req.client_id)))
    stereoDetections2d(req, received, queue_ms);
  reply(req, status, message, output ? &*output : nullptr, received, queue_ms);
}

void Server::Impl::reply(const dds::RecognitionRequestMsg& req, WireStatus status, const std::string& message,
                         const RecognitionOutput* output, Clock::time_point received, double queue_ms) {
  // An IMAGE request is answered on the client's image result topic, with every status (OVERLOADED, shutdown...).
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE)
    return imageReply(req, req.input_kind, status, message, nullptr, "", received, queue_ms);
  dds::Arena arena;
  dds::RecognitionResultMsg r{};
  r.request_id = arena.str(dds::str(req.request_id));
  r.client_id = arena.str(dds::str(req.client_id));
  r.header = dds::copyHeader(req.header, arena);
  r.status = std::uint8_t(status);
  r.message = arena.str(message);
  if (output) dds::fillResult(r, *output, arena);
  else r.catalogue_version = store.library()->catalogueVersion();
  r.queue_ms = queue_ms;
  r.service_ms = msBetween(received, Clock::now());

  const std::string client = dds::str(req.client_id);
  const bool sent = results.send(client, r);

  const bool ok = status == WireStatus::Ok || status == WireStatus::NoMatch;
  (ok && sent ? served : failed)++;
  if (status == WireStatus::Overloaded) ++overloaded;
  if (status == WireStatus::DeadlineExceeded) ++deadline_exceeded;
  if (status == WireStatus::InvalidInput) ++invalid_input;
  if (ok) latency.add(r.service_ms);

  if (!sent) {
    spdlog::error("event=unanswerable request_id={} client_id='{}' status={}: no reply topic for this client id",
                  dds::str(req.request_id), client, dds::toString(status));
  } else if (ok) {
    spdlog::info("event=reply request_id={} client_id={} status={} detections={} clusters={} catalogue_version={} "
                 "queue_ms={:.1f} service_ms={:.1f}",
                 dds::str(req.request_id), client, dds::toString(status), detectionsSummary(*output),
                 output->clusters.size(), output->catalogue_version, queue_ms, r.service_ms);
  } else {
    spdlog::warn("event=reply request_id={} client_id={} status={} message=\"{}\" queue_ms={:.1f} service_ms={:.1f}",
                 dds::str(req.request_id), client, dds::toString(status), message, queue_ms, r.service_ms);
  }
}

void Server::Impl::processRosCloud(const dds::PointCloud2Msg& msg) {
  ++ros_clouds;
  std::optional<RecognitionOutput> output;
  try {
    const PointCloud cloud = fromPointCloud2(dds::viewOf(msg), params.input);
    output = recognizer->recognize(cloud);
    spdlog::info("event=ros_detections frame_id={} stamp={}.{:09d} detections={}", dds::str(msg.header.frame_id),
                 msg.header.stamp.sec, msg.header.stamp.nanosec, detectionsSummary(*output));
  } catch (const std::exception& e) {
    // A cloud the service cannot use gets an empty Detection3DArray; the service goes on.
    spdlog::warn("event=ros_bad_cloud frame_id={} stamp={}.{:09d} message=\"{}\"", dds::str(msg.header.frame_id),
                 msg.header.stamp.sec, msg.header.stamp.nanosec, e.what());
    output.reset();
  }
  publishDetections(msg.header, output ? &*output : nullptr);
}

void Server::Impl::processRosImages(const RosImageSet& set) {
  ++ros_image_sets;
  const char* kind = set.stereo ? "stereo" : "depth";
  const dds::HeaderMsg& header = set.header();
  std::optional<RecognitionOutput> output;
  try {
    // The set as a STEREO / DEPTH request (borrowing the samples' buffers), so that both go through ImageInput.
    dds::ImageMsg images[2];
    dds::CameraInfoMsg infos[1 + 1];
    std::uint32_t n_images = 0, n_infos = 0;
    dds::RecognitionRequestMsg req{};
    if (set.stereo) {
      req.input_kind = objrec_msg_dds__InputKind_Constants_STEREO;
      images[n_images++] = **set.images[kLeftImage];
      images[n_images++] = **set.images[kRightImage];
      infos[n_infos++] = **set.infos[kLeftInfo];
      infos[n_infos++] = **set.infos[kRightInfo];
    } else {
      req.input_kind = objrec_msg_dds__InputKind_Constants_DEPTH;
      images[n_images++] = **set.images[kDepthImage];
      if (set.images[kIntensityImage]) images[n_images++] = **set.images[kIntensityImage];
      infos[n_infos++] = **set.infos[kDepthInfo];
    }
    dds::setSequence(req.images, images, n_images);
    dds::setSequence(req.camera_infos, infos, n_infos);
    ImageCloud images_cloud = image_input.toCloud(req);
    RequestOptions o;
    o.T_world_sensor = images_cloud.T_world_sensor;
    output = recognizer->recognize(images_cloud.cloud, o);
    spdlog::info("event=ros_detections kind={} frame_id={} stamp={}.{:09d} images_ms={:.1f} detections={}", kind,
                 dds::str(header.frame_id), header.stamp.sec, header.stamp.nanosec, images_cloud.ms,
                 detectionsSummary(*output));
  } catch (const std::exception& e) {
    // An unusable set (encoding, sizes, calibration) gets an empty Detection3DArray; the service goes on.
    spdlog::warn("event=ros_bad_images kind={} frame_id={} stamp={}.{:09d} message=\"{}\"", kind,
                 dds::str(header.frame_id), header.stamp.sec, header.stamp.nanosec, e.what());
    output.reset();
  }
  publishDetections(header, output ? &*output : nullptr);
}

// ---- 2-D detections in one colour image -------------------------------------------------------------------

underwater::ImageRecognition Server::Impl::recognizeImage(const dds::ImageMsg& image, const dds::CameraInfoMsg* info,
                                                          const std::vector<std::string>& candidates,
                                                          std::string& poses_note) const {
  // 1. The image, and the camera matrix of its camera_info (same size), both checked.
  const cv::Mat bgr = dds::colourImageOf(image, "image");
  std::optional<Eigen::Matrix3d> K;
  if (info) K = dds::cameraMatrixOf(*info, bgr.size(), "camera_infos[0]", "images[0]");
  // 2. The primitives to pose: the library's, or those the request names (each must be a primitive).
  const auto library = store.library();
  std::vector<NamedPrimitive> primitives;
  if (candidates.empty()) {
    primitives = library->primitives();
  } else {
    for (const auto& name : candidates) {
      auto it = std::find_if(library->primitives().begin(), library->primitives().end(),
                             [&](const NamedPrimitive& p) { return p.object == name; });
      if (it != library->primitives().end()) primitives.push_back(*it);
      else if (library->findObject(name))
        throw Error(ErrorCode::InvalidInput, "candidate_objects: '" + name +
                                                 "' is view-based, not a primitive: a pose from one image needs a cylinder or a box");
      else throw Error(ErrorCode::NotFound, "candidate_objects: unknown object '" + name + "'");
    }
  }
  poses_note = !K ? "no camera_info: a pose from one image needs the camera matrix"
               : primitives.empty() ? "the service's model database holds no primitive (objrec-enroll add-primitive)"
                                    : "";
  // 3. Enhancement + ROI_shape, the mono poses (objrec_underwater, the library call objrec-recognize --image makes).
  const std::string& excl_path = options.underwater.exclusion_mask;
  const cv::Mat excl = excl_path.empty() ? cv::Mat() : underwater::readMaskImage(excl_path, bgr.size(), "exclusion mask");
  return underwater::recognizeImage(bgr, options.underwater, underwater::DetectorKind::Shape, excl, primitives, K);
}

void Server::Impl::processImageRequest(const dds::RecognitionRequestMsg& req, Clock::time_point received) {
  const auto started_at = Clock::now();
  const double queue_ms = msBetween(received, started_at);
  WireStatus status = WireStatus::InternalError;
  std::string message, poses_note;
  std::optional<underwater::ImageRecognition> output;
  LatencyStats& kind_ms = work_ms[objrec_msg_dds__InputKind_Constants_IMAGE];
  try {
    const RequestOptions options = dds::fromWire(req.options, received);
    if (options.deadline && started_at >= *options.deadline)
      throw Error(ErrorCode::Timeout, "deadline of " + std::to_string(req.options.deadline_ms) +
                                          " ms passed before a worker was free (queued " + std::to_string(int(queue_ms)) + " ms)");
    if (options.deadline && this->options.admission_window > 0 && jobs.size() > 0 && kind_ms.size() >= 4) {
      const double typical = kind_ms.quantile(0.9), left = msBetween(started_at, *options.deadline);
      if (left < typical)
        throw Error(ErrorCode::Timeout, "deadline of " + std::to_string(req.options.deadline_ms) + " ms: " +
                                            std::to_string(int(left)) + " ms left, less than recent image requests take (p90 " +
                                            std::to_string(int(typical)) + " ms) while others wait; not started");
    }
    if (req.images._length != 1)
      throw Error(ErrorCode::InvalidInput, "an IMAGE request needs images = [colour image], got " +
                                               std::to_string(req.images._length) + " images");
    if (req.camera_infos._length > 1)
      throw Error(ErrorCode::InvalidInput, "an IMAGE request takes camera_infos = [] or [its camera], got " +
                                               std::to_string(req.camera_infos._length));
    output = recognizeImage(req.images._buffer[0], req.camera_infos._length ? &req.camera_infos._buffer[0] : nullptr,
                            options.candidate_objects, poses_note);
    if (options.deadline && Clock::now() > *options.deadline)
      throw Error(ErrorCode::Timeout, "the detections were ready " +
                                          std::to_string(int(msBetween(*options.deadline, Clock::now()))) +
                                          " ms after the deadline of " + std::to_string(req.options.deadline_ms) + " ms");
    status = output->detections.empty() ? WireStatus::NoMatch : WireStatus::Ok;
    kind_ms.add(msBetween(started_at, Clock::now()));
  } catch (...) {
    const WireFailure failure = currentFailure(dds::recognitionStatusFor);
    status = failure.status;
    message = failure.message;
    output.reset();
  }
  imageReply(req, req.input_kind, status, message, output ? &*output : nullptr, poses_note, received, queue_ms);
}

void Server::Impl::stereoDetections2d(const dds::RecognitionRequestMsg& req, Clock::time_point received, double queue_ms) {
  // The raw left image as sent, its camera_info for the poses; a failure here is reported on the image topic
  // only (the recognition result stands).
  WireStatus status = WireStatus::InternalError;
  std::string message, poses_note;
  std::optional<underwater::ImageRecognition> output;
  try {
    const RequestOptions options = dds::fromWire(req.options, received);
    if (req.images._length < 1 || req.camera_infos._length < 1)
      throw Error(ErrorCode::InvalidInput, "a STEREO request needs images = [left, right] and camera_infos = [left, right]");
    // Only the primitives among the candidates are posed (the others are view-based objects of the 3-D search).
    std::vector<std::string> candidates;
    const auto library = store.library();
    for (const auto& name : options.candidate_objects)
      for (const auto& p : library->primitives())
        if (p.object == name) candidates.push_back(name);
    const bool none = !options.candidate_objects.empty() && candidates.empty();
    output = recognizeImage(req.images._buffer[0], none ? nullptr : &req.camera_infos._buffer[0], candidates, poses_note);
    if (none) poses_note = "no primitive among the request's candidate objects";
    status = output->detections.empty() ? WireStatus::NoMatch : WireStatus::Ok;
  } catch (...) {
    const WireFailure failure = currentFailure(dds::recognitionStatusFor);
    status = failure.status;
    message = failure.message;
    output.reset();
  }
  imageReply(req, req.input_kind, status, message, output ? &*output : nullptr, poses_note, received, queue_ms, false);
}

void Server::Impl::imageReply(const dds::RecognitionRequestMsg& req, std::uint8_t kind, WireStatus status,
                              const std::string& message, const underwater::ImageRecognition* output,
                              const std::string& poses_note, Clock::time_point received, double queue_ms, bool count) {
  dds::Arena arena;
  dds::ImageResultMsg r{};
  r.request_id = arena.str(dds::str(req.request_id));
  r.client_id = arena.str(dds::str(req.client_id));
  r.header = dds::copyHeader(req.header, arena);
  r.input_kind = kind;
  r.status = std::uint8_t(status);
  r.message = arena.str(message);
  r.catalogue_version = store.library()->catalogueVersion();
  r.detector = arena.str(underwater::toString(underwater::DetectorKind::Shape));
  if (output) dds::fillImageResult(r, *output, arena);
  r.poses_note = arena.str(poses_note);
  r.queue_ms = queue_ms;
  r.service_ms = msBetween(received, Clock::now());

  const std::string client = dds::str(req.client_id);
  const bool sent = image_results.send(client, r);
  const bool ok = status == WireStatus::Ok || status == WireStatus::NoMatch;
  if (count) {
    (ok && sent ? served : failed)++;
    if (status == WireStatus::Overloaded) ++overloaded;
    if (status == WireStatus::DeadlineExceeded) ++deadline_exceeded;
    if (status == WireStatus::InvalidInput) ++invalid_input;
    if (ok) latency.add(r.service_ms);
  }
  if (!sent)
    spdlog::error("event=unanswerable request_id={} client_id='{}' status={}: no image result topic for this client id",
                  dds::str(req.request_id), client, dds::toString(status));
  else if (ok)
    spdlog::info("event=image_reply request_id={} client_id={} kind={} status={} detections={} queue_ms={:.1f} "
                 "service_ms={:.1f}",
                 dds::str(req.request_id), client, kind == objrec_msg_dds__InputKind_Constants_IMAGE ? "image" : "stereo_left",
                 dds::toString(status), output ? output->detections.size() : 0, queue_ms, r.service_ms);
  else
    spdlog::warn("event=image_reply request_id={} client_id={} status={} message=\"{}\" queue_ms={:.1f} service_ms={:.1f}",
                 dds::str(req.request_id), client, dds::toString(status), message, queue_ms, r.service_ms);
}

void Server::Impl::processRosMono(const RosImageSet& set) {
  ++ros_image_sets;
  const dds::HeaderMsg& header = set.header();
  std::optional<underwater::ImageRecognition> output;
  try {
    std::string note;
    const dds::CameraInfoMsg* info = set.infos[kMonoInfo] ? &**set.infos[kMonoInfo] : nullptr;
    output = recognizeImage(**set.images[kMonoImage], info, {}, note);
    spdlog::info("event=ros_detections_2d frame_id={} stamp={}.{:09d} detections={} ms={:.1f}", dds::str(header.frame_id),
                 header.stamp.sec, header.stamp.nanosec, output->detections.size(),
                 output->ms_enhance + output->ms_detect + output->ms_poses);
  } catch (const std::exception& e) {
    // An unusable image or camera_info gets an empty Detection2DArray; the service goes on.
    spdlog::warn("event=ros_bad_image frame_id={} stamp={}.{:09d} message=\"{}\"", dds::str(header.frame_id),
                 header.stamp.sec, header.stamp.nanosec, e.what());
    output.reset();
  }
  publishDetections2d(header, output ? &*output : nullptr);
}

void Server::Impl::publishDetections2d(const dds::HeaderMsg& header, const underwater::ImageRecognition* output) {
  dds::Arena arena;
  dds::Detection2DArrayMsg d{};
  dds::fillDetections2D(d, header, output, arena);
  ros_writer_2d.write(d);
}

void Server::Impl::publishDetections(const dds::HeaderMsg& header, const RecognitionOutput* output) {
  dds::Arena arena;
  dds::Detection3DArrayMsg d{};
  dds::fillDetections(d, header, output, arena);
  ros_writer.write(d);
}

// =============================================================================================================
// Enrolment: one change at a time, on its own thread (the database's one-thread rule), then the library swap.
// =============================================================================================================

void Server::Impl::enrolmentLoop() {
  auto next_poll = Clock::now() + options.db_poll_period;
  for (;;) {
    auto job = enrolment_jobs.popFor(options.db_poll_period);
    if (enrolment_jobs.closed()) return;
    try {
      if (job) processEnrolment(*job->request, job->received);
      if (Clock::now() >= next_poll) {
        next_poll = Clock::now() + options.db_poll_period;
        if (store.refreshIfChanged()) {
          recognizer->setLibrary(store.library());
          publishCatalogue();
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("event=enrolment_thread_error what=\"{}\"", e.what());
    }
  }
}

void Server::Impl::processEnrolment(const dds::EnrolmentRequestMsg& req, Clock::time_point received) {
  WireStatus status = WireStatus::Ok;
  std::string message;
  std::optional<EnrolmentOutcome> outcome;
  spdlog::info("event=enrolment request_id={} client_id={} op={} object={} view={} frames={} dataset_dir={}",
               dds::str(req.request_id), dds::str(req.client_id), opName(req.operation), dds::str(req.object),
               dds::str(req.view), req.frames._length, dds::str(req.dataset_dir));
  try {
    if (!options.fleet.shard.empty())
      // Every shard's instances read the enrolment topic: a change applied here would be applied by each shard.
      throw Error(ErrorCode::InvalidInput,
                  "this instance serves shard " + options.fleet.shard + " of a split database, which takes no live "
                  "enrolment (every shard would apply it); enrol into the shard file that holds the object with "
                  "objrec-enroll --db FILE (the service reloads the file when it changes)");
    const EnrolmentChange c = toEnrolmentChange(req, params.input);
    outcome = store.apply(c);
    // The new library serves every recognition that starts from now on -- before the reply goes out.
    recognizer->setLibrary(store.library());
    if (!outcome->imported.errors.empty()) {
      status = dds::enrolmentStatusFor(outcome->imported.errors.front().code);
      message = std::to_string(outcome->imported.errors.size()) + " file(s) failed; first: " +
                outcome->imported.errors.front().message;
    }
  } catch (...) {
    const WireFailure failure = currentFailure(dds::enrolmentStatusFor);
    status = failure.status;
    message = failure.message;
    recognizer->setLibrary(store.library());  // an import stopped half-way may have changed it
  }
  publishCatalogue();
  enrolmentReply(req, status, message, outcome ? &*outcome : nullptr, received);
}

void Server::Impl::enrolmentReply(const dds::EnrolmentRequestMsg& req, WireStatus status, const std::string& message,
                                  const EnrolmentOutcome* outcome, Clock::time_point received) {
  dds::Arena arena;
  dds::EnrolmentReplyMsg r{};
  r.request_id = arena.str(dds::str(req.request_id));
  r.client_id = arena.str(dds::str(req.client_id));
  r.status = std::uint8_t(status);
  r.message = arena.str(message);
  r.catalogue_version = store.library()->catalogueVersion();
  r.T_object_input = dds::toPose(Eigen::Isometry3d::Identity());
  if (outcome) {
    r.view_id = outcome->added.view_id;
    r.points = outcome->added.points;
    r.replaced = outcome->added.replaced;
    r.registered = outcome->added.registration.performed;
    r.registration_fitness = outcome->added.registration.fitness;
    r.registration_coverage = outcome->added.registration.coverage;
    r.T_object_input = dds::toPose(outcome->added.registration.T_object_input);
    r.files = outcome->imported.files;
    r.imported = outcome->imported.imported;
    r.skipped = outcome->imported.skipped;
    r.failed = outcome->imported.errors.size();
    char** errors = arena.array<char*>(outcome->imported.errors.size());
    for (std::size_t i = 0; i < outcome->imported.errors.size(); ++i) errors[i] = arena.str(outcome->imported.errors[i].message);
    dds::setSequence(r.errors, errors, outcome->imported.errors.size());
  }
  r.seconds = msBetween(received, Clock::now()) / 1000.0;
  const bool sent = enrolment_replies.send(dds::str(req.client_id), r);
  spdlog::log(status == WireStatus::Ok ? spdlog::level::info : spdlog::level::warn,
              "event=enrolment_reply request_id={} client_id={} op={} status={} catalogue_version={} seconds={:.2f}{}{}",
              dds::str(req.request_id), dds::str(req.client_id), opName(req.operation), dds::toString(status),
              r.catalogue_version, r.seconds, message.empty() ? "" : " message=\"" + message + "\"",
              sent ? "" : " (not sent: bad client id)");
}

void Server::Impl::publishCatalogue() {
  const auto objects = store.catalogue();
  const std::uint64_t version = store.library()->catalogueVersion();
  std::map<std::string, std::string> now;
  for (const auto& o : objects) {
    std::string sig;
    for (const auto& v : o.views) sig += std::to_string(v.id) + ":" + v.name + ":" + std::to_string(v.points) + ";";
    now[o.info.name] = sig;
    if (auto it = published_catalogue.find(o.info.name); it != published_catalogue.end() && it->second == sig) continue;
    dds::Arena arena;
    dds::CatalogueMsg m{};
    m.object = arena.str(o.info.name);
    m.catalogue_version = version;
    m.total_points = o.info.total_points;
    m.created_at = arena.str(o.info.created_at);
    auto* views = arena.array<dds::CatalogueViewMsg>(o.views.size());
    for (std::size_t i = 0; i < o.views.size(); ++i) {
      views[i].id = o.views[i].id;
      views[i].name = arena.str(o.views[i].name);
      views[i].points = o.views[i].points;
      views[i].frames = o.views[i].frames;
      views[i].added_at = arena.str(o.views[i].added_at);
    }
    dds::setSequence(m.views, views, o.views.size());
    catalogue_writer.write(m);
  }
  for (const auto& [name, sig] : published_catalogue) {
    if (now.count(name)) continue;
    dds::Arena arena;
    dds::CatalogueMsg m{};
    m.object = arena.str(name);
    catalogue_writer.dispose(m);  // the object was removed: its instance goes NOT_ALIVE_DISPOSED
  }
  published_catalogue = std::move(now);
}

// =============================================================================================================
// Shutdown: finish what runs, answer what waits, make sure the answers arrived, then delete the participant.
// =============================================================================================================

void Server::Impl::shutdown() {
  spdlog::info("event=shutting_down in_flight={} queued={}", in_flight.load(), jobs.size());
  // 1. No new work; running requests finish (and are answered) on their workers.
  jobs.close();
  enrolment_jobs.close();
  for (auto& t : workers) t.join();
  workers.clear();
  if (enrolment_thread.joinable()) enrolment_thread.join();

  // 2. Whatever still waits -- in the queues or in the readers -- is answered: nobody will process it.
  const std::string bye = "objrec-service is shutting down; the request was not processed";
  auto answerLeftovers = [&] {
    for (auto& job : jobs.drain()) {
      if (job.request) reply(**job.request, WireStatus::Overloaded, bye, nullptr, job.received, 0.0);
      if (job.ros_cloud) publishDetections((*job.ros_cloud)->header, nullptr);
      if (job.ros_images && job.ros_images->mono) publishDetections2d(job.ros_images->header(), nullptr);
      else if (job.ros_images) publishDetections(job.ros_images->header(), nullptr);
    }
    held_ros.clear();  // never queued: this instance had not started to serve the ROS 2 topics
    for (auto& job : enrolment_jobs.drain()) enrolmentReply(*job.request, WireStatus::Overloaded, bye, nullptr, job.received);
    dds::Sample<dds::RecognitionRequestMsg> req;
    while (intake.take(req)) reply(*req, WireStatus::Overloaded, bye, nullptr, Clock::now(), 0.0);
    dds::Sample<dds::EnrolmentRequestMsg> enr;
    while (enrolment_reader && enrolment_reader.takeValid(enr)) enrolmentReply(*enr, WireStatus::Overloaded, bye, nullptr, Clock::now());
  };
  try {
    answerLeftovers();
    // 3. Nothing is accepted from here on: the request readers go now, not with the participant. Left in place
    //    while the replies are acknowledged, they would take in (and acknowledge) requests for seconds only to
    //    discard them unanswered; deleted, they unmatch, and a client's new request sees the service leave. What
    //    arrived since the drain above is answered first (the window left is the few microseconds to the delete).
    intake.detach();
    enrolment_condition = dds::ReadCondition();
    answerLeftovers();
    intake.close();
    enrolment_reader = {};
    publishStatus();
    // 4. Replies are only delivered once acknowledged; deleting the writers earlier could lose them.
    results.waitForAcks(std::chrono::milliseconds(2000));
    image_results.waitForAcks(std::chrono::milliseconds(1000));
    enrolment_replies.waitForAcks(std::chrono::milliseconds(1000));
    if (ros_writer) ros_writer.waitForAcks(std::chrono::milliseconds(500));
    if (ros_writer_2d) ros_writer_2d.waitForAcks(std::chrono::milliseconds(500));
  } catch (const std::exception& e) {
    spdlog::error("event=shutdown_error what=\"{}\"", e.what());
  }

  // 5. Entities in reverse order of creation -- waitset, conditions, writers, readers, topics -- and last
  //    dds_delete(participant), which would delete whatever was left under it.
  waitset = dds::WaitSet();
  {
    std::lock_guard<std::mutex> lock(stop_mutex);
    stop_condition = dds::GuardCondition();
  }
  intake.close();
  status_condition = dds::ReadCondition();
  enrolment_condition = dds::ReadCondition();
  ros_condition = dds::ReadCondition();
  for (auto& c : ros_image_conditions) c = dds::ReadCondition();
  subscription_condition = dds::ReadCondition();
  results.clear();
  image_results.clear();
  enrolment_replies.clear();
  ros_writer = {};
  ros_writer_2d = {};
  membership.close();
  catalogue_writer = {};
  subscription_reader.reset();
  ros_reader = {};
  for (auto& r : ros_image_readers) r = {};
  for (auto& r : ros_info_readers) r = {};
  enrolment_reader = {};
  ros_detections_topic = {};
  ros_detections_2d_topic = {};
  ros_points_topic = {};
  for (auto& t : ros_image_topics) t = {};
  for (auto& t : ros_info_topics) t = {};
  catalogue_topic = {};
  enrolment_topic = {};
  request_topic = {};
  participant.reset();
  spdlog::info("event=stopped served={} failed={} overloaded={} deadline_exceeded={} invalid_input={} ros_clouds={} "
               "ros_image_sets={} ros_image_sets_dropped={}",
               served.load(), failed.load(), overloaded.load(), deadline_exceeded.load(), invalid_input.load(),
               ros_clouds.load(), ros_image_sets.load(), ros_image_sets_dropped.load());
  // 6. The database is closed when the Server is destroyed (ModelStore, the first member created).
}

// =============================================================================================================

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) { impl_->start(); }

Server::~Server() {
  // run() normally joined everything; if it was never called (or threw), stop the threads here.
  if (!impl_) return;
  impl_->jobs.close();
  impl_->enrolment_jobs.close();
  for (auto& t : impl_->workers)
    if (t.joinable()) t.join();
  if (impl_->enrolment_thread.joinable()) impl_->enrolment_thread.join();
}

void Server::run() { impl_->run(); }

void Server::requestStop() {
  std::lock_guard<std::mutex> lock(impl_->stop_mutex);
  if (impl_->stop_condition.get() > 0) impl_->stop_condition.set();  // after shutdown there is nothing to stop
}

}  // namespace objrec::service
