#include "request_intake.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/topics.hpp"

#include <spdlog/spdlog.h>

namespace objrec::service {

RequestIntake::RequestIntake(const dds::Participant& participant, const dds::Topic<dds::RecognitionRequestMsg>& topic,
                             const std::string& partition, std::size_t dedup_window, dds::WaitSet& waitset,
                             dds_attach_t tag)
    : participant_(&participant), topic_(&topic), waitset_(&waitset), tag_(tag), seen_(dedup_window) {
  try {
    subscriber_ = dds::makeSubscriber(participant, partition);
    dds::Qos q;
    dds::topics::requestReaderQos(q);
    addressed_reader_ = dds::Reader<dds::RecognitionRequestMsg>(subscriber_.get(), topic, q);
  } catch (const dds::DdsError& e) {
    if (e.retcode() != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) throw;
    // Permissions made before the fleet allow the default partition only: serve that, as before.
    spdlog::warn("event=no_instance_partition partition={}: the DDS Security permissions do not allow it (re-make them "
                 "with scripts/make-security.sh); serving the unaddressed path only",
                 partition);
    subscriber_.reset();
    return;
  }
  attach(addressed_reader_, addressed_condition_);
}

void RequestIntake::attach(const dds::Reader<dds::RecognitionRequestMsg>& reader, dds::ReadCondition& condition) {
  condition = dds::ReadCondition(reader.get(), topic_->name());
  waitset_->attach(condition.get(), tag_, topic_->name());
}

void RequestIntake::serveDefaultPath(bool on) {
  if (on == servesDefaultPath() || !participant_) return;
  if (on) {
    dds::Qos q;
    dds::topics::requestReaderQos(q);
    default_reader_ = dds::Reader<dds::RecognitionRequestMsg>(participant_->get(), *topic_, q);  // default partition
    attach(default_reader_, default_condition_);
  } else {
    waitset_->detach(default_condition_.get(), topic_->name());
    default_condition_ = dds::ReadCondition();
    default_reader_ = {};
  }
}

bool RequestIntake::take(dds::Sample<dds::RecognitionRequestMsg>& out) {
  for (auto* reader : {&addressed_reader_, &default_reader_}) {
    while (*reader && reader->takeValid(out)) {
      if (seen_.firstTime(dds::str(out->client_id), dds::str(out->request_id))) return true;
      ++duplicates_;
      spdlog::info("event=duplicate request_id={} client_id={}: seen before, answered once",
                   dds::str(out->request_id), dds::str(out->client_id));
    }
  }
  return false;
}

void RequestIntake::detach() {
  // Deleting a condition detaches it from the waitset.
  addressed_condition_ = dds::ReadCondition();
  default_condition_ = dds::ReadCondition();
}

void RequestIntake::close() {
  detach();
  addressed_reader_ = {};
  default_reader_ = {};
  subscriber_.reset();
}

}  // namespace objrec::service
