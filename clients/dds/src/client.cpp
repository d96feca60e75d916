#include "objrec/client.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/dds_config.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/error.hpp"
#include "objrec/view_builder.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <thread>

namespace objrec {

namespace {

using Clock = std::chrono::steady_clock;
using dds::WireStatus;
using std::chrono::milliseconds;

constexpr milliseconds kReplyGrace{250};  // how long past the timeout a DEADLINE_EXCEEDED answer may take

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

/// An enrolment that got no answer from the service (refused here, lost, timed out): the status and why.
EnrolmentReply enrolmentFailure(ReplyStatus status, std::string message) {
  EnrolmentReply r;
  r.status = status;
  r.message = std::move(message);
  return r;
}

ReplyStatus fromWire(std::uint8_t s) {
  switch (WireStatus(s)) {
    case WireStatus::Ok: return ReplyStatus::Ok;
    case WireStatus::NoMatch: return ReplyStatus::NoMatch;
    case WireStatus::InvalidInput: return ReplyStatus::InvalidInput;
    case WireStatus::Overloaded: return ReplyStatus::Overloaded;
    case WireStatus::DeadlineExceeded: return ReplyStatus::DeadlineExceeded;
    case WireStatus::InternalError: return ReplyStatus::InternalError;
    case WireStatus::NotFound: return ReplyStatus::NotFound;
    case WireStatus::DatabaseError: return ReplyStatus::DatabaseError;
    case WireStatus::Busy: return ReplyStatus::Busy;
  }
  return ReplyStatus::InternalError;
}

std::string sanitize(const std::string& s) {
  std::string out;
  for (char c : s)
    out += ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_') ? c : '_';
  return out;
}

std::string generatedClientId() {
  static std::atomic<int> counter{0};
  char host[64] = {0};
  if (gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "host");
  std::random_device rd;
  char suffix[8];
  std::snprintf(suffix, sizeof suffix, "%04x", unsigned(rd() & 0xffff));
  std::string id = sanitize(host).substr(0, 32) + "_" + std::to_string(getpid()) + "_" + std::to_string(++counter) + "_" + suffix;
  return id;
}

// Waitset tags.
enum Tag : dds_attach_t { kWake = 1, kResults, kEnrolmentReplies, kMatched, kStatuses, kImageResults, kMembers };

namespace fleet = dds::fleet;

}  // namespace

const char* toString(ReplyStatus s) {
  switch (s) {
    case ReplyStatus::Ok: return "OK";
    case ReplyStatus::NoMatch: return "NO_MATCH";
    case ReplyStatus::InvalidInput: return "INVALID_INPUT";
    case ReplyStatus::Overloaded: return "OVERLOADED";
    case ReplyStatus::DeadlineExceeded: return "DEADLINE_EXCEEDED";
    case ReplyStatus::InternalError: return "INTERNAL_ERROR";
    case ReplyStatus::NotFound: return "NOT_FOUND";
    case ReplyStatus::DatabaseError: return "DATABASE_ERROR";
    case ReplyStatus::Busy: return "BUSY";
    case ReplyStatus::NoService: return "NO_SERVICE";
    case ReplyStatus::Timeout: return "TIMEOUT";
    case ReplyStatus::ServiceLost: return "SERVICE_LOST";
    case ReplyStatus::NotPermitted: return "NOT_PERMITTED";
    case ReplyStatus::Partial: return "PARTIAL";
  }
  return "UNKNOWN";
}

ErrorCode errorCodeOf(ReplyStatus s) {
  switch (s) {
    case ReplyStatus::Ok:
    case ReplyStatus::NoMatch:
    case ReplyStatus::InvalidInput: return ErrorCode::InvalidInput;
    case ReplyStatus::NotFound: return ErrorCode::NotFound;
    case ReplyStatus::DatabaseError: return ErrorCode::Database;
    case ReplyStatus::Busy: return ErrorCode::Busy;
    case ReplyStatus::Overloaded:
    case ReplyStatus::DeadlineExceeded:
    case ReplyStatus::NoService:
    case ReplyStatus::Timeout:
    case ReplyStatus::ServiceLost:
    case ReplyStatus::Partial: return ErrorCode::Timeout;
    case ReplyStatus::InternalError: return ErrorCode::Internal;
    case ReplyStatus::NotPermitted: return ErrorCode::Config;  // the identity folder given is the wrong one
  }
  return ErrorCode::Internal;
}

struct Client::Impl {
  ClientOptions options;
  std::string client_id;

  // DDS entities, in creation order (destroyed in reverse: the waitset first, the participant last).
  std::shared_ptr<dds::Domain> domain;
  dds::Participant participant;
  dds::Topic<dds::RecognitionRequestMsg> request_topic;
  dds::Topic<dds::RecognitionResultMsg> result_topic;
  dds::Topic<dds::EnrolmentRequestMsg> enrolment_topic;
  dds::Topic<dds::EnrolmentReplyMsg> enrolment_reply_topic;
  dds::Reader<dds::RecognitionResultMsg> result_reader;
  dds::Topic<dds::ImageResultMsg> image_result_topic;
  dds::Reader<dds::ImageResultMsg> image_result_reader;  // IMAGE requests; STEREO requests' 2-D detections
  dds::Reader<dds::EnrolmentReplyMsg> enrolment_reply_reader;
  dds::Writer<dds::RecognitionRequestMsg> request_writer;
  dds::Writer<dds::EnrolmentRequestMsg> enrolment_writer;
  std::mutex lazy_mutex;  // the catalogue and status readers, created on first use
  dds::Topic<dds::CatalogueMsg> catalogue_topic;
  dds::Reader<dds::CatalogueMsg> catalogue_reader;
  dds::Topic<dds::ServiceStatusMsg> status_topic;
  dds::Reader<dds::ServiceStatusMsg> status_reader;
  // Several instances (issue 15 section 1): every instance's status, and a request writer per instance in its
  // partition, so that a request's bytes reach only the instance chosen for it.
  dds::Topic<dds::ServiceStatusMsg> member_topic;
  dds::Reader<dds::ServiceStatusMsg> member_reader;
  // Each instance's shard (objrec/member, keyed by service id).
  dds::Topic<dds::ServiceMemberMsg> shard_topic;
  dds::Reader<dds::ServiceMemberMsg> shard_reader;
  dds::GuardCondition wake;
  dds::ReadCondition result_condition, enrolment_condition, member_condition, image_result_condition, shard_condition;
  dds::WaitSet waitset;
  std::thread thread;  // receives replies, tracks matching, expires timeouts

  /// A request as written, kept (with its own copy of the cloud or images) so that it can be sent again.
  struct Outgoing {
    std::mutex mutex;  // one write at a time: a resend updates deadline_ms
    dds::Arena arena;
    dds::RecognitionRequestMsg msg{};
    Clock::time_point wire_end;  // the deadline on the wire, on this client's clock
  };
  /// One instance this client addresses.
  struct Target {
    std::string shard;      // what it serves ("" = the whole database): its partition follows
    dds::Entity publisher;  // in fleet::instancePartition(id), or fleet::shardPartition(shard, id)
    dds::Writer<dds::RecognitionRequestMsg> writer;
  };
  struct Pending {
    std::function<void(RecognitionReply)> done;
    bool image = false;                   // an IMAGE request: answered on the image result topic
    std::shared_ptr<ImageReply> image_reply;  // what came on the image result topic (IMAGE, or STEREO's 2-D part)
    Clock::time_point sent, expires;
    std::shared_ptr<Outgoing> out;
    std::string target;            // service id it was last sent to; "" = the unaddressed path
    std::string holder;            // unaddressed: the instance the fleet's rule gave that path to ("" = none known)
    bool holder_lost = false;      // unaddressed: an instance that may have held that path went
    std::set<std::string> tried;   // service ids it was sent to
    int attempts = 1;
    Clock::time_point resend_at = Clock::time_point::max();
    std::string shard;             // a sharded database: the shard this part of a request goes to ("" = whole)
  };
  struct PendingEnrolment {
    std::promise<EnrolmentReply> promise;
    Clock::time_point expires;
  };
  std::mutex mutex;
  std::condition_variable matched_cv;
  std::uint32_t request_matched = 0, result_matched = 0, enrolment_matched = 0, enrolment_reply_matched = 0,
                image_result_matched = 0;
  std::map<std::string, Pending> pending;
  std::map<std::string, PendingEnrolment> pending_enrolments;
  fleet::MemberTable members;                               // the instances' last statuses
  std::map<std::string, std::string> shard_of;              // service id -> "K/N" from objrec/member
  std::map<std::string, std::shared_ptr<Target>> targets;   // by service id; created on the client thread
  std::map<std::string, std::string> part_targets;          // a shard's part of a request -> the instance it went to
  std::set<std::string> shards_seen;                        // shards that had an addressable instance at a request
  bool refused_partitions = false;                          // client thread: security allows no instance partition
  bool stopping = false;
  std::atomic<std::uint64_t> counter{0};
  std::string recognition_refused, enrolment_refused, image_refused;  // why DDS Security refused that side ("" = allowed)

