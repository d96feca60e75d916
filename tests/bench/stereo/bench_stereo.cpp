// Stereo benchmarks (opt-in, not run by ctest; figures and commands in docs/stereo.md):
//   objrec-bench-stereo middlebury [DATA]  bad-pixel and depth error on ../shared/data/middlebury2014 for BM, SGBM and
//                                          the best configuration, next to OpenCV's plain StereoBM / StereoSGBM
//   objrec-bench-stereo pairs [DATA] [--csv]  every Middlebury pair (2014 quarter size and 2001-2006): bad-1/2/4
//                                          (holes count as bad), density and time per pair and as medians per
//                                          family, for objrec's matchers next to OpenCV's StereoBM (Table I) and the
//                                          plain StereoSGBM call of issue 14, in the same process
//   objrec-bench-stereo cloud [REPS]       640x480 rendered pair -> organized cloud, ms per stage (median of REPS)
//   objrec-bench-stereo roi [REPS]         the same pair with matching restricted to the projected crop box
//   objrec-bench-stereo speed [REPS] [--only fast]  issue 14's fast-mode target: fast, pair -> cloud at 640x480 on
//                                          one thread, as ms and as a ratio to OpenCV's StereoBM (Table I) timed in
//                                          the same process, repetitions interleaved, medians of REPS
#include "support/middlebury.hpp"
#include "support/scene.hpp"

#include "objrec/cloud.hpp"

#include "objrec/stereo/pipeline.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <functional>
#include <map>
#include <memory>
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
  auto sgbm = [](st::StereoParams& p) { p.matcher.algorithm = st::MatcherKind::SemiGlobal; };
  return {
      {"bm (Table I)", [](st::StereoParams&) {}},
      {"bm+lr", [](st::StereoParams& p) { p.post.lr_check = true; }},
      {"sgbm (Table I)", sgbm},
      {"sgbm+lr", [=](st::StereoParams& p) { sgbm(p); p.post.lr_check = true; }},
      {"sgbm+wls", [=](st::StereoParams& p) { sgbm(p); p.post.wls = true; }},
      {"sgbm+subpixel", [=](st::StereoParams& p) { sgbm(p); p.post.subpixel = true; }},
      {"sgbm w5 3way", [=](st::StereoParams& p) {
         sgbm(p); p.matcher.correlation_window_size = 5; p.matcher.P1 = 8 * 25; p.matcher.P2 = 32 * 25;
         p.matcher.sgbm_mode = st::SgbmMode::Sgbm3Way; }},
      {"best: sgbm w3 hh", [=](st::StereoParams& p) {
         sgbm(p); p.matcher.correlation_window_size = 3; p.matcher.P1 = 8 * 9; p.matcher.P2 = 32 * 9;
         p.matcher.sgbm_mode = st::SgbmMode::HH; }},
      {"accurate", [](st::StereoParams& p) { p.matcher.algorithm = st::MatcherKind::Accurate; }},
      {"fast", [](st::StereoParams& p) { p.matcher.algorithm = st::MatcherKind::Fast; }},
  };
}

// --- pairs: every Middlebury pair, objrec's matchers next to the two OpenCV references ---------------------------

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct PairMatcher {
  std::string name;
  std::function<cv::Mat1f(const tst::EvalPair&)> run;
};

// objrec's matcher (DisparityMatcher, as the pipeline calls it) over the pair's range [0, ndisp).
cv::Mat1f objrecDisparity(const tst::EvalPair& pair, const st::StereoParams& base) {
  st::StereoParams p = base;
  p.matcher.disparity_range = pair.ndisp;
  const st::CensusSgmParams& census = p.matcher.algorithm == st::MatcherKind::Fast ? p.fast : p.accurate;
  st::DisparityMatcher m(p.matcher, p.post, census);
  return m.compute(pair.left, pair.right).value;
}

