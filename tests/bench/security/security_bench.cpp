// objrec-bench-security: what DDS Security costs a recognition round trip, plain and secured in the same run.
//
//   objrec-bench-security [--preset demo] [--requests 30] [--points 50000] [--domain 86] [--work DIR]
//
// Makes identity folders with scripts/make-security.sh, enrols the preset (datagen, the real Enroller), starts
// two objrec-service processes on loopback -- plain on --domain, secured (--security DIR/service) on --domain+1 --
// and sends the preset's first scene subsampled to --points points (a table-top cloud of the size a robot sends)
// to each in turn, --requests rounds, from one objrec::Client each (the secured one with DIR/recognizer), so that
// both see the same machine load. Prints per path the round trip p50 / p95 / mean, the service's own time
// (receipt to reply), and the transport share (round trip - service time), and the secured - plain differences.
// Not a test: it asserts nothing and is not run by ctest.
#include "objrec/client.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/model_db.hpp"

#include "../support/bench_support.hpp"

#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using objrec::bench::percentile;

double mean(const std::vector<double>& v) { return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }

pid_t startService(const std::string& db, int domain, const std::string& security, const std::string& log) {
  std::vector<std::string> args = {OBJREC_SERVICE_EXE, "--db", db, "--domain", std::to_string(domain), "--interface", "lo",
                                   "--workers", "1", "--log-level", "warn"};
  if (!security.empty()) args.insert(args.end(), {"--security", security});
  return objrec::bench::startLogged(args, log);
}

void stopService(pid_t pid) {
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
}

struct Figures {
  std::vector<double> round_trip, service, transport;
  int failed = 0;
  void add(const objrec::RecognitionReply& r) {
    if (!r.ok()) {
      ++failed;
      return;
    }
    round_trip.push_back(r.round_trip_ms);
    service.push_back(r.service_ms);
    transport.push_back(r.round_trip_ms - r.service_ms);
  }
  void print(const char* name) const {
    std::printf("  %-8s round trip p50 %7.2f  p95 %7.2f  mean %7.2f ms | service p50 %7.2f ms | transport p50 %6.2f  "
                "p95 %6.2f ms | failed %d\n",
                name, percentile(round_trip, 0.5), percentile(round_trip, 0.95), mean(round_trip),
                percentile(service, 0.5), percentile(transport, 0.5), percentile(transport, 0.95), failed);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-bench-security: a recognition round trip over plain and over secured DDS, same run"};
  std::string preset = "demo", work;
  int requests = 30, domain = 86;
  std::size_t points = 50000;
  app.add_option("--preset", preset, "datagen preset for the database and the cloud")->capture_default_str();
  app.add_option("--requests", requests, "rounds (one plain and one secured request each)")->capture_default_str();
  app.add_option("--points", points, "points of the cloud")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain of the plain service; the secured one uses the next")->capture_default_str();
  app.add_option("--work", work, "folder for the dataset, database, identities and logs (default: a temp folder)");
  CLI11_PARSE(app, argc, argv);
  if (work.empty()) work = (fs::temp_directory_path() / ("objrec-bench-security-" + std::to_string(getpid()))).string();
  fs::create_directories(work);
  const std::string dataset = work + "/dataset", db = work + "/models.db", sec = work + "/security";

  if (!fs::exists(dataset)) objrec::datagen::generateDataset(objrec::datagen::presetSpec(preset), dataset);
  if (!fs::exists(db)) {
    auto d = objrec::ModelDatabase::open(db, objrec::OpenMode::ReadWrite, true);
    objrec::Enroller enroller(d, objrec::Config{});
    enroller.importDataset(dataset);
  }
  if (!fs::exists(sec + "/service")) {
    const std::string cmd = "bash '" OBJREC_MAKE_SECURITY "' '" + sec + "' >/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "make-security.sh failed\n";
      return 2;
    }
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(dataset) / "queries")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  auto scene = std::find_if(files.begin(), files.end(), [](const fs::path& f) { return f.filename().string()[0] == 's'; });
  if (scene == files.end()) {
    std::cerr << "preset " << preset << " has no scene to take the cloud from\n";
    return 2;
  }
  const objrec::PointCloud full = objrec::loadCloud(scene->string());
  const objrec::PointCloud cloud = objrec::bench::subsample(full, points);

  const pid_t plain_pid = startService(db, domain, "", work + "/plain.log");
  const pid_t secured_pid = startService(db, domain + 1, sec + "/service", work + "/secured.log");
  int rc = 0;
  try {
    objrec::ClientOptions po, so;
    po.domain = domain;
    so.domain = domain + 1;
    po.network_interface = so.network_interface = "lo";
    po.discovery_timeout = so.discovery_timeout = 30s;
    so.security_folder = sec + "/recognizer";
    objrec::Client plain(po), secured(so);
    if (!plain.waitForService(60s) || !secured.waitForService(60s))
      throw std::runtime_error("a service did not come up; see " + work + "/{plain,secured}.log");
    // One warm-up request each (first-use allocations, the secured path's key exchange for the reply topic).
    plain.recognize(cloud, {}, 30s);
    secured.recognize(cloud, {}, 30s);
    Figures p, s;
    for (int i = 0; i < requests; ++i) {
      p.add(plain.recognize(cloud, {}, 30s));
      s.add(secured.recognize(cloud, {}, 30s));
    }
    std::ifstream loadavg("/proc/loadavg");
    std::string load;
    loadavg >> load;
    std::printf("objrec-bench-security: preset %s, cloud %s subsampled to %zu points (%.1f MiB on the wire), %d rounds, "
                "1 worker each, load average %s\n",
                preset.c_str(), scene->filename().c_str(), cloud.size(), double(cloud.size()) * 12 / 1048576.0,
                requests, load.c_str());
    p.print("plain");
    s.print("secured");
    std::printf("  secured - plain: round trip p50 %+.2f ms, transport p50 %+.2f ms\n",
                percentile(s.round_trip, 0.5) - percentile(p.round_trip, 0.5),
                percentile(s.transport, 0.5) - percentile(p.transport, 0.5));
    rc = p.failed + s.failed > 0 ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "objrec-bench-security: " << e.what() << "\n";
    rc = 1;
  }
  stopService(plain_pid);
  stopService(secured_pid);
  return rc;
}