  explicit Impl(ClientOptions o) : options(std::move(o)) {
    client_id = options.client_id.empty() ? generatedClientId() : options.client_id;
    if (!dds::topics::validClientId(client_id))
      throw Error(ErrorCode::InvalidInput, "client id '" + client_id + "' must be 1..64 characters of [A-Za-z0-9_]");
    dds::DdsSettings s;
    s.domain_id = options.domain;
    s.network_interface = options.network_interface;
    s.security_folder = options.security_folder;
    domain = dds::Domain::acquire(s);
    participant = dds::Participant(domain);
    // With DDS Security an identity may hold the permissions of one side only (a recognizer may not enrol):
    // Cyclone then refuses that side's topics, and its calls answer NotPermitted instead of the client failing.
    auto side = [&](std::string& refused, const std::function<void()>& create) {
      try {
        create();
      } catch (const dds::DdsError& e) {
        if (e.retcode() != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) throw;
        refused = "the DDS Security identity " + options.security_folder + " may not do this (" + e.what() + ")";
      }
    };
    side(recognition_refused, [&] {
      request_topic = dds::Topic<dds::RecognitionRequestMsg>(participant, dds::topics::kRequest);
      result_topic = dds::Topic<dds::RecognitionResultMsg>(participant, dds::topics::resultTopic(client_id));
      dds::Qos rq, wq;
      dds::topics::replyReaderQos(rq);
      dds::topics::requestWriterQos(wq);
      result_reader = dds::Reader<dds::RecognitionResultMsg>(participant, result_topic, rq);
      request_writer = dds::Writer<dds::RecognitionRequestMsg>(participant, request_topic, wq);
      if (options.fleet.address_instances) {
        // Every status is taken as it arrives (a keyless topic: KEEP_LAST 1 would hold one for all instances).
        member_topic = dds::Topic<dds::ServiceStatusMsg>(participant, dds::topics::kStatus);
        dds::Qos mq;
        mq.reliable().transientLocal().keepLast(16).resourceLimits(16, 1, 16);
        member_reader = dds::Reader<dds::ServiceStatusMsg>(participant, member_topic, mq);
        try {
          shard_topic = dds::Topic<dds::ServiceMemberMsg>(participant, dds::topics::kMember);
          dds::Qos sq;
          dds::topics::memberQos(sq);
          shard_reader = dds::Reader<dds::ServiceMemberMsg>(participant, shard_topic, sq);
        } catch (const dds::DdsError& e) {
          if (e.retcode() != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) throw;
          // Permissions made before the shards: every instance is taken for a whole-database one.
          spdlog::warn("objrec::Client {}: the DDS Security permissions do not allow reading {}; shards are not seen",
                       client_id, dds::topics::kMember);
          shard_topic = {};
        }
      }
    });
    // The image results apart: an identity folder made before IMAGE requests may not read them, and still
    // recognises clouds, pairs and depth images.
    if (recognition_refused.empty())
      side(image_refused, [&] {
        image_result_topic = dds::Topic<dds::ImageResultMsg>(participant, dds::topics::imageResultTopic(client_id));
        dds::Qos rq;
        dds::topics::replyReaderQos(rq);
        image_result_reader = dds::Reader<dds::ImageResultMsg>(participant, image_result_topic, rq);
      });
    else
      image_refused = recognition_refused;
    side(enrolment_refused, [&] {
      enrolment_topic = dds::Topic<dds::EnrolmentRequestMsg>(participant, dds::topics::kEnrolmentRequest);
      enrolment_reply_topic = dds::Topic<dds::EnrolmentReplyMsg>(participant, dds::topics::enrolmentReplyTopic(client_id));
      dds::Qos rq, wq;
      dds::topics::replyReaderQos(rq);
      dds::topics::requestWriterQos(wq);
      enrolment_reply_reader = dds::Reader<dds::EnrolmentReplyMsg>(participant, enrolment_reply_topic, rq);
      enrolment_writer = dds::Writer<dds::EnrolmentRequestMsg>(participant, enrolment_topic, wq);
    });
    wake = dds::GuardCondition(participant);
    waitset = dds::WaitSet(participant);
    waitset.attach(wake.get(), kWake, "wake guard condition");
    // The endpoints' own status conditions, for the matched statuses only.
    if (recognition_refused.empty()) {
      result_condition = dds::ReadCondition(result_reader.get(), result_topic.name());
      waitset.attach(result_condition.get(), kResults, result_topic.name());
      request_writer.entity().setStatusMask(DDS_PUBLICATION_MATCHED_STATUS);
      result_reader.entity().setStatusMask(DDS_SUBSCRIPTION_MATCHED_STATUS);
      waitset.attach(request_writer.get(), kMatched, request_topic.name());
      waitset.attach(result_reader.get(), kMatched, result_topic.name());
      if (image_result_reader) {
        image_result_condition = dds::ReadCondition(image_result_reader.get(), image_result_topic.name());
        waitset.attach(image_result_condition.get(), kImageResults, image_result_topic.name());
        image_result_reader.entity().setStatusMask(DDS_SUBSCRIPTION_MATCHED_STATUS);
        waitset.attach(image_result_reader.get(), kMatched, image_result_topic.name());
      }
      if (member_reader) {
        member_condition = dds::ReadCondition(member_reader.get(), dds::topics::kStatus);
        waitset.attach(member_condition.get(), kStatuses, dds::topics::kStatus);
        if (shard_reader) {
          shard_condition = dds::ReadCondition(shard_reader.get(), dds::topics::kMember);
          waitset.attach(shard_condition.get(), kMembers, dds::topics::kMember);
        }
      }
    }
    if (enrolment_refused.empty()) {
      enrolment_condition = dds::ReadCondition(enrolment_reply_reader.get(), enrolment_reply_topic.name());
      waitset.attach(enrolment_condition.get(), kEnrolmentReplies, enrolment_reply_topic.name());
      enrolment_writer.entity().setStatusMask(DDS_PUBLICATION_MATCHED_STATUS);
      enrolment_reply_reader.entity().setStatusMask(DDS_SUBSCRIPTION_MATCHED_STATUS);
      waitset.attach(enrolment_writer.get(), kMatched, enrolment_topic.name());
      waitset.attach(enrolment_reply_reader.get(), kMatched, enrolment_reply_topic.name());
    }
    updateMatched();
    thread = std::thread([this] { loop(); });
  }

