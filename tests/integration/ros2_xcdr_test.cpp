// XCDR2 bytes on the service's ROS 2 topics (issue 12, the ros2_msgs fuzz finding): Cyclone 0.10.2's
// dds_stream_normalize writes past its buffer for the 186-byte big-endian XCDR2 CameraInfo in
// tests/fuzz/corpus/ros2_msgs/regress-xcdr2-camera-info-normalize-overrun, and Cyclone's receive path normalises
// every received sample in a buffer sized to it. A participant that announces XCDR1 (as every ROS 2 node does)
// and sends those bytes raw reaches that code in the receiving process, whatever the reader's data
// representation QoS. The real objrec-service runs under valgrind (memcheck), which sees the write that glibc's
// allocator slack would hide; it must report none in Cyclone's deserialiser, drop the samples naming their
// encoding, stay up and answer a normal client.
#include "support/raw_cdr_writer.hpp"
#include "support/ros2_detections.hpp"
#include "support/service_fixture.hpp"

#include "sensor_msgs.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#ifndef OBJREC_VALGRIND
#error "OBJREC_VALGRIND must name valgrind (scripts/setup.sh installs it)"
#endif
#ifndef OBJREC_XCDR2_INPUT
#error "OBJREC_XCDR2_INPUT must name the fuzz finding's input"
#endif

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 92;  // 92..99: between Ros2Images (76) and 100
const Watchdog watchdog(std::chrono::seconds(400));

const char* const kInfoTopics[] = {"rt/objrec/left/camera_info", "rt/objrec/right/camera_info",
                                   "rt/objrec/depth/camera_info"};

/// The finding's sample: the harness input without its first byte (the harness's type selector).
std::vector<std::uint8_t> xcdr2CameraInfo() {
  std::ifstream f(OBJREC_XCDR2_INPUT, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (bytes.size() != 191) throw std::runtime_error(std::string("unexpected size of ") + OBJREC_XCDR2_INPUT);
  bytes.erase(bytes.begin());
  return bytes;
}

/// A participant that announces XCDR1 writers of the camera_info topics, as a ROS 2 camera node does.
class LyingCameraNode : public Ros2Participant {
 public:
  explicit LyingCameraNode(int domain) : Ros2Participant(domain) {
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
    for (const char* t : kInfoTopics)
      writers.push_back(std::make_unique<RawCdrWriter>(participant(), sensor_msgs_msg_dds__CameraInfo__desc, t, q));
    dds_delete_qos(q);
  }
  bool waitMatched(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      bool all = true;
      for (const auto& w : writers) all = all && w->matched() > 0;
      if (all) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }
  std::vector<std::unique_ptr<RawCdrWriter>> writers;
};

class Ros2Xcdr : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    good = loadCloud(readQueries(dataset).front().file);
  }
  void TearDown() override { expectCleanStop(service); }

  TempDir tmp{"ros2-xcdr"};
  std::string dataset;
  int domain = 0;
  PointCloud good;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(Ros2Xcdr, RawXcdr2CameraInfosAreDroppedBeforeCycloneNormalisesThemAndTheServiceAnswers) {
  const std::string vg_log = tmp / "valgrind.log";
  ServiceOptions o{tmp / "models.db", domain, 1, 16, {}, tmp / "service.log"};
  // Only memcheck's verdict on Cyclone's deserialiser is asserted: PCL, OpenCV and TBB have their own reports.
  service = std::make_unique<ServiceProcess>(
      o, std::vector<std::string>{OBJREC_VALGRIND, "--tool=memcheck", "--log-file=" + vg_log, "--num-callers=30"});

  LyingCameraNode node(domain);
  ASSERT_TRUE(node.waitMatched(240s)) << "the service's camera_info readers never matched\n" << service->log();
  const std::vector<std::uint8_t> bytes = xcdr2CameraInfo();
  ASSERT_EQ(bytes[0], 0x00);
  ASSERT_EQ(bytes[1], 0x06);  // XCDR2, big-endian
  constexpr int kPerTopic = 5;
  for (int i = 0; i < kPerTopic; ++i)
    for (const auto& w : node.writers) w->write(bytes);
  // Acknowledged: the service's receive thread took every sample (and dropped it, or normalised it).
  for (const auto& w : node.writers) ASSERT_EQ(dds_wait_for_acks(w->get(), DDS_SECS(120)), 0) << service->log();

  ASSERT_TRUE(service->running()) << service->log();
  {
    ClientOptions co = clientOptions(domain);
    co.discovery_timeout = std::chrono::milliseconds(120000);
    Client client(co);
    const RecognitionReply r = client.recognize(good, {}, 240s);
    EXPECT_EQ(r.status, ReplyStatus::Ok) << r.message << "\n" << service->log();
  }
  ASSERT_EQ(service->stop(SIGTERM, 120s), 0) << service->log();

  const std::string vg = readFile(vg_log);
  ASSERT_NE(vg.find("ERROR SUMMARY"), std::string::npos) << "valgrind did not finish:\n" << vg;
  EXPECT_EQ(vg.find("dds_stream_normalize"), std::string::npos)
      << "memcheck reports an error in Cyclone's deserialiser:\n" << vg;
  const std::string log = service->log();
  EXPECT_NE(log.find("dropped a received sensor_msgs::msg::dds_::CameraInfo_ sample with encapsulation 0x0006"),
            std::string::npos) << log;
}

/// A participant with two writers of one camera_info topic: one announcing XCDR2 (created first), one XCDR1.
class TwoEncodingsNode : public Ros2Participant {
 public:
  explicit TwoEncodingsNode(int domain) : Ros2Participant(domain) {
    const dds_entity_t t = CHECK_DDS(dds_create_topic(participant(), &sensor_msgs_msg_dds__CameraInfo__desc,
                                                      kInfoTopics[0], nullptr, nullptr));
    xcdr2 = create(t, DDS_DATA_REPRESENTATION_XCDR2);
    xcdr1 = create(t, DDS_DATA_REPRESENTATION_XCDR1);
  }
  static std::uint32_t matched(dds_entity_t w) {
    dds_publication_matched_status_t s;
    CHECK_DDS(dds_get_publication_matched_status(w, &s));
    return s.current_count;
  }
  dds_entity_t xcdr2 = 0, xcdr1 = 0;

 private:
  dds_entity_t create(dds_entity_t topic, dds_data_representation_id_t representation) {
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
    dds_qset_data_representation(q, 1, &representation);
    const dds_entity_t w = CHECK_DDS(dds_create_writer(participant(), topic, q, nullptr));
    dds_delete_qos(q);
    return w;
  }
};

// The reader says XCDR1 in discovery: an honest XCDR2 writer is not matched at all (without the QoS Cyclone's
// reader default, XCDR1 and XCDR2, matched it). Both writers are matched against the service's reader when this
// participant discovers it, so once the XCDR1 writer is matched the XCDR2 one has been decided too.
TEST_F(Ros2Xcdr, TheCameraInfoReadersMatchAnXcdr1WriterButNotAnXcdr2One) {
  service = std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 1, 16, {}, tmp / "service.log"});
  TwoEncodingsNode node(domain);
  const auto end = std::chrono::steady_clock::now() + 60s;
  while (TwoEncodingsNode::matched(node.xcdr1) == 0 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(20ms);
  ASSERT_EQ(TwoEncodingsNode::matched(node.xcdr1), 1u) << service->log();
  EXPECT_EQ(TwoEncodingsNode::matched(node.xcdr2), 0u) << service->log();
}

}  // namespace
}  // namespace objrec::itest
