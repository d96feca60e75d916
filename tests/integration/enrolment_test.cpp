// Live enrolment over DDS while recognitions run: every change is applied atomically, a recognition sent after the
// enrolment reply sees it, one running meanwhile sees the catalogue before or after (never half an object), and
// the catalogue topic follows.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 148;
const Watchdog watchdog(std::chrono::seconds(150));

using Clock = std::chrono::steady_clock;

const ClusterResult* find(const RecognitionOutput& out, const std::string& object) {
  for (const auto& c : out.clusters)
    if (c.valid && c.object == object) return &c;
  return nullptr;
}

std::vector<PointCloud> viewFrames(const std::string& dataset, const std::string& object, int view) {
  char name[32];
  std::snprintf(name, sizeof name, "view_%02d.pcd", view);
  return {loadCloud((fs::path(dataset) / "models" / object / name).string())};
}

class LiveEnrolment : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
  }
  void startService() {
    service = std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
  }
  void TearDown() override {
    expectCleanStop(service);
  }
  Query queryOf(const std::string& object) {
    for (const Query& q : readQueries(dataset))
      if (q.object == object) return q;
    throw std::runtime_error("no query of " + object);
  }

  TempDir tmp{"enrolment"};
  std::string dataset;
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(LiveEnrolment, RecognitionsDuringEnrolmentSeeWholeObjectsAndAnswersAfterTheReplySeeTheChange) {
  {  // The service starts without the hammer; its views are enrolled live below.
    auto db = ModelDatabase::open(tmp / "models.db", OpenMode::ReadWrite);
    db.removeObject("hammer");
  }
  startService();
  const Query hammer = queryOf("hammer");
  const PointCloud cloud = loadCloud(hammer.file);
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();

  const RecognitionReply before = client.recognize(cloud, {}, 20s);
  ASSERT_TRUE(before.ok()) << before.message;
  EXPECT_EQ(find(before.output, "hammer"), nullptr);
  const std::uint64_t v0 = before.output.catalogue_version;

  // Recognitions run back to back on a second client while the views are enrolled.
  struct Seen {
    Clock::time_point sent;
    std::uint64_t version;
    std::int64_t hammer_view = -1;  // view of a recognised hammer
  };
  std::mutex mutex;
  std::vector<Seen> seen;
  std::atomic<bool> stop{false};
  std::atomic<int> failures{0};
  std::thread background([&] {
    Client other(clientOptions(domain));
    while (!stop) {
      const auto sent = Clock::now();
      const RecognitionReply r = other.recognize(cloud, {}, 20s);
      if (!r.ok()) {
        ++failures;
        continue;
      }
      Seen s{sent, r.output.catalogue_version};
      if (const ClusterResult* c = find(r.output, "hammer")) s.hammer_view = c->view_id;
      std::lock_guard<std::mutex> lock(mutex);
      seen.push_back(s);
    }
  });

  struct Applied {
    Clock::time_point replied;
    std::uint64_t version;
    std::int64_t view_id;
  };
  std::vector<Applied> applied;
  for (int v = 0; v < 4; ++v) {
    const EnrolmentReply r = client.addView("hammer", "live_" + std::to_string(v), viewFrames(dataset, "hammer", v));
    ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message;
    applied.push_back({Clock::now(), r.catalogue_version, r.view_id});
    EXPECT_GT(r.points, 0u);
    // A recognition sent after the reply sees the change.
    const RecognitionReply after = client.recognize(cloud, {}, 20s);
    ASSERT_TRUE(after.ok()) << after.message;
    EXPECT_GE(after.output.catalogue_version, r.catalogue_version);
    std::this_thread::sleep_for(100ms);
  }
  stop = true;
  background.join();
  EXPECT_EQ(failures, 0);

  // Each add is one catalogue version.
  for (std::size_t i = 0; i < applied.size(); ++i) EXPECT_EQ(applied[i].version, v0 + i + 1);
  // With all four views enrolled the hammer is recognised.
  const RecognitionReply last = client.recognize(cloud, {}, 20s);
  ASSERT_EQ(last.status, ReplyStatus::Ok) << last.message;
  const ClusterResult* c = find(last.output, "hammer");
  ASSERT_NE(c, nullptr);
  EXPECT_LT((c->T_sensor_object.translation() - hammer.t_sensor_object).norm(), 0.05);

  ASSERT_FALSE(seen.empty());
  for (const Seen& s : seen) {
    // Only versions that existed: before the first add or one of the adds (never a state in between).
    EXPECT_TRUE(s.version >= v0 && s.version <= applied.back().version) << s.version;
    for (const Applied& a : applied) {
      if (s.sent > a.replied) {
        EXPECT_GE(s.version, a.version) << "a request sent after an enrolment reply missed it";
      }
    }
    if (s.hammer_view >= 0) {
      // The view it matched was enrolled at or before the version the answer was computed against.
      bool known = false;
      for (const Applied& a : applied) known = known || (a.view_id == s.hammer_view && a.version <= s.version);
      EXPECT_TRUE(known) << "hammer view " << s.hammer_view << " at catalogue version " << s.version;
    }
  }

  // The catalogue topic has the object with its four views.
  std::vector<CatalogueEntry> cat;
  const auto end = Clock::now() + 5s;
  while (Clock::now() < end) {
    cat = client.catalogue(2s);
    if (cat.size() == 3 && cat[1].object == "hammer" && cat[1].views.size() == 4) break;
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_EQ(cat.size(), 3u);
  EXPECT_EQ(cat[1].object, "hammer");
  EXPECT_EQ(cat[1].views.size(), 4u);
  EXPECT_EQ(cat[1].catalogue_version, applied.back().version);
}

TEST_F(LiveEnrolment, RemovalsApplyAtOnceAndTheCatalogueFollows) {
  startService();
  const Query hammer = queryOf("hammer");
  const PointCloud cloud = loadCloud(hammer.file);
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  ASSERT_NE(find(client.recognize(cloud, {}, 20s).output, "hammer"), nullptr);
  ASSERT_EQ(client.catalogue(3s).size(), 3u);

  EnrolmentReply r = client.removeView("hammer", "view_00");
  ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message;
  r = client.removeView("hammer", "view_00");
  EXPECT_EQ(r.status, ReplyStatus::NotFound);
  EXPECT_NE(r.message.find("view_00"), std::string::npos) << r.message;

  r = client.removeObject("hammer");
  ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message;
  const RecognitionReply after = client.recognize(cloud, {}, 20s);
  ASSERT_TRUE(after.ok()) << after.message;
  EXPECT_EQ(find(after.output, "hammer"), nullptr);
  EXPECT_GE(after.output.catalogue_version, r.catalogue_version);
  // Asking for a removed object by name is bad input now.
  RequestOptions only_hammer;
  only_hammer.candidate_objects = {"hammer"};
  const RecognitionReply named = client.recognize(cloud, only_hammer, 20s);
  EXPECT_EQ(named.status, ReplyStatus::InvalidInput);
  EXPECT_NE(named.message.find("hammer"), std::string::npos) << named.message;

  std::vector<CatalogueEntry> cat;
  const auto end = Clock::now() + 5s;
  while (Clock::now() < end && (cat = client.catalogue(2s)).size() != 2) std::this_thread::sleep_for(100ms);
  ASSERT_EQ(cat.size(), 2u);
  for (const auto& e : cat) EXPECT_NE(e.object, "hammer");
  // A late joiner gets the same catalogue (TRANSIENT_LOCAL, the removed object disposed).
  Client late(clientOptions(domain));
  const auto late_cat = late.catalogue(3s);
  ASSERT_EQ(late_cat.size(), 2u);
  EXPECT_EQ(late_cat[0].object, cat[0].object);
  EXPECT_EQ(late_cat[1].object, cat[1].object);

  // Bad enrolment input is refused with a message; nothing changes.
  PointCloud nan_frame;
  nan_frame.points.assign(100, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  nan_frame.width = 100;
  r = client.addView("hammer", "bad", {nan_frame});
  EXPECT_EQ(r.status, ReplyStatus::InvalidInput) << toString(r.status);
  EXPECT_NE(r.message.find("finite"), std::string::npos) << r.message;
  EXPECT_EQ(client.catalogue(1s).size(), 2u);
}

TEST_F(LiveEnrolment, ImportIntoAnEmptyServiceOverDds) {
  fs::remove(tmp / "models.db");
  service = std::make_unique<ServiceProcess>(
      ServiceOptions{tmp / "empty.db", domain, 2, 16, {"--create"}, tmp / "service.log"});
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  const Query q0 = readQueries(dataset).front();
  const PointCloud cloud = loadCloud(q0.file);
  const RecognitionReply none = client.recognize(cloud, {}, 20s);
  EXPECT_EQ(none.status, ReplyStatus::NoMatch) << none.message;

  EnrolmentReply r = client.importDataset(tmp / "no-such-folder");
  EXPECT_EQ(r.status, ReplyStatus::NotFound) << toString(r.status) << ": " << r.message;
  EXPECT_NE(r.message.find("no-such-folder"), std::string::npos) << r.message;

  r = client.importDataset(dataset);
  ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message;
  EXPECT_EQ(r.files, 12u);
  EXPECT_EQ(r.imported, 12u);
  EXPECT_EQ(r.failed, 0u);
  const RecognitionReply now = client.recognize(cloud, {}, 20s);
  ASSERT_EQ(now.status, ReplyStatus::Ok) << now.message;
  EXPECT_NE(find(now.output, q0.object), nullptr);
  EXPECT_EQ(now.output.catalogue_version, r.catalogue_version);
}

}  // namespace
}  // namespace objrec::itest
