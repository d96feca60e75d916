// The hot loops of census_sgm.cpp, included twice by it: once for the baseline instruction set (SSE2 on x86-64,
// whatever the target has elsewhere) and once under `#pragma GCC target("avx2,popcnt")`, chosen at run time by
// the CPU. Everything here is integer arithmetic, so both builds give the same result to the bit (the unit test
// stereo.CensusSgm.SameResultOnEveryInstructionSet checks it).
//
// Expects, from the including file: kCostScale, kBig, kInvalid, OBJREC_POPCOUNT64(v), OBJREC_KERNELS_AVX2 (0 or 1:
// whether the AVX2 intrinsics may be used) and CensusSgmParams.

// Census strings of an 8-bit grey image, borders replicated.
inline std::vector<std::uint64_t> censusTransform(const cv::Mat& img, int cw, int ch) {
  const int W = img.cols, H = img.rows, hw = cw / 2, hh = ch / 2;
  cv::Mat pad;
  cv::copyMakeBorder(img, pad, hh, hh, hw, hw, cv::BORDER_REPLICATE);
  std::vector<std::uint64_t> out(std::size_t(W) * std::size_t(H));
  for (int y = 0; y < H; ++y) {
    std::uint64_t* row = out.data() + std::ptrdiff_t(y) * W;
    std::fill(row, row + W, 0);
    const std::uint8_t* centre = pad.ptr<std::uint8_t>(y + hh) + hw;
    for (int j = 0; j < ch; ++j) {
      const std::uint8_t* n = pad.ptr<std::uint8_t>(y + j);
      for (int i = 0; i < cw; ++i) {
        if (j == hh && i == hw) continue;
        const std::uint8_t* q = n + i;
        for (int x = 0; x < W; ++x) row[x] = (row[x] << 1) | std::uint64_t(q[x] < centre[x]);
      }
    }
  }
  return out;
}

