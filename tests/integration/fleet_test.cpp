// Several objrec-service instances on one domain (issue 15 section 1), with real processes on loopback: each
// request is answered by exactly one instance, also when one instance is killed (SIGKILL) mid-run, and a client
// that does not address instances (today's clients) is served exactly once too, as is each cloud a ROS 2 node
// publishes, before and after the instance that serves the ROS 2 topics is killed. The fleet's pure rules (who is
// picked, who serves the unaddressed path, what is a repeat) are checked first, without DDS.
#include "support/ros2_points.hpp"
#include "support/service_fixture.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/fleet.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <optional>
#include <set>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 4;  // 4..19: below every other executable's base
const Watchdog watchdog(std::chrono::seconds(400));

using Clock = std::chrono::steady_clock;
namespace fleet = dds::fleet;

fleet::Member member(const std::string& id, std::uint32_t workers, std::uint32_t queue, std::uint32_t in_flight) {
  fleet::Member m;
  m.service_id = id;
  m.workers = workers;
  m.queue_depth = queue;
  m.in_flight = in_flight;
  return m;
}

TEST(FleetRules, TheLeastLoadedInstanceIsPickedAndTiesAreDeterministic) {
  const std::vector<fleet::Member> live = {member("a", 1, 2, 1), member("b", 2, 1, 1), member("c", 1, 0, 1)};
  // Loads: a 3/1, b 2/2, c 1/1: b and c tie at 1.0.
  const auto first = fleet::pickMember(live, {});
  ASSERT_TRUE(first);
  EXPECT_NE(*first, "a");
  for (int i = 0; i < 5; ++i) EXPECT_EQ(fleet::pickMember(live, {}), first) << "a tie must be broken the same way";
  // What this client has outstanding counts: two more on c make b the least loaded (b 1.0, c 3.0).
  EXPECT_EQ(fleet::pickMember(live, {{"c", 2}}), std::optional<std::string>("b"));
  // Excluded (tried) instances are skipped; none left: nullopt.
  EXPECT_EQ(fleet::pickMember(live, {}, {"b", "c"}), std::optional<std::string>("a"));
  EXPECT_FALSE(fleet::pickMember(live, {}, {"a", "b", "c"}));
  EXPECT_FALSE(fleet::pickMember({}, {}));
  // Different clients (salts) need not prefer the same one of two idle instances, but each always the same.
  const std::vector<fleet::Member> idle = {member("x", 1, 0, 0), member("y", 1, 0, 0)};
  std::set<std::string> chosen;
  for (int c = 0; c < 16; ++c) {
    const std::string salt = "client" + std::to_string(c);
    const auto id = fleet::pickMember(idle, {}, {}, salt);
    ASSERT_TRUE(id);
    EXPECT_EQ(fleet::pickMember(idle, {}, {}, salt), id);
    chosen.insert(*id);
  }
  EXPECT_EQ(chosen.size(), 2u) << "16 clients all preferred the same idle instance";
}

TEST(FleetRules, TheSmallestLiveIdServesTheUnaddressedPath) {
  EXPECT_EQ(fleet::defaultPathHolder({"host:20", "host:100", "b"}), std::optional<std::string>("b"));
  EXPECT_FALSE(fleet::defaultPathHolder({}));
  fleet::MemberTable t;
  auto m = member("a", 1, 0, 0);
  m.seen = Clock::now() - std::chrono::seconds(10);
  m.status_writer = 7;
  t.update(m);
  auto n = member("b", 1, 0, 0);
  n.seen = Clock::now();
  n.status_writer = 8;
  t.update(n);
  // A member's uptime comes from its status (the others tell from it whether its join wait is over).
  dds::ServiceStatus st;
  st.service_id = "c";
  st.uptime_s = 2.5;
  EXPECT_EQ(fleet::memberOf(st, 9, Clock::now()).uptime_s, 2.5);
  EXPECT_EQ(t.expire(Clock::now(), std::chrono::seconds(3)), std::vector<std::string>{"a"});
  t.keepWriters({7});
  EXPECT_EQ(t.size(), 0u) << "a member whose status writer left is gone";
}

