// Record and replay, as a test engineer uses them: objrec-record stores what a ROS 2 publisher sends on
// /objrec/points while the service answers it; objrec-replay sends the recording again and the same recording
// gives the same results, run after run; a difference is reported with a non-zero exit.
#include "support/service_fixture.hpp"

#include "objrec/recording.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>

#ifndef OBJREC_RECORD_EXE
#error "OBJREC_RECORD_EXE and OBJREC_REPLAY_EXE must name the tools"
#endif

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 212;
const Watchdog watchdog(std::chrono::seconds(150));

/// An extra process (objrec-record) running beside the test, its output in a file.
class Background {
 public:
  Background(const std::string& command, const std::string& log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      ::execl("/bin/sh", "sh", "-c", ("exec " + command + " >" + log + " 2>&1").c_str(), (char*)nullptr);
      std::_Exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  /// Waits for the exit (SIGKILL after `timeout`); returns the exit code or -1.
  int wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }
  void signal(int sig) { ::kill(pid_, sig); }

 private:
  pid_t pid_ = 0;
};

class RecordReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    service = std::make_unique<ServiceProcess>(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
    Client probe(clientOptions(domain));
    ASSERT_TRUE(probe.waitForService(20s)) << service->log();
  }
  void TearDown() override {
    expectCleanStop(service);
  }
  std::string dds() const { return " --domain " + std::to_string(domain) + " --interface lo"; }
  ProcessResult replay(const std::string& args) {
    return runProcess(std::string(OBJREC_REPLAY_EXE) + dds() + " " + args, tmp.path());
  }

  TempDir tmp{"record-replay"};
  std::string dataset;
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
};

TEST_F(RecordReplay, RecordsTheRosTopicAndReplaysItWithTheSameResults) {
  const auto queries = readQueries(dataset);
  // 1. Record while the queries are published on the ROS 2 topic (objrec-replay --mode ros, as a robot would).
  Background recorder(std::string(OBJREC_RECORD_EXE) + dds() + " --count " + std::to_string(queries.size()) +
                          " --out " + q(tmp / "run.orec"),
                      tmp / "record.log");
  // --min-readers 2: the service and the recorder, so that the recorder sees the first cloud too.
  const ProcessResult live = replay("--mode ros --min-readers 2 --timeout-ms 20000 --save " + q(tmp / "ros.jsonl") + " " +
                                    q(dataset + "/queries"));
  ASSERT_EQ(live.exit_code, 0) << live.err;
  ASSERT_EQ(recorder.wait(20s), 0) << readFile(tmp / "record.log");
  const auto ros_docs = lines(readFile(tmp / "ros.jsonl"));
  ASSERT_EQ(ros_docs.size(), queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const auto doc = nlohmann::json::parse(ros_docs[i]);
    EXPECT_EQ(doc["id"], queries[i].id);
    ASSERT_EQ(doc["objects"].size(), 1u) << doc;
    EXPECT_EQ(doc["objects"][0]["object"], queries[i].object);
  }

  // 2. The recording holds every cloud, in order, with its points as published and a timestamp.
  RecordingReader reader(tmp / "run.orec");
  std::int64_t last_ns = 0;
  for (const Query& query : queries) {
    SCOPED_TRACE(query.id);
    const auto rec = reader.next();
    ASSERT_TRUE(rec);
    EXPECT_EQ(rec->topic, "rt/objrec/points");
    EXPECT_GE(rec->received_ns, last_ns);
    last_ns = rec->received_ns;
    EXPECT_GT(rec->stamp_sec, 0);
    const PointCloud original = loadCloud(query.file);
    const PointCloud recorded = fromPointCloud2(rec->cloud.view());
    ASSERT_EQ(recorded.size(), original.size());
    EXPECT_EQ(std::memcmp(recorded.points.data(), original.points.data(), original.size() * sizeof(original.points[0])), 0);
  }
  EXPECT_FALSE(reader.next());
  EXPECT_FALSE(reader.truncated());

  // 3. Replayed as requests, twice: the second run compares equal to the first.
  ProcessResult first = replay("--rate 20 --save " + q(tmp / "first.jsonl") + " " + q(tmp / "run.orec"));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  ProcessResult second = replay("--compare " + q(tmp / "first.jsonl") + " --save " + q(tmp / "second.jsonl") + " " +
                                q(tmp / "run.orec"));
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_NE(second.err.find("0 difference(s)"), std::string::npos) << second.err;
  const auto a = lines(readFile(tmp / "first.jsonl"));
  ASSERT_EQ(a.size(), queries.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto doc = nlohmann::json::parse(a[i]);
    ASSERT_EQ(doc["objects"].size(), 1u) << doc;
    EXPECT_EQ(doc["objects"][0]["object"], queries[i].object);
    // The request path and the ROS 2 path agree on the same cloud.
    const auto ros = nlohmann::json::parse(ros_docs[i]);
    EXPECT_EQ(doc["objects"][0]["t"], ros["objects"][0]["t"]);
  }

  // 4. A changed result is reported, naming the cloud, with exit code 1.
  std::string text = readFile(tmp / "first.jsonl");
  const std::string from = "\"object\":\"" + queries[1].object + "\"";
  text.replace(text.find(from, text.find("\"index\":1,")), from.size(), "\"object\":\"something_else\"");
  { std::ofstream(tmp / "changed.jsonl") << text; }
  ProcessResult changed = replay("--compare " + q(tmp / "changed.jsonl") + " " + q(tmp / "run.orec"));
  EXPECT_EQ(changed.exit_code, 1) << changed.err;
  EXPECT_NE(changed.err.find("difference at cloud 1 (000001): object 0: something_else -> " + queries[1].object),
            std::string::npos)
      << changed.err;
  EXPECT_NE(changed.err.find("1 difference(s)"), std::string::npos) << changed.err;
}