// Cost volume C[(y * W + x) * D + k] for disparity min_d + k: Hamming distances averaged over a box x box square,
// kCostScale steps per bit. A disparity that points outside the right image costs as much as all bits differing.
// `C` must hold W * H * D bytes; every one of them is written.
inline void costVolume(const std::vector<std::uint64_t>& cl, const std::vector<std::uint64_t>& cr, int W, int H, int D, int min_d,
                       int nbits, int box, std::uint8_t* C) {
  const std::size_t WD = std::size_t(W) * std::size_t(D);
  std::vector<std::uint16_t> hsum(box > 1 ? WD * std::size_t(H) : 0);
  std::vector<std::uint8_t> raw(WD);
  std::vector<std::uint64_t> right_rev(static_cast<std::size_t>(W));
  const int r = box / 2;
  for (int y = 0; y < H; ++y) {
    const std::uint64_t* a = &cl[std::size_t(y) * std::size_t(W)];
    // The right row mirrored, so that the loop over disparities reads it forwards (and vectorises).
    for (int j = 0; j < W; ++j) right_rev[std::size_t(j)] = cr[std::size_t(y) * std::size_t(W) + std::size_t(W - 1 - j)];
    // Without averaging the Hamming distances go straight into the volume, scaled.
    std::uint8_t* dst_row = box == 1 ? C + std::size_t(y) * WD : raw.data();
    const int scale = box == 1 ? kCostScale : 1;
    for (int x = 0; x < W; ++x) {
      std::uint8_t* c = dst_row + std::size_t(x) * std::size_t(D);
      // Disparities whose right pixel x - d lies in the image: k in [k_lo, k_hi).
      const int k_lo = std::clamp(x - W + 1 - min_d, 0, D), k_hi = std::clamp(x - min_d + 1, 0, D);
      std::fill(c, c + k_lo, std::uint8_t(nbits * scale));
      const std::uint64_t ax = a[x];
      const std::uint64_t* b = right_rev.data() + (W - 1 - (x - min_d));  // b[k] = right census at x - (min_d + k)
      int k = k_lo;
#if OBJREC_KERNELS_AVX2
      // 16 disparities at a time: popcounts by nibble look-up (pshufb), summed per 64-bit word (psadbw), the 16
      // word counts packed down to bytes in disparity order.
      const __m256i vax = _mm256_set1_epi64x(static_cast<long long>(ax));
      const __m256i lut = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
      const __m256i low4 = _mm256_set1_epi8(0x0f), zero = _mm256_setzero_si256();
      const __m256i order = _mm256_setr_epi8(0, 2, 8, 10, 4, 6, 12, 14, -1, -1, -1, -1, -1, -1, -1, -1, 0, 2, 8, 10, 4, 6, 12, 14, -1, -1, -1,
                                             -1, -1, -1, -1, -1);
      auto counts4 = [&](const std::uint64_t* q) {  // popcount(ax ^ q[i]) in the 4 64-bit lanes
        const __m256i v = _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(q)), vax);
        const __m256i n = _mm256_add_epi8(_mm256_shuffle_epi8(lut, _mm256_and_si256(v, low4)),
                                          _mm256_shuffle_epi8(lut, _mm256_and_si256(_mm256_srli_epi16(v, 4), low4)));
        return _mm256_sad_epu8(n, zero);
      };
      for (; k + 16 <= k_hi; k += 16) {
        // Lanes (128-bit) after the packs: [a0 a1 b0 b1 c0 c1 d0 d1 | a2 a3 b2 b3 c2 c3 d2 d3] as every other byte.
        const __m256i ab = _mm256_packus_epi32(counts4(b + k), counts4(b + k + 4));
        const __m256i cd = _mm256_packus_epi32(counts4(b + k + 8), counts4(b + k + 12));
        __m256i v = _mm256_permute4x64_epi64(_mm256_packus_epi16(ab, cd), 0xd8);  // [a b (lane 0), a b (lane 1) | c d, c d]
        v = _mm256_permute4x64_epi64(_mm256_shuffle_epi8(v, order), 0x08);      // a0..a3 b0..b3 | c0..c3 d0..d3 in the low half
        __m128i out = _mm256_castsi256_si128(v);
        static_assert(kCostScale == 4, "the shift below scales by kCostScale");
        if (scale != 1) out = _mm_slli_epi16(out, 2);  // every byte <= 63 * 4: nothing crosses into its neighbour
        _mm_storeu_si128(reinterpret_cast<__m128i*>(c + k), out);
      }
#endif
      for (; k < k_hi; ++k) c[k] = std::uint8_t(OBJREC_POPCOUNT64(ax ^ b[k]) * scale);
      std::fill(c + std::max(k_lo, k_hi), c + D, std::uint8_t(nbits * scale));
    }
    if (box == 1) continue;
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
  if (box == 1) return;
  // Vertical box sum and scaling to bytes.
  std::vector<std::uint32_t> acc(WD);
  const std::uint32_t recip = (std::uint32_t(kCostScale) << 16) / std::uint32_t(box * box);
  for (int y = 0; y < H; ++y) {
    std::fill(acc.begin(), acc.end(), 0u);
    for (int j = -r; j <= r; ++j) {
      const std::uint16_t* h = &hsum[std::size_t(std::clamp(y + j, 0, H - 1)) * WD];
      for (std::size_t i = 0; i < WD; ++i) acc[i] += h[i];
    }
    std::uint8_t* c = C + std::size_t(y) * WD;
    // acc * kCostScale / n by a 16-bit fixed-point reciprocal (an integer division does not vectorise).
    for (std::size_t i = 0; i < WD; ++i) c[i] = std::uint8_t(std::min<std::uint32_t>(255, (acc[i] * recip + 32768u) >> 16));
  }
}

// How a path step stores its cost into the sum: s = v (the first path of the first sweep), s += v, or s = base + v
// (the first path of the second sweep, onto the first sweep's sum). The sums wrap as uint16 arithmetic does;
// they never get near 2^16 (at most 8 paths x (63 bits x kCostScale + P2)).
enum class SumMode { Set, Add, SetFrom };

