// objrec-bench-dds: what the DDS path costs and how it scales, against the real objrec-service on loopback.
//
//   objrec-bench-dds [--preset demo] [--requests 40] [--throughput-s 20] [--soak-s 600] [--domain 90]
//                    [--workers 2] [--queue 64] [--points 50000] [--work DIR]
//                    [--overload-s 0] [--overload-factor 10] [--overload-clients 4] [--deadline-ms 1000] [--phase-s 20]
//                    [--fleet-s 0] [--fleet-rounds 3] [--fleet-clients 4]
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
// 4. Overload (--overload-s > 0; issue 12 section 4): the capacity is measured first (--workers clients back to
//    back for --phase-s), then --overload-clients clients send at --overload-factor times that rate, open loop
//    (each request with a deadline of --deadline-ms), for --overload-s seconds, then the capacity again. Prints
//    whether every request got exactly one answer and which (OK, OVERLOADED, DEADLINE_EXCEEDED, anything else),
//    the OK round trip p50/p99 against the deadline, the service's RSS at the start, every 10 s and at the end,
//    and the OK throughput before, during and after. `--requests 0 --throughput-s 0 --soak-s 0` runs it alone.
// 5. Fleet (--fleet-s > 0; issue 15 sections 1 and 6): one instance with one worker on one domain, two instances with
//    one worker each on the next domain, all started at once; --fleet-clients clients send the cloud back to back
//    to one setup, then to the other, --fleet-s seconds each, --fleet-rounds times alternating (so that both see
//    the same machine load). Prints OK/s of each and the ratio (target >= 1.8x), and each instance's share.
//    `--requests 0 --throughput-s 0 --soak-s 0 --fleet-s 20` runs it alone.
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

#include "../support/bench_support.hpp"

#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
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

using objrec::bench::percentile;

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

