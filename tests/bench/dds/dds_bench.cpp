// objrec-bench-dds: what the DDS path costs and how it scales, against the real objrec-service on loopback.
//
//   objrec-bench-dds [--preset demo] [--requests 40] [--throughput-s 20] [--soak-s 600] [--domain 90]
//                    [--workers 2] [--points 50000] [--work DIR]
//
// Data: the datagen preset (default demo: 6 objects x 6 views, enrolled with the real Enroller into a fresh
// SQLite file), and for latency and throughput its first scene subsampled (every k-th point) to about --points
// points: a table-top cloud of the size a robot sends.
// 1. Latency: --requests rounds; each round recognises the cloud offline (Recognizer in this process, the same
//    database and parameters, one thread) and then over DDS (objrec::Client round trip), so both see the same
//    machine load. Prints p50/p95 of each and the difference (target: DDS p50 <= offline p50 + 5 ms).
// 2. Throughput: 1 client, then 4 concurrent clients (4 objrec::Client objects, each its own participant),
//    each sending the cloud back to back for --throughput-s seconds; requests/s and the ratio (target >= 1.8x
//    with 2 workers on 2 cores).
// 3. Soak: 2 clients replay every query and scene of the dataset in turn for --soak-s seconds; the service's RSS
//    (/proc/<pid>/status VmRSS) every 10 s, and the growth after the first minute (target: flat).
// Also printed: the service's CPU use (cores, from /proc/<pid>/stat), since on a shared 2-core machine the ratio
// is bounded by the cores the service actually gets. Not a test: it asserts nothing and is not run by ctest.
#include "objrec/client.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/recognizer.hpp"

#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::size_t(p * double(v.size() - 1) + 0.5)];
}

long rssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      return value;
    }
    std::getline(in, key);
  }
  return -1;
}

pid_t startService(const std::string& db, int domain, int workers, const std::string& log) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    const std::string d = std::to_string(domain), w = std::to_string(workers);
    execl(OBJREC_SERVICE_EXE, OBJREC_SERVICE_EXE, "--db", db.c_str(), "--domain", d.c_str(), "--interface", "lo",
          "--workers", w.c_str(), "--queue", "64", "--log-level", "warn", (char*)nullptr);
    _exit(127);
  }
  return pid;
}

/// CPU seconds (user + system) a process used so far, from /proc/<pid>/stat.
double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(in, line);
  std::istringstream rest(line.substr(line.rfind(')') + 2));  // fields after the command name
  std::string f;
  double utime = 0, stime = 0;
  for (int i = 3; rest >> f; ++i) {
    if (i == 14) utime = std::stod(f);
    if (i == 15) {
      stime = std::stod(f);
      break;
    }
  }
  return (utime + stime) / double(sysconf(_SC_CLK_TCK));
}

objrec::PointCloud subsample(const objrec::PointCloud& in, std::size_t target) {
  objrec::PointCloud out;
  const std::size_t n = std::min(target, in.size());
  for (std::size_t k = 0; k < n; ++k) out.points.push_back(in.points[k * in.size() / n]);
  out.width = std::uint32_t(out.points.size());
  out.height = 1;
  out.frame_id = in.frame_id;
  return out;
}

