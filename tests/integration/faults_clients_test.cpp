// Faults around the clients, with the real service process and real clients (issue 12 section 3): a client that
// dies with requests in flight, the service killed and restarted under live clients, a slow reader of results,
// and SIGTERM under load. No request may wait forever, every request the service accepted is answered exactly
// once, and the service goes on serving the others.
#include "support/service_fixture.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <set>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 36;
const Watchdog watchdog(std::chrono::seconds(300));

using Clock = std::chrono::steady_clock;

/// The reply lines of the service's log for `request_id` (one per answer it sent).
std::size_t replyLines(const std::string& log, const std::string& request_id) {
  return count(log, "event=reply request_id=" + request_id + " ");
}

/// The request ids of every reply line of the log.
std::set<std::string> repliedIds(const std::string& log) {
  std::set<std::string> ids;
  const std::string key = "event=reply request_id=";
  for (std::size_t p = log.find(key); p != std::string::npos; p = log.find(key, p + 1)) {
    const std::size_t b = p + key.size();
    ids.insert(log.substr(b, log.find(' ', b) - b));
  }
  return ids;
}

class ClientFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    big = largestQueryCloud(dataset);
  }
  ServiceOptions serviceOptions(int workers, int queue) const {
    return ServiceOptions{tmp / "models.db", domain, workers, queue, {}, tmp / "service.log"};
  }
  /// Polls the service's log until `pred` holds or `timeout` passes.
  template <class Pred>
  bool waitForLog(const ServiceProcess& s, Pred pred, std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      if (pred(s.log())) return true;
      std::this_thread::sleep_for(100ms);
    }
    return pred(s.log());
  }

  TempDir tmp{"faults_clients"};
  std::string dataset;
  int domain = 0;
  PointCloud big;
};

// A client process killed (SIGKILL) with requests queued and running: the service answers them into the void,
// frees its workers and queue, keeps serving the others and still stops cleanly.
TEST_F(ClientFaults, AClientKilledWithRequestsInFlightLeavesTheServiceServing) {
  ServiceProcess service(serviceOptions(1, 8));
  constexpr int kDoomed = 6;
  const std::string doomed_id = "doomed_client_" + std::to_string(::getpid());
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  // The doomed client is a child process (forked before this process joins DDS): it sends its requests, says so,
  // and waits to be killed.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    ::close(ready[0]);
    Client doomed(clientOptions(domain, doomed_id));
    if (!doomed.waitForService(20s)) std::_Exit(3);
    std::vector<std::future<RecognitionReply>> futures;
    for (int i = 0; i < kDoomed; ++i) futures.push_back(doomed.recognizeAsync(big, {}, 60s));
    const char byte = 1;
    if (::write(ready[1], &byte, 1) != 1) std::_Exit(4);
    std::this_thread::sleep_for(120s);
    std::_Exit(0);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the doomed client did not send its requests";
  ::close(ready[0]);
  // Its requests reached the service (the first is being recognised, the others wait), then it dies.
  std::this_thread::sleep_for(500ms);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);

  // Every one of its requests is still answered by the service (nobody listens), none is stuck in a worker ...
  EXPECT_TRUE(waitForLog(service, [&](const std::string& log) {
    std::size_t n = 0;
    for (int i = 1; i <= kDoomed; ++i) n += replyLines(log, doomed_id + "-" + std::to_string(i));
    return n == std::size_t(kDoomed);
  }, 90s)) << service.log();
  // ... and the others are served.
  Client client(clientOptions(domain));
  ASSERT_TRUE(client.waitForService(20s)) << service.log();
  for (int i = 0; i < 2; ++i) {
    const RecognitionReply r = client.recognize(big, {}, 30s);
    EXPECT_EQ(r.status, ReplyStatus::Ok) << toString(r.status) << ": " << r.message;
  }
  std::this_thread::sleep_for(1500ms);  // the status topic catches up
  const auto s = client.status(3s);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->in_flight, 0u);
  EXPECT_EQ(s->queue_depth, 0u);
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();
  const std::string log = service.log();
  for (int i = 1; i <= kDoomed; ++i) EXPECT_EQ(replyLines(log, doomed_id + "-" + std::to_string(i)), 1u) << i;
}

