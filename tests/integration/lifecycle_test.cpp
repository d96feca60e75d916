// The service's lifecycle seen by a client: SIGTERM answers what is in flight and exits cleanly, a client notices
// a service that is gone and recovers by itself once it is back.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>

#include <map>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 180;
const Watchdog watchdog(std::chrono::seconds(150));

class Lifecycle : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    big = largestQueryCloud(dataset);
  }
  ServiceOptions serviceOptions(int workers, int queue) const {
    return ServiceOptions{tmp / "models.db", domain, workers, queue, {}, tmp / "service.log"};
  }

  TempDir tmp{"lifecycle"};
  std::string dataset;
  int domain = 0;
  PointCloud big;
};

TEST_F(Lifecycle, SigtermAnswersEveryRequestInFlightAndExitsCleanly) {
  ServiceProcess service(serviceOptions(1, 8));
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  constexpr int kRequests = 6;
  std::vector<std::future<RecognitionReply>> futures;
  for (int i = 0; i < kRequests; ++i) futures.push_back(client.recognizeAsync(big, {}, 60s));
  // The requests arrive within milliseconds; each takes a worker well over 100 ms, so one runs and the rest wait.
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();

  std::map<ReplyStatus, int> statuses;
  for (auto& f : futures) {
    ASSERT_EQ(f.wait_for(30s), std::future_status::ready);
    const RecognitionReply r = f.get();
    ++statuses[r.status];
    if (r.status == ReplyStatus::Overloaded) {
      EXPECT_NE(r.message.find("shutting down"), std::string::npos) << r.message;
    }
  }
  // Every request got the service's answer: results for what ran, OVERLOADED ("shutting down") for the rest;
  // none was left to the client's own timeout or lost with the service.
  EXPECT_GE(statuses[ReplyStatus::Ok], 1);
  EXPECT_EQ(statuses[ReplyStatus::Ok] + statuses[ReplyStatus::Overloaded], kRequests);
  const std::string log = service.log();
  EXPECT_NE(log.find("event=signal signal=SIGTERM"), std::string::npos) << log;
  EXPECT_NE(log.find("event=stopped"), std::string::npos) << log;
}

TEST_F(Lifecycle, AClientRecoversAfterAServiceRestart) {
  auto service = std::make_unique<ServiceProcess>(serviceOptions(2, 16));
  ClientOptions o = clientOptions(domain);
  o.discovery_timeout = 1500ms;
  Client client(o);
  ASSERT_TRUE(client.waitForService(20s)) << service->log();
  const RecognitionReply first = client.recognize(big, {}, 20s);
  ASSERT_EQ(first.status, ReplyStatus::Ok) << first.message;

  ASSERT_EQ(service->stop(SIGTERM, 30s), 0) << service->log();
  // The service is gone: the client says so, quickly and clearly (after its discovery timeout).
  const auto wait_gone = std::chrono::steady_clock::now() + 20s;
  RecognitionReply gone;
  do {
    gone = client.recognize(big, {}, 3s);
  } while (gone.status == ReplyStatus::Ok && std::chrono::steady_clock::now() < wait_gone);
  EXPECT_TRUE(gone.status == ReplyStatus::NoService || gone.status == ReplyStatus::ServiceLost ||
              gone.status == ReplyStatus::Timeout)
      << toString(gone.status) << ": " << gone.message;
  EXPECT_FALSE(gone.message.empty());

  // A new service process on the same domain: the same Client object finds it again by itself.
  service->start();
  RecognitionReply back;
  const auto wait_back = std::chrono::steady_clock::now() + 30s;
  do {
    back = client.recognize(big, {}, 10s);
  } while (!back.ok() && std::chrono::steady_clock::now() < wait_back);
  ASSERT_EQ(back.status, ReplyStatus::Ok) << toString(back.status) << ": " << back.message << "\n" << service->log();
  ASSERT_EQ(back.output.clusters.size(), first.output.clusters.size());
  EXPECT_EQ(back.output.clusters[0].object, first.output.clusters[0].object);
  EXPECT_TRUE(back.output.clusters[0].T_sensor_object.isApprox(first.output.clusters[0].T_sensor_object, 1e-9));
  EXPECT_EQ(service->stop(SIGTERM, 30s), 0) << service->log();
}

TEST_F(Lifecycle, SigintStopsAnIdleServiceAndAMissingDatabaseIsAnError) {
  ServiceProcess service(serviceOptions(1, 4));
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  EXPECT_EQ(service.stop(SIGINT, 30s), 0) << service.log();

  ServiceProcess missing(ServiceOptions{tmp / "nope.db", domain, 1, 4, {}, tmp / "missing.log"});
  EXPECT_EQ(missing.waitExit(30s), 3) << missing.log();
  EXPECT_NE(missing.log().find("nope.db"), std::string::npos) << missing.log();
}

}  // namespace
}  // namespace objrec::itest