TEST_F(RecordReplay, RecorderStopsOnSigtermAndReplayRefusesBadInput) {
  Background recorder(std::string(OBJREC_RECORD_EXE) + dds() + " --out " + q(tmp / "empty.orec"), tmp / "record.log");
  std::this_thread::sleep_for(1000ms);
  recorder.signal(SIGTERM);
  ASSERT_EQ(recorder.wait(20s), 0) << readFile(tmp / "record.log");
  EXPECT_NE(readFile(tmp / "record.log").find("recorded 0 cloud(s)"), std::string::npos) << readFile(tmp / "record.log");

  ProcessResult r = replay(q(tmp / "empty.orec"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("holds no clouds"), std::string::npos) << r.err;
  { std::ofstream(tmp / "not.orec") << "hello"; }
  r = replay(q(tmp / "not.orec"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("not an objrec recording"), std::string::npos) << r.err;
  r = replay(q(tmp / "missing.orec"));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  r = replay("--mode udp " + q(dataset + "/queries"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

// The file format on its own: a round trip keeps every byte, a killed recorder's partial record is ignored.
TEST(RecordingFormat, RoundTripAndTruncatedLastRecord) {
  TempDir tmp("recording-format");
  PointCloud c;
  for (int i = 0; i < 100; ++i) c.points.emplace_back(0.01f * float(i), -0.5f, 1.0f + 0.001f * float(i));
  c.width = 100;
  RecordedCloud a;
  a.received_ns = 1234567890123456789;
  a.stamp_sec = -7;
  a.stamp_nanosec = 999999999;
  a.topic = "rt/objrec/points";
  a.cloud = toPointCloud2(c);
  a.cloud.frame_id = "camera";
  {
    RecordingWriter w(tmp / "a.orec");
    w.write(a);
    w.write(a);
    EXPECT_EQ(w.count(), 2u);
  }
  {
    RecordingReader r(tmp / "a.orec");
    for (int i = 0; i < 2; ++i) {
      const auto b = r.next();
      ASSERT_TRUE(b);
      EXPECT_EQ(b->received_ns, a.received_ns);
      EXPECT_EQ(b->stamp_sec, a.stamp_sec);
      EXPECT_EQ(b->stamp_nanosec, a.stamp_nanosec);
      EXPECT_EQ(b->topic, a.topic);
      EXPECT_EQ(b->cloud.frame_id, "camera");
      EXPECT_EQ(b->cloud.width, a.cloud.width);
      EXPECT_EQ(b->cloud.point_step, a.cloud.point_step);
      EXPECT_EQ(b->cloud.row_step, a.cloud.row_step);
      ASSERT_EQ(b->cloud.fields.size(), a.cloud.fields.size());
      for (std::size_t k = 0; k < a.cloud.fields.size(); ++k) {
        EXPECT_EQ(b->cloud.fields[k].name, a.cloud.fields[k].name);
        EXPECT_EQ(b->cloud.fields[k].offset, a.cloud.fields[k].offset);
        EXPECT_EQ(b->cloud.fields[k].datatype, a.cloud.fields[k].datatype);
      }
      EXPECT_EQ(b->cloud.data, a.cloud.data);
    }
    EXPECT_FALSE(r.next());
    EXPECT_FALSE(r.truncated());
  }
  fs::resize_file(tmp / "a.orec", fs::file_size(tmp / "a.orec") - 10);
  RecordingReader r(tmp / "a.orec");
  EXPECT_TRUE(r.next());
  EXPECT_FALSE(r.next());
  EXPECT_TRUE(r.truncated());
}

}  // namespace
}  // namespace objrec::itest
