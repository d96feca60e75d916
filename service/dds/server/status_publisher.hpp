// objrec/status: this instance's ServiceStatus_ -- its load, what it answered, its latency, the catalogue version
// it serves, its uptime --, published through Membership, which adds the id and the stamp and owns the writer.
// Dispatcher thread (and shutdown).
#pragma once

#include "latency_stats.hpp"
#include "membership.hpp"
#include "model_store.hpp"
#include "service_counters.hpp"

#include <cstdint>

namespace objrec::service {

class StatusPublisher {
 public:
  /// What the status says about the instance's work right now.
  struct Load {
    std::uint32_t workers = 0, queue_capacity = 0, queue_depth = 0;
    std::uint32_t clients = 0;  ///< recognition clients with a reply writer
  };

  /// Keeps references to all of these; `started` is when the uptime counts from.
  StatusPublisher(Membership& membership, const ServiceCounters& counters, const ModelStore& store,
                  Clock::time_point started)
      : membership_(membership), counters_(counters), store_(store), started_(started) {}

  /// Publishes one status. Throws dds::DdsError when the write fails.
  void publish(const Load& load) const;

 private:
  Membership& membership_;
  const ServiceCounters& counters_;
  const ModelStore& store_;
  const Clock::time_point started_;
};

}  // namespace objrec::service
