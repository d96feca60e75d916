// A writer that puts given serialised bytes (4-byte encapsulation header + payload) on the wire unchanged, as a
// sample of a topic: what a buggy or hostile participant can send. Cyclone 0.10 has no public call for it, so
// the bytes go into a serdata of the topic's own type, sent with dds_writecdr. The writing process never
// normalises them (only the receiver does), so the bytes need not be valid.
#pragma once

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_serdata_default.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace objrec::itest {

class RawCdrWriter {
 public:
  /// A writer of `topic` (type `desc`) under `participant` with `qos` (its data representation is what the
  /// writer announces in discovery, whatever the bytes it sends say).
  RawCdrWriter(dds_entity_t participant, const dds_topic_descriptor_t& desc, const char* topic, const dds_qos_t* qos)
      : desc_(desc) {
    topic_ = ok(dds_create_topic(participant, &desc, topic, nullptr, nullptr), "dds_create_topic");
    writer_ = ok(dds_create_writer(participant, topic_, qos, nullptr), "dds_create_writer");
    // The topic's sertype is not public in 0.10: take it from a sample written to a reader of our own, in a
    // partition nobody else uses, so that this sample reaches no other participant.
    dds_qos_t* pq = dds_create_qos();
    dds_qset_partition1(pq, "objrec-raw-cdr-writer-local");
    const dds_entity_t pub = ok(dds_create_publisher(participant, pq, nullptr), "dds_create_publisher");
    const dds_entity_t sub = ok(dds_create_subscriber(participant, pq, nullptr), "dds_create_subscriber");
    dds_delete_qos(pq);
    dds_qos_t* rq = dds_create_qos();
    dds_qset_reliability(rq, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    const dds_entity_t local_writer = ok(dds_create_writer(pub, topic_, rq, nullptr), "dds_create_writer(local)");
    const dds_entity_t local_reader = ok(dds_create_reader(sub, topic_, rq, nullptr), "dds_create_reader(local)");
    dds_delete_qos(rq);
    void* zero = dds_alloc(desc.m_size);
    ok(dds_write(local_writer, zero), "dds_write(local)");
    dds_sample_free(zero, &desc, DDS_FREE_ALL);
    ddsi_serdata* sd = nullptr;
    dds_sample_info_t info;
    if (ok(dds_takecdr(local_reader, &sd, 1, &info, DDS_ANY_STATE), "dds_takecdr") != 1)
      throw std::runtime_error("RawCdrWriter: the local sample did not arrive");
    type_ = ddsi_sertype_ref(sd->type);
    ddsi_serdata_unref(sd);
    dds_delete(pub);
    dds_delete(sub);
  }
  ~RawCdrWriter() {
    dds_delete(writer_);
    ddsi_sertype_unref(const_cast<ddsi_sertype*>(type_));
  }
  RawCdrWriter(const RawCdrWriter&) = delete;
  RawCdrWriter& operator=(const RawCdrWriter&) = delete;

  /// Sends `bytes` (encapsulation identifier and options as on the wire, then the payload) as one sample. The
  /// payload is padded with zeros to a multiple of 4 (RTPS wants that) and the options say how many, as
  /// Cyclone's own writer does; the receiver normalises exactly the given payload.
  void write(const std::vector<std::uint8_t>& bytes) {
    if (bytes.size() < 4) throw std::runtime_error("RawCdrWriter: fewer than 4 bytes, no encapsulation header");
    const std::uint32_t n = std::uint32_t(bytes.size() - 4);
    // A serdata of this type with room for the payload: a zero sample whose string is long enough.
    std::string room(n + 16, 'x');
    void* sample = dds_alloc(desc_.m_size);
    setFirstString(sample, room.data());
    ddsi_serdata* sd = ddsi_serdata_from_sample(type_, SDK_DATA, sample);
    setFirstString(sample, nullptr);
    dds_sample_free(sample, &desc_, DDS_FREE_ALL);
    if (!sd) throw std::runtime_error("RawCdrWriter: ddsi_serdata_from_sample failed");
    auto* d = reinterpret_cast<ddsi_serdata_default*>(sd);
    dds_istream_t is;
    dds_istream_from_serdata_default(&is, d);  // m_index: where the payload starts; m_size: the room
    if (is.m_size - is.m_index < n + 4) {
      ddsi_serdata_unref(sd);
      throw std::runtime_error("RawCdrWriter: no room for the payload");
    }
    auto* base = reinterpret_cast<unsigned char*>(d);
    std::memcpy(base + is.m_index - 4, bytes.data(), 4);  // struct CDRHeader sits right before the payload
    std::memcpy(base + is.m_index, bytes.data() + 4, n);
    dds_ostream_t os{base, is.m_size, is.m_index + n, CDR_ENC_VERSION_2};
    dds_ostream_add_to_serdata_default(&os, &d);  // sets the payload size and the padding option
    ok(dds_writecdr(writer_, &d->c), "dds_writecdr");
  }

  dds_entity_t get() const { return writer_; }
  std::uint32_t matched() const {
    dds_publication_matched_status_t s;
    ok(dds_get_publication_matched_status(writer_, &s), "dds_get_publication_matched_status");
    return s.current_count;
  }

 private:
  static dds_return_t ok(dds_return_t rc, const char* what) {
    if (rc < 0) throw std::runtime_error(std::string("RawCdrWriter: ") + what + ": " + dds_strretcode(rc));
    return rc;
  }
  // Every ROS 2 message here starts with std_msgs/Header {Time stamp (8 bytes); string frame_id}.
  static void setFirstString(void* sample, char* s) { *reinterpret_cast<char**>(static_cast<char*>(sample) + 8) = s; }

  const dds_topic_descriptor_t& desc_;
  dds_entity_t topic_ = 0, writer_ = 0;
  const ddsi_sertype* type_ = nullptr;
};

}  // namespace objrec::itest