// One step along a path: L(p, k) = C(p, k) + min(L(q, k), L(q, k +- 1) + P1, min L(q) + P2) - min L(q), where q is
// the previous pixel on the path. `lp` and `l` are padded with kBig at [0] and [D + 1].
template <SumMode mode>
inline std::int16_t pathStep(const std::uint8_t* __restrict c, const std::int16_t* __restrict lp, std::int16_t minp, std::int16_t p1,
                             std::int16_t p2, std::int16_t* __restrict l, std::uint16_t* __restrict s,
                             const std::uint16_t* __restrict base, int D) {
  const std::int16_t jump = std::int16_t(minp + p2);
  std::int16_t m = kBig;
  for (int k = 0; k < D; ++k) {
    const std::int16_t near = std::int16_t(std::min(lp[k], lp[k + 2]) + p1);
    const std::int16_t v = std::int16_t(c[k] + std::min(std::min(lp[k + 1], near), jump) - minp);
    l[k + 1] = v;
    if constexpr (mode == SumMode::Set) s[k] = std::uint16_t(v);
    else if constexpr (mode == SumMode::Add) s[k] = std::uint16_t(s[k] + v);
    else s[k] = std::uint16_t(base[k] + v);
    m = std::min(m, v);
  }
  return m;
}

// The steps of N paths into the same pixel at once (every path has its predecessor): one pass over the
// disparities, the sum stored once. s = [base +] v_0 + ... + v_{N-1} wraps exactly as N single steps would.
template <int N, SumMode mode>
inline void pathStepN(const std::uint8_t* __restrict c, const std::int16_t* const* lp, const std::int16_t* minp, std::int16_t p1,
                      const std::int16_t* p2, std::int16_t* const* l, std::uint16_t* __restrict s, const std::uint16_t* __restrict base,
                      int D, std::int16_t* m_out) {
  const std::int16_t* __restrict q[N];
  std::int16_t* __restrict o[N];
  std::int16_t jump[N], mp[N], m[N];
  for (int d = 0; d < N; ++d) q[d] = lp[d], o[d] = l[d], jump[d] = std::int16_t(minp[d] + p2[d]), mp[d] = minp[d], m[d] = kBig;
  for (int k = 0; k < D; ++k) {
    std::uint16_t sum = mode == SumMode::SetFrom ? base[k] : (mode == SumMode::Add ? s[k] : std::uint16_t(0));
    for (int d = 0; d < N; ++d) {
      const std::int16_t near = std::int16_t(std::min(q[d][k], q[d][k + 2]) + p1);
      const std::int16_t v = std::int16_t(c[k] + std::min(std::min(q[d][k + 1], near), jump[d]) - mp[d]);
      o[d][k + 1] = v;
      sum = std::uint16_t(sum + v);
      m[d] = std::min(m[d], v);
    }
    s[k] = sum;
  }
  for (int d = 0; d < N; ++d) m_out[d] = m[d];
}

template <SumMode mode>
inline std::int16_t pathStart(const std::uint8_t* __restrict c, std::int16_t* __restrict l, std::uint16_t* __restrict s,
                              const std::uint16_t* __restrict base, int D) {
  std::int16_t m = kBig;
  for (int k = 0; k < D; ++k) {
    l[k + 1] = c[k];
    if constexpr (mode == SumMode::Set) s[k] = c[k];
    else if constexpr (mode == SumMode::Add) s[k] = std::uint16_t(s[k] + c[k]);
    else s[k] = std::uint16_t(base[k] + c[k]);
    m = std::min<std::int16_t>(m, c[k]);
  }
  return m;
}