// The service killed (SIGKILL) and started again while clients keep asking: every call returns (OK, or
// SERVICE_LOST / TIMEOUT / NO_SERVICE / DEADLINE_EXCEEDED while it is gone), none waits past its timeout, and
// the same Client objects are answered again by the new process without being recreated.
TEST_F(ClientFaults, AServiceKilledAndRestartedUnderLiveClientsLeavesNoCallWaiting) {
  auto service = std::make_unique<ServiceProcess>(serviceOptions(2, 16));
  constexpr int kClients = 2;
  constexpr auto kCallTimeout = 4s;
  std::atomic<bool> stop{false};
  std::atomic<int> phase{0};  // 0 before the kill, 1 service gone, 2 restarted
  struct Tally {
    std::map<ReplyStatus, int> statuses;
    int ok_after_restart = 0;
    double longest_ms = 0;
    std::string unexpected;
  };
  std::vector<Tally> tallies(kClients);
  std::mutex tally_mutex;  // the main thread reads the tallies while the clients' threads write them
  std::vector<std::thread> threads;
  std::atomic<int> ready{0};
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      ClientOptions o = clientOptions(domain);
      o.discovery_timeout = 2000ms;
      Client client(o);
      if (client.waitForService(20s)) ++ready;
      Tally& t = tallies[c];
      while (!stop) {
        const int ph = phase;
        const auto t0 = Clock::now();
        const RecognitionReply r = client.recognize(big, {}, kCallTimeout);
        {
          std::lock_guard<std::mutex> lock(tally_mutex);
          t.longest_ms = std::max(t.longest_ms, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          ++t.statuses[r.status];
          if (ph == 2 && r.ok()) ++t.ok_after_restart;
          // A request resent to the new process keeps its original deadline, so the service may answer that
          // the deadline passed while it worked: a bounded answer that names the problem, as Timeout is.
          const bool expected = r.ok() || r.status == ReplyStatus::ServiceLost || r.status == ReplyStatus::Timeout ||
                                r.status == ReplyStatus::NoService || r.status == ReplyStatus::Overloaded ||
                                r.status == ReplyStatus::DeadlineExceeded;
          if (!expected) t.unexpected += std::string(toString(r.status)) + ": " + r.message + "\n";
        }
        if (!r.ok()) std::this_thread::sleep_for(100ms);
      }
    });
  }
  const auto until = [&](auto pred, std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (!pred() && Clock::now() < end) std::this_thread::sleep_for(50ms);
    return pred();
  };
  EXPECT_TRUE(until([&] { return ready == kClients; }, 30s)) << service->log();
  auto oks = [&] {
    std::lock_guard<std::mutex> lock(tally_mutex);
    int n = 0;
    for (auto& t : tallies) n += t.statuses[ReplyStatus::Ok] + t.statuses[ReplyStatus::NoMatch];
    return n;
  };
  EXPECT_TRUE(until([&] { return oks() >= 2 * kClients; }, 60s)) << service->log();

  phase = 1;
  EXPECT_EQ(service->stop(SIGKILL, 10s), 128 + SIGKILL);
  std::this_thread::sleep_for(2s);  // requests in flight at the kill and sent meanwhile have nobody to answer
  phase = 2;
  service->start();
  EXPECT_TRUE(until([&] {
    std::lock_guard<std::mutex> lock(tally_mutex);
    for (auto& t : tallies)
      if (t.ok_after_restart < 2) return false;
    return true;
  }, 90s)) << service->log();
  stop = true;
  for (auto& th : threads) th.join();

  for (int c = 0; c < kClients; ++c) {
    const Tally& t = tallies[c];
    std::string summary;
    for (const auto& [status, n] : t.statuses) summary += std::string(" ") + toString(status) + "=" + std::to_string(n);
    std::printf("client %d:%s, %d OK after the restart, longest call %.0f ms\n", c, summary.c_str(), t.ok_after_restart,
                t.longest_ms);
    EXPECT_TRUE(t.unexpected.empty()) << "client " << c << ":\n" << t.unexpected;
    EXPECT_GE(t.ok_after_restart, 2) << "client " << c;
    // Bounded by the call's timeout (plus the discovery wait of a call made while no service is matched and
    // generous slack for a loaded machine): no call waited for the lost service indefinitely.
    EXPECT_LT(t.longest_ms, 60000.0) << "client " << c;
  }
  EXPECT_EQ(service->stop(SIGTERM, 30s), 0) << service->log();
}

