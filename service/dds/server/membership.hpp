// The instance's place among the objrec-service instances of its domain (issue 15 section 1): it announces
// itself on objrec/status and follows the others' statuses, so that it knows whether it is the one that serves
// the unaddressed request path and the ROS 2 topics (objrec/dds/fleet.hpp: the live instance with the smallest
// service id, live = heard within fleet.takeover_ms).
//
// A sharded instance (fleet.shard "K/N") announces its shard and request partition on objrec/member, and never
// serves the unaddressed path or the ROS 2 topics: their senders expect an answer from the whole database. The
// others leave the sharded members out when they choose who serves those paths.
//
// Dispatcher thread only.
#pragma once

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/dds/types.hpp"

#include <chrono>
#include <set>
#include <string>
#include <vector>

namespace objrec::service {

class Membership {
 public:
  using Clock = std::chrono::steady_clock;

  Membership() = default;
  /// Creates the status writer and the reader of every instance's status (its own included).
  /// The join wait counts from `started`, the instant the status's uptime_s counts from, so that the others can
  /// tell from it when this instance's join wait ends.
  Membership(const dds::Participant& participant, std::string service_id, dds::fleet::FleetParams params,
             Clock::time_point started);

  /// The shard this instance serves (fleet.shard, parsed), and the partition its request reader is in.
  const dds::fleet::Shard& shard() const { return shard_; }
  std::string requestPartition() const;
  /// Publishes this instance's objrec/member sample (its shard and request partition).
  void announce(dds::Arena& arena) const;

  /// Publishes `status` with this instance's id and the current time filled in.
  void publish(dds::ServiceStatusMsg& status, dds::Arena& arena) const;
  /// Takes the statuses that arrived and forgets the instances gone (writer unmatched, or silent for
  /// fleet.member_timeout_ms).
  void poll(Clock::time_point now);
  /// Whether this instance serves the unaddressed path and the ROS 2 topics now: after fleet.join_wait_ms, when no
  /// instance heard within fleet.takeover_ms and past its own join wait has a smaller service id. A newcomer in its
  /// join wait does not count yet, so the holder serves until the newcomer begins to: the paths pass from one to
  /// the other with no gap.
  bool servesDefaultPath(Clock::time_point now) const;
  /// Still in fleet.join_wait_ms after start (listening for the others before it may serve).
  bool joining(Clock::time_point now) const { return now - started_ < std::chrono::milliseconds(params_.join_wait_ms); }
  /// No other instance heard within fleet.takeover_ms.
  bool alone(Clock::time_point now) const;
  /// The live instances, this one included once its first status came back.
  std::vector<dds::fleet::Member> members() const { return table_.live(); }
  const std::string& serviceId() const { return id_; }
  dds_entity_t statusReader() const { return reader_.get(); }
  /// Deletes the reader (at shutdown; the writer stays until close() so that the last status goes out).
  void closeReader() { reader_ = {}; }
  void close();

 private:
  std::string id_;
  dds::fleet::FleetParams params_;
  Clock::time_point started_{};
  dds::Topic<dds::ServiceStatusMsg> topic_;
  dds::Writer<dds::ServiceStatusMsg> writer_;
  dds::Reader<dds::ServiceStatusMsg> reader_;
  dds::fleet::MemberTable table_;
  dds::fleet::Shard shard_;
  dds::Topic<dds::ServiceMemberMsg> member_topic_;
  dds::Writer<dds::ServiceMemberMsg> member_writer_;
  dds::Reader<dds::ServiceMemberMsg> member_reader_;
  std::set<std::string> sharded_;  // ids of the instances whose objrec/member sample names a shard
  /// Heard within fleet.takeover_ms: the member still holds its share of the paths.
  bool heardRecently(const dds::fleet::Member& m, Clock::time_point now) const {
    return now - m.seen <= std::chrono::milliseconds(params_.takeover_ms);
  }
  /// In its own join wait still: its uptime when it sent its last status, plus the time since.
  bool stillJoining(const dds::fleet::Member& m, Clock::time_point now) const {
    const auto uptime = std::chrono::duration<double>(m.uptime_s) + (now - m.seen);
    return uptime < std::chrono::milliseconds(params_.join_wait_ms);
  }

  bool serving_ = false;          // the role last logged
  std::set<std::string> silent_;  // members past takeover_ms but not yet past member_timeout_ms (logged once)
};

}  // namespace objrec::service
