// Census + semi-global matching on the CPU (the `accurate` and `fast` matchers, issue 14).
//
// Stages, each on plain row-major buffers so that the compiler vectorises the loops over disparities:
//  1. census transform of both images (one bit per window pixel: darker than the centre), which only keeps the
//     order of the grey values and so is indifferent to gain and offset differences between the cameras;
//  2. matching cost = Hamming distance of the two census strings, averaged over a small square (fixed point,
//     kCostScale steps per differing bit), as a W x H x D volume of bytes;
//  3. semi-global aggregation along 4 or 8 straight paths (Hirschmueller 2008) with a P2 that shrinks across
//     intensity edges, summed into one 16-bit volume;
//  4. winner-take-all with a uniqueness test, the right image's disparities from the same volume for the
//     left-right check, and a parabola through the aggregated costs for the sub-pixel part;
//  5. speckle removal, then hole filling: each hole takes the farther (smaller) of the nearest valid disparities
//     left and right on its row (occlusions belong to the background), and the filled pixels are replaced by an
//     image-guided weighted median, so fills follow the colour edges instead of streaking across them.
#include "objrec/stereo/census_sgm.hpp"

#include "objrec/error.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>
#include <opencv2/ximgproc/weighted_median_filter.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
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

// Census strings of an 8-bit grey image, borders replicated.
std::vector<std::uint64_t> censusTransform(const cv::Mat& img, int cw, int ch) {
  const int W = img.cols, H = img.rows, hw = cw / 2, hh = ch / 2;
  cv::Mat pad;
  cv::copyMakeBorder(img, pad, hh, hh, hw, hw, cv::BORDER_REPLICATE);
  std::vector<std::uint64_t> out(std::size_t(W) * std::size_t(H), 0);
  std::vector<std::uint64_t> row(static_cast<std::size_t>(W));
  for (int y = 0; y < H; ++y) {
    std::fill(row.begin(), row.end(), 0);
    const std::uint8_t* centre = pad.ptr<std::uint8_t>(y + hh) + hw;
    for (int j = 0; j < ch; ++j) {
      const std::uint8_t* n = pad.ptr<std::uint8_t>(y + j);
      for (int i = 0; i < cw; ++i) {
        if (j == hh && i == hw) continue;
        const std::uint8_t* q = n + i;
        for (int x = 0; x < W; ++x) row[std::size_t(x)] = (row[std::size_t(x)] << 1) | std::uint64_t(q[x] < centre[x]);
      }
    }
    std::copy(row.begin(), row.end(), out.begin() + std::ptrdiff_t(y) * W);
  }
  return out;
}

