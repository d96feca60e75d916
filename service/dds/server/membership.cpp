#include "membership.hpp"

#include "objrec/dds/topics.hpp"

#include <spdlog/spdlog.h>

#include <set>

namespace objrec::service {

namespace fleet = dds::fleet;

Membership::Membership(const dds::Participant& participant, std::string service_id, fleet::FleetParams params)
    : id_(std::move(service_id)), params_(params), started_(Clock::now()) {
  topic_ = dds::Topic<dds::ServiceStatusMsg>(participant, dds::topics::kStatus, dds::TopicEncoding::Xcdr1Only);
  dds::Qos q;
  dds::topics::statusQos(q);
  writer_ = dds::Writer<dds::ServiceStatusMsg>(participant, topic_, q);
  // KEEP_LAST 1 of a keyless topic would keep one status of all instances together: every sample is taken as
  // it arrives instead, so a reader history of a few samples is enough.
  dds::Qos rq;
  rq.reliable().transientLocal().keepLast(16).resourceLimits(16, 1, 16).xcdr1Only();
  reader_ = dds::Reader<dds::ServiceStatusMsg>(participant, topic_, rq);
}

void Membership::publish(dds::ServiceStatusMsg& s, dds::Arena& arena) const {
  s.service_id = arena.str(id_);
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
  s.stamp.sec = std::int32_t(ns / 1000000000);
  s.stamp.nanosec = std::uint32_t(ns % 1000000000);
  writer_.write(s);
}

void Membership::poll(Clock::time_point now) {
  if (!reader_) return;
  const bool before = servesDefaultPath(now);
  dds::Sample<dds::ServiceStatusMsg> s;
  dds_sample_info_t info;
  while (reader_.takeValid(s, &info)) {
    fleet::Member m;
    m.service_id = dds::str(s->service_id);
    m.workers = s->workers;
    m.queue_capacity = s->queue_capacity;
    m.queue_depth = s->queue_depth;
    m.in_flight = s->in_flight;
    m.catalogue_version = s->catalogue_version;
    m.status_writer = std::int64_t(info.publication_handle);
    m.seen = now;
    if (!table_.has(m.service_id)) spdlog::info("event=member_joined service_id={}", m.service_id);
    table_.update(std::move(m));
  }
  // A writer that left (clean exit) unmatches at once; a killed one only when its lease expires: the timeout.
  dds_instance_handle_t handles[64];
  const dds_return_t n = dds_get_matched_publications(reader_.get(), handles, 64);
  if (n >= 0 && n <= 64) {
    std::set<std::int64_t> alive;
    for (dds_return_t i = 0; i < n; ++i) alive.insert(std::int64_t(handles[i]));
    const auto was = table_.live();
    table_.keepWriters(alive);
    for (const auto& m : was)
      if (!table_.has(m.service_id)) spdlog::info("event=member_left service_id={} why=writer_gone", m.service_id);
  }
  for (const auto& id : table_.expire(now, std::chrono::milliseconds(params_.member_timeout_ms)))
    spdlog::warn("event=member_left service_id={} why=silent_for_{}ms", id, params_.member_timeout_ms);
  const bool after = servesDefaultPath(now);
  if (before != after)
    spdlog::info("event=default_path service_id={} serving={} members={}", id_, after ? "yes" : "no", table_.size());
}

bool Membership::servesDefaultPath(Clock::time_point now) const {
  if (now - started_ < std::chrono::milliseconds(params_.join_wait_ms)) return false;
  std::vector<std::string> ids = {id_};
  for (const auto& m : table_.live()) ids.push_back(m.service_id);
  return fleet::defaultPathHolder(ids) == id_;
}

void Membership::close() {
  reader_ = {};
  writer_ = {};
  topic_ = {};
}

}  // namespace objrec::service