  ~Impl() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stopping = true;
    }
    try {
      wake.set();
    } catch (const std::exception& e) {
      spdlog::error("objrec::Client: {}", e.what());
    }
    if (thread.joinable()) thread.join();
    // Whatever is still pending is answered: every call completes exactly once.
    failAll(ReplyStatus::ServiceLost, "the objrec::Client was destroyed while the request was in flight");
  }

  /// An instance addressable now: its request writer matched (a service that predates addressing never is).
  bool targetReady(const std::string& id) const {
    auto it = targets.find(id);
    return it != targets.end() && it->second->writer.matched().current > 0 && members.has(id);
  }
  std::string shardOf(const std::string& id) const {
    auto it = shard_of.find(id);
    return it == shard_of.end() ? std::string() : it->second;
  }
  /// The addressable members (of `shard` only, unless `any_shard`), each with the shard it announced.
  std::vector<fleet::Member> readyMembers(const std::string& shard = "", bool any_shard = true) const {
    std::vector<fleet::Member> out;
    for (auto m : members.live()) {
      if (!targetReady(m.service_id)) continue;
      m.shard = targets.at(m.service_id)->shard;
      if (any_shard || m.shard == shard) out.push_back(std::move(m));
    }
    return out;
  }
  /// Called with `mutex` held. The shards a request must go to: none (empty) when an instance serves the whole
  /// database or none announced a shard; else "1/N" .. "N/N" for the N most instances announce (ties: the smaller).
  std::vector<std::string> shardsToAsk() const {
    std::map<std::uint32_t, int> counts;
    for (const auto& m : readyMembers()) {
      if (m.shard.empty()) return {};
      counts[fleet::parseShard(m.shard).count]++;
    }
    if (counts.empty()) return {};
    const auto n = std::max_element(counts.begin(), counts.end(), [](const auto& a, const auto& b) { return a.second < b.second; })->first;
    std::vector<std::string> out;
    for (std::uint32_t k = 1; k <= n; ++k) out.push_back(fleet::Shard{k, n}.str());
    return out;
  }
  /// Called with `mutex` held: the shards of `shards` with no addressable instance.
  std::vector<std::string> shardsWithoutInstance(const std::vector<std::string>& shards) const {
    std::set<std::string> have;
    for (const auto& m : readyMembers()) have.insert(m.shard);
    std::vector<std::string> out;
    for (const auto& k : shards)
      if (!have.count(k)) out.push_back(k);
    return out;
  }
  // Called with `mutex` held. The instance that serves objrec/request without a partition, by the fleet's rule
  // over the live members ("" when none is known: a lone service from before the fleet, or no status yet).
  std::string unaddressedHolder() const {
    std::vector<std::string> ids;
    for (const auto& m : members.live()) ids.push_back(m.service_id);
    return fleet::defaultPathHolder(ids).value_or("");
  }
  // Called with `mutex` held.
  bool servicePresent() const { return result_matched > 0 && (request_matched > 0 || !readyMembers().empty()); }
  // Called with `mutex` held: the service also answers IMAGE requests (its image result writer is matched).
  bool imageServicePresent() const { return servicePresent() && image_result_matched > 0; }
  bool enrolmentPresent() const { return enrolment_matched > 0 && enrolment_reply_matched > 0; }

  void updateMatched() {
    // dds_get_*_matched_status also resets the status' trigger.
    const auto rq = request_writer ? request_writer.matched().current : 0;
    const auto rs = result_reader ? result_reader.matched().current : 0;
    const auto is = image_result_reader ? image_result_reader.matched().current : 0;
    const auto eq = enrolment_writer ? enrolment_writer.matched().current : 0;
    const auto es = enrolment_reply_reader ? enrolment_reply_reader.matched().current : 0;
    std::vector<std::pair<std::function<void(RecognitionReply)>, RecognitionReply>> lost;
    std::vector<std::pair<std::promise<EnrolmentReply>, EnrolmentReply>> lost_enrolments;
    {
      std::lock_guard<std::mutex> lock(mutex);
      // Pending requests are lost when the service's reply writer goes (its participant left or its lease
      // expired), not when only its request reader does: a service shutting down deletes its readers first and
      // still delivers the replies it owes.
      const bool was = result_matched > 0, was_enrolment = enrolment_reply_matched > 0;
      request_matched = rq;
      result_matched = rs;
      image_result_matched = is;
      enrolment_matched = eq;
      enrolment_reply_matched = es;
      if (was && result_matched == 0) {
        for (auto& [id, p] : pending) {
          RecognitionReply r;
          r.status = ReplyStatus::ServiceLost;
          r.message = "objrec-service on domain " + std::to_string(options.domain) + " went away while request " + id +
                      " was in flight; retry once it is back";
          r.request_id = id;
          r.round_trip_ms = msSince(p.sent);
          lost.emplace_back(std::move(p.done), std::move(r));
        }
        pending.clear();
      }
      if (was_enrolment && enrolment_reply_matched == 0) {
        for (auto& [id, p] : pending_enrolments) {
          lost_enrolments.emplace_back(
              std::move(p.promise),
              enrolmentFailure(ReplyStatus::ServiceLost,
                               "objrec-service went away while enrolment request " + id + " was in flight; check its catalogue"));
        }
        pending_enrolments.clear();
      }
    }
    matched_cv.notify_all();
    for (auto& [done, r] : lost) done(std::move(r));
    for (auto& [p, r] : lost_enrolments) p.set_value(std::move(r));
  }

  void failAll(ReplyStatus status, const std::string& message) {
    std::map<std::string, Pending> p;
    std::map<std::string, PendingEnrolment> e;
    {
      std::lock_guard<std::mutex> lock(mutex);
      p.swap(pending);
      e.swap(pending_enrolments);
    }
    for (auto& [id, x] : p) {
      RecognitionReply r;
      r.status = status;
      r.message = message;
      r.request_id = id;
      x.done(std::move(r));
    }
    for (auto& [id, x] : e) x.promise.set_value(enrolmentFailure(status, message));
  }

  void loop() {
    for (;;) {
      milliseconds wait{500};
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (stopping) return;
        const auto now = Clock::now();
        for (const auto& [id, p] : pending) {
          wait = std::min(wait, std::chrono::duration_cast<milliseconds>(p.expires - now) + milliseconds(1));
          if (p.resend_at != Clock::time_point::max())
            wait = std::min(wait, std::chrono::duration_cast<milliseconds>(p.resend_at - now) + milliseconds(1));
        }
        for (const auto& [id, p] : pending_enrolments)
          wait = std::min(wait, std::chrono::duration_cast<milliseconds>(p.expires - now) + milliseconds(1));
      }
      try {
        for (dds_attach_t tag : waitset.wait(std::max(wait, milliseconds(0)))) {
          if (tag == kWake) wake.take();
          else if (tag == kResults) takeResults();
          else if (tag == kImageResults) takeImageResults();
          else if (tag == kEnrolmentReplies) takeEnrolmentReplies();
          else if (tag == kStatuses) takeStatuses();
          else if (tag == kMembers) takeShards();
          else if (tag == kMatched) {
            // Replies that arrived before the service went away are delivered, not failed as lost (from the
            // sides this identity has: see `side` in the constructor).
            if (result_reader) takeResults();
            if (enrolment_reply_reader) takeEnrolmentReplies();
            updateMatched();
          }
        }
        if (member_reader) {
          pruneMembers();
          resend();
        }
        expire();
      } catch (const std::exception& e) {
        spdlog::error("objrec::Client {}: {}", client_id, e.what());
        std::this_thread::sleep_for(milliseconds(10));
      }
    }
  }

  /// IMAGE requests complete here; a STEREO request's 2-D part waits in its Pending for the result.
  void takeImageResults() {
    dds::Sample<dds::ImageResultMsg> s;
    while (image_result_reader.takeValid(s)) {
      const std::string id = dds::str(s->request_id);
      auto reply = std::make_shared<ImageReply>();
      reply->request_id = id;
      reply->status = fromWire(s->status);
      reply->message = dds::str(s->message);
      reply->poses_note = dds::str(s->poses_note);
      reply->catalogue_version = s->catalogue_version;
      reply->service_ms = s->service_ms;
      reply->queue_ms = s->queue_ms;
      if (reply->ok()) {
        try {
          reply->output = dds::fromWire(*s);
        } catch (const Error& e) {
          reply->status = ReplyStatus::InternalError;
          reply->message = std::string("objrec::Client: unreadable image result: ") + e.what();
        }
      }
      std::function<void(RecognitionReply)> done;
      RecognitionReply r;
      {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = pending.find(id);
        if (it == pending.end()) continue;  // a reply we gave up on, or history from before a restart
        reply->round_trip_ms = msSince(it->second.sent);
        it->second.image_reply = reply;
        if (!it->second.image) continue;    // STEREO: completed by its result
        done = std::move(it->second.done);
        r.round_trip_ms = reply->round_trip_ms;
        pending.erase(it);
      }
      r.request_id = id;
      r.status = reply->status;
      r.message = reply->message;
      r.service_ms = reply->service_ms;
      r.queue_ms = reply->queue_ms;
      r.left_detections_2d = std::move(*reply);
      done(std::move(r));
    }
  }

  void takeResults() {
    if (image_result_reader) takeImageResults();  // a STEREO request's 2-D part, written before its result
    dds::Sample<dds::RecognitionResultMsg> s;
    while (result_reader.takeValid(s)) {
      const std::string id = dds::str(s->request_id);
      std::function<void(RecognitionReply)> done;
      RecognitionReply r;
      {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = pending.find(id);
        if (it == pending.end()) continue;  // a reply we gave up on, or history from before a restart
        done = std::move(it->second.done);
        r.round_trip_ms = msSince(it->second.sent);
        if (it->second.image_reply) r.left_detections_2d = std::move(*it->second.image_reply);
        pending.erase(it);
      }
      r.request_id = id;
      r.status = fromWire(s->status);
      r.message = dds::str(s->message);
      r.service_ms = s->service_ms;
      r.queue_ms = s->queue_ms;
      if (r.ok()) r.output = dds::fromWire(*s);
      else r.output.frame_id = dds::str(s->header.frame_id);
      done(std::move(r));
    }
  }

  void takeEnrolmentReplies() {
    dds::Sample<dds::EnrolmentReplyMsg> s;
    while (enrolment_reply_reader.takeValid(s)) {
      const std::string id = dds::str(s->request_id);
      std::promise<EnrolmentReply> promise;
      {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = pending_enrolments.find(id);
        if (it == pending_enrolments.end()) continue;
        promise = std::move(it->second.promise);
        pending_enrolments.erase(it);
      }
      EnrolmentReply r;
      r.status = fromWire(s->status);
      r.message = dds::str(s->message);
      r.catalogue_version = s->catalogue_version;
      r.view_id = s->view_id;
      r.points = std::size_t(s->points);
      r.replaced = s->replaced;
      r.registered = s->registered;
      r.registration_fitness = s->registration_fitness;
      r.registration_coverage = s->registration_coverage;
      try {
        r.T_object_input = dds::toIsometry(s->T_object_input, "T_object_input");
      } catch (const Error&) {
        r.T_object_input = Eigen::Isometry3d::Identity();
      }
      r.files = std::size_t(s->files);
      r.imported = std::size_t(s->imported);
      r.skipped = std::size_t(s->skipped);
      r.failed = std::size_t(s->failed);
      for (std::uint32_t i = 0; i < s->errors._length; ++i) r.errors.push_back(dds::str(s->errors._buffer[i]));
      r.seconds = s->seconds;
      promise.set_value(std::move(r));
    }
  }

  // ---- several instances -------------------------------------------------------------------------------

  void takeStatuses() {
    dds::Sample<dds::ServiceStatusMsg> s;
    dds_sample_info_t info;
    std::vector<std::string> fresh;
    while (member_reader.takeValid(s, &info)) {
      fleet::Member m = fleet::memberOf(dds::statusFromWire(*s), std::int64_t(info.publication_handle), Clock::now());
      std::lock_guard<std::mutex> lock(mutex);
      if (!targets.count(m.service_id) && std::find(fresh.begin(), fresh.end(), m.service_id) == fresh.end())
        fresh.push_back(m.service_id);
      members.update(std::move(m));
    }
    for (const auto& id : fresh) {
      std::string shard;
      {
        std::lock_guard<std::mutex> lock(mutex);
        shard = shardOf(id);
      }
      if (!makeTarget(id, shard)) break;
    }
    if (!fresh.empty()) matched_cv.notify_all();
  }

  /// Creates the request writer of instance `id` in the partition it reads (its shard's, when it serves one).
  /// False when DDS Security refuses the partition (then the unaddressed path only, as before the fleet).
  bool makeTarget(const std::string& id, const std::string& shard) {
    if (refused_partitions) return false;
    const std::string partition = shard.empty() ? fleet::instancePartition(id) : fleet::shardPartition(fleet::parseShard(shard), id);
    auto t = std::make_shared<Target>();
    t->shard = shard;
    try {
      t->publisher = dds::makePublisher(participant, partition);
      dds::Qos wq;
      dds::topics::requestWriterQos(wq);
      t->writer = dds::Writer<dds::RecognitionRequestMsg>(t->publisher.get(), request_topic, wq);
    } catch (const dds::DdsError& e) {
      if (e.retcode() != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) throw;
      // Permissions made before the fleet: the unaddressed path only, as before.
      spdlog::warn("objrec::Client {}: the DDS Security permissions do not allow partition {}; sending unaddressed",
                   client_id, partition);
      refused_partitions = true;
      return false;
    }
    t->writer.entity().setStatusMask(DDS_PUBLICATION_MATCHED_STATUS);
    waitset.attach(t->writer.get(), kMatched, request_topic.name() + " of " + id);
    std::shared_ptr<Target> old;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto& slot = targets[id];
      old = std::move(slot);
      slot = std::move(t);
    }
    if (old) waitset.detach(old->writer.get(), request_topic.name());
    return true;
  }

  /// The instances' shards (objrec/member): an instance whose shard is now known gets its request writer in that
  /// shard's partition (a writer made from its status alone, in the whole-database partition, never matches it).
  void takeShards() {
    dds::Sample<dds::ServiceMemberMsg> s;
    std::vector<std::pair<std::string, std::string>> changed;
    while (shard_reader.takeValid(s)) {
      const std::string id = dds::str(s->service_id);
      std::string shard;
      try {
        if (s->shard_count > 0) {
          shard = fleet::Shard{s->shard_index, s->shard_count}.str();
          fleet::parseShard(shard);  // an index outside 1..count is refused
        }
      } catch (const Error& e) {
        spdlog::warn("objrec::Client {}: instance {} announces a bad shard: {}", client_id, id, e.what());
        continue;
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (shardOf(id) == shard && shard_of.count(id)) continue;
      shard_of[id] = shard;
      auto it = targets.find(id);
      if (it != targets.end() && it->second->shard != shard) changed.emplace_back(id, shard);
    }
    for (const auto& [id, shard] : changed) makeTarget(id, shard);
    if (!changed.empty()) matched_cv.notify_all();
  }

  /// Forgets the instances whose status writer left or that fell silent, with their request writers.
  void pruneMembers() {
    dds_instance_handle_t handles[64];
    const dds_return_t n = dds_get_matched_publications(member_reader.get(), handles, 64);
    std::vector<std::shared_ptr<Target>> gone;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (n >= 0 && n <= 64) {
        std::set<std::int64_t> alive;
        for (dds_return_t i = 0; i < n; ++i) alive.insert(std::int64_t(handles[i]));
        members.keepWriters(alive);
      }
      members.expire(Clock::now(), options.fleet.member_timeout);
      for (auto it = targets.begin(); it != targets.end();) {
        if (members.has(it->first)) {
          ++it;
          continue;
        }
        spdlog::info("objrec::Client {}: instance {} is gone; its requests go to another", client_id, it->first);
        // An unaddressed request went to the smallest live id when it was sent; this client may not have heard
        // that instance's status yet, so any instance whose id is not above the one it thought is suspect.
        for (auto& [rid, p] : pending)
          if (p.target.empty() && (p.holder.empty() || it->first <= p.holder)) p.holder_lost = true;
        gone.push_back(std::move(it->second));
        it = targets.erase(it);
      }
    }
    for (auto& t : gone) waitset.detach(t->writer.get(), request_topic.name());
    // The writers go with the last reference (a sender may still be writing through one).
  }

  /// Sends again the requests whose instance is gone, or that waited fleet.resend_after, to another instance.
  void resend() {
    const auto now = Clock::now();
    std::vector<std::pair<std::shared_ptr<Outgoing>, std::shared_ptr<Target>>> sends;
    std::vector<std::pair<std::function<void(RecognitionReply)>, RecognitionReply>> gone_parts;
    std::vector<std::string> gone_ids;
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (pending.empty()) return;
      std::map<std::string, int> outstanding;
      for (const auto& [id, p] : pending) ++outstanding[p.target];
      for (auto& [id, p] : pending) {
        // Unaddressed: the instance that held that path when it was sent got it; if it goes, so does the request.
        const bool lost = p.target.empty() ? p.holder_lost : !targets.count(p.target);
        const bool slow = now >= p.resend_at;
        if (!(lost || slow) || !p.out || p.attempts >= options.fleet.max_attempts) continue;
        // A shard's part goes to another instance of that shard only.
        const std::vector<fleet::Member> ready = readyMembers(p.shard, false);
        std::optional<std::string> next = fleet::pickMember(ready, outstanding, p.tried, client_id);
        // An instance lost with the request: one that had it before is better than none (it de-duplicates).
        if (!next && lost) next = fleet::pickMember(ready, outstanding, {}, client_id);
        if (!next && lost && !p.shard.empty()) {
          // No instance of that shard is left: the part is missing now rather than at the timeout.
          RecognitionReply r;
          r.status = ReplyStatus::ServiceLost;
          r.request_id = id;
          r.round_trip_ms = msSince(p.sent);
          r.message = "shard " + p.shard + ": its instance " + p.target + " is gone and no other instance serves it";
          gone_parts.emplace_back(std::move(p.done), std::move(r));
          gone_ids.push_back(id);
          continue;
        }
        if (!next) continue;
        spdlog::info("objrec::Client {}: request {} to {} ({} {})", client_id, id, *next,
                     lost ? "instance lost:" : "no answer from", p.target.empty() ? "the unaddressed path" : p.target);
        --outstanding[p.target];
        ++outstanding[*next];
        p.target = *next;
        p.tried.insert(*next);
        if (!p.shard.empty()) part_targets[id] = *next;
        ++p.attempts;
        p.resend_at = options.fleet.resend_after.count() > 0 ? now + options.fleet.resend_after : Clock::time_point::max();
        sends.emplace_back(p.out, targets[*next]);
      }
      for (const auto& id : gone_ids) pending.erase(id);
    }
    for (auto& [done, r] : gone_parts) done(std::move(r));
    for (auto& [out, target] : sends) {
      try {
        writeRequest(*out, target->writer);
      } catch (const std::exception& e) {
        // The first answer (or the timeout) still completes the call.
        spdlog::warn("objrec::Client {}: resending failed: {}", client_id, e.what());
      }
    }
  }

  /// Writes `out`, its deadline counted down to what is left of it.
  static void writeRequest(Outgoing& out, const dds::Writer<dds::RecognitionRequestMsg>& writer) {
    std::lock_guard<std::mutex> lock(out.mutex);
    const auto left = std::chrono::duration_cast<milliseconds>(out.wire_end - Clock::now()).count();
    out.msg.options.deadline_ms = std::uint32_t(std::max<std::int64_t>(1, std::min<std::int64_t>(left, std::numeric_limits<std::uint32_t>::max())));
    writer.write(out.msg);
  }

  void expire() {
    const auto now = Clock::now();
    std::vector<std::pair<std::function<void(RecognitionReply)>, RecognitionReply>> late;
    std::vector<std::pair<std::promise<EnrolmentReply>, EnrolmentReply>> late_enrolments;
    {
      std::lock_guard<std::mutex> lock(mutex);
      for (auto it = pending.begin(); it != pending.end();) {
        if (it->second.expires > now) {
          ++it;
          continue;
        }
        RecognitionReply r;
        r.status = ReplyStatus::Timeout;
        r.request_id = it->first;
        r.round_trip_ms = msSince(it->second.sent);
        r.message = "no reply from objrec-service on domain " + std::to_string(options.domain) + " within " +
                    std::to_string(int(std::lround(r.round_trip_ms))) + " ms (request " + it->first + ")";
        late.emplace_back(std::move(it->second.done), std::move(r));
        it = pending.erase(it);
      }
      for (auto it = pending_enrolments.begin(); it != pending_enrolments.end();) {
        if (it->second.expires > now) {
          ++it;
          continue;
        }
        late_enrolments.emplace_back(std::move(it->second.promise),
                                     enrolmentFailure(ReplyStatus::Timeout,
                                                      "no enrolment reply from objrec-service within the timeout (request " +
                                                          it->first + "); the change may still be applied: check the catalogue"));
        it = pending_enrolments.erase(it);
      }
    }
    for (auto& [done, r] : late) done(std::move(r));
    for (auto& [p, r] : late_enrolments) p.set_value(std::move(r));
  }

  template <class Pred>
  bool waitFor(Pred pred, milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex);
    return matched_cv.wait_for(lock, timeout, [&] { return pred() || stopping; }) && !stopping;
  }

  std::string noServiceMessage(milliseconds waited) const {
    return "no objrec-service found on domain " + std::to_string(options.domain) + " within " +
           std::to_string(waited.count()) + " ms" +
           (options.network_interface.empty() ? "" : " (interface " + options.network_interface + ")");
  }

  std::string nextId() { return client_id + "-" + std::to_string(++counter); }

  // ---- recognition ---------------------------------------------------------------------------------------

  void send(const PointCloud2Buffer& cloud, const RequestOptions& options_in, milliseconds timeout,
            std::function<void(RecognitionReply)> done) {
    sendRequest(
        cloud.frame_id,
        [&](dds::RecognitionRequestMsg& msg, dds::Arena& arena) {
          msg.input_kind = objrec_msg_dds__InputKind_Constants_POINT_CLOUD;
          dds::fillCloud(msg.cloud, cloud, msg.header, arena);
        },
        options_in, timeout, std::move(done));
  }

  /// Sends one request whose input `fill` writes into the message (before anything is sent: if it throws, the
  /// request was not sent and `done` not called).
  void sendRequest(const std::string& frame_id, const std::function<void(dds::RecognitionRequestMsg&, dds::Arena&)>& fill,
                   const RequestOptions& options_in, milliseconds timeout, std::function<void(RecognitionReply)> done,
                   bool image = false) {
    const auto t0 = Clock::now();
    const auto end = t0 + timeout;
    RecognitionReply fail;
    fail.request_id = nextId();
    if (!recognition_refused.empty()) {
      fail.status = ReplyStatus::NotPermitted;
      fail.message = recognition_refused;
      done(std::move(fail));
      return;
    }
    if (image && !image_refused.empty()) {
      fail.status = ReplyStatus::NotPermitted;
      fail.message = image_refused;
      done(std::move(fail));
      return;
    }
    const milliseconds discovery = std::min(options.discovery_timeout, timeout);
    if (!waitFor([&] { return image ? imageServicePresent() : servicePresent(); }, discovery)) {
      fail.status = ReplyStatus::NoService;
      fail.message = noServiceMessage(discovery);
      done(std::move(fail));
      return;
    }
    // The deadline on the wire: the caller's, or else the timeout (nobody will read a later answer).
    std::int64_t deadline_ms = std::chrono::duration_cast<milliseconds>(end - Clock::now()).count();
    if (options_in.deadline) {
      const double left = std::chrono::duration<double, std::milli>(*options_in.deadline - Clock::now()).count();
      if (left <= 0) {
        fail.status = ReplyStatus::DeadlineExceeded;
        fail.message = "the request's deadline passed before it could be sent";
        done(std::move(fail));
        return;
      }
      deadline_ms = std::int64_t(std::ceil(left));
    }
    deadline_ms = std::max<std::int64_t>(1, std::min<std::int64_t>(deadline_ms, std::numeric_limits<std::uint32_t>::max()));

    std::vector<std::string> shards;
    if (member_reader) {
      std::lock_guard<std::mutex> lock(mutex);
      shards = shardsToAsk();
    }
    if (!shards.empty() && !image) {  // an IMAGE request needs no objects' views: one instance answers it
      // Every shard's instance, as far as the discovery timeout allows, unless that shard had one before and lost
      // it (then the part is missing at once); a shard still without one is missing.
      const auto left = std::chrono::duration_cast<milliseconds>(t0 + discovery - Clock::now());
      waitFor(
          [&] {
            for (const auto& k : shardsWithoutInstance(shards))
              if (!shards_seen.count(k)) return false;
            return true;
          },
          std::max(left, milliseconds(0)));
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& m : readyMembers()) shards_seen.insert(m.shard);
      }
      sendSharded(fail.request_id, shards, frame_id, fill, options_in, std::uint32_t(deadline_ms), end, std::move(done));
      return;
    }
    dispatch(fail.request_id, "", frame_id, fill, options_in, std::uint32_t(deadline_ms), end, std::move(done), image);
  }

  /// The parts of one request to a sharded database, and what came back of each.
  struct Gather {
    std::mutex mutex;
    std::function<void(RecognitionReply)> done;
    std::string request_id, frame_id;
    std::optional<float> accept_threshold;
    Clock::time_point sent;
    std::vector<std::string> shards;                 // "1/N" .. "N/N"
    std::map<std::string, RecognitionReply> parts;   // by shard
  };

  /// Sends one part of the request per shard (ids <request_id>_s<K>) and hands `done` one merged answer once
  /// every part is answered, failed or timed out.
  void sendSharded(const std::string& request_id, const std::vector<std::string>& shards, const std::string& frame_id,
                   const std::function<void(dds::RecognitionRequestMsg&, dds::Arena&)>& fill, const RequestOptions& options_in,
                   std::uint32_t deadline_ms, Clock::time_point end, std::function<void(RecognitionReply)> done) {
    auto g = std::make_shared<Gather>();
    g->done = std::move(done);
    g->request_id = request_id;
    g->frame_id = frame_id;
    g->accept_threshold = options_in.accept_threshold;
    g->sent = Clock::now();
    g->shards = shards;
    const ShardMergeParams merge = options.shard_merge;
    for (const std::string& shard : shards) {
      const std::string part_id = request_id + "_s" + std::to_string(fleet::parseShard(shard).index);
      dispatch(part_id, shard, frame_id, fill, options_in, deadline_ms, end, [this, g, shard, merge](RecognitionReply r) {
        std::unique_lock<std::mutex> lock(g->mutex);
        g->parts[shard] = std::move(r);
        if (g->parts.size() < g->shards.size()) return;
        lock.unlock();
        finishSharded(*g, merge);
      });
    }
  }

  /// The merged answer of a sharded request (every part has come back).
  void finishSharded(Gather& g, const ShardMergeParams& merge) {
    RecognitionReply r;
    r.request_id = g.request_id;
    r.round_trip_ms = msSince(g.sent);
    r.output.frame_id = g.frame_id;
    std::vector<ShardOutput> answered;
    const RecognitionReply* first_failure = nullptr;
    std::string missing;
    for (const std::string& shard : g.shards) {
      RecognitionReply& part = g.parts.at(shard);
      ShardReply info;
      info.shard = shard;
      {
        std::lock_guard<std::mutex> lock(mutex);
        info.service_id = part_targets.count(part.request_id) ? part_targets[part.request_id] : "";
        part_targets.erase(part.request_id);
      }
      info.status = part.status;
      info.message = part.message;
      info.round_trip_ms = part.round_trip_ms;
      info.service_ms = part.service_ms;
      info.queue_ms = part.queue_ms;
      info.catalogue_version = part.output.catalogue_version;
      r.service_ms = std::max(r.service_ms, part.service_ms);
      r.queue_ms = std::max(r.queue_ms, part.queue_ms);
      r.shards.push_back(info);
      if (part.ok()) {
        answered.push_back({shard, std::move(part.output)});
      } else {
        if (!first_failure) first_failure = &part;
        r.missing_shards.push_back(shard);
        missing += (missing.empty() ? "" : "; ") + std::string("shard ") + shard +
                   (info.service_id.empty() ? "" : " (" + info.service_id + ")") + ": " + toString(part.status) +
                   (part.message.empty() ? "" : ": " + part.message);
      }
    }
    try {
      if (!answered.empty()) r.output = mergeShardOutputs(std::move(answered), merge, g.accept_threshold);
      r.output.frame_id = g.frame_id;
    } catch (const std::exception& e) {
      r.status = ReplyStatus::InternalError;
      r.message = std::string("merging the shards' answers failed: ") + e.what();
      g.done(std::move(r));
      return;
    }
    if (r.missing_shards.empty()) {
      const bool any = std::any_of(r.output.clusters.begin(), r.output.clusters.end(), [](const ClusterResult& c) { return c.valid; });
      r.status = any ? ReplyStatus::Ok : ReplyStatus::NoMatch;
    } else if (r.missing_shards.size() == g.shards.size() &&
               std::all_of(g.shards.begin(), g.shards.end(), [&](const std::string& k) { return g.parts.at(k).status == first_failure->status; })) {
      // Every shard said the same (INVALID_INPUT for a bad cloud, OVERLOADED, ...): that is the answer.
      r.status = first_failure->status;
      r.message = first_failure->message;
    } else {
      r.status = ReplyStatus::Partial;
      r.message = std::to_string(r.missing_shards.size()) + " of " + std::to_string(g.shards.size()) +
                  " shards missing, the answer covers the others only: " + missing;
    }
    g.done(std::move(r));
  }

  /// Sends one request (or one shard's part of it: `shard` non-empty) to the least loaded instance that serves it.
  void dispatch(const std::string& request_id, const std::string& shard, const std::string& frame_id,
                const std::function<void(dds::RecognitionRequestMsg&, dds::Arena&)>& fill, const RequestOptions& options_in,
                std::uint32_t deadline_ms, Clock::time_point end, std::function<void(RecognitionReply)> done,
                bool image = false) {
    RecognitionReply fail;
    fail.request_id = request_id;
    auto out = std::make_shared<Outgoing>();
    dds::Arena& arena = out->arena;
    dds::RecognitionRequestMsg& msg = out->msg;
    msg.request_id = arena.str(fail.request_id);
    msg.client_id = arena.str(client_id);
    msg.header = dds::makeHeader(frame_id, arena);
    fill(msg, arena);
    dds::fillOptions(msg.options, options_in, deadline_ms, arena);
    out->wire_end = Clock::now() + milliseconds(deadline_ms);
    if (member_reader) ownBuffers(msg, arena);  // a resend may come after the caller's buffers are gone
    std::shared_ptr<Target> target;
    bool no_instance = false;  // a shard's part with no live instance of that shard
    {
      std::lock_guard<std::mutex> lock(mutex);
      Pending p;
      p.image = image;
      p.sent = Clock::now();
      p.expires = std::max(end, p.sent) + kReplyGrace;
      // The least loaded instance that can be addressed; none (a service that predates addressing): the
      // unaddressed path, as before.
      const std::vector<fleet::Member> ready = readyMembers(shard, false);
      std::map<std::string, int> outstanding;
      for (const auto& [id, q] : pending) ++outstanding[q.target];
      p.shard = shard;
      if (auto id = fleet::pickMember(ready, outstanding, {}, client_id)) {
        target = targets[*id];
        p.target = *id;
        p.tried.insert(*id);
        if (!shard.empty()) part_targets[request_id] = *id;
        if (options.fleet.resend_after.count() > 0) p.resend_at = Clock::now() + options.fleet.resend_after;
      } else if (!shard.empty()) {
        // No live instance serves this shard: the part is missing, the others still go out.
        fail.status = ReplyStatus::NoService;
        fail.message = "no live instance serves shard " + shard;
        no_instance = true;
      } else {
        p.holder = unaddressedHolder();
      }
      // Kept for a resend (its buffers are owned when the client follows the fleet), addressed or not.
      if (member_reader) p.out = out;
      if (!no_instance) {
        p.done = std::move(done);
        pending[fail.request_id] = std::move(p);
      }
    }
    if (no_instance) {
      done(std::move(fail));
      return;
    }
    try {
      writeRequest(*out, target ? target->writer : request_writer);
    } catch (const dds::DdsError& e) {
      std::function<void(RecognitionReply)> d;
      {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = pending.find(fail.request_id);
        if (it == pending.end()) return;  // answered meanwhile (cannot really happen before the write)
        d = std::move(it->second.done);
        pending.erase(it);
      }
      fail.status = e.retcode() == DDS_RETCODE_TIMEOUT ? ReplyStatus::Overloaded : ReplyStatus::InternalError;
      fail.message = e.retcode() == DDS_RETCODE_TIMEOUT
                         ? "objrec-service did not take the request (its reader is full); retry later"
                         : std::string("sending the request failed: ") + e.what();
      d(std::move(fail));
    }
  }

  /// Makes `msg` own copies of the buffers the fill functions point at the caller's data (cloud, images).
  static void ownBuffers(dds::RecognitionRequestMsg& msg, dds::Arena& arena) {
    auto own = [&](auto& seq) {
      if (seq._length == 0 || !seq._buffer) return;
      auto* copy = arena.array<std::uint8_t>(seq._length);
      std::memcpy(copy, seq._buffer, seq._length);
      dds::setSequence(seq, copy, seq._length);
    };
    own(msg.cloud.data);
    for (std::uint32_t i = 0; i < msg.images._length; ++i) own(msg.images._buffer[i].data);
  }

  // ---- enrolment -----------------------------------------------------------------------------------------

  EnrolmentReply enrol(dds::EnrolmentRequestMsg& msg, dds::Arena& arena, milliseconds timeout) {
    if (!enrolment_refused.empty()) return enrolmentFailure(ReplyStatus::NotPermitted, enrolment_refused);
    const milliseconds discovery = std::min(options.discovery_timeout, timeout);
    if (!waitFor([&] { return enrolmentPresent(); }, discovery))
      return enrolmentFailure(ReplyStatus::NoService, noServiceMessage(discovery));
    const std::string id = nextId();
    msg.request_id = arena.str(id);
    msg.client_id = arena.str(client_id);
    std::future<EnrolmentReply> f;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto& p = pending_enrolments[id];
      p.expires = Clock::now() + timeout;
      f = p.promise.get_future();
    }
    try {
      enrolment_writer.write(msg);
    } catch (const dds::DdsError& e) {
      std::lock_guard<std::mutex> lock(mutex);
      pending_enrolments.erase(id);
      return enrolmentFailure(ReplyStatus::InternalError, std::string("sending the enrolment request failed: ") + e.what());
    }
    return f.get();  // the client thread completes it: reply, timeout or service lost
  }

  // ---- catalogue and status ------------------------------------------------------------------------------

  void ensureInfoReaders(milliseconds wait) {
    std::unique_lock<std::mutex> lock(lazy_mutex);
    if (catalogue_reader) return;
    catalogue_topic = dds::Topic<dds::CatalogueMsg>(participant, dds::topics::kCatalogue);
    status_topic = dds::Topic<dds::ServiceStatusMsg>(participant, dds::topics::kStatus);
    dds::Qos cq, sq;
    dds::topics::catalogueQos(cq);
    dds::topics::statusQos(sq);
    catalogue_reader = dds::Reader<dds::CatalogueMsg>(participant, catalogue_topic, cq);
    status_reader = dds::Reader<dds::ServiceStatusMsg>(participant, status_topic, sq);
    // Transient-local history arrives shortly after the match. The service's status (transient-local as well)
    // says how many objects it has, so wait until that many have arrived; without a status, until the count
    // stayed the same for a while.
    const auto end = Clock::now() + wait;
    while (Clock::now() < end && catalogue_reader.matched().current == 0) std::this_thread::sleep_for(milliseconds(5));
    std::size_t last = std::size_t(-1);
    int stable = 0;
    while (Clock::now() < end) {
      const std::size_t n = readCatalogue().size();
      const std::optional<ServiceStatusInfo> st = readStatus();
      if (st && n == st->objects) break;
      stable = (n == last) ? stable + 1 : 0;
      if (!st && stable >= 10 && catalogue_reader.matched().current > 0) break;
      last = n;
      std::this_thread::sleep_for(milliseconds(20));
    }
  }

  /// The latest status sample, if one arrived.
  std::optional<ServiceStatusInfo> readStatus() {
    void* buf[1] = {nullptr};
    dds_sample_info_t info;
    const dds_return_t n = dds::check(dds_read(status_reader.get(), buf, &info, 1, 1), "dds_read", dds::topics::kStatus);
    if (n <= 0) return std::nullopt;
    std::optional<ServiceStatusInfo> out;
    if (info.valid_data) out = dds::statusFromWire(*static_cast<const dds::ServiceStatusMsg*>(buf[0]));
    dds::check(dds_return_loan(status_reader.get(), buf, n), "dds_return_loan", dds::topics::kStatus);
    return out;
  }

  std::vector<CatalogueEntry> readCatalogue() {
    std::vector<CatalogueEntry> out;
    constexpr int kMax = 1024;
    std::vector<void*> buf(kMax, nullptr);
    std::vector<dds_sample_info_t> info(kMax);
    const dds_return_t n =
        dds::check(dds_read(catalogue_reader.get(), buf.data(), info.data(), kMax, kMax), "dds_read", dds::topics::kCatalogue);
    for (int i = 0; i < n; ++i) {
      if (!info[std::size_t(i)].valid_data || info[std::size_t(i)].instance_state == DDS_IST_NOT_ALIVE_DISPOSED) continue;
      const auto* m = static_cast<const dds::CatalogueMsg*>(buf[std::size_t(i)]);
      CatalogueEntry e;
      e.object = dds::str(m->object);
      e.catalogue_version = m->catalogue_version;
      e.total_points = std::size_t(m->total_points);
      e.created_at = dds::str(m->created_at);
      for (std::uint32_t k = 0; k < m->views._length; ++k) {
        const auto& v = m->views._buffer[k];
        e.views.push_back({v.id, dds::str(v.name), std::size_t(v.points), v.frames, dds::str(v.added_at)});
      }
      out.push_back(std::move(e));
    }
    if (n > 0) dds::check(dds_return_loan(catalogue_reader.get(), buf.data(), n), "dds_return_loan", dds::topics::kCatalogue);
    std::sort(out.begin(), out.end(), [](const CatalogueEntry& a, const CatalogueEntry& b) { return a.object < b.object; });
    return out;
  }
};

