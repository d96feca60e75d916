// Recognition over DDS: the real objrec-service on a private loopback domain, the real objrec::Client, a generated
// dataset enrolled into a real SQLite file. The answers must be the ones the same library call gives offline.
#include "support/service_fixture.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/model.hpp"
#include "objrec/recognizer.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 100;
const Watchdog watchdog(std::chrono::seconds(150));

const ClusterResult* bestValid(const RecognitionOutput& out) {
  const ClusterResult* best = nullptr;
  for (const auto& c : out.clusters)
    if (c.valid && c.object != kUnknownObject && (!best || c.score > best->score)) best = &c;
  return best;
}

class Recognition : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    service = std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
  }
  void TearDown() override {
    expectCleanStop(service);
  }

  TempDir tmp{"recognition"};
  std::string dataset;
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(Recognition, RecognisesGeneratedQueriesWithTheOfflinePoses) {
  // The offline answer: the same database, the same library build, the same parameters (one thread per request).
  std::uint64_t version = 0;
  std::vector<ModelViewData> views;
  {
    auto db = ModelDatabase::open(tmp / "models.db", OpenMode::ReadOnly);
    views = db.loadAllViews(&version);
  }
  RecognitionParams params = Config{}.recognition;
  params.threads = 1;
  const Recognizer offline(params, ModelLibrary::build(std::move(views), params, version));

  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  int recognised = 0;
  for (const Query& q : readQueries(dataset)) {
    if (q.object == kUnknownObject) continue;
    SCOPED_TRACE(q.id + " (" + q.object + ")");
    const PointCloud cloud = loadCloud(q.file);
    const RecognitionReply r = client.recognize(cloud, {}, 20s);
    ASSERT_EQ(r.status, ReplyStatus::Ok) << toString(r.status) << ": " << r.message;
    EXPECT_EQ(r.output.catalogue_version, version);
    EXPECT_EQ(r.output.input_points, cloud.size());
    const ClusterResult* best = bestValid(r.output);
    ASSERT_NE(best, nullptr);
    EXPECT_EQ(best->object, q.object);
    // Within a few cm of the truth (partial, noisy views); the exact check is against offline below.
    EXPECT_LT((best->T_sensor_object.translation() - q.t_sensor_object).norm(), 0.05);

    // Same clusters, objects and poses as offline (the wire carries doubles; poses as t + unit quaternion).
    const RecognitionOutput ref = offline.recognize(cloud);
    ASSERT_EQ(r.output.clusters.size(), ref.clusters.size());
    for (std::size_t i = 0; i < ref.clusters.size(); ++i) {
      EXPECT_EQ(r.output.clusters[i].object, ref.clusters[i].object);
      EXPECT_EQ(r.output.clusters[i].view_id, ref.clusters[i].view_id);
      EXPECT_EQ(r.output.clusters[i].shortlist_objects, ref.clusters[i].shortlist_objects);
      EXPECT_NEAR(r.output.clusters[i].score, ref.clusters[i].score, 1e-9);
      EXPECT_TRUE(r.output.clusters[i].T_sensor_object.isApprox(ref.clusters[i].T_sensor_object, 1e-6));
    }
    EXPECT_GT(r.round_trip_ms, 0.0);
    EXPECT_GE(r.round_trip_ms, r.service_ms);
    ++recognised;
  }
  EXPECT_GE(recognised, 4);
}

TEST_F(Recognition, FutureAndCallbackGiveTheBlockingAnswer) {
  const Query q = readQueries(dataset).front();
  const PointCloud cloud = loadCloud(q.file);
  Client client(clientOptions(domain));
  const RecognitionReply blocking = client.recognize(cloud, {}, 20s);
  ASSERT_TRUE(blocking.ok()) << blocking.message;

  std::future<RecognitionReply> f = client.recognizeAsync(cloud, {}, 20s);
  std::promise<RecognitionReply> from_callback;
  client.recognizeAsync(cloud, {}, 20s, [&](RecognitionReply r) { from_callback.set_value(std::move(r)); });
  const RecognitionReply a = f.get();
  const RecognitionReply b = from_callback.get_future().get();
  for (const RecognitionReply* r : {&a, &b}) {
    ASSERT_EQ(r->status, blocking.status) << r->message;
    ASSERT_EQ(r->output.clusters.size(), blocking.output.clusters.size());
    for (std::size_t i = 0; i < blocking.output.clusters.size(); ++i) {
      EXPECT_EQ(r->output.clusters[i].object, blocking.output.clusters[i].object);
      EXPECT_TRUE(r->output.clusters[i].T_sensor_object.isApprox(blocking.output.clusters[i].T_sensor_object, 1e-9));
    }
  }
  EXPECT_NE(a.request_id, b.request_id);
}

