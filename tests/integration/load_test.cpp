// Overload and deadlines over DDS: a full queue answers OVERLOADED at once, a missed deadline DEADLINE_EXCEEDED
// instead of a late answer; every request is answered exactly once and the service goes on serving.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 132;
const Watchdog watchdog(std::chrono::seconds(150));

class Load : public ::testing::Test {
 protected:
  void start(int workers, int queue) {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    service = std::make_unique<ServiceProcess>(
        ServiceOptions{tmp / "models.db", domain, workers, queue, {}, tmp / "service.log"});
    big = largestQueryCloud(dataset);
  }
  void TearDown() override {
    expectCleanStop(service);
  }

  TempDir tmp{"load"};
  std::string dataset;
  int domain = 0;
  PointCloud big;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(Load, AFullQueueAnswersOverloadedAndEveryRequestOnce) {
  start(1, 1);
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  constexpr int kRequests = 12;
  std::vector<std::future<RecognitionReply>> futures;
  for (int i = 0; i < kRequests; ++i) futures.push_back(client.recognizeAsync(big, {}, 60s));
  std::map<ReplyStatus, int> statuses;
  std::set<std::string> ids;
  for (auto& f : futures) {
    ASSERT_EQ(f.wait_for(90s), std::future_status::ready);
    const RecognitionReply r = f.get();
    ++statuses[r.status];
    ids.insert(r.request_id);
    if (r.status == ReplyStatus::Overloaded) {
      EXPECT_NE(r.message.find("overloaded"), std::string::npos) << r.message;
    }
  }
  EXPECT_EQ(ids.size(), std::size_t(kRequests));
  // One worker, one queue slot: at most two run, the others are refused at once.
  EXPECT_GE(statuses[ReplyStatus::Ok], 1);
  EXPECT_GE(statuses[ReplyStatus::Overloaded], kRequests - 4);
  EXPECT_EQ(statuses[ReplyStatus::Ok] + statuses[ReplyStatus::Overloaded], kRequests);
  // And it still serves.
  const RecognitionReply after = client.recognize(big, {}, 30s);
  EXPECT_EQ(after.status, ReplyStatus::Ok) << after.message;
  // Answered exactly once: the service's log has one reply line per request id (read once it has exited: a
  // reply may reach the client before its log line is written).
  ASSERT_EQ(service->stop(), 0);
  const std::string log = service->log();
  for (const auto& id : ids) EXPECT_EQ(count(log, "event=reply request_id=" + id + " "), 1u) << id;
}

TEST_F(Load, AMissedDeadlineGetsDeadlineExceeded) {
  start(1, 8);
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service->log();

  // A deadline shorter than any recognition: the recogniser stops and the answer says so.
  RequestOptions tight;
  tight.deadline = std::chrono::steady_clock::now() + 2ms;
  const RecognitionReply r = client.recognize(big, tight, 20s);
  EXPECT_EQ(r.status, ReplyStatus::DeadlineExceeded) << toString(r.status) << ": " << r.message;
  EXPECT_NE(r.message.find("deadline"), std::string::npos) << r.message;

  // A request that waits behind a long one past its deadline is not started at all.
  std::future<RecognitionReply> first = client.recognizeAsync(big, {}, 30s);
  RequestOptions short_wait;
  short_wait.deadline = std::chrono::steady_clock::now() + 30ms;
  std::future<RecognitionReply> second = client.recognizeAsync(big, short_wait, 30s);
  const RecognitionReply a = first.get(), b = second.get();
  EXPECT_EQ(a.status, ReplyStatus::Ok) << a.message;
  EXPECT_EQ(b.status, ReplyStatus::DeadlineExceeded) << toString(b.status) << ": " << b.message;
  EXPECT_NE(b.message.find("deadline"), std::string::npos) << b.message;

  // A call's timeout is its deadline on the wire, too.
  const RecognitionReply c = client.recognize(big, {}, 5ms);
  EXPECT_TRUE(c.status == ReplyStatus::DeadlineExceeded || c.status == ReplyStatus::Timeout) << toString(c.status);

  const RecognitionReply after = client.recognize(big, {}, 30s);
  EXPECT_EQ(after.status, ReplyStatus::Ok) << after.message;
  std::this_thread::sleep_for(1500ms);  // let the status topic catch up
  const auto s = client.status(3s);
  ASSERT_TRUE(s);
  EXPECT_GE(s->deadline_exceeded, 2u);
}

}  // namespace
}  // namespace objrec::itest
