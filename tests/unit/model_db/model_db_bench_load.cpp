// Benchmark (opt-in, not a test): how long the service's catalogue load takes.
//
//   model_db_bench_load [views=1000] [points=3000] [directory=system temp dir]
//
// Enrols `views` views of `points` points with normals, FPFH at every 10th point for 2 radii and a 32-float
// global descriptor (50 objects), one addView (= one fsync'ed transaction) each; then times loadAllViews()
// (first call after reopening, then best/median of 5), getView, listObjects and a catalogueVersion() poll.
// The database lives in a fresh temp directory that is removed at the end.
//
// Command and figures (Release build, Debian 12 VM, 2 cores shared with other builds: load average ~8, so
// wall times include waiting for a CPU; the cpu column is this process's own time):
//   cmake --build build-db --target model_db_bench_load && build-db/tests/unit/model_db/model_db_bench_load 1000 3000
//   enrol   1000 views x 3000 points: 4.7 ms per view (one fsync'ed transaction each); file 156 MB
//   load    first loadAllViews after open: 1.09 s wall, 0.54 s cpu
//   load    loadAllViews again: median 0.47 s wall, 0.23 s cpu (about half of it page faults of the fresh
//           156 MB of vectors, not SQLite)
//   get     getView 0.11 ms; listObjects 7 ms; catalogueVersion poll 12 us
#include "model_db_test_support.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>

using namespace objrec;
using namespace objrec::test;
using Clock = std::chrono::steady_clock;

namespace {
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// CPU time of this process (user + system): on a busy machine, wall time says more about the neighbours.
double cpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
}  // namespace

int main(int argc, char** argv) {
  const std::size_t n_views = argc > 1 ? std::stoul(argv[1]) : 1000;
  const std::size_t n_points = argc > 2 ? std::stoul(argv[2]) : 3000;
  if (argc > 3) setenv("TMPDIR", argv[3], 1);
  TempDir dir;
  const std::string path = dir.file("bench.db");

  {
    auto db = ModelDatabase::open(path, OpenMode::ReadWrite, true);
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < n_views; ++i) {
      db.addView(makeView("object_" + std::to_string(i % 50), "view_" + std::to_string(i), i + 1, n_points));
    }
    const double s = secondsSince(t0);
    std::printf("enrol   %zu views x %zu points: %.2f s (%.1f ms per view, one fsync'ed transaction each)\n",
                n_views, n_points, s, 1e3 * s / static_cast<double>(n_views));
  }
  std::printf("file    %.1f MB\n", static_cast<double>(std::filesystem::file_size(path)) / 1e6);

  auto db = ModelDatabase::open(path, OpenMode::ReadOnly);
  auto t0 = Clock::now();
  double c0 = cpuSeconds();
  std::size_t loaded = db.loadAllViews().size();
  std::printf("load    first loadAllViews after open: %.3f s wall, %.3f s cpu (%zu views)\n", secondsSince(t0),
              cpuSeconds() - c0, loaded);
  std::vector<double> times, cpu;
  for (int i = 0; i < 5; ++i) {
    t0 = Clock::now();
    c0 = cpuSeconds();
    loaded = db.loadAllViews().size();
    times.push_back(secondsSince(t0));
    cpu.push_back(cpuSeconds() - c0);
  }
  std::sort(times.begin(), times.end());
  std::sort(cpu.begin(), cpu.end());
  std::printf("load    loadAllViews wall best %.3f s, median %.3f s; cpu median %.3f s (5 runs, file in the OS "
              "page cache)\n", times[0], times[2], cpu[2]);

  t0 = Clock::now();
  for (std::size_t i = 0; i < 100; ++i) db.getView("object_" + std::to_string(i % 50), "view_" + std::to_string(i));
  std::printf("get     getView(object, view): %.3f ms each\n", secondsSince(t0) * 1e3 / 100);
  t0 = Clock::now();
  const auto objects = db.listObjects();
  std::printf("list    listObjects (%zu objects): %.3f ms\n", objects.size(), secondsSince(t0) * 1e3);
  constexpr int kPolls = 100000;
  std::uint64_t sum = 0;
  t0 = Clock::now();
  for (int i = 0; i < kPolls; ++i) sum += db.catalogueVersion();
  std::printf("poll    catalogueVersion: %.2f us each (version %llu)\n", secondsSince(t0) * 1e6 / kPolls,
              static_cast<unsigned long long>(sum / kPolls));
  return loaded == n_views ? 0 : 1;
}
