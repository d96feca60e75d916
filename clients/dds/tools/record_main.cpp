// objrec-record: stores the point clouds seen on a DDS topic, with their timestamps, in a recording file
// (format: clients/dds/include/objrec/recording.hpp).
//
//   objrec-record --out FILE.orec [--domain N] [--interface lo] [--security DIR] [--topic rt/objrec/points] [--count N]
//                 [--duration-s S] [--best-effort]
//
// --topic is a sensor_msgs/PointCloud2 topic (default the ROS 2 topic /objrec/points, DDS name rt/objrec/points),
// or objrec/request to record the clouds that clients send to objrec-service. Runs until --count clouds, until
// --duration-s, or until SIGINT/SIGTERM; each record is flushed as it is written. The summary goes to stderr.
// Exit codes: 0 ok, 2 bad option, 5 DDS or file error.
#include "cli_common.hpp"

#include "objrec/dds/convert.hpp"
#include "objrec/dds/dds.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/error.hpp"
#include "objrec/recording.hpp"

#include <spdlog/spdlog.h>

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace {

using objrec::Error;
using objrec::ErrorCode;
using Clock = std::chrono::steady_clock;

std::int64_t wallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct Options {
  std::string out, topic = objrec::dds::topics::kRosPoints, interface, security;
  int domain = 0;
  long count = 0;
  double duration_s = 0;
  bool best_effort = false;
};

objrec::RecordedCloud recordOf(const objrec::dds::PointCloud2Msg& m, const std::string& topic) {
  objrec::RecordedCloud r;
  r.received_ns = wallNs();
  r.stamp_sec = m.header.stamp.sec;
  r.stamp_nanosec = m.header.stamp.nanosec;
  r.topic = topic;
  r.cloud = objrec::dds::toBuffer(m);
  return r;
}

template <class T>
int recordLoop(const Options& o, const objrec::dds::Participant& p, const std::atomic<bool>& stop,
               objrec::RecordingWriter& writer, const objrec::dds::PointCloud2Msg& (*cloudOf)(const T&)) {
  namespace dds = objrec::dds;
  dds::Topic<T> topic(p, o.topic);
  dds::Qos q;
  if (o.best_effort) q.bestEffort().volatileDurability().keepLast(10);
  else q.reliable().volatileDurability().keepAll().resourceLimits(64, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);  // bounded: see topics.hpp
  dds::Reader<T> reader(p, topic, q);
  dds::ReadCondition cond(reader.get(), o.topic);
  dds::WaitSet ws(p);
  ws.attach(cond.get(), 1, o.topic);
  const auto end = o.duration_s > 0 ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                         std::chrono::duration<double>(o.duration_s))
                                    : Clock::time_point::max();
  spdlog::info("recording {} on domain {} into {}", o.topic, o.domain, o.out);
  while (!stop && Clock::now() < end && (o.count <= 0 || long(writer.count()) < o.count)) {
    ws.wait(std::chrono::milliseconds(100));
    dds::Sample<T> s;
    while (reader.takeValid(s) && (o.count <= 0 || long(writer.count()) < o.count)) {
      const dds::PointCloud2Msg& m = cloudOf(*s);
      writer.write(recordOf(m, o.topic));
      spdlog::debug("cloud {}: {} x {} points, stamp {}.{:09d}", writer.count(), m.width, m.height, m.header.stamp.sec,
                    m.header.stamp.nanosec);
    }
  }
  ws.detach(cond.get(), o.topic);
  return 0;
}

const objrec::dds::PointCloud2Msg& plainCloud(const objrec::dds::PointCloud2Msg& m) { return m; }
const objrec::dds::PointCloud2Msg& requestCloud(const objrec::dds::RecognitionRequestMsg& m) { return m.cloud; }

}  // namespace

int main(int argc, char** argv) {
  objrec::cli::setupLogging("objrec-record");
  CLI::App app{"objrec-record: store the point clouds seen on a DDS topic, with their timestamps, in a file"};
  app.footer("Exit codes: 0 ok, 2 bad option, 5 DDS or file error. Format: clients/dds/include/objrec/recording.hpp.");
  Options o;
  bool verbose = false;
  app.add_option("--out", o.out, "recording file to write (truncated)")->required();
  app.add_option("--domain", o.domain, "DDS domain")->capture_default_str();
  app.add_option("--interface", o.interface, "network interface for DDS ('lo' = loopback only)");
  app.add_option("--security", o.security, "DDS Security identity folder (scripts/make-security.sh DIR: DIR/recognizer)");
  app.add_option("--topic", o.topic, "PointCloud2 topic (DDS name), or objrec/request")->capture_default_str();
  app.add_option("--count", o.count, "stop after this many clouds (0 = no limit)");
  app.add_option("--duration-s", o.duration_s, "stop after this many seconds (0 = no limit)");
  app.add_flag("--best-effort", o.best_effort, "subscribe best-effort (for publishers with ROS 2 sensor-data QoS)");
  app.add_flag("-v,--verbose", verbose, "debug logging");

  // SIGINT/SIGTERM end the recording: blocked here, received by a helper thread that sets `stop`.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::atomic<bool> stop{false}, done{false};
  std::thread signals([&] {
    const timespec timeout{0, 100 * 1000 * 1000};
    while (!done)
      if (sigtimedwait(&set, nullptr, &timeout) > 0) stop = true;
  });
  struct Join {
    std::atomic<bool>& done;
    std::thread& t;
    ~Join() {
      done = true;
      t.join();
    }
  } join{done, signals};

  return objrec::cli::run(app, argc, argv, [&]() -> int {
    objrec::cli::setVerbose(verbose);
    if (o.count < 0 || o.duration_s < 0) throw Error(ErrorCode::InvalidInput, "--count and --duration-s must be >= 0");
    objrec::dds::DdsSettings s;
    s.domain_id = o.domain;
    s.network_interface = o.interface;
    s.security_folder = o.security;
    objrec::dds::Participant p(objrec::dds::Domain::acquire(s));
    objrec::RecordingWriter writer(o.out);
    const auto t0 = Clock::now();
    const int rc = o.topic == objrec::dds::topics::kRequest
                       ? recordLoop<objrec::dds::RecognitionRequestMsg>(o, p, stop, writer, &requestCloud)
                       : recordLoop<objrec::dds::PointCloud2Msg>(o, p, stop, writer, &plainCloud);
    spdlog::info("recorded {} cloud(s) from {} in {:.1f} s into {}", writer.count(), o.topic,
                 std::chrono::duration<double>(Clock::now() - t0).count(), o.out);
    return rc;
  });
}