TEST(FleetRules, ARepeatedRequestIsSeenOnceWithinTheWindow) {
  fleet::SeenRequests seen(3);
  EXPECT_TRUE(seen.firstTime("c1", "r1"));
  EXPECT_FALSE(seen.firstTime("c1", "r1"));
  EXPECT_TRUE(seen.firstTime("c2", "r1")) << "request ids are per client";
  EXPECT_TRUE(seen.firstTime("c1", "r2"));
  EXPECT_TRUE(seen.firstTime("c1", "r3"));  // r1 of c1 leaves the window of 3
  EXPECT_TRUE(seen.firstTime("c1", "r1"));
  EXPECT_EQ(seen.size(), 3u);
  EXPECT_EQ(fleet::instancePartition("host:12*?"), "objrec.instance.host:12__");
}

class Fleet : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    for (const Query& q : readQueries(dataset)) clouds.push_back(loadCloud(q.file));
    // Failover within about 2 s of a kill: the instances' statuses come every second.
    std::ofstream(tmp / "fleet.yaml") << "dds:\n  fleet:\n    member_timeout_ms: 2000\n    join_wait_ms: 1500\n";
  }
  std::unique_ptr<ServiceProcess> start(const std::string& id, bool ros = false) {
    std::vector<std::string> args = {"--service-id", id, "--config", tmp / "fleet.yaml"};
    if (!ros) args.push_back("--no-ros");
    return std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 1, 64, args, tmp / (id + ".log")});
  }
  /// Starts fleet_a and fleet_b and waits until `c` can address both and has a service.
  void startTwo(std::unique_ptr<ServiceProcess>& a, std::unique_ptr<ServiceProcess>& b, Client& c) {
    a = start("fleet_a");
    b = start("fleet_b");
    ASSERT_TRUE(waitForInstances(c, 2, 30s)) << a->log() << b->log();
    ASSERT_TRUE(c.waitForService(15s));
  }
  /// Starts fleet_a and fleet_b with the ROS 2 topics and waits until `node` is matched with both and fleet_a,
  /// the smaller id, serves them (past its join wait, with fleet_b discovered).
  void startTwoForRos(std::unique_ptr<ServiceProcess>& a, std::unique_ptr<ServiceProcess>& b, RosNode& node) {
    a = start("fleet_a", true);
    b = start("fleet_b", true);
    ASSERT_TRUE(node.waitForService(30s, 2)) << a->log() << b->log();
    const auto end = Clock::now() + 30s;
    while (Clock::now() < end && a->log().find("event=default_path service_id=fleet_a serving=yes") == std::string::npos)
      std::this_thread::sleep_for(50ms);
    ASSERT_NE(a->log().find("event=default_path service_id=fleet_a serving=yes"), std::string::npos) << a->log();
    std::this_thread::sleep_for(500ms);  // fleet_b's join wait, which began at about the same time, is over too
  }
  ClientOptions client(bool address) const {
    ClientOptions c = clientOptions(domain);
    c.fleet.address_instances = address;
    c.fleet.member_timeout = std::chrono::milliseconds(2000);
    return c;
  }
  /// Waits until the client can address `n` instances (their statuses came, their partitions matched).
  static bool waitForInstances(Client& c, std::size_t n, std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      std::size_t ready = 0;
      for (const auto& i : c.instances()) ready += i.addressable ? 1 : 0;
      if (ready >= n) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }

  /// Sends `n` requests at once (asynchronously) and collects every callback by request id.
  struct Tally {
    std::mutex mutex;
    std::condition_variable cv;
    std::map<std::string, int> calls;
    std::map<std::string, ReplyStatus> status;
    int done = 0;
  };
  void sendAll(Client& c, int n, Tally& t, const std::function<void(int)>& after_reply = {}) {
    for (int i = 0; i < n; ++i) {
      c.recognizeAsync(clouds[std::size_t(i) % clouds.size()], RequestOptions{}, std::chrono::seconds(90),
                       [&t, after_reply](RecognitionReply r) {
                         int done = 0;
                         {
                           std::lock_guard<std::mutex> lock(t.mutex);
                           ++t.calls[r.request_id];
                           t.status[r.request_id] = r.status;
                           done = ++t.done;
                         }
                         t.cv.notify_all();
                         if (after_reply) after_reply(done);
                       });
    }
  }
  static bool waitDone(Tally& t, int n, std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(t.mutex);
    return t.cv.wait_for(lock, timeout, [&] { return t.done >= n; });
  }

  TempDir tmp{"fleet"};
  std::string dataset;
  int domain = 0;
  std::vector<PointCloud> clouds;
};

