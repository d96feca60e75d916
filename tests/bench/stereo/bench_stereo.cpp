// Stereo benchmarks (opt-in, not run by ctest; figures and commands in docs/stereo.md):
//   objrec-bench-stereo middlebury [DATA]  bad-pixel and depth error on ../shared/data/middlebury2014 for BM, SGBM and
//                                          the best configuration, next to OpenCV's plain StereoBM / StereoSGBM
//   objrec-bench-stereo cloud [REPS]       640x480 rendered pair -> organized cloud, ms per stage (median of REPS)
//   objrec-bench-stereo roi [REPS]         the same pair with matching restricted to the projected crop box
#include "support/middlebury.hpp"

#include "objrec/stereo/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

namespace st = objrec::stereo;
namespace tst = objrec::stereo::testing;

namespace {


struct Config {
  std::string name;
  std::function<void(st::StereoParams&)> set;
};

// The configurations of the table. "best" is the one docs/stereo.md recommends for accuracy.
std::vector<Config> configs() {
  return {
      {"bm", [](st::StereoParams&) {}},
      {"sgbm w5", [](st::StereoParams& p) {
         p.matcher.algorithm = st::MatcherKind::SemiGlobal; p.matcher.correlation_window_size = 5;
         p.matcher.P1 = 8 * 25; p.matcher.P2 = 32 * 25; }},
      {"sgbm w5 lr", [](st::StereoParams& p) {
         p.matcher.algorithm = st::MatcherKind::SemiGlobal; p.matcher.correlation_window_size = 5;
         p.matcher.P1 = 8 * 25; p.matcher.P2 = 32 * 25; p.post.lr_check = true; }},
      {"sgbm w5 3way", [](st::StereoParams& p) {
         p.matcher.algorithm = st::MatcherKind::SemiGlobal; p.matcher.correlation_window_size = 5;
         p.matcher.P1 = 8 * 25; p.matcher.P2 = 32 * 25; p.matcher.sgbm_mode = st::SgbmMode::Sgbm3Way; }},
      {"sgbm w5 hh lr", [](st::StereoParams& p) {
         p.matcher.algorithm = st::MatcherKind::SemiGlobal; p.matcher.correlation_window_size = 5;
         p.matcher.P1 = 8 * 25; p.matcher.P2 = 32 * 25; p.matcher.sgbm_mode = st::SgbmMode::HH; p.post.lr_check = true;}},
      {"sgbm w3 hh", [](st::StereoParams& p) {
         p.matcher.algorithm = st::MatcherKind::SemiGlobal; p.matcher.correlation_window_size = 3;
         p.matcher.P1 = 8 * 9; p.matcher.P2 = 32 * 9; p.matcher.sgbm_mode = st::SgbmMode::HH; }},
  };
}

int middlebury(const std::string& data) {
  const auto scenes = tst::middleburyScenes(data);
  if (scenes.empty()) {
    std::fprintf(stderr, "no Middlebury scenes under %s/middlebury2014\n", data.c_str());
    return 2;
  }
  std::printf("%-12s %-24s %8s %8s %8s %9s %10s %9s %8s\n", "scene", "matcher", "bad1 %", "bad2 %", "miss %", "bad1m %", "dZ med mm", "dZ rel %", "ms");
  for (const auto& name : scenes) {
    const tst::MiddleburyScene s = tst::loadMiddlebury(data + "/middlebury2014/" + name);
    for (auto kind : {st::MatcherKind::BlockMatching, st::MatcherKind::SemiGlobal}) {
      const auto t0 = std::chrono::steady_clock::now();
      const tst::DisparityScore o = tst::scoreDisparity(s, tst::openCvDisparity(s, tst::middleburyMatcher(s, kind)));
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%-12s %-24s %8.2f %8.2f %8.2f %9.2f %10.1f %9.2f %8.1f\n", name.c_str(),
                  kind == st::MatcherKind::BlockMatching ? "opencv StereoBM" : "opencv StereoSGBM", 100 * o.bad1, 100 * o.bad2,
                  100 * o.missing, 100 * o.bad1_matched, o.depth_median_mm, 100 * o.depth_median_rel, ms);
    }
    for (const auto& c : configs()) {
      st::StereoParams p;
      p.matcher = tst::middleburyMatcher(s, st::MatcherKind::BlockMatching);
      c.set(p);
      st::StereoPipeline pipe(s.calib, p);
      const st::StereoFrame f = pipe.process({s.left, st::Encoding::Bgr8}, {s.right, st::Encoding::Bgr8});
      const tst::DisparityScore d = tst::scoreDisparity(s, f.disparity.value), z = tst::scoreCloudDepth(s, f.cloud);
      std::printf("%-12s %-24s %8.2f %8.2f %8.2f %9.2f %10.1f %9.2f %8.1f\n", name.c_str(), ("objrec " + c.name).c_str(), 100 * d.bad1,
                  100 * d.bad2, 100 * d.missing, 100 * d.bad1_matched, z.depth_median_mm, 100 * z.depth_median_rel, f.times.total_ms);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "";
  try {
    if (what == "middlebury") return middlebury(argc > 2 ? argv[2] : OBJREC_SHARED_DATA);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: %s middlebury [DATA] | cloud [REPS] | roi [REPS]\n", argv[0]);
  return 2;
}