// ---- Client ------------------------------------------------------------------------------------------------

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Client::~Client() = default;

const std::string& Client::clientId() const { return impl_->client_id; }

std::vector<InstanceInfo> Client::instances() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<InstanceInfo> out;
  for (const auto& m : impl_->members.live())
    out.push_back({m.service_id, m.workers, m.queue_depth, m.in_flight, m.catalogue_version, impl_->targetReady(m.service_id),
                   impl_->shardOf(m.service_id)});
  return out;
}

FleetClientOptions fleetOptionsFromConfig(const std::string& config_path) {
  const dds::fleet::FleetParams p = dds::chooseFleetParams(config_path);
  FleetClientOptions o;
  o.member_timeout = milliseconds(p.member_timeout_ms);
  o.resend_after = milliseconds(p.resend_after_ms);
  o.max_attempts = p.max_attempts;
  return o;
}
int Client::domain() const { return impl_->options.domain; }

bool Client::waitForService(milliseconds timeout) {
  return impl_->waitFor([&] { return impl_->servicePresent(); }, timeout);
}

void Client::recognizeAsync(const PointCloud2Buffer& cloud, const RequestOptions& options, milliseconds timeout,
                            std::function<void(RecognitionReply)> done) {
  try {
    impl_->send(cloud, options, timeout, std::move(done));
  } catch (const std::exception& e) {
    // Building the request failed (out of memory, a DDS error before the write): still one answer.
    RecognitionReply r;
    r.status = ReplyStatus::InternalError;
    r.message = std::string("objrec::Client: ") + e.what();
    if (done) done(std::move(r));
  }
}

