#include "enrolment_handler.hpp"

#include "enrolment_request.hpp"
#include "wire_failure.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/error.hpp"

#include <spdlog/spdlog.h>

#include <optional>

namespace objrec::service {

using dds::WireStatus;

namespace {

const char* opName(std::uint8_t op) {
  switch (op) {
    case objrec_msg_dds__EnrolmentOp_Constants_ADD_VIEW: return "add_view";
    case objrec_msg_dds__EnrolmentOp_Constants_REMOVE_VIEW: return "remove_view";
    case objrec_msg_dds__EnrolmentOp_Constants_REMOVE_OBJECT: return "remove_object";
    case objrec_msg_dds__EnrolmentOp_Constants_IMPORT_DATASET: return "import_dataset";
  }
  return "unknown";
}

}  // namespace

EnrolmentHandler::EnrolmentHandler(const ServerOptions& options, const RecognitionParams& params, ModelStore& store,
                                   Recognizer& recognizer, CataloguePublisher& catalogue,
                                   ReplyWriters<dds::EnrolmentReplyMsg>& replies)
    : options_(options), params_(params), store_(store), recognizer_(recognizer), catalogue_(catalogue), replies_(replies) {}

void EnrolmentHandler::open(const dds::Participant& participant, const dds::Topic<dds::EnrolmentRequestMsg>& topic) {
  dds::Qos q;
  dds::topics::requestReaderQos(q);
  reader_ = dds::Reader<dds::EnrolmentRequestMsg>(participant, topic, q);
}

void EnrolmentHandler::attach(dds::WaitSet& waitset, dds_attach_t tag) {
  condition_ = dds::ReadCondition(reader_.get(), dds::topics::kEnrolmentRequest);
  waitset.attach(condition_.get(), tag, dds::topics::kEnrolmentRequest);
}

void EnrolmentHandler::onRequests() {
  for (;;) {
    EnrolmentJob job;
    if (!reader_.takeValid(job.request)) return;
    job.received = Clock::now();
    replies_.ensure(dds::str(job.request->client_id));
    if (!jobs_.tryPush(job))
      reply(*job.request, WireStatus::Overloaded,
            "objrec-service has " + std::to_string(jobs_.capacity()) + " enrolment requests waiting already; retry later",
            nullptr, job.received);
  }
}

void EnrolmentHandler::run() {
  auto next_poll = Clock::now() + options_.db_poll_period;
  for (;;) {
    auto job = jobs_.popFor(options_.db_poll_period);
    if (jobs_.closed()) return;
    try {
      if (job) process(*job->request, job->received);
      if (Clock::now() >= next_poll) {
        next_poll = Clock::now() + options_.db_poll_period;
        if (store_.refreshIfChanged()) {
          recognizer_.setLibrary(store_.library());
          catalogue_.publish(store_);
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("event=enrolment_thread_error what=\"{}\"", e.what());
    }
  }
}

void EnrolmentHandler::process(const dds::EnrolmentRequestMsg& req, Clock::time_point received) {
  WireFailure answer{WireStatus::Ok, ""};
  std::optional<EnrolmentOutcome> outcome;
  spdlog::info("event=enrolment request_id={} client_id={} op={} object={} view={} frames={} dataset_dir={}",
               dds::str(req.request_id), dds::str(req.client_id), opName(req.operation), dds::str(req.object),
               dds::str(req.view), req.frames._length, dds::str(req.dataset_dir));
  try {
    if (!options_.fleet.shard.empty())
      // Every shard's instances read the enrolment topic: a change applied here would be applied by each shard.
      throw Error(ErrorCode::InvalidInput,
                  "this instance serves shard " + options_.fleet.shard + " of a split database, which takes no live "
                  "enrolment (every shard would apply it); enrol into the shard file that holds the object with "
                  "objrec-enroll --db FILE (the service reloads the file when it changes)");
    const EnrolmentChange c = toEnrolmentChange(req, params_.input);
    outcome = store_.apply(c);
    // The new library serves every recognition that starts from now on -- before the reply goes out.
    recognizer_.setLibrary(store_.library());
    if (!outcome->imported.errors.empty()) {
      answer.status = dds::enrolmentStatusFor(outcome->imported.errors.front().code);
      answer.message = std::to_string(outcome->imported.errors.size()) + " file(s) failed; first: " +
                       outcome->imported.errors.front().message;
    }
  } catch (...) {
    answer = currentFailure(dds::enrolmentStatusFor);
    recognizer_.setLibrary(store_.library());  // an import stopped half-way may have changed it
  }
  catalogue_.publish(store_);
  reply(req, answer.status, answer.message, outcome ? &*outcome : nullptr, received);
}

void EnrolmentHandler::reply(const dds::EnrolmentRequestMsg& req, WireStatus status, const std::string& message,
                             const EnrolmentOutcome* outcome, Clock::time_point received) {
  dds::Arena arena;
  dds::EnrolmentReplyMsg r{};
  r.request_id = arena.str(dds::str(req.request_id));
  r.client_id = arena.str(dds::str(req.client_id));
  r.status = std::uint8_t(status);
  r.message = arena.str(message);
  r.catalogue_version = store_.library()->catalogueVersion();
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
  const bool sent = replies_.send(dds::str(req.client_id), r);
  spdlog::log(status == WireStatus::Ok ? spdlog::level::info : spdlog::level::warn,
              "event=enrolment_reply request_id={} client_id={} op={} status={} catalogue_version={} seconds={:.2f}{}{}",
              dds::str(req.request_id), dds::str(req.client_id), opName(req.operation), dds::toString(status),
              r.catalogue_version, r.seconds, message.empty() ? "" : " message=\"" + message + "\"",
              sent ? "" : " (not sent: bad client id)");
}

void EnrolmentHandler::answerLeftovers(const std::string& message) {
  for (auto& job : jobs_.drain()) reply(*job.request, WireStatus::Overloaded, message, nullptr, job.received);
  dds::Sample<dds::EnrolmentRequestMsg> req;
  while (reader_ && reader_.takeValid(req)) reply(*req, WireStatus::Overloaded, message, nullptr, Clock::now());
}

}  // namespace objrec::service
