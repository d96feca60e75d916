// What an objrec-service says about itself on objrec/status (ServiceStatus_), as plain values. No DDS types, so
// that objrec::Client's public header shows it as it is (client.hpp: ServiceStatusInfo).
#pragma once

#include <cstdint>
#include <string>

namespace objrec::dds {

/// One ServiceStatus_ sample (convert.hpp: statusFromWire).
struct ServiceStatus {
  std::string service_id;
  std::uint32_t workers = 0, queue_capacity = 0, queue_depth = 0, in_flight = 0;
  std::uint64_t served = 0, failed = 0, overloaded = 0, deadline_exceeded = 0, invalid_input = 0, ros_clouds = 0;
  std::uint64_t ros_image_sets = 0, ros_image_sets_dropped = 0;  ///< from the ROS 2 image topics
  double latency_p50_ms = 0, latency_p95_ms = 0, latency_p99_ms = 0;
  std::uint64_t catalogue_version = 0;
  std::uint32_t objects = 0, views = 0, clients = 0;
  double uptime_s = 0;
};

}  // namespace objrec::dds