// Two instances, one client sending 24 requests at once: 24 answers, each request answered by exactly one
// instance, and both instances took a share.
TEST_F(Fleet, TwoInstancesAnswerEachRequestOnce) {
  std::unique_ptr<ServiceProcess> a, b;
  Client c(client(true));
  ASSERT_NO_FATAL_FAILURE(startTwo(a, b, c));
  constexpr int kN = 24;
  Tally t;
  sendAll(c, kN, t);
  ASSERT_TRUE(waitDone(t, kN, 120s)) << t.done << " of " << kN;
  for (const auto& [id, calls] : t.calls) {
    EXPECT_EQ(calls, 1) << id;
    EXPECT_EQ(t.status[id], ReplyStatus::Ok) << id;
  }
  EXPECT_EQ(t.calls.size(), std::size_t(kN));
  expectCleanStop(a);
  expectCleanStop(b);
  const auto ra = replies(a->log()), rb = replies(b->log());
  for (const auto& [id, calls] : t.calls) EXPECT_EQ((ra.count(id) ? ra.at(id) : 0) + (rb.count(id) ? rb.at(id) : 0), 1) << id;
  EXPECT_EQ(ra.size() + rb.size(), std::size_t(kN));
  EXPECT_GT(ra.size(), 0u) << "instance a served nothing";
  EXPECT_GT(rb.size(), 0u) << "instance b served nothing";
}

// A client that does not address instances (as today's clients) writes in the default partition: only the
// instance with the smallest id reads it, so each of its requests is answered once, by fleet_a.
TEST_F(Fleet, AnUnaddressedClientIsServedOnceByTheSmallestId) {
  auto a = start("fleet_a");
  auto b = start("fleet_b");
  {
    Client probe(client(true));
    ASSERT_TRUE(waitForInstances(probe, 2, 30s));
  }
  std::this_thread::sleep_for(3s);  // past join_wait_ms, and b has seen a
  Client c(client(false));
  ASSERT_TRUE(c.waitForService(15s));
  constexpr int kN = 12;
  Tally t;
  sendAll(c, kN, t);
  ASSERT_TRUE(waitDone(t, kN, 120s)) << t.done << " of " << kN;
  for (const auto& [id, calls] : t.calls) {
    EXPECT_EQ(calls, 1) << id;
    EXPECT_EQ(t.status[id], ReplyStatus::Ok) << id;
  }
  expectCleanStop(a);
  expectCleanStop(b);
  EXPECT_EQ(replies(a->log()).size(), std::size_t(kN));
  EXPECT_EQ(replies(b->log()).size(), 0u) << b->log();
}