std::vector<PairMatcher> pairMatchers() {
  std::vector<PairMatcher> out;
  out.push_back({"opencv StereoBM (Table I)", [](const tst::EvalPair& p) { return tst::tableIBmDisparity(p.left, p.right, p.ndisp); }});
  out.push_back({"opencv StereoSGBM call", [](const tst::EvalPair& p) { return tst::plainSgbmDisparity(p.left, p.right, p.ndisp); }});
  for (const char* name : {"bm (Table I)", "sgbm (Table I)", "best: sgbm w3 hh", "accurate", "fast"})
    for (const auto& c : configs())
      if (c.name == name) {
        st::StereoParams p;
        c.set(p);
        out.push_back({std::string("objrec ") + name, [p](const tst::EvalPair& pair) { return objrecDisparity(pair, p); }});
      }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int pairs(const std::string& data, bool csv) {
  const std::vector<tst::EvalPair> all = tst::evaluationPairs(data);
  if (all.empty()) {
    std::fprintf(stderr, "no Middlebury pairs under %s (middlebury2014/, middlebury_2001_2006/)\n", data.c_str());
    return 2;
  }
  const auto matchers = pairMatchers();
  struct Row { double bad1, bad2, bad4, density, ms; };
  std::map<std::string, std::map<std::string, std::vector<Row>>> rows;  // family -> matcher -> per pair
  std::vector<std::string> families;
  const char* head = csv ? "%s,%s,%s,%s,%s,%s,%s,%s\n" : "%-9s %-10s %-28s %7s %7s %7s %8s %9s\n";
  std::printf(head, "family", "pair", "matcher", "bad1", "bad2", "bad4", "density", "ms");
  for (const auto& pair : all) {
    if (std::find(families.begin(), families.end(), pair.family) == families.end()) families.push_back(pair.family);
    for (const auto& m : matchers) {
      const auto t0 = Clock::now();
      const cv::Mat1f d = m.run(pair);
      const double ms = msSince(t0);
      const tst::BadPixels b = tst::scoreBadPixels(pair, d);
      rows[pair.family][m.name].push_back({b.bad1, b.bad2, b.bad4, b.density, ms});
      std::printf(csv ? "%s,%s,%s,%.4f,%.4f,%.4f,%.4f,%.1f\n" : "%-9s %-10s %-28s %7.3f %7.3f %7.3f %8.3f %9.1f\n", pair.family.c_str(),
                  pair.name.c_str(), m.name.c_str(), b.bad1, b.bad2, b.bad4, b.density, ms);
      std::fflush(stdout);
    }
  }
  // Medians per family and over every pair; then, per family, on how many pairs each matcher beats the SGBM call.
  std::printf(csv ? "\nfamily,matcher,median bad1,median bad2,median bad4,median density,median ms,pairs,bad2 below sgbm call\n"
                  : "\n%-9s %-28s %7s %7s %7s %8s %9s %6s %s\n",
              "family", "matcher", "bad1", "bad2", "bad4", "density", "ms", "pairs", "bad2 < sgbm call");
  families.push_back("all");
  for (const auto& fam : families) {
    for (const auto& m : matchers) {
      std::vector<Row> r, ref;
      for (const auto& f : families) {
        if (f == "all" || (fam != "all" && f != fam)) continue;
        r.insert(r.end(), rows[f][m.name].begin(), rows[f][m.name].end());
        ref.insert(ref.end(), rows[f]["opencv StereoSGBM call"].begin(), rows[f]["opencv StereoSGBM call"].end());
      }
      auto col = [&](double Row::*f) { std::vector<double> v; for (const auto& x : r) v.push_back(x.*f); return median(v); };
      int better = 0;
      for (std::size_t i = 0; i < r.size(); ++i) better += r[i].bad2 < ref[i].bad2;
      std::printf(csv ? "%s,%s,%.4f,%.4f,%.4f,%.4f,%.1f,%zu,%d\n" : "%-9s %-28s %7.3f %7.3f %7.3f %8.3f %9.1f %6zu %d\n", fam.c_str(),
                  m.name.c_str(), col(&Row::bad1), col(&Row::bad2), col(&Row::bad4), col(&Row::density), col(&Row::ms), r.size(), better);
    }
  }
  return 0;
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

// The generated table-top scene of the scene test (objects, textured table, marker), 640x480, f = 600 px.
tst::StereoScene benchScene() {
  tst::SceneSpec spec;
  spec.objects = {{"drill", 0.24, 0.12, 0.6}, {"cereal_box", 0.26, -0.13, -0.3}};
  return tst::renderStereoScene(spec);
}

struct Timing {
  double rectify = 0, world = 0, match = 0, post = 0, reproject = 0, total = 0;
  std::size_t finite = 0;
  cv::Rect roi;
};

Timing timeIt(st::StereoPipeline& pipe, const tst::StereoScene& s, int reps) {
  std::vector<double> r, w, m, p, q, t;
  Timing out;
  pipe.process(s.left, s.right);  // warm-up: first-call allocations
  for (int i = 0; i < reps; ++i) {
    const st::StereoFrame f = pipe.process(s.left, s.right);
    r.push_back(f.times.rectify_ms); w.push_back(f.times.world_ms); m.push_back(f.times.match_ms);
    p.push_back(f.times.post_ms); q.push_back(f.times.reproject_ms); t.push_back(f.times.total_ms);
    out.finite = objrec::countFinite(f.cloud.points);
    out.roi = f.disparity.roi;
  }
  auto med = [](std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; };
  out.rectify = med(r); out.world = med(w); out.match = med(m); out.post = med(p); out.reproject = med(q); out.total = med(t);
  return out;
}

void printTiming(const char* name, const Timing& t) {
  std::printf("%-34s %8.2f %8.2f %8.2f %8.2f %9.2f %8.2f %9zu\n", name, t.rectify, t.world, t.match, t.post, t.reproject, t.total, t.finite);
}

int cloud(int reps) {
  const tst::StereoScene s = benchScene();
  std::printf("640x480 generated table-top pair -> organized cloud, median of %d runs [ms]\n", reps);
  std::printf("%-34s %8s %8s %8s %8s %9s %8s %9s\n", "configuration", "rectify", "world", "match", "post", "reproject", "total", "points");
  for (const auto& c : configs()) {
    st::StereoParams p;
    c.set(p);
    st::StereoPipeline pipe(s.calib, p);
    printTiming(c.name.c_str(), timeIt(pipe, s, reps));
  }
  // A calibration that needs remapping (a rotated, distorted rig's camera_info), Table I BM.
  st::StereoCalibration raw = s.calib;
  raw.left.D = {-0.1, 0.02, 0, 0, 0};
  raw.right.D = {-0.1, 0.02, 0, 0, 0};
  st::StereoPipeline pipe(raw, st::StereoParams{});
  printTiming("bm (Table I), with rectification", timeIt(pipe, s, reps));
  return 0;
}

int roi(int reps) {
  const tst::StereoScene s = benchScene();
  std::printf("ROI from the world crop box (marker frame) projected into the left image, median of %d runs [ms]\n", reps);
  std::printf("%-34s %8s %8s %8s %8s %9s %8s %9s  roi\n", "configuration", "rectify", "world", "match", "post", "reproject", "total", "points");
  const st::WorldBox box{{0.1f, -0.35f, 0.005f}, {0.5f, 0.35f, 0.4f}};  // test_scene.cpp's crop box
  for (const char* kind : {"bm", "sgbm", "fast"}) {
    st::StereoParams p;
    if (std::string(kind) == "sgbm") p.matcher.algorithm = st::MatcherKind::SemiGlobal;
    if (std::string(kind) == "fast") p.matcher.algorithm = st::MatcherKind::Fast;
    p.world.source = st::WorldSource::Marker;
    p.world.marker = s.marker;
    st::StereoPipeline full(s.calib, p, box);
    p.roi.from_crop_box = true;
    st::StereoPipeline cropped(s.calib, p, box);
    const Timing a = timeIt(full, s, reps), b = timeIt(cropped, s, reps);
    printTiming((std::string(kind) + ", whole image").c_str(), a);
    printTiming((std::string(kind) + ", crop-box ROI").c_str(), b);
    std::printf("  %s: ROI %dx%d = %.0f %% of the image; matching %.0f %% and the whole pair %.0f %% faster\n", kind, b.roi.width,
                b.roi.height, 100.0 * b.roi.area() / (640.0 * 480.0), 100 * (1 - b.match / a.match), 100 * (1 - b.total / a.total));
  }
  return 0;
}


// issue 14's fast-mode target, honestly: one thread (cv::setNumThreads(1); objrec's own matcher has no threads),
// the 640x480 table-top pair, and every contender timed in the same loop: repetition i runs each of them once, in
// an order that rotates with i, so that a change of machine load hits all of them alike. Printed: the median ms
// of each, and fast's time as a ratio to OpenCV's StereoBM (Table I) -- the median of the per-repetition ratios,
// which is what stays put when the machine is shared.
int speed(int reps, bool only_fast) {
  cv::setNumThreads(1);
  const tst::StereoScene s = benchScene();
  struct Contender {
    std::string name;
    std::function<double()> run;  // one pair, returns ms
    std::vector<double> ms;
  };
  std::vector<Contender> cs;
  const cv::Mat left = s.left.mat, right = s.right.mat;
  // OpenCV's own StereoBM with Table I's parameters, on the grey pair: what the ratio is taken against.
  cv::Ptr<cv::StereoMatcher> bm = st::createOpenCvMatcher(st::MatcherParams{});
  if (!only_fast)
    cs.push_back({"opencv StereoBM (Table I), match only", [&] {
                    cv::Mat d16;
                    const auto t0 = Clock::now();
                    bm->compute(left, right, d16);
                    return msSince(t0);
                  }, {}});
  std::vector<std::unique_ptr<st::StereoPipeline>> pipes;
  auto pipeline = [&](const std::string& name, const std::function<void(st::StereoParams&)>& set) {
    st::StereoParams p;
    set(p);
    pipes.push_back(std::make_unique<st::StereoPipeline>(s.calib, p));
    st::StereoPipeline* pipe = pipes.back().get();
    cs.push_back({name, [pipe, &s] {
                    const auto t0 = Clock::now();
                    const st::StereoFrame f = pipe->process(s.left, s.right);
                    return msSince(t0);
                  }, {}});
  };
  if (!only_fast) {
    pipeline("objrec bm (Table I), pair -> cloud", [](st::StereoParams&) {});
    pipeline("objrec sgbm w5 3way, pair -> cloud", [](st::StereoParams& p) {
      p.matcher.algorithm = st::MatcherKind::SemiGlobal; p.matcher.correlation_window_size = 5; p.matcher.P1 = 8 * 25;
      p.matcher.P2 = 32 * 25; p.matcher.sgbm_mode = st::SgbmMode::Sgbm3Way; });
  }
  pipeline("objrec fast, pair -> cloud", [](st::StereoParams& p) { p.matcher.algorithm = st::MatcherKind::Fast; });
  for (auto& c : cs) c.run();  // warm-up: first-call allocations, caches
  for (int i = 0; i < reps; ++i)
    for (std::size_t j = 0; j < cs.size(); ++j) {
      Contender& c = cs[(j + std::size_t(i)) % cs.size()];
      c.ms.push_back(c.run());
    }
  std::printf("640x480 generated table-top pair, 128 disparities, one thread (cv::setNumThreads(1)), %d interleaved "
              "repetitions\n", reps);
  std::printf("%-40s %9s %9s %9s\n", "", "median ms", "min ms", "max ms");
  for (const auto& c : cs)
    std::printf("%-40s %9.2f %9.2f %9.2f\n", c.name.c_str(), median(c.ms), *std::min_element(c.ms.begin(), c.ms.end()),
                *std::max_element(c.ms.begin(), c.ms.end()));
  {
    // A fingerprint of fast's disparity on this pair (FNV-1a over the float bits): a speed-up that claims to change
    // nothing must leave it unchanged.
    st::StereoParams p;
    p.matcher.algorithm = st::MatcherKind::Fast;
    st::StereoPipeline pipe(s.calib, p);
    const cv::Mat1f d = pipe.process(s.left, s.right).disparity.value;
    std::uint64_t h = 1469598103934665603ULL;
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        std::uint32_t bits;
        std::memcpy(&bits, &d(y, x), 4);
        h = (h ^ bits) * 1099511628211ULL;
      }
    std::printf("fast disparity: %d of %d pixels valid, fingerprint %016llx\n", cv::countNonZero(d < std::numeric_limits<float>::infinity()),
                d.rows * d.cols, static_cast<unsigned long long>(h));
  }
  if (only_fast) return 0;
  auto ratio = [&](std::size_t a, std::size_t b) {
    std::vector<double> r;
    for (int i = 0; i < reps; ++i) r.push_back(cs[a].ms[std::size_t(i)] / cs[b].ms[std::size_t(i)]);
    return median(r);
  };
  const std::size_t fast = cs.size() - 1;
  std::printf("fast (pair -> cloud) / opencv StereoBM Table I (match only): %.2f  (median of per-repetition ratios)\n", ratio(fast, 0));
  std::printf("fast (pair -> cloud) / objrec bm Table I (pair -> cloud):    %.2f\n", ratio(fast, 1));
  std::printf("fast (pair -> cloud) / objrec sgbm w5 3way (pair -> cloud):  %.2f\n", ratio(fast, 2));
  std::printf("target: fast <= 30 ms a pair; median here %.2f ms\n", median(cs[fast].ms));
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "";
  try {
    if (what == "pairs") {
      std::string data = OBJREC_SHARED_DATA;
      bool csv = false;
      for (int i = 2; i < argc; ++i) {
        if (std::string(argv[i]) == "--csv") csv = true;
        else data = argv[i];
      }
      return pairs(data, csv);
    }
    if (what == "middlebury") return middlebury(argc > 2 ? argv[2] : OBJREC_SHARED_DATA);
    if (what == "cloud") return cloud(argc > 2 ? std::max(1, std::atoi(argv[2])) : 30);
    if (what == "roi") return roi(argc > 2 ? std::max(1, std::atoi(argv[2])) : 30);
    if (what == "speed") {
      int reps = 31;
      bool only_fast = false;
      for (int i = 2; i < argc; ++i) {
        if (std::string(argv[i]) == "--only" && i + 1 < argc && std::string(argv[i + 1]) == "fast") only_fast = true, ++i;
        else reps = std::max(1, std::atoi(argv[i]));
      }
      return speed(reps, only_fast);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: %s middlebury [DATA] | pairs [DATA] [--csv] | cloud [REPS] | roi [REPS] | speed [REPS] [--only fast]\n", argv[0]);
  return 2;
}
