// Topics whose received samples must be plain CDR (XCDR1), checked before Cyclone deserialises them.
//
// Why: Cyclone 0.10.2's dds_stream_normalize, which checks every received sample, writes up to 13 bytes past its
// buffer for some XCDR2 input (a 186-byte big-endian CameraInfo, tests/fuzz/corpus/ros2_msgs/
// regress-xcdr2-camera-info-normalize-overrun; README, Reliability). The receive path sizes that buffer to the
// sample, so a remote participant can corrupt the heap of any process that reads such a topic. A reader's
// data representation QoS does not help: it only decides which writers match, and a writer that announces
// XCDR1 may still send XCDR2 bytes, which Cyclone then normalises. ROS 2 (rmw_cyclonedds) and objrec's own
// writers send XCDR1 only (every type is @final), so the service's readers refuse everything else.
//
// How: the topic gets a sertype that is the default one (same type name, layout, type information, so matching
// and ROS 2 interoperability are unchanged) except that its from_ser checks the 4-byte encapsulation header
// first and drops a sample that is not CDR_BE / CDR_LE, as Cyclone drops a sample it cannot deserialise.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>

namespace objrec::dds {

/// True for the encapsulation identifiers of plain CDR (XCDR1): 0x0000 (big-endian) and 0x0001 (little-endian);
/// `header` points at the 2 identifier bytes as on the wire.
inline bool isXcdr1Encapsulation(const std::uint8_t* header) { return header[0] == 0 && (header[1] == 0 || header[1] == 1); }

/// dds_create_topic for `desc` whose samples, received from other processes, are refused unless they are XCDR1.
/// Throws DdsError (naming the topic) when Cyclone refuses, or when the type is not an XCDR1 type.
dds_entity_t createXcdr1OnlyTopic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const std::string& name);

/// Received samples refused by the guard so far, in this process (all topics).
std::uint64_t refusedNonXcdr1Samples();

}  // namespace objrec::dds
