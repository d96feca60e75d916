// The ROS 2 side of the ROS 2 integration tests: a bare ROS 2-style participant (nothing of objrec's DDS layer,
// only the Cyclone C API and the generated vision_msgs types) that reads /objrec/detections; each test adds the
// writers of its input topics.
#pragma once

#include "vision_msgs.h"

#include <dds/dds.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

/// Runs a Cyclone call; a negative return code throws with the call's text.
#define CHECK_DDS(call)                                                                      \
  [&] {                                                                                      \
    const auto rc_ = (call);                                                                 \
    if (rc_ < 0) throw std::runtime_error(std::string(#call) + ": " + dds_strretcode(rc_)); \
    return rc_;                                                                              \
  }()

namespace objrec::itest {

/// A ROS 2-style participant: loopback only (as the service's --interface lo), ROS 2 default QoS, a reader of
/// rt/objrec/detections. Writers made with writer() are deleted with the participant.
class Ros2Participant {
 public:
  explicit Ros2Participant(int domain) {
    const std::string xml =
        "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
        "<AllowMulticast>false</AllowMulticast><MaxMessageSize>65500B</MaxMessageSize></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"
        "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
    domain_ = CHECK_DDS(dds_create_domain(dds_domainid_t(domain), xml.c_str()));
    participant_ = CHECK_DDS(dds_create_participant(dds_domainid_t(domain), nullptr, nullptr));
    qos_ = dds_create_qos();
    dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, 10);
    const dds_entity_t detections = CHECK_DDS(dds_create_topic(
        participant_, &vision_msgs_msg_dds__Detection3DArray__desc, "rt/objrec/detections", nullptr, nullptr));
    reader_ = CHECK_DDS(dds_create_reader(participant_, detections, qos_, nullptr));
  }
  ~Ros2Participant() {
    dds_delete(participant_);
    dds_delete(domain_);
    dds_delete_qos(qos_);
  }
  Ros2Participant(const Ros2Participant&) = delete;
  Ros2Participant& operator=(const Ros2Participant&) = delete;

  /// One detection of a Detection3DArray: its first hypothesis, its box and its own header.
  struct Detection {
    std::string class_id;
    double score = 0;
    Eigen::Vector3d position;
    Eigen::Quaterniond orientation;  ///< as received, not normalised
    Eigen::Vector3d box_size;
    std::int32_t sec = 0;
    std::uint32_t nanosec = 0;
    std::string frame_id;
  };
  struct Array {
    std::int32_t sec = 0;
    std::uint32_t nanosec = 0;
    std::string frame_id;
    std::vector<Detection> detections;
    dds_instance_handle_t writer = 0;  ///< the publishing writer: tells several services apart
  };

  /// The next Detection3DArray (a copy of what is needed), or false after `timeout`.
  bool take(Array& out, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      void* buf[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t n = CHECK_DDS(dds_take(reader_, buf, &info, 1, 1));
      if (n > 0) {
        bool got = false;
        if (info.valid_data) {
          const auto* m = static_cast<const vision_msgs_msg_dds__Detection3DArray_*>(buf[0]);
          out = Array{};
          out.sec = m->header.stamp.sec;
          out.nanosec = m->header.stamp.nanosec;
          out.frame_id = m->header.frame_id ? m->header.frame_id : "";
          out.writer = info.publication_handle;
          for (std::uint32_t i = 0; i < m->detections._length; ++i) {
            const auto& d = m->detections._buffer[i];
            if (d.results._length == 0) continue;
            const auto& h = d.results._buffer[0];
            const auto& p = h.pose.pose;
            out.detections.push_back({h.hypothesis.class_id ? h.hypothesis.class_id : "", h.hypothesis.score,
                                      {p.position.x, p.position.y, p.position.z},
                                      Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z),
                                      {d.bbox.size.x, d.bbox.size.y, d.bbox.size.z}, d.header.stamp.sec,
                                      d.header.stamp.nanosec, d.header.frame_id ? d.header.frame_id : ""});
          }
          got = true;
        }
        dds_return_loan(reader_, buf, n);
        if (got) return true;
        continue;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 protected:
  dds_entity_t participant() const { return participant_; }
  /// A writer of `topic` with the ROS 2 default QoS.
  dds_entity_t writer(const dds_topic_descriptor_t& type, const char* topic) {
    const dds_entity_t t = CHECK_DDS(dds_create_topic(participant_, &type, topic, nullptr, nullptr));
    return CHECK_DDS(dds_create_writer(participant_, t, qos_, nullptr));
  }
  /// True once the reader of rt/objrec/detections is matched with `services` services' writers.
  bool readerMatched(std::uint32_t services = 1) {
    dds_subscription_matched_status_t s;
    CHECK_DDS(dds_get_subscription_matched_status(reader_, &s));
    return s.current_count >= services;
  }

 private:
  dds_entity_t domain_ = 0, participant_ = 0, reader_ = 0;
  dds_qos_t* qos_ = nullptr;
};

}  // namespace objrec::itest
