#include "status_publisher.hpp"

#include "objrec/dds/convert.hpp"

namespace objrec::service {

void StatusPublisher::publish(const Load& load) const {
  dds::Arena arena;
  dds::ServiceStatusMsg s{};
  s.workers = load.workers;
  s.queue_capacity = load.queue_capacity;
  s.queue_depth = load.queue_depth;
  s.in_flight = counters_.in_flight.load();
  s.served = counters_.served.load();
  s.failed = counters_.failed.load();
  s.overloaded = counters_.overloaded.load();
  s.deadline_exceeded = counters_.deadline_exceeded.load();
  s.invalid_input = counters_.invalid_input.load();
  s.ros_clouds = counters_.ros_clouds.load();
  s.ros_image_sets = counters_.ros_image_sets.load();
  s.ros_image_sets_dropped = counters_.ros_image_sets_dropped.load();
  const auto p = counters_.latency.percentiles();
  s.latency_p50_ms = p.p50;
  s.latency_p95_ms = p.p95;
  s.latency_p99_ms = p.p99;
  const auto lib = store_.library();
  s.catalogue_version = lib->catalogueVersion();
  s.objects = std::uint32_t(lib->objects().size());
  s.views = std::uint32_t(lib->views().size());
  s.clients = load.clients;
  s.uptime_s = msBetween(started_, Clock::now()) / 1000.0;
  membership_.publish(s, arena);  // with the id and the stamp
}

}  // namespace objrec::service