#if OBJREC_KERNELS_AVX2
// Horizontal minimum of 16 uint16 lanes.
inline std::uint16_t hmin16(__m256i v) {
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return std::uint16_t(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
}
#endif

// Winner-take-all over one row of aggregated costs `srow` (W x D): the disparity with a uniqueness test, the right
// image's winners from the same costs for the left-right check, the parabola for the sub-pixel part.
// `best`, `right_cost` and `right_k` hold W entries each (scratch). The right image's winner at xr = x - d is the
// lowest cost over the left pixels that see xr, and among equal costs the smaller disparity: the left pixels are
// visited with growing x, so growing k for the same xr, and only a strictly lower cost replaces the kept one.
inline void selectRow(const std::uint16_t* srow, int W, int D, int min_disparity, const CensusSgmParams& p, float* drow, float* crow,
                      int* best, std::uint16_t* right_cost, std::uint16_t* right_k) {
  std::fill(right_cost, right_cost + W, std::uint16_t(0xffff));
  std::fill(right_k, right_k + W, std::uint16_t(0));
  const bool has_right_key = p.lr_max_diff >= 0;
  for (int x = 0; x < W; ++x) {
    const std::uint16_t* s = srow + std::size_t(x) * std::size_t(D);
    // right_cost / right_k are stored mirrored (index W - 1 - xr) so that the loops walk them forwards.
    const int x0 = x - min_disparity, k_lo = std::clamp(x0 - W + 1, 0, D), k_hi = std::clamp(x0 + 1, 0, D);
    std::uint16_t* __restrict rc = right_cost + (W - 1 - x0);
    std::uint16_t* __restrict rk = right_k + (W - 1 - x0);
    std::uint16_t b16 = 0xffff, s16 = 0xffff;
    int k0 = 0;
#if OBJREC_KERNELS_AVX2
    const int D16 = D & ~15;
    __m256i vmin = _mm256_set1_epi16(-1);
    for (int k = 0; k < D16; k += 16) vmin = _mm256_min_epu16(vmin, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + k)));
    b16 = hmin16(vmin);
    for (int k = D16; k < D; ++k) b16 = std::min(b16, s[k]);
    // Its first index.
    const __m256i vb = _mm256_set1_epi16(short(b16));
    k0 = -1;
    for (int k = 0; k < D16; k += 16) {
      const unsigned mask = unsigned(_mm256_movemask_epi8(_mm256_cmpeq_epi16(vb, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + k)))));
      if (mask != 0) { k0 = k + __builtin_ctz(mask) / 2; break; }
    }
    if (k0 < 0) { k0 = D16; while (s[k0] != b16) ++k0; }
    // The best cost that is not the winner or its neighbour: lanes k0 - 1 .. k0 + 1 masked to 0xffff.
    const __m256i lane = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15), two = _mm256_set1_epi16(2);
    __m256i vs = _mm256_set1_epi16(-1);
    for (int k = 0; k < D16; k += 16) {
      const __m256i t = _mm256_sub_epi16(_mm256_add_epi16(lane, _mm256_set1_epi16(short(k))), _mm256_set1_epi16(short(k0 - 1)));
      const __m256i excluded = _mm256_cmpeq_epi16(_mm256_min_epu16(t, two), t);  // (k - k0 + 1) <= 2 as uint16
      vs = _mm256_min_epu16(vs, _mm256_or_si256(excluded, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + k))));
    }
    s16 = hmin16(vs);
    for (int k = D16; k < D; ++k) s16 = std::min(s16, unsigned(k - k0 + 1) <= 2u ? std::uint16_t(0xffff) : s[k]);
    if (has_right_key) {
      int k = k_lo;
      for (; k + 16 <= k_hi; k += 16) {
        const __m256i sv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(s + k));
        const __m256i cv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rc + k));
        const __m256i kv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rk + k));
        // sv < cv as uint16: min(sv, cv) == sv and sv != cv.
        const __m256i lower = _mm256_andnot_si256(_mm256_cmpeq_epi16(sv, cv), _mm256_cmpeq_epi16(_mm256_min_epu16(sv, cv), sv));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(rc + k), _mm256_min_epu16(sv, cv));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(rk + k),
                            _mm256_blendv_epi8(kv, _mm256_add_epi16(lane, _mm256_set1_epi16(short(k))), lower));
      }
      for (; k < k_hi; ++k) {
        const bool lower = s[k] < rc[k];  // branch-free: the outcome is data-dependent
        rc[k] = lower ? s[k] : rc[k];
        rk[k] = lower ? std::uint16_t(k) : rk[k];
      }
    }
