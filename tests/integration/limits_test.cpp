// Limits before allocation (issue 12 section 2): the service's Cyclone cap on a received sample comes from its
// input limits, and what arrives above it, or in a flood just below it, cannot grow the service's memory past
// a bound, while a normal client goes on being answered.
//
// The attacker is a plain participant of this process (Cyclone's own 2 GiB send limit, so it can send what the
// service must refuse) writing objrec/request directly. Loopback only; every loop is bounded.
#include "support/service_fixture.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 44;
const Watchdog watchdog(std::chrono::seconds(240));

// The service's input limit in this test, and so its cap: 200k points x 32 B + 8 MiB = 14.1 MiB.
constexpr std::size_t kMaxPoints = 200'000;
// Samples the flood sends, each just below the cap (bounded: the writer blocks at most 10 s a sample).
constexpr int kFloodSamples = 24;
// How much the service's RSS may grow over the attack: 9 samples at the cap (the 4 queued requests and the one
// being answered, and the 4 the receive path may be reassembling, DdsSettings::defrag_reliable_max_samples).
// Without the cap the same attack grows it by about 535 MiB (measured with CYCLONEDDS_URI lifting MaxSampleSize);
// with it, by about 45 MiB (the test prints the figure).
constexpr int kBoundSamples = 9;

std::size_t statusField(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == field) {
      std::size_t kib = 0;
      in >> kib;
      return kib * 1024;
    }
    in.ignore(1 << 20, '\n');
  }
  return 0;
}