void Client::recognizeAsync(const PointCloud& cloud, const RequestOptions& options, milliseconds timeout,
                            std::function<void(RecognitionReply)> done) {
  recognizeAsync(toPointCloud2(cloud), options, timeout, std::move(done));
}

std::future<RecognitionReply> Client::recognizeAsync(const PointCloud2Buffer& cloud, const RequestOptions& options,
                                                     milliseconds timeout) {
  auto promise = std::make_shared<std::promise<RecognitionReply>>();
  auto future = promise->get_future();
  recognizeAsync(cloud, options, timeout, [promise](RecognitionReply r) { promise->set_value(std::move(r)); });
  return future;
}

std::future<RecognitionReply> Client::recognizeAsync(const PointCloud& cloud, const RequestOptions& options,
                                                     milliseconds timeout) {
  return recognizeAsync(toPointCloud2(cloud), options, timeout);
}

RecognitionReply Client::recognize(const PointCloud2Buffer& cloud, const RequestOptions& options, milliseconds timeout) {
  return recognizeAsync(cloud, options, timeout).get();
}

RecognitionReply Client::recognize(const PointCloud& cloud, const RequestOptions& options, milliseconds timeout) {
  return recognizeAsync(toPointCloud2(cloud), options, timeout).get();
}

namespace {
// A header like the request's, naming `frame_id` (strings in `arena`).
dds::HeaderMsg headerFor(const dds::HeaderMsg& request, const std::string& frame_id, dds::Arena& arena) {
  dds::HeaderMsg h = request;
  h.frame_id = arena.str(frame_id);
  return h;
}

// One answer for a request that could not be built (an empty image, a bad encoding): nothing was sent.
RecognitionReply unsent(const std::exception& e) {
  RecognitionReply r;
  const auto* oe = dynamic_cast<const Error*>(&e);
  r.status = oe && oe->code() == ErrorCode::InvalidInput ? ReplyStatus::InvalidInput : ReplyStatus::InternalError;
  r.message = std::string("objrec::Client: ") + e.what();
  return r;
}
}  // namespace