// One of two instances killed (SIGKILL) with requests queued on it: the client sends them again to the other,
// and every request is still answered once (the survivor answers none twice).
TEST_F(Fleet, KillingOneInstanceMidRunLosesNoRequest) {
  std::unique_ptr<ServiceProcess> a, b;
  Client c(client(true));
  ASSERT_NO_FATAL_FAILURE(startTwo(a, b, c));
  constexpr int kN = 24;
  Tally t;
  std::atomic<bool> killed{false};
  const pid_t victim = b->pid();
  sendAll(c, kN, t, [&](int done) {
    if (done == 6 && !killed.exchange(true)) ::kill(victim, SIGKILL);
  });
  ASSERT_TRUE(waitDone(t, kN, 150s)) << t.done << " of " << kN;
  EXPECT_TRUE(killed.load());
  for (const auto& [id, calls] : t.calls) {
    EXPECT_EQ(calls, 1) << id;
    EXPECT_EQ(t.status[id], ReplyStatus::Ok) << id;
  }
  EXPECT_EQ(t.calls.size(), std::size_t(kN));
  EXPECT_NE(b->waitExit(5s), 0);
  expectCleanStop(a);
  const auto ra = replies(a->log()), rb = replies(b->log());
  for (const auto& [id, n] : ra) EXPECT_EQ(n, 1) << id << " answered twice by the survivor";
  std::size_t answered = 0;
  for (const auto& [id, calls] : t.calls) answered += (ra.count(id) || rb.count(id)) ? 1 : 0;
  // b logs a reply after writing it: the kill can take the log line of its one reply in flight (one worker).
  EXPECT_GE(answered, std::size_t(kN - 1));
  EXPECT_LT(rb.size(), std::size_t(kN / 2)) << "the kill came too late: nothing was resent";
  EXPECT_NE(a->log().find("event=member_left service_id=fleet_b"), std::string::npos) << a->log();
}

// An instance that stops answering without leaving (SIGSTOP: its status writer stays matched and, with a long
// member timeout, it stays a member): after fleet.resend_after the client sends its requests to the other one,
// and when the stopped instance resumes and answers late, the caller still gets one answer per request.
TEST_F(Fleet, ARequestUnansweredPastResendAfterGoesToAnotherInstanceAndIsCompletedOnce) {
  std::unique_ptr<ServiceProcess> a, b;
  ClientOptions o = client(true);
  o.fleet.member_timeout = std::chrono::milliseconds(120000);  // only the resend rule may move requests
  o.fleet.resend_after = std::chrono::milliseconds(1500);
  Client c(o);
  ASSERT_NO_FATAL_FAILURE(startTwo(a, b, c));
  ASSERT_EQ(::kill(b->pid(), SIGSTOP), 0);
  constexpr int kN = 8;
  Tally t;
  sendAll(c, kN, t);
  ASSERT_TRUE(waitDone(t, kN, 120s)) << t.done << " of " << kN;
  ASSERT_EQ(::kill(b->pid(), SIGCONT), 0);
  std::this_thread::sleep_for(3s);  // b answers what it had, late: those answers must not reach the caller again
  for (const auto& [id, calls] : t.calls) {
    EXPECT_EQ(calls, 1) << id;
    EXPECT_EQ(t.status[id], ReplyStatus::Ok) << id;
  }
  EXPECT_EQ(t.calls.size(), std::size_t(kN));
  expectCleanStop(a);
  expectCleanStop(b);
  const auto ra = replies(a->log());
  EXPECT_EQ(ra.size(), std::size_t(kN)) << "a answered every request, those resent to it included";
  EXPECT_GT(replies(b->log()).size(), 0u) << "nothing was sent to b: the resend was not tested";
  for (const auto& [id, n] : ra) EXPECT_EQ(n, 1) << id;
}

