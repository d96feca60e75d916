#include "membership.hpp"

#include "objrec/dds/topics.hpp"

#include <spdlog/spdlog.h>

#include <set>

namespace objrec::service {

namespace fleet = dds::fleet;

Membership::Membership(const dds::Participant& participant, std::string service_id, fleet::FleetParams params,
                       Clock::time_point started)
    : id_(std::move(service_id)), params_(params), started_(started), shard_(fleet::parseShard(params.shard)) {
  topic_ = dds::Topic<dds::ServiceStatusMsg>(participant, dds::topics::kStatus, dds::TopicEncoding::Xcdr1Only);
  dds::Qos q;
  dds::topics::statusQos(q);
  writer_ = dds::Writer<dds::ServiceStatusMsg>(participant, topic_, q);
  // KEEP_LAST 1 of a keyless topic would keep one status of all instances together: every sample is taken as
  // it arrives instead, so a reader history of a few samples is enough.
  dds::Qos rq;
  rq.reliable().transientLocal().keepLast(16).resourceLimits(16, 1, 16).xcdr1Only();
  reader_ = dds::Reader<dds::ServiceStatusMsg>(participant, topic_, rq);
  member_topic_ = dds::Topic<dds::ServiceMemberMsg>(participant, dds::topics::kMember);
  dds::Qos mq;
  dds::topics::memberQos(mq);
  member_writer_ = dds::Writer<dds::ServiceMemberMsg>(participant, member_topic_, mq);
  member_reader_ = dds::Reader<dds::ServiceMemberMsg>(participant, member_topic_, mq);
}

std::string Membership::requestPartition() const {
  return shard_.sharded() ? fleet::shardPartition(shard_, id_) : fleet::instancePartition(id_);
}

void Membership::announce(dds::Arena& arena) const {
  dds::ServiceMemberMsg m{};
  m.service_id = arena.str(id_);
  m.shard_index = shard_.index;
  m.shard_count = shard_.count;
  m.request_partition = arena.str(requestPartition());
  member_writer_.write(m);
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
  dds::Sample<dds::ServiceStatusMsg> s;
  dds_sample_info_t info;
  while (reader_.takeValid(s, &info)) {
    fleet::Member m = fleet::memberOf(dds::statusFromWire(*s), std::int64_t(info.publication_handle), now);
    if (!table_.has(m.service_id)) spdlog::info("event=member_joined service_id={}", m.service_id);
    table_.update(std::move(m));
  }
  {
    dds::Sample<dds::ServiceMemberMsg> m;
    while (member_reader_.takeValid(m)) {
      const std::string id = dds::str(m->service_id);
      if (m->shard_count > 0 && sharded_.insert(id).second)
        spdlog::info("event=member_shard service_id={} shard={}/{}", id, m->shard_index, m->shard_count);
    }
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
  // A member silent past takeover_ms stays in the table (clients still list it) but no longer holds the paths.
  std::set<std::string> silent;
  for (const auto& m : table_.live()) {
    if (m.service_id == id_ || heardRecently(m, now)) continue;
    silent.insert(m.service_id);
    if (!silent_.count(m.service_id))
      spdlog::warn("event=member_silent service_id={} for_ms={:.0f}", m.service_id,
                   std::chrono::duration<double, std::milli>(now - m.seen).count());
  }
  silent_ = std::move(silent);
  // Against the last state logged: the end of the join wait changes it with no status arriving.
  const bool serving = servesDefaultPath(now);
  if (serving != serving_)
    spdlog::info("event=default_path service_id={} serving={} members={} (objrec/request unaddressed, ROS 2 topics)",
                 id_, serving ? "yes" : "no", table_.size());
  serving_ = serving;
}

bool Membership::servesDefaultPath(Clock::time_point now) const {
  if (joining(now) || shard_.sharded()) return false;
  std::vector<std::string> ids = {id_};
  for (const auto& m : table_.live())
    if (m.service_id != id_ && heardRecently(m, now) && !stillJoining(m, now) && !sharded_.count(m.service_id))
      ids.push_back(m.service_id);
  return fleet::defaultPathHolder(ids) == id_;
}

bool Membership::alone(Clock::time_point now) const {
  for (const auto& m : table_.live())
    if (m.service_id != id_ && heardRecently(m, now)) return false;
  return true;
}

void Membership::close() {
  member_reader_ = {};
  member_writer_ = {};  // disposes this instance's objrec/member sample
  member_topic_ = {};
  reader_ = {};
  writer_ = {};
  topic_ = {};
}

}  // namespace objrec::service
