// Bad input over DDS: every malformed cloud or option gets INVALID_INPUT with a message naming the problem, and
// the service answers the next good request as if nothing happened.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 116;
const Watchdog watchdog(std::chrono::seconds(150));

struct BadCase {
  std::string name;
  std::function<void(PointCloud2Buffer&, RequestOptions&)> spoil;
  std::vector<std::string> message_has;  // every one must appear in the reply's message
};

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    service = std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
    good = loadCloud(readQueries(dataset).front().file);
    expected_object = readQueries(dataset).front().object;
  }
  void TearDown() override {
    expectCleanStop(service);
  }

  void expectServing(Client& client) {
    const RecognitionReply r = client.recognize(good, {}, 20s);
    ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message;
    bool found = false;
    for (const auto& c : r.output.clusters) found = found || (c.valid && c.object == expected_object);
    EXPECT_TRUE(found);
  }

  TempDir tmp{"bad-input"};
  std::string dataset, expected_object;
  int domain = 0;
  PointCloud good;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(BadInput, MalformedCloudsAndOptionsGetInvalidInputAndTheServiceKeepsServing) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<BadCase> cases = {
      {"wrong point_step (fields do not fit)",
       [](PointCloud2Buffer& c, RequestOptions&) {
         c.point_step = 8;
         c.row_step = c.width * 8;
       },
       {"point_step 8", "field 'z'"}},
      {"point_step larger than row_step allows",
       [](PointCloud2Buffer& c, RequestOptions&) { c.point_step = 16; },
       {"row_step", "point_step"}},
      {"data shorter than width x height x point_step",
       [](PointCloud2Buffer& c, RequestOptions&) { c.data.resize(c.data.size() / 2); },
       {"data holds", "bytes", "need"}},
      {"NaN coordinates",
       [nan](PointCloud2Buffer& c, RequestOptions&) {
         for (std::size_t i = 0; i + 4 <= c.data.size(); i += 4) std::memcpy(&c.data[i], &nan, 4);
       },
       {"no finite points"}},
      {"absurd size",
       [](PointCloud2Buffer& c, RequestOptions&) {
         c.width = 100000;
         c.height = 100000;
         c.row_step = c.width * c.point_step;
       },
       {"10000000000 points", "limit"}},
      {"empty cloud",
       [](PointCloud2Buffer& c, RequestOptions&) {
         c.width = 0;
         c.row_step = 0;
         c.data.clear();
       },
       {"cloud is empty"}},
      {"unknown field layout (no x, y, z)",
       [](PointCloud2Buffer& c, RequestOptions&) {
         c.fields[0].name = "a";
         c.fields[1].name = "b";
         c.fields[2].name = "c";
       },
       {"no x, y and z fields", "a, b, c"}},
      {"unknown field datatype",
       [](PointCloud2Buffer& c, RequestOptions&) { c.fields[2].datatype = 42; },
       {"field 'z'", "unknown datatype 42"}},
      {"integer coordinates",
       [](PointCloud2Buffer& c, RequestOptions&) { c.fields[0].datatype = std::uint8_t(PointFieldType::Int32); },
       {"field 'x'", "float32"}},
      {"accept threshold above 1",
       [](PointCloud2Buffer&, RequestOptions& o) { o.accept_threshold = 2.f; },
       {"accept_threshold"}},
      {"unknown candidate object",
       [](PointCloud2Buffer&, RequestOptions& o) { o.candidate_objects = {"no_such_object"}; },
       {"no_such_object"}},
      {"inverted crop box",
       [](PointCloud2Buffer&, RequestOptions& o) {
         Aabb box;
         box.min = Eigen::Vector3f(1, 1, 1);
         box.max = Eigen::Vector3f(-1, -1, -1);
         o.crop_box = box;
       },
       {"crop_box"}},
  };

  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  expectServing(client);
  for (const BadCase& bad : cases) {
    SCOPED_TRACE(bad.name);
    PointCloud2Buffer cloud = toPointCloud2(good);
    RequestOptions options;
    bad.spoil(cloud, options);
    const RecognitionReply r = client.recognize(cloud, options, 20s);
    EXPECT_EQ(r.status, ReplyStatus::InvalidInput) << toString(r.status) << ": " << r.message;
    for (const auto& word : bad.message_has) EXPECT_NE(r.message.find(word), std::string::npos) << r.message;
    EXPECT_TRUE(r.output.clusters.empty());
    ASSERT_TRUE(service->running()) << service->log();
    expectServing(client);
  }
  // The service counted the refusals, and logged each with its request id. A reply is sent before it is
  // counted, so the status topic may lag the last answer by one publication: wait for both counts.
  std::optional<ServiceStatusInfo> s;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < end &&
         !(s && s->invalid_input == cases.size() && s->served == cases.size() + 1)) {
    s = client.status(2s);
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(s);
  EXPECT_EQ(s->invalid_input, cases.size());
  EXPECT_EQ(s->served, cases.size() + 1);
  ASSERT_EQ(service->stop(), 0);
  const std::string log = service->log();
  EXPECT_EQ(count(log, "status=INVALID_INPUT"), cases.size()) << log;
}

// Resident memory of a process [bytes] (VmRSS), 0 when unknown.
std::size_t residentBytes(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      std::size_t kib = 0;
      in >> kib;
      return kib * 1024;
    }
    in.ignore(1 << 20, '\n');
  }
  return 0;
}

// A cloud of `points` points spread over a 1 m cube (what it shows does not matter: it is never read).
PointCloud bigCloud(std::size_t points) {
  PointCloud c;
  c.points.resize(points);
  for (std::size_t i = 0; i < points; ++i)
    c.points[i] = Eigen::Vector3f(float(i % 1000) * 1e-3f, float((i / 1000) % 1000) * 1e-3f, 0.5f + float(i % 7) * 1e-3f);
  c.width = std::uint32_t(points);
  return c;
}

// Samples above the service's cap are dropped by Cyclone before the service allocates them: no reply (the client
// times out), no growth of the service's memory, and the next normal request is answered.
TEST_F(BadInput, SamplesAboveTheCapAreDroppedUnreadAndTheServiceKeepsServing) {
  service.reset();  // the fixture's, uncapped
  service = std::make_unique<ServiceProcess>(
      ServiceOptions{tmp / "models.db", domain, 2, 16, {"--max-sample-mib", "4"}, tmp / "service-capped.log"});
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  expectServing(client);
  const std::size_t rss_before = residentBytes(service->pid());
  ASSERT_GT(rss_before, 0u);
  // 4 M points: a 64 MiB sample, sixteen times the cap; twice, so that a leak would show.
  const PointCloud huge = bigCloud(4'000'000);
  for (int k = 0; k < 2; ++k) {
    const RecognitionReply r = client.recognize(huge, {}, 4s);
    EXPECT_EQ(r.status, ReplyStatus::Timeout) << toString(r.status) << ": " << r.message;
  }
  expectServing(client);
  const std::size_t rss_after = residentBytes(service->pid());
  EXPECT_LT(rss_after, rss_before + (16u << 20)) << "RSS " << rss_before << " -> " << rss_after;
  ASSERT_TRUE(service->running());
  ASSERT_EQ(service->stop(), 0);
  EXPECT_NE(service->log().find("max_sample_mib=4.0"), std::string::npos) << service->log();
}

}  // namespace
}  // namespace objrec::itest
