// Helpers the benchmarks share (objrec-bench-dds, -security, -shards, -image-dds, -stereo-dds): percentiles of
// timings, the table-top cloud they send, and starting an objrec-service child process with its output in a log
// file (bench_service.hpp: the same through the integration tests' ServiceProcess, with a client that waits).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include "objrec/cloud.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace objrec::bench {

/// The p-quantile (0..1) of `v` by nearest rank; 0 for no values.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::size_t(p * double(v.size() - 1) + 0.5)];
}

/// Every k-th point of `in`, about `target` of them, as an unorganised cloud (the size a robot sends).
inline PointCloud subsample(const PointCloud& in, std::size_t target) {
  PointCloud out;
  const std::size_t n = std::min(target, in.size());
  for (std::size_t k = 0; k < n; ++k) out.points.push_back(in.points[k * in.size() / n]);
  out.width = std::uint32_t(out.points.size());
  out.height = 1;
  out.frame_id = in.frame_id;
  return out;
}

/// Starts `args` (args[0] the executable) as a child writing stdout and stderr to `log`. The child dies with the
/// benchmark (PR_SET_PDEATHSIG), so an interrupted run leaves no service behind.
inline pid_t startLogged(std::vector<std::string> args, const std::string& log) {
  // Built before fork: the child of a threaded process must not allocate.
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the parent died before prctl took effect
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

}  // namespace objrec::bench