// Cost volume C[(y * W + x) * D + k] for disparity min_d + k: Hamming distances averaged over a k x k square,
// kCostScale steps per bit. A disparity that points outside the right image costs as much as all bits differing.
std::vector<std::uint8_t> costVolume(const std::vector<std::uint64_t>& cl, const std::vector<std::uint64_t>& cr, int W, int H, int D,
                                     int min_d, int nbits, int box) {
  const std::size_t WD = std::size_t(W) * std::size_t(D);
  std::vector<std::uint8_t> C(WD * std::size_t(H));
  std::vector<std::uint16_t> hsum(box > 1 ? WD * std::size_t(H) : 0);
  std::vector<std::uint8_t> raw(WD);
  std::vector<std::uint64_t> right_rev(static_cast<std::size_t>(W));
  const int r = box / 2;
  for (int y = 0; y < H; ++y) {
    const std::uint64_t* a = &cl[std::size_t(y) * std::size_t(W)];
    // The right row mirrored, so that the loop over disparities reads it forwards (and vectorises).
    for (int j = 0; j < W; ++j) right_rev[std::size_t(j)] = cr[std::size_t(y) * std::size_t(W) + std::size_t(W - 1 - j)];
    for (int x = 0; x < W; ++x) {
      std::uint8_t* c = &raw[std::size_t(x) * std::size_t(D)];
      // Disparities whose right pixel x - d lies in the image: k in [k_lo, k_hi).
      const int k_lo = std::clamp(x - W + 1 - min_d, 0, D), k_hi = std::clamp(x - min_d + 1, 0, D);
      std::fill(c, c + k_lo, std::uint8_t(nbits));
      const std::uint64_t ax = a[x];
      const std::uint64_t* b = right_rev.data() + (W - 1 - (x - min_d));  // b[k] = right census at x - (min_d + k)
      for (int k = k_lo; k < k_hi; ++k) c[k] = std::uint8_t(popcount64(ax ^ b[k]));
      std::fill(c + std::max(k_lo, k_hi), c + D, std::uint8_t(nbits));
    }
    if (box == 1) {  // no averaging: scaled straight into the volume
      std::uint8_t* c = &C[std::size_t(y) * WD];
      for (std::size_t i = 0; i < WD; ++i) c[i] = std::uint8_t(raw[i] * kCostScale);
      continue;
    }
    // Horizontal box sum, borders replicated.
    std::uint16_t* h = &hsum[std::size_t(y) * WD];
    for (int x = 0; x < W; ++x) {
      std::uint16_t* o = h + std::size_t(x) * std::size_t(D);
      std::fill(o, o + D, 0);
      for (int i = -r; i <= r; ++i) {
        const std::uint8_t* c = &raw[std::size_t(std::clamp(x + i, 0, W - 1)) * std::size_t(D)];
        for (int k = 0; k < D; ++k) o[k] = std::uint16_t(o[k] + c[k]);
      }
    }
  }
  // Vertical box sum and scaling to bytes.
  if (box == 1) return C;
  std::vector<std::uint32_t> acc(WD);
  const std::uint32_t recip = (std::uint32_t(kCostScale) << 16) / std::uint32_t(box * box);
  for (int y = 0; y < H; ++y) {
    std::fill(acc.begin(), acc.end(), 0u);
    for (int j = -r; j <= r; ++j) {
      const std::uint16_t* h = &hsum[std::size_t(std::clamp(y + j, 0, H - 1)) * WD];
      for (std::size_t i = 0; i < WD; ++i) acc[i] += h[i];
    }
    std::uint8_t* c = &C[std::size_t(y) * WD];
    // acc * kCostScale / n by a 16-bit fixed-point reciprocal (an integer division does not vectorise).
    for (std::size_t i = 0; i < WD; ++i) c[i] = std::uint8_t(std::min<std::uint32_t>(255, (acc[i] * recip + 32768u) >> 16));
  }
  return C;
}

// One step along a path: L(p, k) = C(p, k) + min(L(q, k), L(q, k +- 1) + P1, min L(q) + P2) - min L(q), where q is
// the previous pixel on the path. `lp` and `l` are padded with kBig at [0] and [D + 1].
inline std::int16_t pathStep(const std::uint8_t* c, const std::int16_t* lp, std::int16_t minp, std::int16_t p1, std::int16_t p2,
                             std::int16_t* l, std::uint16_t* s, int D) {
  const std::int16_t jump = std::int16_t(minp + p2);
  std::int16_t m = kBig;
  for (int k = 0; k < D; ++k) {
    const std::int16_t near = std::int16_t(std::min(lp[k], lp[k + 2]) + p1);
    const std::int16_t v = std::int16_t(c[k] + std::min(std::min(lp[k + 1], near), jump) - minp);
    l[k + 1] = v;
    s[k] = std::uint16_t(s[k] + v);
    m = std::min(m, v);
  }
  return m;
}

inline std::int16_t pathStart(const std::uint8_t* c, std::int16_t* l, std::uint16_t* s, int D) {
  std::int16_t m = kBig;
  for (int k = 0; k < D; ++k) {
    l[k + 1] = c[k];
    s[k] = std::uint16_t(s[k] + c[k]);
    m = std::min<std::int16_t>(m, c[k]);
  }
  return m;
}