// Two clients ask at the same time. A spy participant subscribes to each client's reply topic and sees there only
// that client's answers, each request exactly once: replies are routed by client, not filtered at the reader.
TEST_F(Recognition, RepliesReachOnlyTheClientThatAskedExactlyOnce) {
  const auto queries = readQueries(dataset);
  const PointCloud small = loadCloud(queries.front().file);
  Client a(clientOptions(domain, "client_a"));
  Client b(clientOptions(domain, "client_b"));
  ASSERT_TRUE(a.waitForService(20s));
  ASSERT_TRUE(b.waitForService(20s));

  dds::DdsSettings s;
  s.domain_id = domain;
  s.network_interface = "lo";
  dds::Participant spy(dds::Domain::acquire(s));
  std::map<std::string, dds::Topic<dds::RecognitionResultMsg>> topics;
  std::map<std::string, dds::Reader<dds::RecognitionResultMsg>> readers;
  for (const std::string id : {"client_a", "client_b"}) {
    topics[id] = dds::Topic<dds::RecognitionResultMsg>(spy, dds::topics::resultTopic(id));
    dds::Qos q;
    dds::topics::replyReaderQos(q);
    readers[id] = dds::Reader<dds::RecognitionResultMsg>(spy, topics[id], q);
  }

  constexpr int kEach = 6;
  std::vector<std::future<RecognitionReply>> fa, fb;
  for (int i = 0; i < kEach; ++i) {
    fa.push_back(a.recognizeAsync(small, {}, 30s));
    fb.push_back(b.recognizeAsync(small, {}, 30s));
  }
  std::set<std::string> ids_a, ids_b;
  for (auto& f : fa) {
    const auto r = f.get();
    EXPECT_TRUE(r.ok()) << r.message;
    ids_a.insert(r.request_id);
  }
  for (auto& f : fb) {
    const auto r = f.get();
    EXPECT_TRUE(r.ok()) << r.message;
    ids_b.insert(r.request_id);
  }
  ASSERT_EQ(ids_a.size(), std::size_t(kEach));
  ASSERT_EQ(ids_b.size(), std::size_t(kEach));

  // Reliable, transient-local replies: by now the spy holds everything that was sent on each topic.
  std::map<std::string, std::map<std::string, int>> seen;  // topic's client -> request id -> times
  const auto end = std::chrono::steady_clock::now() + 10s;
  std::size_t total = 0;
  while (total < 2 * kEach && std::chrono::steady_clock::now() < end) {
    for (auto& [id, reader] : readers) {
      dds::Sample<dds::RecognitionResultMsg> m;
      while (reader.takeValid(m)) {
        EXPECT_EQ(dds::str(m->client_id), id);
        ++seen[id][dds::str(m->request_id)];
        ++total;
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(300ms);  // a duplicate would arrive now
  for (auto& [id, reader] : readers) {
    dds::Sample<dds::RecognitionResultMsg> m;
    while (reader.takeValid(m)) ++seen[id][dds::str(m->request_id)];
  }
  ASSERT_EQ(seen["client_a"].size(), std::size_t(kEach));
  ASSERT_EQ(seen["client_b"].size(), std::size_t(kEach));
  for (const auto& [id, n] : seen["client_a"]) {
    EXPECT_EQ(n, 1) << id;
    EXPECT_TRUE(ids_a.count(id)) << id << " on client_a's topic is not client_a's request";
  }
  for (const auto& [id, n] : seen["client_b"]) {
    EXPECT_EQ(n, 1) << id;
    EXPECT_TRUE(ids_b.count(id)) << id << " on client_b's topic is not client_b's request";
  }
}

// A multi-megabyte sample (Cyclone's message and fragment sizes, socket buffers): a query plus 400,000 far points
// (4.8 MB on the wire) that the request's crop box removes.
TEST_F(Recognition, AMultiMegabyteCloudWithACropBox) {
  const Query q = readQueries(dataset).front();
  PointCloud cloud = loadCloud(q.file);
  const std::size_t original = cloud.size();
  for (int i = 0; i < 400000; ++i)
    cloud.points.emplace_back(0.001f * float(i % 1000), 0.001f * float(i / 1000), 5.0f + 0.0001f * float(i % 7));
  cloud.width = std::uint32_t(cloud.points.size());
  RequestOptions options;
  Aabb box;
  box.min = Eigen::Vector3f(-1, -1, 0);
  box.max = Eigen::Vector3f(1, 1, 2);
  options.crop_box = box;
  Client client(clientOptions(domain));
  const RecognitionReply r = client.recognize(cloud, options, 60s);
  ASSERT_EQ(r.status, ReplyStatus::Ok) << toString(r.status) << ": " << r.message;
  EXPECT_EQ(r.output.input_points, original + 400000);
  const ClusterResult* best = bestValid(r.output);
  ASSERT_NE(best, nullptr);
  EXPECT_EQ(best->object, q.object);
}

TEST_F(Recognition, StatusTopicCountsWhatWasServed) {
  const PointCloud cloud = loadCloud(readQueries(dataset).front().file);
  Client client(clientOptions(domain));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(client.recognize(cloud, {}, 20s).ok());
  std::optional<ServiceStatusInfo> s;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < end) {
    s = client.status(2s);
    if (s && s->served >= 3) break;
    std::this_thread::sleep_for(200ms);
  }
  ASSERT_TRUE(s);
  EXPECT_EQ(s->served, 3u);
  EXPECT_EQ(s->failed, 0u);
  EXPECT_EQ(s->workers, 2u);
  EXPECT_EQ(s->queue_capacity, 16u);
  EXPECT_EQ(s->objects, 3u);
  EXPECT_EQ(s->views, 12u);
  EXPECT_GT(s->latency_p50_ms, 0.0);
}

TEST(RecognitionWithoutService, NoServiceIsReportedClearly) {
  ClientOptions o = clientOptions(testDomain(kDomainBase));
  o.discovery_timeout = 1000ms;
  Client client(o);
  PointCloud cloud;
  cloud.points = {Eigen::Vector3f(0, 0, 1)};
  cloud.width = 1;
  cloud.height = 1;
  const auto t0 = std::chrono::steady_clock::now();
  const RecognitionReply r = client.recognize(cloud, {}, 5s);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 4s);  // waited for discovery, not for the whole timeout
  EXPECT_EQ(r.status, ReplyStatus::NoService);
  EXPECT_NE(r.message.find("no objrec-service found on domain " + std::to_string(o.domain)), std::string::npos) << r.message;
  EXPECT_EQ(errorCodeOf(r.status), ErrorCode::Timeout);
}

}  // namespace
}  // namespace objrec::itest