// The same request written twice into an instance's partition (a resend that reaches the instance that has it):
// computed and answered once.
TEST_F(Fleet, AnInstanceAnswersARepeatedRequestIdOnce) {
  auto a = start("fleet_a");
  dds::DdsSettings settings;
  settings.domain_id = domain;
  settings.network_interface = "lo";
  dds::Participant p(dds::Domain::acquire(settings));
  dds::Topic<dds::RecognitionRequestMsg> topic(p, dds::topics::kRequest);
  dds::Entity publisher = dds::makePublisher(p, fleet::instancePartition("fleet_a"));
  dds::Qos q;
  dds::topics::requestWriterQos(q);
  dds::Writer<dds::RecognitionRequestMsg> w(publisher.get(), topic, q);
  const auto end = Clock::now() + 30s;
  while (w.matched().current == 0 && Clock::now() < end) std::this_thread::sleep_for(20ms);
  ASSERT_GT(w.matched().current, 0u) << a->log();
  const PointCloud2Buffer cloud = toPointCloud2(clouds.front());
  dds::Arena arena;
  dds::RecognitionRequestMsg msg{};
  msg.request_id = arena.str("twice_1");
  msg.client_id = arena.str("raw_twice");
  msg.header = dds::makeHeader("sensor", arena);
  msg.input_kind = objrec_msg_dds__InputKind_Constants_POINT_CLOUD;
  dds::fillCloud(msg.cloud, cloud, msg.header, arena);
  dds::fillOptions(msg.options, RequestOptions{}, 30000, arena);
  w.write(msg);
  w.write(msg);
  msg.request_id = arena.str("twice_2");  // a different id is a different request
  w.write(msg);
  ASSERT_TRUE(w.waitForAcks(10s));
  const auto log_end = Clock::now() + 60s;
  while (replies(a->log()).size() < 2 && Clock::now() < log_end) std::this_thread::sleep_for(100ms);
  std::this_thread::sleep_for(1s);  // a second answer to twice_1 would come right after the first
  expectCleanStop(a);
  const auto r = replies(a->log());
  EXPECT_EQ(r.size(), 2u) << a->log();
  EXPECT_EQ(r.count("twice_1") ? r.at("twice_1") : 0, 1) << a->log();
  EXPECT_EQ(count(a->log(), "event=duplicate request_id=twice_1 "), 1u) << a->log();
}

// A ROS 2 node publishing on /objrec/points with plain ROS 2 QoS (no addressing) beside two instances: each cloud
// is recognised and answered once, by fleet_a (the smallest id); fleet_b reads the topic and recognises none.
TEST_F(Fleet, TwoInstancesRecogniseEachRos2CloudOnce) {
  RosNode node(domain);
  std::unique_ptr<ServiceProcess> a, b;
  ASSERT_NO_FATAL_FAILURE(startTwoForRos(a, b, node));
  constexpr int kN = 12;
  constexpr std::int32_t kSec = 1700000000;
  std::map<std::int32_t, int> answers;  // stamp.sec -> arrays received
  RosNode::Array out;
  // Taken while publishing: the reader keeps the last 10 arrays only (ROS 2's default depth).
  for (int i = 0; i < kN; ++i) {
    RosCloud ros(clouds[std::size_t(i) % clouds.size()], "fleet_ros", kSec + i, 0);
    node.publish(ros.msg);
    const auto next = Clock::now() + 100ms;
    while (Clock::now() < next)
      if (node.take(out, 5ms)) ++answers[out.sec];
  }
  const auto end = Clock::now() + 120s;
  while (answers.size() < std::size_t(kN) && Clock::now() < end)
    if (node.take(out, 1s)) ++answers[out.sec];
  // A second answer to a cloud would come right after the first (both instances got it at once).
  while (node.take(out, 2s)) ++answers[out.sec];
  EXPECT_EQ(answers.size(), std::size_t(kN)) << a->log() << b->log();
  for (const auto& [sec, n] : answers) EXPECT_EQ(n, 1) << "cloud " << sec - kSec << " answered " << n << " times";
  expectCleanStop(a);
  expectCleanStop(b);
  EXPECT_EQ(count(a->log(), "event=ros_detections frame_id=fleet_ros "), std::size_t(kN)) << a->log();
  EXPECT_EQ(count(b->log(), "event=ros_detections frame_id=fleet_ros "), 0u) << b->log();
}

