// The ROS 2 node of the points tests (ros2_wire_test, fleet_test): a writer of rt/objrec/points with ROS 2's
// default QoS besides the detections reader, and a PointCloud2 filled as a ROS 2 driver fills it.
#pragma once

#include "support/ros2_detections.hpp"

#include "objrec/cloud.hpp"

#include "sensor_msgs.h"

#include <cstring>
#include <string>
#include <vector>

namespace objrec::itest {

using namespace std::chrono_literals;

/// The ROS 2 node of these tests: a writer of rt/objrec/points besides the detections reader.
class RosNode : public Ros2Participant {
 public:
  explicit RosNode(int domain)
      : Ros2Participant(domain), writer_(writer(sensor_msgs_msg_dds__PointCloud2__desc, "rt/objrec/points")) {}

  /// Waits until the readers and writers of `services` services are matched.
  bool waitForService(std::chrono::milliseconds timeout, std::uint32_t services = 1) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      dds_publication_matched_status_t p;
      CHECK_DDS(dds_get_publication_matched_status(writer_, &p));
      if (p.current_count >= services && readerMatched(services)) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

  void publish(const sensor_msgs_msg_dds__PointCloud2_& msg) { CHECK_DDS(dds_write(writer_, &msg)); }

 private:
  dds_entity_t writer_ = 0;
};

/// A PointCloud2 as a ROS 2 driver fills it: x, y, z float32, point_step 16 (a padding float, as many drivers do).
struct RosCloud {
  std::vector<std::uint8_t> data;
  sensor_msgs_msg_dds__PointField_ fields[3];
  sensor_msgs_msg_dds__PointCloud2_ msg{};
  std::string frame;

  RosCloud(const PointCloud& cloud, const std::string& frame_id, std::int32_t sec, std::uint32_t nanosec) : frame(frame_id) {
    const char* names[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      fields[i].name = const_cast<char*>(names[i]);
      fields[i].offset = std::uint32_t(4 * i);
      fields[i].datatype = 7;  // FLOAT32
      fields[i].count = 1;
    }
    data.resize(cloud.size() * 16);
    for (std::size_t i = 0; i < cloud.size(); ++i) std::memcpy(&data[i * 16], cloud.points[i].data(), 12);
    msg.header.stamp.sec = sec;
    msg.header.stamp.nanosec = nanosec;
    msg.header.frame_id = frame.data();
    msg.height = 1;
    msg.width = std::uint32_t(cloud.size());
    msg.fields._buffer = fields;
    msg.fields._length = msg.fields._maximum = 3;
    msg.fields._release = false;
    msg.is_bigendian = false;
    msg.point_step = 16;
    msg.row_step = 16 * msg.width;
    msg.data._buffer = data.data();
    msg.data._length = msg.data._maximum = std::uint32_t(data.size());
    msg.data._release = false;
    msg.is_dense = true;
  }
};

}  // namespace objrec::itest
