// Census + semi-global matching on the CPU (the `accurate` and `fast` matchers, issue 14).
//
// Stages, each on plain row-major buffers so that the loops over disparities vectorise (stages 1-4 live in
// census_sgm_kernels.inc, compiled for baseline x86-64 and for AVX2, picked at run time; the same bits either way):
//  1. census transform of both images (one bit per window pixel: darker than the centre), which only keeps the
//     order of the grey values and so is indifferent to gain and offset differences between the cameras;
//  2. matching cost = Hamming distance of the two census strings, averaged over a small square (fixed point,
//     kCostScale steps per differing bit), as a W x H x D volume of bytes;
//  3. semi-global aggregation along 4 or 8 straight paths (Hirschmueller 2008) with a P2 that shrinks across
//     intensity edges: the first sweep's paths summed into a 16-bit volume, the second sweep's added onto it row
//     by row in a one-row buffer;
//  4. on that row at once: winner-take-all with a uniqueness test, the right image's disparities from the same
//     costs for the left-right check, and a parabola through the aggregated costs for the sub-pixel part;
//  5. speckle removal, then hole filling: each hole takes the farther (smaller) of the nearest valid disparities
//     left and right on its row (occlusions belong to the background), and the filled pixels are replaced by an
//     image-guided weighted median, so fills follow the colour edges instead of streaking across them.
#include "objrec/stereo/census_sgm.hpp"

#include "objrec/error.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>
#include <opencv2/ximgproc/weighted_median_filter.hpp>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace objrec::stereo {

namespace {

constexpr float kInvalid = std::numeric_limits<float>::infinity();
constexpr int kCostScale = 4;          // fixed-point steps per differing census bit
constexpr std::int16_t kBig = 0x3fff;  // padding of the path buffers: never the minimum, no overflow with + P1

// Portable popcount (no -mpopcnt needed; the same result on every machine). Shifts and adds only, so that the
// loop over disparities vectorises with plain SSE2.
inline std::uint64_t popcount64(std::uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ULL);
  v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
  v += v >> 8;
  v += v >> 16;
  v += v >> 32;
  return v & 0x7f;
}

#define OBJREC_POPCOUNT64(v) popcount64(v)
#define OBJREC_KERNELS_AVX2 0
namespace generic {
#include "census_sgm_kernels.inc"
}  // namespace generic
#undef OBJREC_POPCOUNT64
#undef OBJREC_KERNELS_AVX2

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define OBJREC_CENSUS_SGM_AVX2 1
// The same loops for CPUs with AVX2 and POPCNT (16 lanes of 16 bits; a popcount instruction per census word).
// GCC takes the target for a region by pragma; clang (the fuzz build) by an attribute applied to each function.
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,popcnt"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,popcnt")
#endif
#define OBJREC_POPCOUNT64(v) std::uint64_t(__builtin_popcountll(v))
#define OBJREC_KERNELS_AVX2 1  // (the pragma does not define __AVX2__ for C++)
namespace avx2 {
#include "census_sgm_kernels.inc"
}  // namespace avx2
#undef OBJREC_POPCOUNT64
#undef OBJREC_KERNELS_AVX2
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif

// Which build of the kernels runs: AVX2 where the CPU has it, unless OBJREC_CENSUS_SGM_ISA=generic (for the test
// that both give the same result, and for comparing their speed). Read on every call: a getenv is cheap.
bool useAvx2() {
#ifdef OBJREC_CENSUS_SGM_AVX2
  const char* isa = std::getenv("OBJREC_CENSUS_SGM_ISA");
  if (isa != nullptr && std::string(isa) == "generic") return false;
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
  }();
  return has;
#else
  return false;
#endif
}

// Census -> cost volume -> aggregation and winners, into `out` (preset to kInvalid / 0).
template <typename Census, typename Cost, typename Aggregate>
void match(Census census, Cost cost, Aggregate aggregate, const cv::Mat& left, const cv::Mat& right, int min_disparity, int D,
           const CensusSgmParams& p, CensusSgmResult& out) {
  const int W = left.cols, H = left.rows;
  const int nbits = p.census_width * p.census_height - 1;
  const std::size_t n = std::size_t(W) * std::size_t(H) * std::size_t(D);
  // Not value-initialised: every entry is written before it is read (no 15 MB memset a frame for fast).
  std::unique_ptr<std::uint8_t[]> C(new std::uint8_t[n]);
  {
    const auto cl = census(left, p.census_width, p.census_height);
    const auto cr = census(right, p.census_width, p.census_height);
    cost(cl, cr, W, H, D, min_disparity, nbits, p.cost_window, C.get());
  }
  std::unique_ptr<std::uint16_t[]> S1(new std::uint16_t[n]);
  aggregate(C.get(), S1.get(), left, W, H, D, min_disparity, p, out.disparity, out.confidence);
}

