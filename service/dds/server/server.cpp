// Server::Impl is the wiring of objrec-service: it creates the DDS entities in lifecycle order, runs the
// dispatcher loop that takes what arrives and hands it to the part that serves it, owns the worker and enrolment
// threads, and shuts down. The parts, each in its own file:
//   recognition_handler   objrec/request -> objrec/result/<client_id> (and IMAGE requests, the STEREO 2-D detections)
//   ros_bridge            the ROS 2 points and image topics -> rt/objrec/detections, rt/objrec/detections_2d
//   enrolment_handler     objrec/enrolment/request -> objrec/enrolment/reply/<client_id>, the file's reloads
//   catalogue_publisher   objrec/catalogue
//   status_publisher      objrec/status (through membership: which instance serves the unaddressed paths)
//   request_intake        the request readers (addressed, unaddressed) and the de-duplication
//   reply_router          the reply writer of each client
#include "server.hpp"

#include "catalogue_publisher.hpp"
#include "enrolment_handler.hpp"
#include "image_input.hpp"
#include "latency_stats.hpp"
#include "membership.hpp"
#include "model_store.hpp"
#include "recognition_handler.hpp"
#include "recognition_job.hpp"
#include "reply_router.hpp"
#include "request_intake.hpp"
#include "ros_bridge.hpp"
#include "service_counters.hpp"
#include "status_publisher.hpp"
#include "work_queue.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/error.hpp"
#include "objrec/recognizer.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <optional>
#include <thread>

namespace objrec::service {

namespace {

using dds::WireStatus;

std::string hostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "host";
  return buf;
}

// How often the dispatcher re-checks which instance serves the unaddressed path and the ROS 2 topics [ms]: a
// fraction of fleet.takeover_ms, so that a takeover is not delayed by the check.
constexpr int kMembershipCheck = 100;

// Waitset tags.
enum Tag : dds_attach_t { kStopTag = 1, kRequestTag, kEnrolmentTag, kRosTag, kSubscriptionTag, kRosImageTag, kStatusTag };

std::optional<stereo::WorldBox> worldCropBox(const Config& c) {
  const auto& p = c.recognition.preprocess;
  if (!p.crop_enabled) return std::nullopt;
  stereo::WorldBox b;
  b.min = p.crop_min;
  b.max = p.crop_max;
  return b;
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
  dds::Entity subscription_reader;  // built-in DCPSSubscription: discovers the clients' reply readers
  CataloguePublisher catalogue;     // objrec/catalogue
  Membership membership;            // objrec/status: this instance's announcement, the others' (membership.hpp)
  ReplyWriters<dds::RecognitionResultMsg> results;
  ReplyWriters<dds::ImageResultMsg> image_results;  // IMAGE requests; STEREO requests' 2-D detections
  ReplyWriters<dds::EnrolmentReplyMsg> enrolment_replies;
  std::mutex stop_mutex;  // guards stop_condition between requestStop() and its deletion at shutdown
  dds::GuardCondition stop_condition;
  dds::ReadCondition subscription_condition, status_condition;
  dds::WaitSet waitset;
  RequestIntake intake;  // objrec/request, addressed and (when this instance holds it) unaddressed (request_intake.hpp)

  // ---- work ------------------------------------------------------------------------------------------------
  ServiceCounters counters;  // for the status topic
  StatusPublisher status{membership, counters, store, started};
  WorkQueue<RecognitionJob> jobs;
  // The parts, made in start() once the recogniser exists.
  std::optional<RecognitionHandler> recognition;
  std::optional<RosBridge> ros;
  std::optional<EnrolmentHandler> enrolment;
  std::vector<std::thread> workers;
  std::thread enrolment_thread;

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
  void onSubscriptions();
  void publishStatus();
  // workers
  void workerLoop();
  void process(RecognitionJob& job);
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

  // 1. The model library from the database, and the parts that serve with it.
  store.load();
  recognizer = std::make_unique<Recognizer>(params, store.library());
  recognition.emplace(options, params, store, *recognizer, image_input, results, image_results, counters, jobs);
  ros.emplace(params, *recognizer, image_input, *recognition, membership, jobs, counters, options.ros_pending_sets);
  enrolment.emplace(options, params, store, *recognizer, catalogue, enrolment_replies);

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

  // 4. Writers before readers: the catalogue is published before the first request can arrive.
  catalogue = CataloguePublisher(participant);
  membership = Membership(participant, options.service_id, options.fleet, started);
  {
    dds::Arena arena;
    membership.announce(arena);  // objrec/member: the shard this instance serves, and its request partition
  }
  catalogue.publish(store);
  enrolment->open(participant, enrolment_topic);
  if (options.ros) ros->open(participant);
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
  subscription_condition = dds::ReadCondition(subscription_reader.get(), "DCPSSubscription");
  waitset = dds::WaitSet(participant);
  waitset.attach(stop_condition.get(), kStopTag, "stop guard condition");
  // The request readers: this instance's partition now, the unaddressed path once fleet.join_wait_ms showed
  // that no instance with a smaller id is live (run() applies the role).
  intake = RequestIntake(participant, request_topic, membership.requestPartition(),
                         std::size_t(std::max(1, options.fleet.dedup_window)), waitset, kRequestTag);
  status_condition = dds::ReadCondition(membership.statusReader(), dds::topics::kStatus);
  waitset.attach(status_condition.get(), kStatusTag, dds::topics::kStatus);
  enrolment->attach(waitset, kEnrolmentTag);
  waitset.attach(subscription_condition.get(), kSubscriptionTag, "DCPSSubscription");
  if (options.ros) ros->attach(waitset, kRosTag, kRosImageTag);

  // 6. Threads.
  for (int i = 0; i < options.workers; ++i) workers.emplace_back([this] { workerLoop(); });
  enrolment_thread = std::thread([this] { enrolment->run(); });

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
      ros->releaseHeld(now);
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
          case kEnrolmentTag: enrolment->onRequests(); break;
          case kRosTag: ros->onClouds(); break;
          case kRosImageTag: ros->onImages(); break;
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
    RecognitionJob job;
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
      recognition->reply(r, WireStatus::Overloaded,
                         "objrec-service is overloaded: " + std::to_string(jobs.capacity()) + " requests already wait for " +
                             std::to_string(options.workers) + " workers; retry later",
                         nullptr, job.received, 0.0);
    }
  }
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
  status.publish({std::uint32_t(options.workers), std::uint32_t(jobs.capacity()), std::uint32_t(jobs.size()),
                  std::uint32_t(results.size())});
}