objrec::ClientOptions clientOptions(int domain) {
  objrec::ClientOptions o;
  o.domain = domain;
  o.network_interface = "lo";
  o.discovery_timeout = 20s;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-bench-dds: DDS latency vs offline, throughput with 1 and 4 clients, service memory over a soak"};
  std::string preset = "demo", work;
  int requests = 40, domain = 90, workers = 2;
  double throughput_s = 20, soak_s = 600;
  std::size_t points = 50000;
  app.add_option("--preset", preset, "datagen preset for the database and the clouds")->capture_default_str();
  app.add_option("--requests", requests, "latency rounds (offline + DDS each)")->capture_default_str();
  app.add_option("--throughput-s", throughput_s, "seconds per throughput run")->capture_default_str();
  app.add_option("--soak-s", soak_s, "seconds of the soak (0 = skip)")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain (loopback)")->capture_default_str();
  app.add_option("--workers", workers, "service workers")->capture_default_str();
  app.add_option("--points", points, "points of the latency / throughput cloud")->capture_default_str();
  app.add_option("--work", work, "folder for the dataset, database and service log (default: a temp folder)");
  CLI11_PARSE(app, argc, argv);

  const bool own_work = work.empty();
  if (own_work) work = (fs::temp_directory_path() / ("objrec-bench-dds-" + std::to_string(getpid()))).string();
  fs::create_directories(work);
  const std::string dataset = work + "/dataset", db = work + "/models.db";

  // ---- data ------------------------------------------------------------------------------------------------
  if (!fs::exists(dataset)) objrec::datagen::generateDataset(objrec::datagen::presetSpec(preset), dataset);
  if (!fs::exists(db)) {
    auto d = objrec::ModelDatabase::open(db, objrec::OpenMode::ReadWrite, true);
    objrec::Enroller enroller(d, objrec::Config{});
    enroller.importDataset(dataset);
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(dataset) / "queries")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  fs::path scene;
  for (const auto& f : files)
    if (f.filename().string()[0] == 's') {
      scene = f;
      break;
    }
  if (scene.empty()) {
    std::cerr << "preset " << preset << " has no scene to take the large cloud from\n";
    return 2;
  }
  const objrec::PointCloud cloud = subsample(objrec::loadCloud(scene.string()), points);
  std::vector<objrec::PointCloud2Buffer> replay;
  for (const auto& f : files) replay.push_back(objrec::toPointCloud2(objrec::loadCloud(f.string())));

  std::uint64_t version = 0;
  std::vector<objrec::ModelViewData> views;
  {
    auto d = objrec::ModelDatabase::open(db, objrec::OpenMode::ReadOnly);
    views = d.loadAllViews(&version);
  }
  objrec::RecognitionParams params = objrec::Config{}.recognition;
  params.threads = 1;  // as the service's --threads-per-request default
  const objrec::Recognizer offline(params, objrec::ModelLibrary::build(std::move(views), params, version));

  const pid_t service = startService(db, domain, workers, work + "/service.log");
  int rc = 0;
  try {
    objrec::Client client(clientOptions(domain));
    if (!client.waitForService(30s)) throw std::runtime_error("the service did not come up; see " + work + "/service.log");
    const unsigned cores = std::thread::hardware_concurrency();
    std::printf("objrec-bench-dds: preset %s (%zu views), cloud %s subsampled to %zu points, %d workers, %u cores, "
                "load average at start %s\n",
                preset.c_str(), offline.library()->views().size(), scene.filename().c_str(), cloud.size(), workers, cores,
                [] {
                  std::ifstream in("/proc/loadavg");
                  std::string a;
                  in >> a;
                  return a;
                }().c_str());

    // ---- 1. latency ----------------------------------------------------------------------------------------
    for (int i = 0; i < 3; ++i) {  // warm-up: discovery, caches, allocator
      (void)offline.recognize(cloud);
      (void)client.recognize(cloud, {}, 30s);
    }
    std::vector<double> off, dds, service_ms, transport_ms;
    double off_cpu = 0, dds_cpu = 0;
    for (int i = 0; i < requests; ++i) {
      const double c0 = cpuSeconds(getpid());
      const auto t0 = Clock::now();
      (void)offline.recognize(cloud);  // the recogniser alone: parsing the cloud counts against DDS
      off.push_back(ms(Clock::now() - t0));
      const double c1 = cpuSeconds(getpid()), s0 = cpuSeconds(service);
      const objrec::RecognitionReply r = client.recognize(cloud, {}, 30s);
      dds_cpu += cpuSeconds(service) - s0;
      off_cpu += c1 - c0;
      if (!r.ok()) throw std::runtime_error(std::string("DDS request failed: ") + objrec::toString(r.status) + " " + r.message);
      dds.push_back(r.round_trip_ms);
      service_ms.push_back(r.service_ms);
      transport_ms.push_back(r.round_trip_ms - r.service_ms);
    }
    const double off50 = percentile(off, 0.5), dds50 = percentile(dds, 0.5);
    std::printf("latency (%d rounds, %zu points): offline p50 %.1f ms p95 %.1f ms | DDS round trip p50 %.1f ms p95 %.1f ms "
                "| DDS - offline p50 %+.1f ms (target <= +5 ms: %s)\n",
                requests, cloud.size(), off50, percentile(off, 0.95), dds50, percentile(dds, 0.95), dds50 - off50,
                dds50 <= off50 + 5 ? "met" : "NOT met");
    std::printf("  of the DDS round trip: service receipt-to-reply p50 %.1f ms, transport (round trip - service) p50 %.1f "
                "ms p95 %.1f ms; CPU per request: offline %.1f ms (this process), service %.1f ms\n",
                percentile(service_ms, 0.5), percentile(transport_ms, 0.5), percentile(transport_ms, 0.95),
                1000 * off_cpu / requests, 1000 * dds_cpu / requests);

    // ---- 2. throughput ---------------------------------------------------------------------------------------
    auto throughput = [&](int n_clients) {
      std::vector<std::unique_ptr<objrec::Client>> clients;
      for (int i = 0; i < n_clients; ++i) {
        clients.push_back(std::make_unique<objrec::Client>(clientOptions(domain)));
        clients.back()->waitForService(30s);
      }
      std::atomic<long> done{0}, failed{0};
      const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(throughput_s));
      const auto t0 = Clock::now();
      const double cpu0 = cpuSeconds(service);
      std::vector<std::thread> threads;
      for (auto& c : clients)
        threads.emplace_back([&, c = c.get()] {
          while (Clock::now() < end) (c->recognize(cloud, {}, 60s).ok() ? done : failed)++;
        });
      for (auto& t : threads) t.join();
      const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
      if (failed) std::printf("  (%ld failed requests with %d clients)\n", failed.load(), n_clients);
      return std::make_pair(double(done) / secs, (cpuSeconds(service) - cpu0) / secs);
    };
    if (throughput_s > 0) {
      const auto one = throughput(1), four = throughput(4);
      std::printf("throughput (%.0f s each, %zu points): 1 client %.2f req/s | 4 clients %.2f req/s | ratio %.2fx "
                  "(target >= 1.8x: %s); service CPU use %.2f cores with 1 client, %.2f with 4\n",
                  throughput_s, cloud.size(), one.first, four.first, four.first / one.first,
                  four.first / one.first >= 1.8 ? "met" : "NOT met", one.second, four.second);
      // Cores the service got vs requests per CPU-second: tells a shared, busy machine from a service that
      // does not scale.
      std::printf("  requests per service CPU-second: %.2f with 1 client, %.2f with 4\n", one.first / one.second,
                  four.first / four.second);
    }

    // ---- 3. soak ---------------------------------------------------------------------------------------------
    if (soak_s > 0) {
      std::atomic<bool> stop{false};
      std::atomic<long> done{0}, failed{0};
      std::vector<std::thread> threads;
      for (int k = 0; k < 2; ++k)
        threads.emplace_back([&, k] {
          objrec::Client c(clientOptions(domain));
          c.waitForService(30s);
          for (std::size_t i = std::size_t(k); !stop; ++i) (c.recognize(replay[i % replay.size()], {}, 60s).ok() ? done : failed)++;
        });
      const auto t0 = Clock::now();
      std::vector<std::pair<double, long>> samples;
      std::printf("soak (%zu clouds replayed by 2 clients for %.0f s): service RSS [MiB] every 10 s:", replay.size(), soak_s);
      std::fflush(stdout);
      while (ms(Clock::now() - t0) < soak_s * 1000) {
        samples.emplace_back(ms(Clock::now() - t0) / 1000, rssKb(service));
        std::printf(" %.1f", double(samples.back().second) / 1024);
        std::fflush(stdout);
        std::this_thread::sleep_for(std::min(10s, std::chrono::duration_cast<std::chrono::seconds>(
                                                      std::chrono::duration<double>(soak_s) - (Clock::now() - t0)) + 1s));
      }
      samples.emplace_back(ms(Clock::now() - t0) / 1000, rssKb(service));
      stop = true;
      for (auto& t : threads) t.join();
      long after_warmup = samples.front().second, peak = 0;
      for (const auto& [t, kb] : samples) {
        if (t <= 60) after_warmup = kb;
        peak = std::max(peak, kb);
      }
      std::printf("\nsoak: %ld requests (%ld failed), RSS first %.1f MiB, at 60 s %.1f MiB, last %.1f MiB, peak %.1f MiB; "
                  "growth after the first minute %+.1f MiB\n",
                  done.load(), failed.load(), double(samples.front().second) / 1024, double(after_warmup) / 1024,
                  double(samples.back().second) / 1024, double(peak) / 1024,
                  double(samples.back().second - after_warmup) / 1024);
    }
  } catch (const std::exception& e) {
    std::cerr << "objrec-bench-dds: " << e.what() << "\n";
    rc = 1;
  }
  kill(service, SIGTERM);
  int status = 0;
  waitpid(service, &status, 0);
  if (own_work) fs::remove_all(work);
  return rc;
}
