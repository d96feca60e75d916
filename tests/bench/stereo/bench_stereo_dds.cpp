// End-to-end stereo latency over DDS (opt-in, not run by ctest; figures in docs/stereo.md):
//   objrec-bench-stereo-dds [REQUESTS] [DOMAIN]
// Enrols generated views of the scene's objects into a fresh SQLite database, starts the real objrec-service on
// DOMAIN (default 79) on loopback, sends the generated 640x480 table-top stereo pair REQUESTS times (default 50)
// with objrec::Client::recognizeStereo, one at a time, and prints the round-trip percentiles.
#include "../support/bench_service.hpp"  // the service process and its client; percentile
#include "support/table_scene.hpp"         // tests/integration: the scene and its enrolled database

#include <algorithm>
#include <cstdio>
#include <cstdlib>

using namespace objrec;

int main(int argc, char** argv) {
  const int requests = argc > 1 ? std::max(1, std::atoi(argv[1])) : 50;
  const int domain = argc > 2 ? std::atoi(argv[2]) : 79;
  const itest::TableScene table("bench-stereo-dds");
  const stereo::testing::StereoScene& s = table.scene;

  itest::ServiceOptions o;
  o.db = table.dir / "models.db";
  o.domain = domain;
  o.log = table.dir / "service.log";
  bench::BenchService running(o);
  if (!running.ready()) return 1;
  Client& client = running.client;
  using bench::percentile;
  // Two kinds of request: the bare pair (the table is removed as a plane), and the pair with the table's world
  // frame and crop box (what a robot with a marker or a fixed extrinsic sends; paper 003's bounded region).
  const RequestOptions cropped = table.worldFrameAndCropBox();
  std::printf("640x480 stereo pair -> recognition over DDS (loopback, 2 workers), %d requests each, one at a time [ms]\n", requests);
  for (const auto& [name, opts] : {std::pair<const char*, RequestOptions>{"bare pair", {}}, {"world frame + crop box", cropped}}) {
    // Warm-up: the service's first request allocates its matcher and rectification maps.
    client.recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, opts, std::chrono::seconds(30));
    std::vector<double> rt, sv, rec, pre, feat, ransac, icp, verify, clusters;
    int ok = 0;
    for (int i = 0; i < requests; ++i) {
      const RecognitionReply r = client.recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, opts, std::chrono::seconds(30));
      if (r.status != ReplyStatus::Ok) {
        std::fprintf(stderr, "request %d: %s: %s\n", i, toString(r.status), r.message.c_str());
        continue;
      }
      int found = 0;
      for (const auto& c : r.output.clusters) found += c.valid;
      ok += found == 2;
      rt.push_back(r.round_trip_ms);
      sv.push_back(r.service_ms);
      rec.push_back(r.output.timings.total_ms);
      pre.push_back(r.output.timings.preprocess_ms);
      feat.push_back(r.output.timings.features_ms);
      ransac.push_back(r.output.timings.ransac_ms);
      icp.push_back(r.output.timings.icp_ms);
      verify.push_back(r.output.timings.verify_ms);
      clusters.push_back(double(r.output.clusters.size()));
    }
    std::printf("%-24s round trip p50 %6.1f  p95 %6.1f | in service p50 %6.1f | recogniser p50 %6.1f | both objects %d/%zu\n", name,
                percentile(rt, 0.5), percentile(rt, 0.95), percentile(sv, 0.5), percentile(rec, 0.5), ok, rt.size());
    // Where the recogniser's time goes (medians per stage, summed over clusters), to see what to speed up.
    std::printf("%-24s   preprocess %.1f  features %.1f  ransac %.1f  icp %.1f  verify %.1f  clusters %.0f\n", "",
                percentile(pre, 0.5), percentile(feat, 0.5), percentile(ransac, 0.5), percentile(icp, 0.5),
                percentile(verify, 0.5), percentile(clusters, 0.5));
  }
  running.service.stop();
  return 0;
}
