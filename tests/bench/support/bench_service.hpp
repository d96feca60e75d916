// For the benchmarks that start objrec-service through the integration tests' ServiceProcess
// (objrec-bench-image-dds, objrec-bench-stereo-dds): the service on a private domain on loopback, and a client
// that waits for it. Needs tests/integration on the include path and OBJREC_SERVICE_EXE, as service_fixture.hpp.
#pragma once

#include "bench_support.hpp"

#include "support/service_fixture.hpp"  // tests/integration: the service process, client options

#include <chrono>
#include <cstdio>

namespace objrec::bench {

/// The real objrec-service started with `options`, and a client on its domain.
struct BenchService {
  explicit BenchService(const itest::ServiceOptions& options)
      : service(options), client(itest::clientOptions(options.domain)) {}

  /// Waits until the client sees the service (30 s at most); false, with the service's log on stderr, if not.
  bool ready() {
    if (client.waitForService(std::chrono::seconds(30))) return true;
    std::fprintf(stderr, "no service on domain %d:\n%s\n", service.options().domain, service.log().c_str());
    return false;
  }

  itest::ServiceProcess service;
  Client client;
};

}  // namespace objrec::bench