// =============================================================================================================
// Workers: one job at a time each, all on the one Recognizer.
// =============================================================================================================

void Server::Impl::workerLoop() {
  while (auto job = jobs.pop()) {
    ++counters.in_flight;
    process(*job);
    --counters.in_flight;
  }
}

void Server::Impl::process(RecognitionJob& job) {
  try {
    if (job.request) recognition->serve(**job.request, job.received);
    else ros->process(job);
  } catch (const std::exception& e) {
    // Only a failed reply write gets here (the handlers answer every error themselves): log it and go on.
    spdlog::error("event=reply_failed what=\"{}\"", e.what());
  }
}

// =============================================================================================================
// Shutdown: finish what runs, answer what waits, make sure the answers arrived, then delete the participant.
// =============================================================================================================

void Server::Impl::shutdown() {
  spdlog::info("event=shutting_down in_flight={} queued={}", counters.in_flight.load(), jobs.size());
  // 1. No new work; running requests finish (and are answered) on their workers.
  jobs.close();
  enrolment->close();
  for (auto& t : workers) t.join();
  workers.clear();
  if (enrolment_thread.joinable()) enrolment_thread.join();

  // 2. Whatever still waits -- in the queues or in the readers -- is answered: nobody will process it.
  const std::string bye = "objrec-service is shutting down; the request was not processed";
  auto answerLeftovers = [&] {
    for (auto& job : jobs.drain()) {
      if (job.request) recognition->reply(**job.request, WireStatus::Overloaded, bye, nullptr, job.received, 0.0);
      else ros->answerEmpty(job);
    }
    ros->dropHeld();  // never queued: this instance had not started to serve the ROS 2 topics
    dds::Sample<dds::RecognitionRequestMsg> req;
    while (intake.take(req)) recognition->reply(*req, WireStatus::Overloaded, bye, nullptr, Clock::now(), 0.0);
    enrolment->answerLeftovers(bye);
  };
  try {
    answerLeftovers();
    // 3. Nothing is accepted from here on: the request readers go now, not with the participant. Left in place
    //    while the replies are acknowledged, they would take in (and acknowledge) requests for seconds only to
    //    discard them unanswered; deleted, they unmatch, and a client's new request sees the service leave. What
    //    arrived since the drain above is answered first (the window left is the few microseconds to the delete).
    intake.detach();
    enrolment->detach();
    answerLeftovers();
    intake.close();
    enrolment->closeReader();
    publishStatus();
    // 4. Replies are only delivered once acknowledged; deleting the writers earlier could lose them.
    results.waitForAcks(std::chrono::milliseconds(2000));
    image_results.waitForAcks(std::chrono::milliseconds(1000));
    enrolment_replies.waitForAcks(std::chrono::milliseconds(1000));
    ros->waitForAcks(std::chrono::milliseconds(500));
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
  enrolment->detach();
  ros->detach();
  subscription_condition = dds::ReadCondition();
  results.clear();
  image_results.clear();
  enrolment_replies.clear();
  ros->close();
  membership.close();
  catalogue.close();
  subscription_reader.reset();
  enrolment->closeReader();
  enrolment_topic = {};
  request_topic = {};
  participant.reset();
  spdlog::info("event=stopped served={} failed={} overloaded={} deadline_exceeded={} invalid_input={} ros_clouds={} "
               "ros_image_sets={} ros_image_sets_dropped={}",
               counters.served.load(), counters.failed.load(), counters.overloaded.load(),
               counters.deadline_exceeded.load(), counters.invalid_input.load(), counters.ros_clouds.load(),
               counters.ros_image_sets.load(), counters.ros_image_sets_dropped.load());
  // 6. The database is closed when the Server is destroyed (ModelStore, the first member created).
}

// =============================================================================================================

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) { impl_->start(); }

Server::~Server() {
  // run() normally joined everything; if it was never called (or threw), stop the threads here.
  if (!impl_) return;
  impl_->jobs.close();
  if (impl_->enrolment) impl_->enrolment->close();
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