#else
    for (int k = 0; k < D; ++k) b16 = std::min(b16, s[k]);  // the minimum first (vectorises), then its first index
    while (s[k0] != b16) ++k0;
    // The best cost that is not the winner or its neighbour: the three costs around the winner set aside.
    for (int k = 0; k < k0 - 1; ++k) s16 = std::min(s16, s[k]);
    for (int k = k0 + 2; k < D; ++k) s16 = std::min(s16, s[k]);
    if (has_right_key)
      for (int k = k_lo; k < k_hi; ++k) {
        const bool lower = s[k] < rc[k];
        rc[k] = lower ? s[k] : rc[k];
        rk[k] = lower ? std::uint16_t(k) : rk[k];
      }
#endif
    best[x] = k0;
    // Uniqueness: the best must beat every disparity that is not its neighbour by the ratio.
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
  if (has_right_key) {
    for (int x = 0; x < W; ++x) {
      if (drow[x] == kInvalid) continue;
      const int xr = x - (min_disparity + best[x]);
      // No left pixel sees xr (cost still 0xffff; aggregated costs stay far below it): the match is dropped.
      const bool seen = xr >= 0 && xr < W && right_cost[W - 1 - xr] != 0xffff;
      if (!seen || std::abs(int(right_k[W - 1 - xr]) - best[x]) > p.lr_max_diff) drow[x] = kInvalid, crow[x] = 0.f;
    }
  }
}

