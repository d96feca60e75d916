// End-to-end stereo latency over DDS (opt-in, not run by ctest; figures in docs/stereo.md):
//   objrec-bench-stereo-dds [REQUESTS] [DOMAIN]
// Enrols generated views of the scene's objects into a fresh SQLite database, starts the real objrec-service on
// DOMAIN (default 79) on loopback, sends the generated 640x480 table-top stereo pair REQUESTS times (default 50)
// with objrec::Client::recognizeStereo, one at a time, and prints the round-trip percentiles.
#include "support/service_fixture.hpp"  // tests/integration: database, service process, client options

#include "support/scene.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

using namespace objrec;

int main(int argc, char** argv) {
  const int requests = argc > 1 ? std::max(1, std::atoi(argv[1])) : 50;
  const int domain = argc > 2 ? std::atoi(argv[2]) : 79;
  itest::TempDir dir("bench-stereo-dds");
  datagen::DatasetSpec spec = itest::smallSpec({"drill", "cereal_box"}, 0);
  spec.views = 12;
  spec.frames = 4;
  itest::makeDatabase(spec, dir);
  stereo::testing::SceneSpec scene;
  scene.objects = {{"drill", 0.24, 0.12, 0.6}, {"cereal_box", 0.26, -0.13, -0.3}};
  const stereo::testing::StereoScene s = stereo::testing::renderStereoScene(scene);

  itest::ServiceOptions o;
  o.db = dir / "models.db";
  o.domain = domain;
  o.log = dir / "service.log";
  itest::ServiceProcess service(o);
  Client client(itest::clientOptions(domain));
  if (!client.waitForService(std::chrono::seconds(30))) {
    std::fprintf(stderr, "no service on domain %d:\n%s\n", domain, service.log().c_str());
    return 1;
  }
  // Warm-up: the service's first request allocates its matcher and rectification maps.
  client.recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, {}, std::chrono::seconds(30));
  std::vector<double> rt, sv;
  int ok = 0;
  for (int i = 0; i < requests; ++i) {
    const RecognitionReply r = client.recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, {}, std::chrono::seconds(30));
    if (r.status != ReplyStatus::Ok) {
      std::fprintf(stderr, "request %d: %s: %s\n", i, toString(r.status), r.message.c_str());
      continue;
    }
    int found = 0;
    for (const auto& c : r.output.clusters) found += c.valid;
    ok += found == 2;
    rt.push_back(r.round_trip_ms);
    sv.push_back(r.service_ms);
  }
  service.stop();
  if (rt.empty()) return 1;
  auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(p * double(v.size())))];
  };
  std::printf("640x480 stereo pair -> recognition over DDS (loopback, 2 workers), %zu requests, %d with both objects\n", rt.size(), ok);
  std::printf("round trip  p50 %.1f ms  p95 %.1f ms  max %.1f ms\n", pct(rt, 0.5), pct(rt, 0.95), pct(rt, 1.0));
  std::printf("in service  p50 %.1f ms  p95 %.1f ms\n", pct(sv, 0.5), pct(sv, 0.95));
  return 0;
}