// kill -9 of fleet_a, the instance that serves the ROS 2 topics, while a ROS 2 node publishes a cloud every 50 ms:
// fleet_b takes over. No cloud is answered twice or by the dead instance; before the kill at least 90 % are
// answered by fleet_a, and of the clouds published from 3 s after it at least 90 % by fleet_b. The takeover printed is the time from the kill to the
// publication of the first cloud fleet_b answered (to 50 ms); dds.fleet.takeover_ms (700 ms) aims under 1 s, the
// assertion allows 3 s so that a loaded machine does not fail it.
TEST_F(Fleet, KillingTheRos2HolderHandsTheTopicsToTheOtherInstance) {
  RosNode node(domain);
  std::unique_ptr<ServiceProcess> a, b;
  ASSERT_NO_FATAL_FAILURE(startTwoForRos(a, b, node));
  // A small cloud (every 20th point of a query): recognised in far less than the 50 ms between clouds.
  PointCloud small;
  for (std::size_t i = 0; i < clouds.front().size(); i += 20) small.points.push_back(clouds.front().points[i]);
  RosCloud ros(small, "fleet_ros", 0, 0);
  constexpr std::int32_t kSec = 1700000000;
  constexpr int kBefore = 40, kAfter = 120;  // 2 s before the kill, 6 s after it
  constexpr auto kPeriod = 50ms;
  std::vector<Clock::time_point> published;
  std::map<std::int32_t, std::vector<dds_instance_handle_t>> answers;  // stamp.sec -> the writers that answered
  RosNode::Array out;
  auto drainUntil = [&](Clock::time_point until) {
    do {
      if (node.take(out, 1ms)) answers[out.sec].push_back(out.writer);
    } while (Clock::now() < until);
  };
  Clock::time_point killed_at;
  for (int i = 0; i < kBefore + kAfter; ++i) {
    if (i == kBefore) {
      killed_at = Clock::now();
      ASSERT_EQ(::kill(a->pid(), SIGKILL), 0);
    }
    ros.msg.header.stamp.sec = kSec + i;
    published.push_back(Clock::now());
    node.publish(ros.msg);
    drainUntil(published.back() + kPeriod);
  }
  drainUntil(Clock::now() + 5s);  // the last answers of the survivor's queue
  EXPECT_NE(a->waitExit(5s), 0);

  // The writer of the answers before the kill is fleet_a's; every later answer must come from another writer.
  dds_instance_handle_t writer_a = 0;
  for (int i = 0; i < kBefore / 2 && !writer_a; ++i)
    if (answers.count(kSec + i)) writer_a = answers[kSec + i].front();
  ASSERT_NE(writer_a, 0u) << "no answer before the kill" << a->log() << b->log();
  std::optional<double> takeover_ms;
  int answered_after = 0, answered_before = 0;
  for (int i = 0; i < kBefore + kAfter; ++i) {
    const auto it = answers.find(kSec + i);
    const std::size_t n = it == answers.end() ? 0 : it->second.size();
    EXPECT_LE(n, 1u) << "cloud " << i << " answered " << n << " times";
    if (i < kBefore - 10) answered_before += n ? 1 : 0;
    if (i < kBefore || n == 0) continue;
    EXPECT_NE(it->second.front(), writer_a) << "cloud " << i << " answered by the killed instance";
    ++answered_after;
    if (!takeover_ms) takeover_ms = std::chrono::duration<double, std::milli>(published[std::size_t(i)] - killed_at).count();
  }
  // A loaded machine (ctest -j2 beside other services) may drop a cloud from a reader's history: the shares,
  // not every single cloud, are asserted.
  EXPECT_GE(answered_before, (kBefore - 10) * 9 / 10) << "of " << kBefore - 10 << " clouds well before the kill";
  int late = 0, late_answered = 0;
  for (int i = kBefore; i < kBefore + kAfter; ++i) {
    const double after_kill_s = std::chrono::duration<double>(published[std::size_t(i)] - killed_at).count();
    if (after_kill_s <= 3.0) continue;
    ++late;
    late_answered += answers.count(kSec + i) ? 1 : 0;
  }
  EXPECT_GE(late_answered, late * 9 / 10) << "of " << late << " clouds published more than 3 s after the kill";
  ASSERT_TRUE(takeover_ms) << "fleet_b answered nothing after the kill" << b->log();
  std::printf("ROS 2 takeover after kill -9 of the holder: %.0f ms (the first cloud fleet_b answered was published "
              "that long after the kill; a cloud every 50 ms; %d of %d clouds after the kill answered)\n",
              *takeover_ms, answered_after, kAfter);
  EXPECT_LT(*takeover_ms, 3000.0) << b->log();
  expectCleanStop(b);
  EXPECT_NE(b->log().find("event=default_path service_id=fleet_b serving=yes"), std::string::npos) << b->log();
}

