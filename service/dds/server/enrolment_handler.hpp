// Live enrolment: objrec/enrolment/request -> objrec/enrolment/reply/<client_id>. Requests are taken on the
// dispatcher thread into a bounded queue (OVERLOADED beyond it) and applied one at a time on the enrolment thread
// (the database's one-thread rule, model_store.hpp): the change is committed, the new library swapped into the
// Recognizer before the reply goes out, and the catalogue republished. The same thread reloads the file when an
// operator changed it behind the service's back (ServerOptions::db_poll_period). A sharded instance refuses live
// enrolment (every shard would apply it).
#pragma once

#include "catalogue_publisher.hpp"
#include "latency_stats.hpp"
#include "model_store.hpp"
#include "reply_router.hpp"
#include "server.hpp"
#include "work_queue.hpp"

#include "objrec/dds/dds.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/recognizer.hpp"

#include <string>

namespace objrec::service {

struct EnrolmentJob {
  dds::Sample<dds::EnrolmentRequestMsg> request;
  Clock::time_point received;
};

class EnrolmentHandler {
 public:
  /// Keeps references to all of these.
  EnrolmentHandler(const ServerOptions& options, const RecognitionParams& params, ModelStore& store,
                   Recognizer& recognizer, CataloguePublisher& catalogue, ReplyWriters<dds::EnrolmentReplyMsg>& replies);
  EnrolmentHandler(const EnrolmentHandler&) = delete;
  EnrolmentHandler& operator=(const EnrolmentHandler&) = delete;

  /// Creates the request reader. Throws dds::DdsError.
  void open(const dds::Participant& participant, const dds::Topic<dds::EnrolmentRequestMsg>& topic);
  /// Attaches the reader's condition to `waitset` with `tag`.
  void attach(dds::WaitSet& waitset, dds_attach_t tag);

  /// Dispatcher: takes the requests that arrived into the queue, or answers OVERLOADED when it is full.
  void onRequests();
  /// The enrolment thread: applies and answers the queued requests, polls the file, until close().
  void run();
  /// Wakes run() and ends it; what is still queued waits for answerLeftovers().
  void close() { jobs_.close(); }

  /// Shutdown: answers what is queued and what the reader still holds with OVERLOADED and `message`.
  void answerLeftovers(const std::string& message);
  /// Shutdown: deletes the read condition (nothing more is dispatched; answerLeftovers() still drains the reader).
  void detach() { condition_ = dds::ReadCondition(); }
  /// Shutdown: deletes the reader, so that clients see the service leave.
  void closeReader() { reader_ = {}; }

 private:
  void process(const dds::EnrolmentRequestMsg& req, Clock::time_point received);
  void reply(const dds::EnrolmentRequestMsg& req, dds::WireStatus status, const std::string& message,
             const EnrolmentOutcome* outcome, Clock::time_point received);

  const ServerOptions& options_;
  const RecognitionParams& params_;
  ModelStore& store_;
  Recognizer& recognizer_;
  CataloguePublisher& catalogue_;
  ReplyWriters<dds::EnrolmentReplyMsg>& replies_;
  dds::Reader<dds::EnrolmentRequestMsg> reader_;
  dds::ReadCondition condition_;
  WorkQueue<EnrolmentJob> jobs_{8};
};

}  // namespace objrec::service