pid_t startService(const std::string& db, int domain, int workers, int queue, const std::string& log,
                   const std::string& service_id = "") {
  std::vector<std::string> args{OBJREC_SERVICE_EXE, "--db", db, "--domain", std::to_string(domain), "--interface", "lo",
                                "--workers", std::to_string(workers), "--queue", std::to_string(queue)};
  if (!service_id.empty()) args.insert(args.end(), {"--service-id", service_id, "--no-ros"});
  args.insert(args.end(), {"--log-level", "error"});
  return objrec::bench::startLogged(args, log);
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

using objrec::bench::subsample;

objrec::ClientOptions clientOptions(int domain) {
  objrec::ClientOptions o;
  o.domain = domain;
  o.network_interface = "lo";
  o.discovery_timeout = 20s;
  return o;
}

/// OK answers per second of `n_clients` clients sending `cloud` back to back for `seconds` (closed loop).
double capacity(int domain, const objrec::PointCloud& cloud, int n_clients, double seconds) {
  std::vector<std::unique_ptr<objrec::Client>> clients;
  for (int i = 0; i < n_clients; ++i) {
    clients.push_back(std::make_unique<objrec::Client>(clientOptions(domain)));
    clients.back()->waitForService(30s);
  }
  std::atomic<long> ok{0};
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (auto& c : clients)
    threads.emplace_back([&, c = c.get()] {
      while (Clock::now() < end)
        if (c->recognize(cloud, {}, 60s).ok()) ++ok;
    });
  for (auto& t : threads) t.join();
  return double(ok) / std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Section 5 of the header: one instance (1 worker) against two (1 worker each), alternating, same clouds.
void fleetBench(const std::string& db, int domain, const objrec::PointCloud& cloud, double seconds, int rounds,
                int n_clients, const std::string& work) {
  const pid_t single = startService(db, domain, 1, 64, work + "/fleet_single.log", "single");
  const pid_t pair_a = startService(db, domain + 1, 1, 64, work + "/fleet_a.log", "fleet_a");
  const pid_t pair_b = startService(db, domain + 1, 1, 64, work + "/fleet_b.log", "fleet_b");
  struct Phase {
    double ok_per_s = 0, cores = 0;  // OK answers per second; CPU cores the instances used meanwhile
    std::vector<double> each;        // cores of each instance: a share far from even means the picks herd
  };
  auto run = [&](int d) {
    const std::vector<pid_t> pids = d == domain ? std::vector<pid_t>{single} : std::vector<pid_t>{pair_a, pair_b};
    std::vector<std::unique_ptr<objrec::Client>> clients;
    for (int i = 0; i < n_clients; ++i) {
      clients.push_back(std::make_unique<objrec::Client>(clientOptions(d)));
      clients.back()->waitForService(30s);
    }
    if (d == domain + 1) {  // both instances known to every client before the clock starts
      const auto end = Clock::now() + 20s;
      for (auto& c : clients)
        for (;;) {
          int ready = 0;
          for (const auto& i : c->instances()) ready += i.addressable ? 1 : 0;
          if (ready >= 2 || Clock::now() >= end) break;
          std::this_thread::sleep_for(20ms);
        }
    }
    std::atomic<long> ok{0}, failed{0};
    std::vector<double> cpu0;
    for (pid_t p : pids) cpu0.push_back(cpuSeconds(p));
    const auto t0 = Clock::now();
    const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    std::vector<std::thread> threads;
    for (auto& c : clients)
      threads.emplace_back([&, c = c.get()] {
        while (Clock::now() < end) (c->recognize(cloud, {}, 60s).ok() ? ok : failed)++;
      });
    for (auto& t : threads) t.join();
    if (failed) std::printf("  (%ld failed requests)\n", failed.load());
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    Phase out{double(ok) / secs, 0, {}};
    for (std::size_t i = 0; i < pids.size(); ++i) {
      out.each.push_back((cpuSeconds(pids[i]) - cpu0[i]) / secs);
      out.cores += out.each.back();
    }
    return out;
  };
  std::printf("fleet: %d clients back to back, %zu points, %.0f s per phase, %d rounds\n", n_clients, cloud.size(), seconds, rounds);
  double sum1 = 0, sum2 = 0, cores1 = 0, cores2 = 0;
  for (int r = 0; r < rounds; ++r) {
    const Phase one = run(domain), two = run(domain + 1);
    sum1 += one.ok_per_s;
    sum2 += two.ok_per_s;
    cores1 += one.cores;
    cores2 += two.cores;
    std::printf("  round %d: 1 instance x 1 worker %.2f OK/s (%.2f cores) | 2 instances x 1 worker %.2f OK/s (%.2f + %.2f cores) "
                "| ratio %.2fx; load average %s\n",
                r + 1, one.ok_per_s, one.cores, two.ok_per_s, two.each[0], two.each[1], two.ok_per_s / one.ok_per_s, [] {
                  std::ifstream in("/proc/loadavg");
                  std::string a;
                  in >> a;
                  return a;
                }().c_str());
    std::fflush(stdout);
  }
  for (pid_t p : {single, pair_a, pair_b}) kill(p, SIGTERM);
  for (pid_t p : {single, pair_a, pair_b}) {
    int status = 0;
    waitpid(p, &status, 0);
  }
  std::printf("fleet: 1 instance %.2f OK/s, 2 instances %.2f OK/s (mean of %d rounds): ratio %.2fx (target >= 1.8x: %s)\n",
              sum1 / rounds, sum2 / rounds, rounds, sum2 / sum1, sum2 / sum1 >= 1.8 ? "met" : "NOT met");
  // On a shared machine the ratio is bounded by the cores the instances got: OK per CPU-second tells a fleet
  // that does not scale from one that was not given the second core.
  std::printf("fleet: cores used %.2f (1 instance) / %.2f (2 instances); OK per service CPU-second %.2f / %.2f\n",
              cores1 / rounds, cores2 / rounds, sum1 / cores1, sum2 / cores2);
}

/// Section 4 of the header: capacity, then factor x capacity open loop with deadlines, then capacity again.
void overload(pid_t service, int domain, const objrec::PointCloud& cloud, int workers, int n_clients, double factor,
              double seconds, double phase_s, int deadline_ms) {
  const long rss_start = rssKb(service);
  const double before = capacity(domain, cloud, workers, phase_s);
  if (before <= 0) throw std::runtime_error("no OK answer while measuring the capacity");
  const double rate = factor * before;  // requests/s over all clients
  std::printf("overload: capacity before %.2f OK/s (%d clients back to back, %.0f s); sending %.1f req/s (%.0fx) from %d "
              "clients for %.0f s, deadline %d ms\n",
              before, workers, phase_s, rate, factor, n_clients, seconds, deadline_ms);
  std::fflush(stdout);

  struct Answer {
    int count = 0;
    objrec::ReplyStatus status = objrec::ReplyStatus::InternalError;
    double round_trip_ms = 0, service_ms = 0;
    std::string message;
  };
  std::mutex mutex;
  std::map<std::string, Answer> answers;  // request id -> what came back
  std::atomic<long> sent{0}, ok_during{0};
  std::vector<std::unique_ptr<objrec::Client>> clients;
  for (int i = 0; i < n_clients; ++i) {
    clients.push_back(std::make_unique<objrec::Client>(clientOptions(domain)));
    clients.back()->waitForService(30s);
  }
  const objrec::PointCloud2Buffer wire = objrec::toPointCloud2(cloud);  // converted once: the clients only send
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(double(n_clients) / rate));
  std::vector<std::thread> threads;
  for (auto& c : clients)
    threads.emplace_back([&, c = c.get()] {
      // Open loop: a request every `period` whatever the answers do (catching up after a blocked write).
      for (auto next = Clock::now(); next < end; next += period) {
        std::this_thread::sleep_until(next);
        objrec::RequestOptions o;
        o.deadline = Clock::now() + std::chrono::milliseconds(deadline_ms);
        ++sent;
        // The client's own timeout is well past the deadline: an answer the service owes is not cut short.
        c->recognizeAsync(wire, o, std::chrono::milliseconds(deadline_ms + 10000), [&](objrec::RecognitionReply r) {
          std::lock_guard<std::mutex> lock(mutex);
          Answer& a = answers[r.request_id];
          ++a.count;
          a.status = r.status;
          a.round_trip_ms = r.round_trip_ms;
          a.service_ms = r.service_ms;
          if (a.message.empty()) a.message = r.message;
          if (r.ok() && Clock::now() <= end) ++ok_during;
        });
      }
    });
  std::vector<long> rss;
  while (Clock::now() < end) {
    rss.push_back(rssKb(service));
    std::this_thread::sleep_until(std::min(end, Clock::now() + 10s));
  }
  for (auto& t : threads) t.join();
  const double during_s = std::chrono::duration<double>(Clock::now() - t0).count();
  // Every answer is due by deadline + client timeout; wait for the stragglers.
  const auto wait_end = Clock::now() + std::chrono::milliseconds(deadline_ms + 15000);
  while (Clock::now() < wait_end) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (long(answers.size()) >= sent) break;
    }
    std::this_thread::sleep_for(100ms);
  }
  clients.clear();  // answers anything still pending (SERVICE_LOST), so the tally below is final
  const double after = capacity(domain, cloud, workers, phase_s);
  const long rss_end = rssKb(service);

  std::map<objrec::ReplyStatus, long> statuses;
  std::map<std::string, long> late_kinds;  // DEADLINE_EXCEEDED by where it was noticed (the message without numbers)
  long duplicates = 0;
  std::vector<double> ok_ms, ok_service_ms;
  std::string other;
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [id, a] : answers) {
      ++statuses[a.status];
      if (a.count != 1) ++duplicates;
      if (a.status == objrec::ReplyStatus::DeadlineExceeded) {
        std::string kind;
        for (char ch : a.message) kind += (ch >= '0' && ch <= '9') ? 'N' : ch;
        std::string squeezed;  // "NNN" -> "N"
        for (char ch : kind)
          if (!(ch == 'N' && !squeezed.empty() && squeezed.back() == 'N')) squeezed += ch;
        ++late_kinds[squeezed];
      }
      if (a.status == objrec::ReplyStatus::Ok || a.status == objrec::ReplyStatus::NoMatch) {
        ok_ms.push_back(a.round_trip_ms);
        ok_service_ms.push_back(a.service_ms);
      }
      else if (a.status != objrec::ReplyStatus::Overloaded && a.status != objrec::ReplyStatus::DeadlineExceeded &&
               other.size() < 400)
        other += std::string(" ") + objrec::toString(a.status) + " (" + a.message + ");";
    }
  }
  const long ok = statuses[objrec::ReplyStatus::Ok] + statuses[objrec::ReplyStatus::NoMatch];
  const long expected = statuses[objrec::ReplyStatus::Overloaded] + statuses[objrec::ReplyStatus::DeadlineExceeded] + ok;
  const long answered = long(answers.size());
  std::printf("overload: %ld sent (%.1f req/s achieved), %ld answered, %ld without an answer, %ld answered more than once\n",
              sent.load(), double(sent) / during_s, answered, sent.load() - answered, duplicates);
  std::printf("  answers: OK %ld | OVERLOADED %ld | DEADLINE_EXCEEDED %ld | other %ld%s\n", ok,
              statuses[objrec::ReplyStatus::Overloaded], statuses[objrec::ReplyStatus::DeadlineExceeded],
              answered - expected, other.empty() ? "" : (":" + other).c_str());
  for (const auto& [kind, n] : late_kinds) std::printf("    DEADLINE_EXCEEDED %ld x \"%s\"\n", n, kind.c_str());
  // The service holds the deadline on its clock, from receipt; the client's round trip adds the transport both
  // ways (and the time a request waits in the service's DDS reader before it is taken).
  const double p99 = percentile(ok_ms, 0.99), service_p99 = percentile(ok_service_ms, 0.99);
  std::printf("  OK round trip (client) p50 %.0f ms, p99 %.0f ms, max %.0f ms | service receipt-to-reply p99 %.0f ms, "
              "max %.0f ms | deadline %d ms (client p99 under it: %s; service p99: %s)\n",
              percentile(ok_ms, 0.5), p99, ok_ms.empty() ? 0.0 : *std::max_element(ok_ms.begin(), ok_ms.end()),
              service_p99, ok_service_ms.empty() ? 0.0 : *std::max_element(ok_service_ms.begin(), ok_service_ms.end()),
              deadline_ms, p99 < deadline_ms ? "yes" : "NO", service_p99 < deadline_ms ? "yes" : "NO");
  std::printf("  OK throughput: before %.2f/s | during %.2f/s | after %.2f/s (after/before %.2f)\n", before,
              double(ok_during) / during_s, after, after / before);
  std::printf("  service RSS [MiB]: start %.1f | during", double(rss_start) / 1024);
  for (long kb : rss) std::printf(" %.1f", double(kb) / 1024);
  std::printf(" | end %.1f (end - start %+.1f)\n", double(rss_end) / 1024, double(rss_end - rss_start) / 1024);
  const bool held = sent == answered && duplicates == 0 && answered == expected && service_p99 < deadline_ms;
  std::printf("overload verdict: %s\n", held ? "every request answered exactly once with OK / OVERLOADED / "
                                              "DEADLINE_EXCEEDED, OK p99 under the deadline on the service's clock"
                                            : "NOT held (see above)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-bench-dds: DDS latency vs offline, throughput with 1 and 4 clients, service memory over a soak"};
  std::string preset = "demo", work;
  int requests = 40, domain = 90, workers = 2, queue = 64, overload_clients = 4, deadline_ms = 1000;
  double throughput_s = 20, soak_s = 600, overload_s = 0, overload_factor = 10, phase_s = 20, fleet_s = 0;
  int fleet_rounds = 3, fleet_clients = 4;
  std::size_t points = 50000;
  app.add_option("--preset", preset, "datagen preset for the database and the clouds")->capture_default_str();
  app.add_option("--requests", requests, "latency rounds (offline + DDS each)")->capture_default_str();
  app.add_option("--throughput-s", throughput_s, "seconds per throughput run")->capture_default_str();
  app.add_option("--soak-s", soak_s, "seconds of the soak (0 = skip)")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain (loopback)")->capture_default_str();
  app.add_option("--workers", workers, "service workers")->capture_default_str();
  app.add_option("--points", points, "points of the latency / throughput cloud")->capture_default_str();
  app.add_option("--queue", queue, "service queue (--queue of objrec-service)")->capture_default_str();
  app.add_option("--overload-s", overload_s, "seconds of the overload run (0 = skip; 600 for the README figure)")
      ->capture_default_str();
  app.add_option("--overload-factor", overload_factor, "overload rate as a multiple of the measured capacity")
      ->capture_default_str();
  app.add_option("--overload-clients", overload_clients, "clients sending the overload")->capture_default_str();
  app.add_option("--deadline-ms", deadline_ms, "deadline of every overload request")->capture_default_str();
  app.add_option("--phase-s", phase_s, "seconds of the capacity runs before and after the overload")->capture_default_str();
  app.add_option("--fleet-s", fleet_s, "seconds per phase of the 1-vs-2-instances run (0 = skip)")->capture_default_str();
  app.add_option("--fleet-rounds", fleet_rounds, "alternations of the fleet run")->capture_default_str();
  app.add_option("--fleet-clients", fleet_clients, "clients of the fleet run")->capture_default_str();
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

  const pid_t service = startService(db, domain, workers, queue, work + "/service.log");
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
    for (int i = 0; i < 3 && requests > 0; ++i) {  // warm-up: discovery, caches, allocator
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
    if (requests > 0) std::printf("latency (%d rounds, %zu points): offline p50 %.1f ms p95 %.1f ms | DDS round trip p50 %.1f ms p95 %.1f ms "
                "| DDS - offline p50 %+.1f ms (target <= +5 ms: %s)\n",
                requests, cloud.size(), off50, percentile(off, 0.95), dds50, percentile(dds, 0.95), dds50 - off50,
                dds50 <= off50 + 5 ? "met" : "NOT met");
    if (requests > 0) std::printf("  of the DDS round trip: service receipt-to-reply p50 %.1f ms, transport (round trip - service) p50 %.1f "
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

    // ---- 4. overload -----------------------------------------------------------------------------------------
    if (overload_s > 0) overload(service, domain, cloud, workers, overload_clients, overload_factor, overload_s,
                                 phase_s, deadline_ms);

    // ---- 5. fleet (its own services, on the next two domains) ---------------------------------------------
    if (fleet_s > 0) fleetBench(db, domain + 1, cloud, fleet_s, std::max(1, fleet_rounds), fleet_clients, work);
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