// An instance with a smaller id joins while fleet_b serves the ROS 2 topics alone and a cloud is published every
// 50 ms: the topics pass to the newcomer when its join wait ends, with no cloud lost meanwhile. The newcomer is
// heard during its join wait, but the holder only yields to it once that wait is over, so the handover can
// overlap (both answer a cloud) for about the time the two take to discover each other, and leaves no gap.
// Printed: the clouds answered by none and by both around the handover.
TEST_F(Fleet, ASmallerIdJoiningTakesTheRos2TopicsWithoutAGap) {
  RosNode node(domain);
  std::unique_ptr<ServiceProcess> b = start("fleet_b", true);
  ASSERT_TRUE(node.waitForService(30s, 1)) << b->log();
  {
    const auto end = Clock::now() + 30s;
    while (Clock::now() < end && b->log().find("event=default_path service_id=fleet_b serving=yes") == std::string::npos)
      std::this_thread::sleep_for(50ms);
    ASSERT_NE(b->log().find("event=default_path service_id=fleet_b serving=yes"), std::string::npos) << b->log();
  }
  PointCloud small;
  for (std::size_t i = 0; i < clouds.front().size(); i += 20) small.points.push_back(clouds.front().points[i]);
  RosCloud ros(small, "fleet_ros", 0, 0);
  constexpr std::int32_t kSec = 1700000000;
  constexpr int kBefore = 20, kAfter = 120;  // 1 s before fleet_a starts, 6 s after
  constexpr auto kPeriod = 50ms;
  std::vector<Clock::time_point> published;
  std::map<std::int32_t, std::vector<dds_instance_handle_t>> answers;
  RosNode::Array out;
  auto drainUntil = [&](Clock::time_point until) {
    do {
      if (node.take(out, 1ms)) answers[out.sec].push_back(out.writer);
    } while (Clock::now() < until);
  };
  std::unique_ptr<ServiceProcess> a;
  Clock::time_point started_a;
  for (int i = 0; i < kBefore + kAfter; ++i) {
    if (i == kBefore) {
      started_a = Clock::now();
      a = start("fleet_a", true);
    }
    ros.msg.header.stamp.sec = kSec + i;
    published.push_back(Clock::now());
    node.publish(ros.msg);
    drainUntil(published.back() + kPeriod);
  }
  drainUntil(Clock::now() + 5s);

  dds_instance_handle_t writer_b = 0;
  for (int i = 0; i < kBefore && !writer_b; ++i)
    if (answers.count(kSec + i)) writer_b = answers[kSec + i].front();
  ASSERT_NE(writer_b, 0u) << "no answer before fleet_a started" << b->log();
  int unanswered = 0, twice = 0, late = 0, late_by_a = 0;
  for (int i = kBefore; i < kBefore + kAfter; ++i) {
    const auto it = answers.find(kSec + i);
    const std::size_t n = it == answers.end() ? 0 : it->second.size();
    unanswered += n == 0 ? 1 : 0;
    twice += n > 1 ? 1 : 0;
    if (std::chrono::duration<double>(published[std::size_t(i)] - started_a).count() <= 4.0) continue;
    ++late;
    late_by_a += n == 1 && it->second.front() != writer_b ? 1 : 0;
  }
  std::printf("ROS 2 handover to a smaller id joining: of %d clouds published after it started, %d answered by "
              "none, %d by both (a cloud every 50 ms; join wait 1.5 s)\n", kAfter, unanswered, twice);
  // The join wait is 30 clouds: losing them was the failure this guards. A loaded machine may drop a cloud from a
  // reader's history, and discovery takes some hundreds of ms at most.
  EXPECT_LE(unanswered, 6) << a->log() << b->log();
  EXPECT_LE(twice, 10) << a->log() << b->log();
  EXPECT_GE(late_by_a, late * 9 / 10) << "of " << late << " clouds published more than 4 s after fleet_a started";
  expectCleanStop(a);
  expectCleanStop(b);
  EXPECT_NE(a->log().find("event=default_path service_id=fleet_a serving=yes"), std::string::npos) << a->log();
}

}  // namespace
}  // namespace objrec::itest
