// objrec-service: the recognition service over Cyclone DDS.
//
//   objrec-service --db FILE [--config FILE] [--stereo-config FILE] [--domain N] [--interface lo] [--workers N] [--queue N]
//                  [--threads-per-request N] [--no-ros] [--create] [--security DIR] [--log-level info]
//
// Serves recognition requests (objrec/request), live enrolment (objrec/enrolment/request), the catalogue
// (objrec/catalogue) and a status topic (objrec/status), and the ROS 2 topics /objrec/points, the stereo pair and
// the depth image -> /objrec/detections, until SIGINT or SIGTERM, on which it shuts down gracefully (server.hpp).
//
// Logs go to stderr, one line per event, as key=value pairs with the request id (event=reply request_id=...).
// Exit codes as the other tools: 0 after a clean shutdown, 3 database not found, 4 database error, 5 DDS
// (network) error, 6 config error, 2 bad option.
#include "server.hpp"

#include "objrec/config.hpp"
#include "objrec/dds/dds_config.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/stereo_config.hpp"
#include "objrec/underwater/underwater_config.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <ctime>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

namespace {

// SIGINT / SIGTERM are blocked in every thread (the mask is set before any thread starts, DDS's included) and
// received by one thread with sigtimedwait, which then calls Server::requestStop() -- an ordinary function
// call, not a signal handler, so nothing async-signal-unsafe happens in signal context.
class SignalWatcher {
 public:
  SignalWatcher() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
  }
  ~SignalWatcher() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }
  void start() {
    thread_ = std::thread([this] {
      const timespec timeout{0, 200 * 1000 * 1000};
      while (!done_) {
        const int sig = sigtimedwait(&set_, nullptr, &timeout);
        if (sig <= 0) continue;
        spdlog::info("event=signal signal={}", sig == SIGINT ? "SIGINT" : "SIGTERM");
        requested_ = true;
        std::lock_guard<std::mutex> lock(mutex_);
        if (server_) server_->requestStop();
      }
    });
  }
  void attach(objrec::service::Server* server) {
    std::lock_guard<std::mutex> lock(mutex_);
    server_ = server;
    if (server_ && requested_) server_->requestStop();  // a signal during start-up
  }
  bool requested() const { return requested_; }

 private:
  sigset_t set_;
  std::thread thread_;
  std::atomic<bool> done_{false}, requested_{false};
  std::mutex mutex_;
  objrec::service::Server* server_ = nullptr;
};

}  // namespace

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("objrec-service");
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %n %^%l%$ %v");
  spdlog::set_default_logger(logger);

  CLI::App app{"objrec-service: 3D object recognition over DDS (recognition, live enrolment, catalogue, ROS 2 topics)"};
  objrec::service::ServerOptions o;
  std::string config_path, stereo_config_path, log_level = "info";
  int queue = int(o.queue_capacity);
  app.add_option("--db", o.db_path, "model database file (SQLite)")->required();
  app.add_flag("--create", o.create_db, "create an empty model database when the file does not exist");
  app.add_option("--config", config_path, "YAML config (objrec-recognize --print-config shows every key)");
  app.add_option("--stereo-config", stereo_config_path,
                 "YAML with a `stereo:` section (objrec-stereo --print-config): matcher, world frame, depth images; "
                 "for STEREO / DEPTH requests and the ROS 2 image topics (default: --config's stereo section, else the library defaults)");
  app.add_option("--domain", o.dds.domain_id, "DDS domain id, 0..232")->capture_default_str();
  app.add_option("--interface", o.dds.network_interface,
                 "network interface name or address for DDS; 'lo' = loopback only (default: Cyclone's choice)");
  app.add_option("--workers", o.workers, "recognition worker threads (0 = one per hardware thread)")->capture_default_str();
  app.add_option("--queue", queue, "requests that may wait for a worker; more get OVERLOADED")->capture_default_str();
  app.add_option("--threads-per-request", o.threads_per_request,
                 "threads of one recognition (recognition.threads; 0 = all cores)")->capture_default_str();
  app.add_flag("!--no-ros", o.ros, "do not serve the ROS 2 topics (/objrec/points, the stereo and depth image topics, /objrec/detections)");
  double max_sample_mib = 0;
  app.add_option("--max-sample-mib", max_sample_mib,
                 "samples larger than this [MiB] are dropped by Cyclone before they are read (0 = from "
                 "recognition.input.max_points: 32 bytes a point plus 8 MiB)")->capture_default_str();
  std::string security;
  app.add_option("--security", security,
                 "DDS Security identity folder (scripts/make-security.sh DIR: DIR/service); default: the config "
                 "file's dds.security, else none");
  app.add_option("--service-id", o.service_id, "name in the status topic (default host:pid)");
  std::string shard;
  app.add_option("--shard", shard,
                 "serve part K/N of a database split by `objrec-enroll split` (--db is that part's file); default: the "
                 "config file's dds.fleet.shard, else the whole database");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  app.footer("Exit codes: 0 clean shutdown, 2 bad option, 3 database not found, 4 database error, 5 DDS error, "
             "6 config error, 70 internal error.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (queue < 1) {
    spdlog::error("--queue must be >= 1");
    return 2;
  }
  o.queue_capacity = std::size_t(queue);
  if (!(max_sample_mib >= 0)) {
    spdlog::error("--max-sample-mib must be >= 0");
    return 2;
  }
  o.dds.max_sample_bytes = std::size_t(max_sample_mib * 1024 * 1024);

  SignalWatcher signals;  // before any thread exists, so that every thread inherits the blocked mask
  signals.start();
  try {
    o.config = config_path.empty() ? objrec::Config{} : objrec::loadConfig(config_path);
    objrec::validateConfig(o.config);
    o.dds.security_folder = objrec::dds::chooseSecurityFolder(security, config_path);
    o.fleet = objrec::dds::chooseFleetParams(config_path);
    if (!shard.empty()) o.fleet.shard = shard;
    objrec::dds::fleet::parseShard(o.fleet.shard);  // a bad K/N is an error before anything starts
    if (!o.dds.security_folder.empty()) spdlog::info("event=security folder={}", o.dds.security_folder);
    // The stereo settings: --stereo-config's `stereo:` section, else --config's (one file can hold everything).
    // The underwater images' settings: --config's `underwater:` section (the defaults without one).
    if (!config_path.empty()) o.underwater = objrec::underwater::loadUnderwaterParams(config_path);
    if (!stereo_config_path.empty()) o.stereo = objrec::stereo::loadStereoParams(stereo_config_path);
    else if (!config_path.empty()) o.stereo = objrec::stereo::loadStereoParams(config_path);
    objrec::service::Server server(std::move(o));
    struct Detach {  // destroyed before `server`, also when run() throws
      SignalWatcher& s;
      ~Detach() { s.attach(nullptr); }
    } detach{signals};
    signals.attach(&server);
    server.run();
  } catch (const objrec::Error& e) {
    spdlog::error("event=fatal kind={} message=\"{}\"", objrec::toString(e.code()), e.what());
    return objrec::exitCodeFor(e.code());
  } catch (const std::exception& e) {
    spdlog::error("event=fatal kind=internal message=\"{}\"", e.what());
    return 70;
  }
  return 0;
}
