// Several objrec-service instances on one domain (issue 15 section 1): who is there, whom a client sends to, and
// which requests an instance has seen already. Shared by objrec-service and objrec::Client; no DDS entity here.
//
// Addressing: every instance reads objrec/request in its own partition, instancePartition(service_id), so that a
// request written in that partition reaches that instance only (DDS matches a writer only with readers of a
// common partition, and sends to matched readers only). Instances announce themselves on objrec/status
// (ServiceStatus_: service_id, workers, queue_depth, in_flight, catalogue_version); a client keeps a MemberTable
// of them and picks one with pickMember().
//
// The unaddressed path (the default partition, which today's clients write in) and the ROS 2 topics (which have
// no addressing) are served by exactly one live instance: the one with the smallest service_id among the members
// heard within takeover_ms (defaultPathHolder()). One instance on its own is that instance, so it behaves as
// before.
#pragma once

#include "objrec/dds/service_status.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_set>
#include <vector>

namespace objrec::dds::fleet {

using Clock = std::chrono::steady_clock;

/// The `dds.fleet:` section of the config file (dds_config.hpp), read by objrec-service and the clients.
struct FleetParams {
  /// An instance whose last status is older than this is taken for gone (kill -9, a cut link: DDS's own lease
  /// is 10 s). Keep it at 2-3 status periods (objrec-service publishes its status every second).
  int member_timeout_ms = 3000;
  /// objrec-service publishes its status at least this often (also between status periods), so that the other
  /// instances notice its death within takeover_ms.
  int heartbeat_ms = 200;
  /// Service: an instance whose last status is older than this no longer counts for who serves the unaddressed
  /// path and the ROS 2 topics, so that another takes them over (kill -9: under a second). Keep it >= 3
  /// heartbeats; every instance of a fleet needs the same heartbeat_ms.
  int takeover_ms = 700;
  /// A starting instance listens this long for the others' statuses (TRANSIENT_LOCAL, so they arrive on
  /// discovery) before it takes the unaddressed path; alone, it takes it after this delay.
  int join_wait_ms = 1500;
  /// Request ids an instance remembers, per instance: a request resent to an instance that has it already
  /// (the client's resend, or a request that came by both paths) is answered once.
  int dedup_window = 4096;
  /// Client: a request the chosen instance has not answered this long after it was sent is sent to another
  /// instance as well (same request id; the first answer wins). 0 = only when the instance is lost.
  int resend_after_ms = 0;
  /// Client: instances a request is sent to at most (the first included).
  int max_attempts = 3;
  /// Service: the part of a split database this instance serves, "K/N" (1 <= K <= N; `objrec-enroll split` makes
  /// the N files), or "" = the whole database. A sharded instance reads requests in shardPartition() only and never
  /// serves the unaddressed path or the ROS 2 topics (their senders expect a whole answer).
  std::string shard;
};

/// A shard of a database split into `count` parts by object: `index` in 1..count; count 0 = the whole database.
struct Shard {
  std::uint32_t index = 0, count = 0;
  bool sharded() const { return count > 0; }
  /// "K/N", or "" for the whole database.
  std::string str() const;
  bool operator==(const Shard& o) const { return index == o.index && count == o.count; }
  bool operator<(const Shard& o) const { return count != o.count ? count < o.count : index < o.index; }
};
/// Parses "K/N" (1 <= K <= N <= 4096) or ""; throws objrec::Error (InvalidInput) naming the text otherwise.
Shard parseShard(const std::string& text);

/// The partition a sharded instance reads objrec/request in: "objrec.shard.K.of.N." + the id (sanitised as in
/// instancePartition). Distinct from instancePartition, so that a client that does not know the shard yet (or
/// predates shards) never addresses it a request for the whole database.
std::string shardPartition(const Shard& shard, const std::string& service_id);

/// The DDS partition instance `service_id` reads requests in: "objrec.instance." + the id, with any character
/// outside [A-Za-z0-9_.:-] replaced by '_' (a '*' or '?' would be a partition wildcard).
std::string instancePartition(const std::string& service_id);

/// One instance as its last status described it.
struct Member {
  std::string service_id;
  std::uint32_t workers = 0, queue_capacity = 0, queue_depth = 0, in_flight = 0;
  std::uint64_t catalogue_version = 0;
  std::string shard;              ///< "K/N" from its objrec/member sample; "" = the whole database (or not heard yet)
  std::int64_t status_writer = 0; ///< instance handle of its status writer (to drop it when the writer goes)
  Clock::time_point seen{};       ///< when its last status arrived (the receiver's clock)
  double uptime_s = 0;            ///< its uptime when it sent that status (its own clock, from its start)
  /// Requests per worker, waiting or running: (queue_depth + in_flight) / max(1, workers).
  double load() const;
};

/// The member a status describes; `status_writer` and `seen` as in Member.
Member memberOf(const ServiceStatus& status, std::int64_t status_writer, Clock::time_point seen);

/// The live instances, by service id.
class MemberTable {
 public:
  /// A status arrived: adds or refreshes the member (m.seen must be set).
  void update(Member m);
  /// Removes the members whose status writer is not among `alive_writers` (a clean exit unmatches at once).
  void keepWriters(const std::set<std::int64_t>& alive_writers);
  /// Removes the members not heard of for `timeout`; returns their ids.
  std::vector<std::string> expire(Clock::time_point now, std::chrono::milliseconds timeout);
  bool has(const std::string& id) const { return members_.count(id) > 0; }
  const Member* find(const std::string& id) const;
  /// Live members ordered by service id.
  std::vector<Member> live() const;
  std::size_t size() const { return members_.size(); }

 private:
  std::map<std::string, Member> members_;
};

/// The smallest id among `ids` (the instance that serves the unaddressed path); nullopt when empty.
std::optional<std::string> defaultPathHolder(const std::vector<std::string>& ids);

/// The member a client sends to: the lowest load() + outstanding[id] / workers (what this client sent it and
/// is still waiting for, which the instance's last status may not show yet). Ties are broken by a hash of
/// `tie_salt` + id (then by the id): deterministic, and with the client id as salt different clients prefer
/// different instances, so that the clients that read the same (up to a second old) statuses do not all pick the
/// same instance. Members in `exclude` are skipped; nullopt when none is left.
std::optional<std::string> pickMember(const std::vector<Member>& live, const std::map<std::string, int>& outstanding,
                                      const std::set<std::string>& exclude = {}, const std::string& tie_salt = "");

/// The request ids an instance has seen, the last `capacity` of them (oldest forgotten first).
class SeenRequests {
 public:
  explicit SeenRequests(std::size_t capacity) : capacity_(capacity ? capacity : 1) {}
  /// True the first time (client_id, request_id) is seen, false for a repeat within the window.
  bool firstTime(const std::string& client_id, const std::string& request_id);
  std::size_t size() const { return order_.size(); }

 private:
  std::size_t capacity_;
  std::deque<std::string> order_;
  std::unordered_set<std::string> set_;
};

}  // namespace objrec::dds::fleet
