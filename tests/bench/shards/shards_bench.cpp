// objrec-bench-shards (opt-in, never run by ctest; issue 15 sections 3 and 6): a database split into N shards
// (objrec-enroll split), one objrec-service per shard, against the whole database in one objrec-service, with the
// same queries, one at a time, through objrec::Client:
//
//   objrec-bench-shards --db out/bench/heldout-1000.db --queries out/bench/heldout [--shards 4,2] [--limit 60]
//
// Prints, per N: the rows (one per cluster) whose answer differs from the whole database's (object, valid, or the
// pose by more than 1 mm or 0.1 degree), and the round trips' p50 / p95: the whole database, the sharded answer,
// its slowest shard (each part's round trip as the client measured it), and the overhead (the sharded answer
// minus its slowest shard: the fan-out and the merge). Every service has one worker. The shard services and the
// whole-database service run at the same time, on two domains; each query goes to the whole database, then to
// the shards, so that they never compete with each other for the cores (the shards of one query do).
#include "objrec/client.hpp"
#include "objrec/cloud_io.hpp"

#include "../support/bench_support.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using objrec::bench::percentile;

std::string shellQuoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

pid_t startService(const std::string& db, int domain, const std::string& id, const std::string& shard, const std::string& log) {
  std::vector<std::string> args{OBJREC_SERVICE_EXE, "--db", db, "--domain", std::to_string(domain), "--interface", "lo",
                                "--workers", "1", "--queue", "64", "--service-id", id, "--no-ros", "--log-level", "warn"};
  if (!shard.empty()) args.insert(args.end(), {"--shard", shard});
  return objrec::bench::startLogged(args, log);
}

void stop(pid_t pid) {
  if (pid <= 0) return;
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
}

objrec::ClientOptions clientOptions(int domain) {
  objrec::ClientOptions o;
  o.domain = domain;
  o.network_interface = "lo";
  o.discovery_timeout = 60s;
  return o;
}

// Whether two answers to one cluster differ: object, valid, or the pose by more than 1 mm / 0.1 degree.
bool differs(const objrec::ClusterResult& a, const objrec::ClusterResult& b) {
  if (a.object != b.object || a.valid != b.valid || a.best_candidate != b.best_candidate) return true;
  const double dt = (a.T_sensor_object.translation() - b.T_sensor_object.translation()).norm();
  const double dr = Eigen::AngleAxisd(a.T_sensor_object.linear().transpose() * b.T_sensor_object.linear()).angle();
  return dt > 1e-3 || dr > 0.1 * M_PI / 180.0;
}

struct Figures {
  std::vector<double> whole, sharded, slowest, overhead;
  int rows = 0, differing = 0, failed = 0;
  int best_differs = 0, valid_differs = 0, pose_differs = 0, clusters_differ = 0;  // what differed, first reason only
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-bench-shards: N shards of a database against the whole database, same queries"};
  std::string db, queries_dir, shards_list = "4,2", work;
  int limit = 60, domain = 220;
  app.add_option("--db", db, "the whole database (e.g. out/bench/heldout-1000.db)")->required();
  app.add_option("--queries", queries_dir, "a dataset folder whose queries/*.pcd are sent (e.g. out/bench/heldout)")->required();
  app.add_option("--shards", shards_list, "shard counts to measure, comma-separated")->capture_default_str();
  app.add_option("--limit", limit, "queries sent (the first ones by name)")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain of the whole database (the shards use the next one)")->capture_default_str();
  app.add_option("--work", work, "folder for the shard files and the logs (default: a temp folder)");
  CLI11_PARSE(app, argc, argv);