// Semi-global aggregation of C along 4 (horizontal, vertical) or 8 (and diagonal) directions, and the winners.
// Two sweeps: top-down left-to-right for the paths that come from the left or from above, whose sum goes to S1
// (W * H * D, every entry written); then bottom-up right-to-left for the rest, whose sum is added row by row
// into a one-row buffer, on which the row's winners are taken at once (the row is still in the cache, and the
// whole volume is written once and read once). `disp` and `conf` are H x W, preset to kInvalid / 0.
inline void aggregateAndSelect(const std::uint8_t* C, std::uint16_t* S1, const cv::Mat& img, int W, int H, int D, int min_disparity,
                               const CensusSgmParams& p, cv::Mat1f& disp, cv::Mat1f& conf) {
  const std::size_t WD = std::size_t(W) * std::size_t(D), stride = std::size_t(D) + 2;
  const int ndir = p.paths == 8 ? 4 : 2;
  // [dir][row parity][x] padded path costs and their minima.
  std::vector<std::int16_t> L(std::size_t(ndir) * 2 * std::size_t(W) * stride, kBig);
  std::vector<std::int16_t> M(std::size_t(ndir) * 2 * std::size_t(W), 0);
  std::vector<std::uint16_t> srow(WD);
  std::vector<int> best(static_cast<std::size_t>(W));
  std::vector<std::uint16_t> right_cost(static_cast<std::size_t>(W)), right_k(static_cast<std::size_t>(W));
  auto buf = [&](int dir, int parity, int x) { return &L[((std::size_t(dir) * 2 + std::size_t(parity)) * std::size_t(W) + std::size_t(x)) * stride]; };
  auto mins = [&](int dir, int parity, int x) -> std::int16_t& { return M[(std::size_t(dir) * 2 + std::size_t(parity)) * std::size_t(W) + std::size_t(x)]; };
  const std::int16_t p1 = std::int16_t(p.P1 * kCostScale);
  // P2 by the intensity step |dI| (0..255), tabulated once: no division per pixel and path.
  std::int16_t p2_of_step[256];
  for (int di = 0; di < 256; ++di)
    p2_of_step[di] = std::int16_t(p.p2_edge <= 0 ? p.P2 * kCostScale
                                                 : std::max(p.P1 * kCostScale + 1, p.P2 * kCostScale * p.p2_edge / (p.p2_edge + di)));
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
        const std::size_t at = std::size_t(x) * std::size_t(D);
        const std::uint8_t* c = C + std::size_t(y) * WD + at;
        std::uint16_t* s = sweep == 0 ? S1 + std::size_t(y) * WD + at : srow.data() + at;
        const std::uint16_t* base = sweep == 0 ? nullptr : S1 + std::size_t(y) * WD + at;
        if (xi > 0 && xi < W - 1 && yi > 0) {
          // Inside the image every path has its predecessor: all of this sweep's paths in one pass.
          const std::int16_t* lp[4];
          std::int16_t* l[4];
          std::int16_t minp[4], p2[4], m[4];
          for (int dir = 0; dir < ndir; ++dir) {
            const int px = x + sx * fdx[dir], par = fdy[dir] == 0 ? cur : prev;
            lp[dir] = buf(dir, par, px);
            l[dir] = buf(dir, cur, x);
            minp[dir] = mins(dir, par, px);
            p2[dir] = p2_of_step[std::abs(int(irow[x]) - int(fdy[dir] == 0 ? irow[px] : iprev[px]))];
          }
          if (ndir == 2) {
            if (sweep == 0) pathStepN<2, SumMode::Set>(c, lp, minp, p1, p2, l, s, base, D, m);
            else pathStepN<2, SumMode::SetFrom>(c, lp, minp, p1, p2, l, s, base, D, m);
          } else {  // two at a time: four at once run out of registers
            if (sweep == 0) pathStepN<2, SumMode::Set>(c, lp, minp, p1, p2, l, s, base, D, m);
            else pathStepN<2, SumMode::SetFrom>(c, lp, minp, p1, p2, l, s, base, D, m);
            pathStepN<2, SumMode::Add>(c, lp + 2, minp + 2, p1, p2 + 2, l + 2, s, base, D, m + 2);
          }
          for (int dir = 0; dir < ndir; ++dir) mins(dir, cur, x) = m[dir];
          continue;
        }
        for (int dir = 0; dir < ndir; ++dir) {
          const int px = x + sx * fdx[dir], py_rel = fdy[dir];  // py_rel: 0 same row, -1 previous row of the sweep
          std::int16_t* l = buf(dir, cur, x);
          const bool has = px >= 0 && px < W && (py_rel == 0 || yi > 0);
          std::int16_t m;
          if (!has) {
            if (dir > 0) m = pathStart<SumMode::Add>(c, l, s, base, D);
            else if (sweep == 0) m = pathStart<SumMode::Set>(c, l, s, base, D);
            else m = pathStart<SumMode::SetFrom>(c, l, s, base, D);
          } else {
            const int par = py_rel == 0 ? cur : prev;
            const int a = irow[x], b = py_rel == 0 ? irow[px] : iprev[px];
            const std::int16_t* lp = buf(dir, par, px);
            const std::int16_t minp = mins(dir, par, px), p2 = p2_of_step[std::abs(a - b)];
            if (dir > 0) m = pathStep<SumMode::Add>(c, lp, minp, p1, p2, l, s, base, D);
            else if (sweep == 0) m = pathStep<SumMode::Set>(c, lp, minp, p1, p2, l, s, base, D);
            else m = pathStep<SumMode::SetFrom>(c, lp, minp, p1, p2, l, s, base, D);
          }
          mins(dir, cur, x) = m;
        }
      }
      if (sweep == 1) selectRow(srow.data(), W, D, min_disparity, p, disp.ptr<float>(y), conf.ptr<float>(y), best.data(), right_cost.data(),
                                 right_k.data());
    }
  }
}