// Sums the path costs of 4 (horizontal, vertical) or 8 (and diagonal) directions into S. Two sweeps: top-down
// left-to-right for the paths that come from the left or from above, then bottom-up right-to-left for the rest.
std::vector<std::uint16_t> aggregate(const std::vector<std::uint8_t>& C, const cv::Mat& img, int W, int H, int D, int paths, int P1,
                                     int P2, int p2_edge) {
  const std::size_t WD = std::size_t(W) * std::size_t(D), stride = std::size_t(D) + 2;
  std::vector<std::uint16_t> S(WD * std::size_t(H), 0);
  const int ndir = paths == 8 ? 4 : 2;
  // [dir][row parity][x] padded path costs and their minima.
  std::vector<std::int16_t> L(std::size_t(ndir) * 2 * std::size_t(W) * stride, kBig);
  std::vector<std::int16_t> M(std::size_t(ndir) * 2 * std::size_t(W), 0);
  auto buf = [&](int dir, int parity, int x) { return &L[((std::size_t(dir) * 2 + std::size_t(parity)) * std::size_t(W) + std::size_t(x)) * stride]; };
  auto mins = [&](int dir, int parity, int x) -> std::int16_t& { return M[(std::size_t(dir) * 2 + std::size_t(parity)) * std::size_t(W) + std::size_t(x)]; };
  const std::int16_t p1 = std::int16_t(P1 * kCostScale);
  // P2 by the intensity step |dI| (0..255), tabulated once: no division per pixel and path.
  std::int16_t p2_of_step[256];
  for (int di = 0; di < 256; ++di)
    p2_of_step[di] = std::int16_t(p2_edge <= 0 ? P2 * kCostScale : std::max(P1 * kCostScale + 1, P2 * kCostScale * p2_edge / (p2_edge + di)));
  auto penalty2 = [&](int a, int b) { return p2_of_step[std::abs(a - b)]; };
  // Predecessor offsets (dx, dy) per direction and sweep; dy is 0 or "the previous row of the sweep".
  const int fdx[4] = {-1, 0, -1, 1}, fdy[4] = {0, -1, -1, -1};
  for (int sweep = 0; sweep < 2; ++sweep) {
    const int sx = sweep == 0 ? 1 : -1;  // sweep 1 mirrors every offset
    for (int yi = 0; yi < H; ++yi) {
      const int y = sweep == 0 ? yi : H - 1 - yi, cur = yi & 1, prev = cur ^ 1;
      const std::uint8_t* irow = img.ptr<std::uint8_t>(y);
      const std::uint8_t* iprev = yi > 0 ? img.ptr<std::uint8_t>(y - sx) : nullptr;
      for (int xi = 0; xi < W; ++xi) {
        const int x = sweep == 0 ? xi : W - 1 - xi;
        const std::uint8_t* c = &C[std::size_t(y) * WD + std::size_t(x) * std::size_t(D)];
        std::uint16_t* s = &S[std::size_t(y) * WD + std::size_t(x) * std::size_t(D)];
        for (int dir = 0; dir < ndir; ++dir) {
          const int px = x + sx * fdx[dir], py_rel = fdy[dir];  // py_rel: 0 same row, -1 previous row of the sweep
          std::int16_t* l = buf(dir, cur, x);
          const bool has = px >= 0 && px < W && (py_rel == 0 || yi > 0);
          if (!has) {
            mins(dir, cur, x) = pathStart(c, l, s, D);
            continue;
          }
          const int par = py_rel == 0 ? cur : prev;
          const int a = irow[x], b = py_rel == 0 ? irow[px] : iprev[px];
          mins(dir, cur, x) = pathStep(c, buf(dir, par, px), mins(dir, par, px), p1, penalty2(a, b), l, s, D);
        }
      }
    }
  }
  return S;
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
  const int nbits = p.census_width * p.census_height - 1;
  const auto cl = censusTransform(left_in, p.census_width, p.census_height);
  const auto cr = censusTransform(right_in, p.census_width, p.census_height);
  std::vector<std::uint8_t> C = costVolume(cl, cr, W, H, D, min_disparity, nbits, p.cost_window);
  const std::vector<std::uint16_t> S = aggregate(C, left_in, W, H, D, p.paths, p.P1, p.P2, p.p2_edge);
  C = {};

  CensusSgmResult out;
  out.disparity = cv::Mat1f(H, W, kInvalid);
  out.confidence = cv::Mat1f(H, W, 0.f);
  const std::size_t WD = std::size_t(W) * std::size_t(D);
  std::vector<int> best(static_cast<std::size_t>(W));
  std::vector<std::int32_t> right_key(static_cast<std::size_t>(W));
  for (int y = 0; y < H; ++y) {
    const std::uint16_t* srow = &S[std::size_t(y) * WD];
    std::fill(right_key.begin(), right_key.end(), std::numeric_limits<std::int32_t>::max());
    float* drow = out.disparity.ptr<float>(y);
    float* crow = out.confidence.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const std::uint16_t* s = srow + std::size_t(x) * std::size_t(D);
      std::uint16_t b16 = 0xffff;  // the minimum first (vectorises), then its first index
      for (int k = 0; k < D; ++k) b16 = std::min(b16, s[k]);
      int k0 = 0;
      while (s[k0] != b16) ++k0;
      best[std::size_t(x)] = k0;
      // The right image's winner at xr = x - d, from the same volume: the minimum of (cost << 11 | k) keeps the
      // lowest cost and, among equal costs, the smaller disparity. right_key is stored mirrored (index W - 1 - xr)
      // so that the loop walks it forwards and vectorises.
      const int x0 = x - min_disparity, k_lo = std::clamp(x0 - W + 1, 0, D), k_hi = std::clamp(x0 + 1, 0, D);
      std::int32_t* rk = right_key.data() + (W - 1 - x0);
      for (int k = k_lo; k < k_hi; ++k) rk[k] = std::min(rk[k], std::int32_t(s[k]) << 11 | k);
      // Uniqueness: the best must beat every disparity that is not its neighbour by the ratio.
      std::uint16_t s16 = 0xffff;
      for (int k = 0; k < k0 - 1; ++k) s16 = std::min(s16, s[k]);
      for (int k = k0 + 2; k < D; ++k) s16 = std::min(s16, s[k]);
      const std::uint32_t b = b16, second = s16 == 0xffff ? std::numeric_limits<std::uint32_t>::max() : s16;
      if (second != std::numeric_limits<std::uint32_t>::max() && second * 100u < b * std::uint32_t(100 + p.uniqueness_ratio)) continue;
      float off = 0.f;
      if (p.subpixel && k0 > 0 && k0 < D - 1) {
        const float cm = s[k0 - 1], c0 = s[k0], cp = s[k0 + 1], denom = cm - 2.f * c0 + cp;
        if (denom > 0) off = std::clamp(0.5f * (cm - cp) / denom, -0.5f, 0.5f);
      }
      drow[x] = float(min_disparity + k0) + off;
      crow[x] = second == std::numeric_limits<std::uint32_t>::max() || second == 0 ? 1.f : float(second - b) / float(second);
    }
    if (p.lr_max_diff >= 0) {
      for (int x = 0; x < W; ++x) {
        if (drow[x] == kInvalid) continue;
        const int xr = x - (min_disparity + best[std::size_t(x)]);
        const std::int32_t key = xr >= 0 && xr < W ? right_key[std::size_t(W - 1 - xr)] : std::numeric_limits<std::int32_t>::max();
        if (key == std::numeric_limits<std::int32_t>::max() || std::abs((key & 2047) - best[std::size_t(x)]) > p.lr_max_diff)
          drow[x] = kInvalid, crow[x] = 0.f;
      }
    }
  }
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