RecognitionReply Client::recognizeStereo(const stereo::Image& left, const stereo::Image& right, const stereo::CameraInfo& left_info,
                                         const stereo::CameraInfo& right_info, const RequestOptions& options, milliseconds timeout) {
  auto promise = std::make_shared<std::promise<RecognitionReply>>();
  auto future = promise->get_future();
  try {
    impl_->sendRequest(
        left_info.frame_id,
        [&](dds::RecognitionRequestMsg& msg, dds::Arena& arena) {
          msg.input_kind = objrec_msg_dds__InputKind_Constants_STEREO;
          auto* images = arena.array<dds::ImageMsg>(2);
          dds::fillImage(images[0], left, headerFor(msg.header, left_info.frame_id, arena), arena);
          dds::fillImage(images[1], right, headerFor(msg.header, right_info.frame_id, arena), arena);
          dds::setSequence(msg.images, images, 2);
          auto* infos = arena.array<dds::CameraInfoMsg>(2);
          dds::fillCameraInfo(infos[0], left_info, headerFor(msg.header, left_info.frame_id, arena), arena);
          dds::fillCameraInfo(infos[1], right_info, headerFor(msg.header, right_info.frame_id, arena), arena);
          dds::setSequence(msg.camera_infos, infos, 2);
        },
        options, timeout, [promise](RecognitionReply r) { promise->set_value(std::move(r)); });
  } catch (const std::exception& e) {
    return unsent(e);
  }
  return future.get();
}