void fillHoles(cv::Mat1f& d, const cv::Mat& guide, const CensusSgmParams& p) {
  cv::Mat1b hole = d == kInvalid;
  if (cv::countNonZero(hole) == 0) return;
  cv::Mat1f filled = d.clone();
  for (int y = 0; y < d.rows; ++y) {
    const float* in = d.ptr<float>(y);
    float* out = filled.ptr<float>(y);
    std::vector<float> left_valid(std::size_t(d.cols), kInvalid);
    float last = kInvalid;
    for (int x = 0; x < d.cols; ++x) {
      if (in[x] != kInvalid) last = in[x];
      left_valid[std::size_t(x)] = last;
    }
    last = kInvalid;
    for (int x = d.cols - 1; x >= 0; --x) {
      if (in[x] != kInvalid) {
        last = in[x];
        continue;
      }
      // The farther of the two neighbours: an occlusion is the background's, and inf (none) loses to any value.
      const float a = left_valid[std::size_t(x)], b = last;
      out[x] = a == kInvalid ? b : (b == kInvalid ? a : std::min(a, b));
    }
  }
  if (p.fill_median_radius > 0) {
    cv::Mat1f src = filled.clone();
    src.setTo(0.f, src == kInvalid);  // whole rows without a match: nothing to propagate
    cv::Mat med;
    cv::ximgproc::weightedMedianFilter(guide, src, med, p.fill_median_radius, p.fill_median_sigma, cv::ximgproc::WMF_EXP);
    med.copyTo(filled, hole & (filled != kInvalid));
  }
  d = filled;
}

}  // namespace

void checkCensusSgmParams(const CensusSgmParams& p, const std::string& prefix) {
  auto bad = [&](const std::string& key, const std::string& what) { throw Error(ErrorCode::Config, "'" + prefix + key + "' " + what); };
  if (p.census_width % 2 == 0 || p.census_width < 3 || p.census_width > 9) bad("census_width", "must be odd, 3..9");
  if (p.census_height % 2 == 0 || p.census_height < 3 || p.census_height > 9) bad("census_height", "must be odd, 3..9");
  if (p.census_width * p.census_height > 65) bad("census_height", "census_width x census_height must be at most 65 (64 bits)");
  if (p.cost_window % 2 == 0 || p.cost_window < 1 || p.cost_window > 9) bad("cost_window", "must be odd, 1..9");
  if (p.paths != 4 && p.paths != 8) bad("paths", "must be 4 or 8");
  if (p.P1 < 0 || p.P1 > 500) bad("P1", "must be 0..500");
  if (p.P2 <= p.P1 || p.P2 > 500) bad("P2", "must exceed P1 and be at most 500");
  if (p.p2_edge < 0) bad("p2_edge", "must be >= 0");
  if (p.uniqueness_ratio < 0 || p.uniqueness_ratio > 100) bad("uniqueness_ratio", "must be 0..100");
  if (p.speckle_size < 0) bad("speckle_size", "must be >= 0");
  if (!(p.speckle_range >= 0)) bad("speckle_range", "must be >= 0");
  if (p.fill_median_radius < 0 || p.fill_median_radius > 50) bad("fill_median_radius", "must be 0..50");
  if (!(p.fill_median_sigma > 0)) bad("fill_median_sigma", "must be > 0");
  if (p.downscale != 1 && p.downscale != 2) bad("downscale", "must be 1 or 2");
}

CensusSgmResult censusSgm(const cv::Mat& left_in, const cv::Mat& right_in, const cv::Mat& guide_in, int min_disparity, int range,
                          const CensusSgmParams& p) {
  CV_Assert(left_in.type() == CV_8UC1 && right_in.type() == CV_8UC1 && left_in.size() == right_in.size());
  cv::Mat guide = guide_in.empty() ? left_in : guide_in;
  if (p.downscale == 2) {
    // Match at half resolution (half the range), then scale the result back up: a quarter of the pixels and half
    // the disparities, an eighth of the work.
    CensusSgmParams half = p;
    half.downscale = 1;
    cv::Mat l, r, g;
    cv::resize(left_in, l, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    cv::resize(right_in, r, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    cv::resize(guide, g, l.size(), 0, 0, cv::INTER_AREA);
    const int lo = static_cast<int>(std::floor(min_disparity / 2.0));
    const int hi = static_cast<int>(std::ceil((min_disparity + range) / 2.0));
    CensusSgmResult small = censusSgm(l, r, g, lo, hi - lo, half);
    CensusSgmResult out;
    cv::resize(small.disparity, out.disparity, left_in.size(), 0, 0, cv::INTER_NEAREST);
    out.disparity *= 2.0;  // inf stays inf
    cv::resize(small.confidence, out.confidence, left_in.size(), 0, 0, cv::INTER_NEAREST);
    return out;
  }
  CV_Assert(range >= 1 && range <= 2048);  // disparity indices are kept in 11 bits
  const int W = left_in.cols, H = left_in.rows, D = range;
  CensusSgmResult out;
  out.disparity = cv::Mat1f(H, W, kInvalid);
  out.confidence = cv::Mat1f(H, W, 0.f);
#ifdef OBJREC_CENSUS_SGM_AVX2
  if (useAvx2())
    match(avx2::censusTransform, avx2::costVolume, avx2::aggregateAndSelect, left_in, right_in, min_disparity, D, p, out);
  else
#endif
    match(generic::censusTransform, generic::costVolume, generic::aggregateAndSelect, left_in, right_in, min_disparity, D, p, out);
  if (p.speckle_size > 0) {
    // cv::filterSpeckles works on 1/16 px fixed point; blobs that differ by more than the range are separate.
    cv::Mat1s d16(H, W);
    const std::int16_t none = std::int16_t((min_disparity - 1) * 16);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float v = out.disparity(y, x);
        d16(y, x) = v == kInvalid ? none : std::int16_t(std::lround(v * 16));
      }
    cv::filterSpeckles(d16, none, p.speckle_size, p.speckle_range * 16);
    out.disparity.setTo(kInvalid, d16 == none);
    out.confidence.setTo(0.f, d16 == none);
  }
  if (p.fill_holes) fillHoles(out.disparity, guide, p);
  return out;
}

}  // namespace objrec::stereo