/// The attacker: a writer of objrec/request that fills the cloud with `bytes` of zeros (a layout the service
/// refuses as INVALID_INPUT: more points than max_points), under client id `flood`.
class RawRequester {
 public:
  explicit RawRequester(int domain) {
    dds::DdsSettings s;
    s.domain_id = domain;
    s.network_interface = "lo";
    participant_ = dds::Participant(dds::Domain::acquire(s));
    topic_ = dds::Topic<dds::RecognitionRequestMsg>(participant_, dds::topics::kRequest);
    dds::Qos q;
    dds::topics::requestWriterQos(q);
    huge_writer_ = dds::Writer<dds::RecognitionRequestMsg>(participant_, topic_, q);
    flood_writer_ = dds::Writer<dds::RecognitionRequestMsg>(participant_, topic_, q);
  }
  bool waitMatched(std::chrono::milliseconds timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (huge_writer_.matched().current > 0 && flood_writer_.matched().current > 0) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  /// Writes one request of `bytes` cloud bytes; false when the writer gave up (its blocking time passed).
  bool send(bool huge, std::size_t bytes, int n) {
    if (data_.size() < bytes) data_.assign(bytes, 0);
    PointCloud2Buffer b;
    b.height = 1;
    b.point_step = 16;
    b.width = std::uint32_t(bytes / 16);
    b.row_step = b.width * 16;
    for (int i = 0; i < 3; ++i) b.fields.push_back({std::string(1, char('x' + i)), std::uint32_t(4 * i), 7, 1});
    dds::Arena arena;
    dds::RecognitionRequestMsg msg{};
    msg.request_id = arena.str("flood_" + std::to_string(n));
    msg.client_id = arena.str("flood");
    msg.header = dds::makeHeader("sensor", arena);
    msg.input_kind = objrec_msg_dds__InputKind_Constants_POINT_CLOUD;
    dds::fillCloud(msg.cloud, b, msg.header, arena);
    dds::setSequence(msg.cloud.data, data_.data(), bytes);
    dds::fillOptions(msg.options, RequestOptions{}, 2000, arena);
    try {
      (huge ? huge_writer_ : flood_writer_).write(msg);
      return true;
    } catch (const dds::DdsError& e) {
      if (e.retcode() == DDS_RETCODE_TIMEOUT) return false;
      throw;
    }
  }

 private:
  dds::Participant participant_;
  dds::Topic<dds::RecognitionRequestMsg> topic_;
  dds::Writer<dds::RecognitionRequestMsg> huge_writer_, flood_writer_;
  std::vector<std::uint8_t> data_;
};

TEST(SampleLimits, TheDefaultCapComesFromTheInputLimitsWithRoomForAStereoPair) {
  dds::SampleLimits l;
  EXPECT_EQ(dds::maxSampleBytes(l), 160'000'000u + (8u << 20));
  // The largest stereo pair objrec accepts for max_points (rgba8 images at the half-resolution matcher's 4
  // pixels a point) fits, and so does the cloud.
  l.max_points = 1'228'800;  // 1280 x 960
  EXPECT_GE(dds::maxSampleBytes(l), 2 * (4 * l.max_points) * 4 + (1u << 20));
  EXPECT_GE(dds::maxSampleBytes(l), l.max_points * 32);
  l.point_bytes = 16;  // the stereo pair dominates now
  EXPECT_EQ(dds::maxSampleBytes(l), 2 * 4 * l.max_points * 4 + (8u << 20));
  const std::string xml = dds::cycloneConfigXml(dds::DdsSettings{}, false, false);
  EXPECT_NE(xml.find("<DefragReliableMaxSamples>4</DefragReliableMaxSamples>"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("<Security>"), std::string::npos);
}

TEST(SampleLimits, AHugeRequestAndAFloodOfMaximumSizeSamplesLeaveTheServiceMemoryBoundedAndServing) {
  TempDir tmp("limits");
  const std::string dataset = makeDatabase(smallSpec(), tmp);
  const int domain = testDomain(kDomainBase);
  {
    std::ofstream cfg(tmp / "limits.yaml");
    cfg << "recognition:\n  input:\n    max_points: " << kMaxPoints << "\n";
  }
  // Not --max-sample-mib: the service derives the cap from its config by default.
  ServiceProcess service(ServiceOptions{tmp / "models.db", domain, 1, 4, {"--config", tmp / "limits.yaml"}, tmp / "service.log"});
  const std::size_t cap = dds::maxSampleBytes(dds::SampleLimits{kMaxPoints});
  const std::size_t kRssBoundBytes = kBoundSamples * cap;
  const auto good = loadCloud(readQueries(dataset).front().file);
  ASSERT_LT(good.size(), kMaxPoints);

  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  ASSERT_EQ(client.recognize(good, {}, 20s).status, ReplyStatus::Ok);
  char mib[32];
  std::snprintf(mib, sizeof mib, "max_sample_mib=%.1f", double(cap) / (1024.0 * 1024.0));
  EXPECT_NE(service.log().find(mib), std::string::npos) << mib << "\n" << service.log();

  RawRequester attacker(domain);
  ASSERT_TRUE(attacker.waitMatched(20s));
  // Peak RSS over the attack: VmHWM after resetting it (clear_refs 5), and VmRSS sampled meanwhile.
  const std::size_t before = statusField(service.pid(), "VmRSS:");
  ASSERT_GT(before, 0u);
  const bool hwm_reset = bool(std::ofstream("/proc/" + std::to_string(service.pid()) + "/clear_refs") << "5");
  std::atomic<bool> sampling{true};
  std::atomic<std::size_t> peak{before};
  std::thread sampler([&] {
    while (sampling) {
      peak = std::max<std::size_t>(peak, statusField(service.pid(), "VmRSS:"));
      std::this_thread::sleep_for(10ms);
    }
  });

  // 1. A 200 MB request: dropped by the service's Cyclone at its first fragment.
  EXPECT_TRUE(attacker.send(true, 200'000'000, 0));
  // 2. A flood of samples just below the cap (the CDR framing of the rest of the request takes a few hundred
  // bytes), interleaved with normal requests that must be answered.
  int sent = 0;
  for (int k = 1; k <= kFloodSamples; ++k) {
    sent += attacker.send(false, cap - (64u << 10), k) ? 1 : 0;
    if (k % 8 == 0) {
      const RecognitionReply r = client.recognize(good, {}, 30s);
      EXPECT_EQ(r.status, ReplyStatus::Ok) << toString(r.status) << ": " << r.message;
    }
  }
  std::this_thread::sleep_for(2s);  // let the last samples arrive and be answered
  const RecognitionReply after = client.recognize(good, {}, 30s);
  sampling = false;
  sampler.join();
  EXPECT_EQ(after.status, ReplyStatus::Ok) << toString(after.status) << ": " << after.message;

  const std::size_t hwm = hwm_reset ? statusField(service.pid(), "VmHWM:") : 0;
  const std::size_t high = std::max<std::size_t>(peak, hwm);
  std::printf("[ limits ] cap %.1f MiB; flood %d of %d samples sent; service RSS %.1f MiB before, peak %.1f MiB "
              "(VmHWM %s), growth %.1f MiB (bound %.0f MiB)\n",
              double(cap) / 1048576.0, sent, kFloodSamples, double(before) / 1048576.0, double(high) / 1048576.0,
              hwm_reset ? "reset" : "not resettable", double(high - before) / 1048576.0, double(kRssBoundBytes) / 1048576.0);
  EXPECT_GT(sent, 0);
  EXPECT_LT(high, before + kRssBoundBytes) << "RSS " << before << " -> peak " << high;
  // The flood was refused by the service (answered INVALID_INPUT), not lost in the middleware.
  EXPECT_NE(service.log().find("flood_"), std::string::npos) << service.log();
  ASSERT_TRUE(service.running()) << service.log();
  EXPECT_EQ(service.stop(), 0) << service.log();
}

}  // namespace
}  // namespace objrec::itest