RecognitionReply Client::recognizeDepth(const stereo::Image& depth, const stereo::CameraInfo& info, const stereo::Image& image,
                                        const RequestOptions& options, milliseconds timeout) {
  auto promise = std::make_shared<std::promise<RecognitionReply>>();
  auto future = promise->get_future();
  try {
    impl_->sendRequest(
        info.frame_id,
        [&](dds::RecognitionRequestMsg& msg, dds::Arena& arena) {
          msg.input_kind = objrec_msg_dds__InputKind_Constants_DEPTH;
          const std::size_t n = image.empty() ? 1 : 2;
          auto* images = arena.array<dds::ImageMsg>(n);
          const dds::HeaderMsg h = headerFor(msg.header, info.frame_id, arena);
          dds::fillImage(images[0], depth, h, arena);
          if (n == 2) dds::fillImage(images[1], image, h, arena);
          dds::setSequence(msg.images, images, n);
          auto* infos = arena.array<dds::CameraInfoMsg>(1);
          dds::fillCameraInfo(infos[0], info, h, arena);
          dds::setSequence(msg.camera_infos, infos, 1);
        },
        options, timeout, [promise](RecognitionReply r) { promise->set_value(std::move(r)); });
  } catch (const std::exception& e) {
    return unsent(e);
  }
  return future.get();
}