// A client whose reply callback is slow (it blocks its own thread for a while on every answer): its answers wait
// in its own reader, the service's writers do not block on it, another client is served meanwhile, and the slow
// one still gets each answer exactly once.
TEST_F(ClientFaults, ASlowReaderOfResultsDelaysOnlyItselfAndGetsEveryAnswerOnce) {
  ServiceProcess service(serviceOptions(2, 32));
  Client slow(clientOptions(domain));
  Client other(clientOptions(domain));
  ASSERT_TRUE(slow.waitForService(20s)) << service.log();
  ASSERT_TRUE(other.waitForService(20s)) << service.log();

  constexpr int kSlow = 8;
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::string, int> answers;
  std::map<ReplyStatus, int> statuses;
  for (int i = 0; i < kSlow; ++i) {
    slow.recognizeAsync(big, {}, 120s, [&](RecognitionReply r) {
      std::this_thread::sleep_for(700ms);  // the slow reader
      std::lock_guard<std::mutex> lock(mutex);
      ++answers[r.request_id];
      ++statuses[r.status];
      cv.notify_all();
    });
  }
  // While the slow client's answers pile up, the other client is answered.
  for (int i = 0; i < 3; ++i) {
    const RecognitionReply r = other.recognize(big, {}, 60s);
    EXPECT_EQ(r.status, ReplyStatus::Ok) << toString(r.status) << ": " << r.message;
  }
  {
    std::unique_lock<std::mutex> lock(mutex);
    EXPECT_TRUE(cv.wait_for(lock, 120s, [&] { return answers.size() == std::size_t(kSlow); }));
  }
  std::this_thread::sleep_for(1s);  // a duplicate, if any, would arrive now
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(answers.size(), std::size_t(kSlow));
  for (const auto& [id, n] : answers) EXPECT_EQ(n, 1) << id;
  EXPECT_EQ(statuses[ReplyStatus::Ok], kSlow);
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();
}

// SIGTERM while several clients keep the queue full: every request the service accepted is answered exactly once
// (a result, or OVERLOADED "shutting down"), each client gets the answer the service logged, and no call is left
// waiting.
TEST_F(ClientFaults, SigtermDuringLoadAnswersEveryAcceptedRequestExactlyOnce) {
  ServiceProcess service(serviceOptions(2, 6));
  constexpr int kClients = 3, kOutstanding = 4;
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::map<std::string, std::vector<ReplyStatus>> got;  // request id -> every answer the client saw
  std::atomic<int> ready{0}, answered{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&] {
      ClientOptions o = clientOptions(domain);
      o.discovery_timeout = 2000ms;
      Client client(o);
      if (!client.waitForService(20s)) return;
      ++ready;
      while (!stop) {
        std::vector<std::future<RecognitionReply>> batch;
        for (int i = 0; i < kOutstanding; ++i) batch.push_back(client.recognizeAsync(big, {}, 30s));
        for (auto& f : batch) {
          if (f.wait_for(60s) != std::future_status::ready) {
            ADD_FAILURE() << "a request waited more than 60 s";
            continue;
          }
          const RecognitionReply r = f.get();
          std::lock_guard<std::mutex> lock(mutex);
          got[r.request_id].push_back(r.status);
          ++answered;
        }
      }
    });
  }
  const auto end = Clock::now() + 60s;
  while ((ready < kClients || answered < 2 * kClients) && Clock::now() < end) std::this_thread::sleep_for(50ms);
  ASSERT_EQ(ready, kClients) << service.log();
  std::this_thread::sleep_for(500ms);  // queue full, workers busy
  EXPECT_EQ(service.stop(SIGTERM, 30s), 0) << service.log();
  stop = true;
  for (auto& t : threads) t.join();

  const std::string log = service.log();
  const std::set<std::string> replied = repliedIds(log);
  ASSERT_FALSE(replied.empty());
  std::map<ReplyStatus, int> statuses;
  int shutting_down = 0;
  for (const auto& [id, answers] : got) {
    ASSERT_EQ(answers.size(), 1u) << id;  // one answer per request, also through the shutdown
    ++statuses[answers[0]];
    const bool from_service = answers[0] != ReplyStatus::ServiceLost && answers[0] != ReplyStatus::Timeout &&
                              answers[0] != ReplyStatus::NoService;
    // An answer from the service is one the service logged exactly once; a request the service accepted (it has
    // a reply line) reached its client: none was lost with the participant.
    if (from_service) {
      EXPECT_EQ(replyLines(log, id), 1u) << id;
    }
    if (replied.count(id)) {
      EXPECT_TRUE(from_service) << id << " was answered by the service but the client saw " << toString(answers[0]);
    }
  }
  for (const auto& id : replied) {
    EXPECT_EQ(replyLines(log, id), 1u) << id;
    EXPECT_TRUE(got.count(id)) << id << " answered but never seen";
  }
  shutting_down = int(count(log, "shutting down; the request was not processed"));
  std::string summary;
  for (const auto& [status, n] : statuses) summary += std::string(" ") + toString(status) + "=" + std::to_string(n);
  std::printf("SIGTERM under load: %zu requests,%s; %zu answered by the service (%d \"shutting down\")\n", got.size(),
              summary.c_str(), replied.size(), shutting_down);
  EXPECT_GE(statuses[ReplyStatus::Ok], 1);
  RecordProperty("shutting_down_answers", shutting_down);
}

}  // namespace
}  // namespace objrec::itest