  if (work.empty()) {
    char tmpl[] = "/tmp/objrec-bench-shards-XXXXXX";
    if (!mkdtemp(tmpl)) return 1;
    work = tmpl;
  }
  fs::create_directories(work);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(queries_dir) / "queries"))
    if (e.path().extension() == ".pcd" || e.path().extension() == ".ply") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (int(files.size()) > limit) files.resize(std::size_t(limit));
  std::vector<objrec::PointCloud> clouds;
  for (const auto& f : files) clouds.push_back(objrec::loadCloud(f));
  std::printf("shards: %s, %zu queries of %s, work folder %s\n", db.c_str(), clouds.size(), queries_dir.c_str(), work.c_str());

  const pid_t whole_pid = startService(db, domain, "whole", "", work + "/whole.log");
  objrec::Client whole(clientOptions(domain));
  if (!whole.waitForService(120s)) {
    std::fprintf(stderr, "the whole-database service did not come up: %s/whole.log\n", work.c_str());
    return 1;
  }
  // The whole database's answers, once (the same for every N).
  std::vector<objrec::RecognitionReply> expected;
  std::vector<double> whole_ms;
  for (const auto& c : clouds) {
    expected.push_back(whole.recognize(c, {}, 120s));
    whole_ms.push_back(expected.back().round_trip_ms);
  }

  std::stringstream list(shards_list);
  for (std::string item; std::getline(list, item, ',');) {
    const int n = std::stoi(item);
    const std::string dir = work + "/split" + std::to_string(n);
    const std::string cmd = std::string(OBJREC_ENROLL_EXE) + " --db " + shellQuoted(db) + " --json split --shards " +
                            std::to_string(n) + " --out " + shellQuoted(dir) + " > " + shellQuoted(dir + ".json");
    const auto t_split = Clock::now();
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "split failed: %s\n", cmd.c_str());
      return 1;
    }
    const double split_s = std::chrono::duration<double>(Clock::now() - t_split).count();
    const nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + ".json"));
    std::vector<pid_t> pids;
    std::string views;
    for (int k = 1; k <= n; ++k) {
      const auto& part = report[std::size_t(k - 1)];
      views += (views.empty() ? "" : " / ") + std::to_string(part["views"].get<std::size_t>());
      pids.push_back(startService(part["file"].get<std::string>(), domain + 1, "shard" + std::to_string(k),
                                  std::to_string(k) + "/" + std::to_string(n), work + "/shard" + std::to_string(k) + "of" + std::to_string(n) + ".log"));
    }
    objrec::Client sharded(clientOptions(domain + 1));
    const auto end = Clock::now() + 120s;
    while (Clock::now() < end) {
      std::size_t ready = 0;
      for (const auto& i : sharded.instances()) ready += (i.addressable && !i.shard.empty()) ? 1 : 0;
      if (ready >= std::size_t(n)) break;
      std::this_thread::sleep_for(100ms);
    }
    Figures f;
    f.whole = whole_ms;
    for (std::size_t q = 0; q < clouds.size(); ++q) {
      const objrec::RecognitionReply r = sharded.recognize(clouds[q], {}, 120s);
      const objrec::RecognitionReply& e = expected[q];
      if (!r.ok() || !e.ok()) {
        ++f.failed;
        std::fprintf(stderr, "query %s: whole %s, shards %s %s\n", files[q].c_str(), objrec::toString(e.status),
                     objrec::toString(r.status), r.message.c_str());
        continue;
      }
      double slowest = 0;
      for (const auto& s : r.shards) slowest = std::max(slowest, s.round_trip_ms);
      f.sharded.push_back(r.round_trip_ms);
      f.slowest.push_back(slowest);
      f.overhead.push_back(r.round_trip_ms - slowest);
      const std::size_t rows = std::max(r.output.clusters.size(), e.output.clusters.size());
      for (std::size_t i = 0; i < rows; ++i) {
        ++f.rows;
        if (i >= r.output.clusters.size() || i >= e.output.clusters.size()) {
          ++f.differing;
          ++f.clusters_differ;
        } else if (differs(r.output.clusters[i], e.output.clusters[i])) {
          ++f.differing;
          const auto& a = r.output.clusters[i];
          const auto& b = e.output.clusters[i];
          if (a.best_candidate != b.best_candidate) ++f.best_differs;
          else if (a.valid != b.valid) ++f.valid_differs;
          else ++f.pose_differs;
        }
      }
    }
    for (pid_t p : pids) stop(p);
    std::printf("shards %d (views %s; split in %.1f s): %d rows, %d differ from the whole database's, %d queries failed\n", n,
                views.c_str(), split_s, f.rows, f.differing, f.failed);
    std::printf("  of which: best candidate %d, only accepted / rejected %d, only the pose %d, cluster count %d\n",
                f.best_differs, f.valid_differs, f.pose_differs, f.clusters_differ);
    std::printf("  round trip p50 / p95 [ms]: whole %.1f / %.1f, sharded %.1f / %.1f, slowest shard %.1f / %.1f\n",
                percentile(f.whole, 0.5), percentile(f.whole, 0.95), percentile(f.sharded, 0.5), percentile(f.sharded, 0.95),
                percentile(f.slowest, 0.5), percentile(f.slowest, 0.95));
    std::printf("  overhead (sharded - slowest shard) p50 / p95 [ms]: %.2f / %.2f (target p50 <= 10 ms)\n",
                percentile(f.overhead, 0.5), percentile(f.overhead, 0.95));
  }
  stop(whole_pid);
  return 0;
}