ImageReply Client::recognizeImage(const stereo::Image& image, const std::optional<stereo::CameraInfo>& camera,
                                  const RequestOptions& options, milliseconds timeout) {
  auto promise = std::make_shared<std::promise<RecognitionReply>>();
  auto future = promise->get_future();
  const std::string frame_id = camera ? camera->frame_id : std::string();
  try {
    impl_->sendRequest(
        frame_id,
        [&](dds::RecognitionRequestMsg& msg, dds::Arena& arena) {
          msg.input_kind = objrec_msg_dds__InputKind_Constants_IMAGE;
          auto* images = arena.array<dds::ImageMsg>(1);
          dds::fillImage(images[0], image, msg.header, arena);
          dds::setSequence(msg.images, images, 1);
          if (camera) {
            auto* infos = arena.array<dds::CameraInfoMsg>(1);
            dds::fillCameraInfo(infos[0], *camera, msg.header, arena);
            dds::setSequence(msg.camera_infos, infos, 1);
          }
        },
        options, timeout, [promise](RecognitionReply r) { promise->set_value(std::move(r)); }, true);
  } catch (const std::exception& e) {
    const RecognitionReply u = unsent(e);
    ImageReply r;
    r.status = u.status;
    r.message = u.message;
    return r;
  }
  RecognitionReply r = future.get();
  // The image part when it came; otherwise (no service, timeout, a service that answered on the result topic)
  // the call's status and message.
  ImageReply out = r.left_detections_2d ? std::move(*r.left_detections_2d) : ImageReply{};
  if (!r.left_detections_2d) {
    out.status = r.status;
    out.message = r.message;
    out.service_ms = r.service_ms;
    out.queue_ms = r.queue_ms;
  }
  out.request_id = r.request_id;
  out.round_trip_ms = r.round_trip_ms;
  return out;
}

EnrolmentReply Client::addView(const std::string& object, const std::string& view, const std::vector<PointCloud>& frames,
                               const AddViewOptions& options, milliseconds timeout) {
  dds::Arena arena;
  dds::EnrolmentRequestMsg msg{};
  msg.operation = objrec_msg_dds__EnrolmentOp_Constants_ADD_VIEW;
  msg.object = arena.str(object);
  msg.view = arena.str(view);
  std::vector<PointCloud2Buffer> buffers;
  buffers.reserve(frames.size());
  for (const auto& f : frames) buffers.push_back(toPointCloud2(f));
  auto* msgs = arena.array<dds::PointCloud2Msg>(buffers.size());
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    const dds::HeaderMsg h = dds::makeHeader(buffers[i].frame_id, arena);
    dds::fillCloud(msgs[i], buffers[i], h, arena);
  }
  dds::setSequence(msg.frames, msgs, buffers.size());
  // As the Enroller does for files: without a viewpoint, the first frame with a plausible sensor origin gives it
  // (the PointCloud2 layout cannot carry a PCD VIEWPOINT).
  std::optional<Eigen::Vector3f> viewpoint = options.viewpoint;
  for (std::size_t i = 0; !viewpoint && i < frames.size(); ++i) {
    const Eigen::Vector3f v = viewpointOf(frames[i]);
    if (v.allFinite()) viewpoint = v;
  }
  if (viewpoint) {
    msg.has_viewpoint = true;
    msg.viewpoint = {viewpoint->x(), viewpoint->y(), viewpoint->z()};
  }
  msg.replace = options.replace;
  msg.register_view = options.register_view;
  msg.source = arena.str(options.source);
  msg.dataset_dir = arena.str("");
  return impl_->enrol(msg, arena, timeout);
}

EnrolmentReply Client::removeView(const std::string& object, const std::string& view, milliseconds timeout) {
  dds::Arena arena;
  dds::EnrolmentRequestMsg msg{};
  msg.operation = objrec_msg_dds__EnrolmentOp_Constants_REMOVE_VIEW;
  msg.object = arena.str(object);
  msg.view = arena.str(view);
  msg.source = arena.str("");
  msg.dataset_dir = arena.str("");
  return impl_->enrol(msg, arena, timeout);
}

EnrolmentReply Client::removeObject(const std::string& object, milliseconds timeout) {
  dds::Arena arena;
  dds::EnrolmentRequestMsg msg{};
  msg.operation = objrec_msg_dds__EnrolmentOp_Constants_REMOVE_OBJECT;
  msg.object = arena.str(object);
  msg.view = arena.str("");
  msg.source = arena.str("");
  msg.dataset_dir = arena.str("");
  return impl_->enrol(msg, arena, timeout);
}

EnrolmentReply Client::importDataset(const std::string& dir, const ImportDatasetOptions& options, milliseconds timeout) {
  dds::Arena arena;
  dds::EnrolmentRequestMsg msg{};
  msg.operation = objrec_msg_dds__EnrolmentOp_Constants_IMPORT_DATASET;
  msg.object = arena.str("");
  msg.view = arena.str("");
  msg.source = arena.str("");
  msg.dataset_dir = arena.str(dir);
  msg.replace = options.replace;
  msg.stop_on_error = options.stop_on_error;
  msg.jobs = options.jobs;
  return impl_->enrol(msg, arena, timeout);
}

std::vector<CatalogueEntry> Client::catalogue(milliseconds wait) {
  try {
    impl_->ensureInfoReaders(wait);
    return impl_->readCatalogue();
  } catch (const std::exception& e) {
    spdlog::error("objrec::Client::catalogue: {}", e.what());
    return {};
  }
}

std::optional<ServiceStatusInfo> Client::status(milliseconds wait) {
  try {
    impl_->ensureInfoReaders(std::min(wait, milliseconds(1000)));
    const auto end = Clock::now() + wait;
    for (;;) {
      if (auto s = impl_->readStatus()) return s;
      if (Clock::now() >= end) return std::nullopt;
      std::this_thread::sleep_for(milliseconds(20));
    }
  } catch (const std::exception& e) {
    spdlog::error("objrec::Client::status: {}", e.what());
    return std::nullopt;
  }
}

}  // namespace objrec
