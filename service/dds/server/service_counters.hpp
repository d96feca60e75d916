// What the service counts for objrec/status (ServiceStatus_): the answers by outcome, the ROS 2 inputs, the
// requests running, and the latency of the answered ones. Thread-safe: the workers count, the dispatcher reads.
#pragma once

#include "latency_stats.hpp"

#include "objrec/dds/types.hpp"

#include <atomic>
#include <cstdint>

namespace objrec::service {

struct ServiceCounters {
  std::atomic<std::uint64_t> served{0}, failed{0}, overloaded{0}, deadline_exceeded{0}, invalid_input{0}, ros_clouds{0},
      ros_image_sets{0}, ros_image_sets_dropped{0};
  std::atomic<std::uint32_t> in_flight{0};
  LatencyStats latency;  ///< service_ms of the OK / NO_MATCH answers [ms]

  /// One answer to a request: served when it is OK / NO_MATCH and was `sent`, failed otherwise; OVERLOADED,
  /// DEADLINE_EXCEEDED and INVALID_INPUT are counted apart as well, and an OK / NO_MATCH answer's `service_ms`
  /// goes into the latency.
  void countAnswer(dds::WireStatus status, bool sent, double service_ms) {
    const bool ok = status == dds::WireStatus::Ok || status == dds::WireStatus::NoMatch;
    (ok && sent ? served : failed)++;
    if (status == dds::WireStatus::Overloaded) ++overloaded;
    if (status == dds::WireStatus::DeadlineExceeded) ++deadline_exceeded;
    if (status == dds::WireStatus::InvalidInput) ++invalid_input;
    if (ok) latency.add(service_ms);
  }
};

}  // namespace objrec::service
