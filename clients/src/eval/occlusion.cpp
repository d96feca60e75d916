#include "objrec/eval/occlusion.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <sstream>

namespace objrec::eval {
namespace {

std::uint64_t splitmix(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Uniform in [0, 1) from the top 53 bits.
double unit(std::uint64_t& state) { return static_cast<double>(splitmix(state) >> 11) * (1.0 / 9007199254740992.0); }

std::string formatShare(double x) {
  char buf[32];
  for (int digits = 2; digits <= 6; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*f", digits, x);
    if (std::abs(std::strtod(buf, nullptr) - x) < 1e-9) break;
  }
  return buf;
}

bool parseShare(std::string s, double& out) {
  s.erase(0, s.find_first_not_of(" \t"));
  s.erase(s.find_last_not_of(" \t") + 1);
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
}

}  // namespace

std::string OcclusionRange::label() const { return formatShare(lo) + "-" + formatShare(hi); }

std::vector<OcclusionRange> parseOcclusionRanges(const std::string& text) {
  std::vector<OcclusionRange> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.find(':');
    OcclusionRange r;
    if (colon == std::string::npos || !parseShare(item.substr(0, colon), r.lo) ||
        !parseShare(item.substr(colon + 1), r.hi))
      throw Error(ErrorCode::InvalidInput, "occlusion range '" + item + "' in '" + text +
                                               "': expected LO:HI with shares in [0, 1], e.g. 0.3:0.4");
    if (r.lo < 0 || r.hi > 1 || r.lo > r.hi)
      throw Error(ErrorCode::InvalidInput,
                  "occlusion range '" + item + "': need 0 <= LO <= HI <= 1 (shares of points, not percent)");
    for (const auto& o : out)
      if (o.label() == r.label()) throw Error(ErrorCode::InvalidInput, "occlusion range '" + item + "' is given twice");
    out.push_back(r);
  }
  if (out.empty()) throw Error(ErrorCode::InvalidInput, "no occlusion range in '" + text + "'");
  return out;
}

std::uint64_t occlusionSeed(const std::string& query_id, const OcclusionRange& range, std::uint64_t base_seed) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64
  auto mix = [&h](const std::string& s) {
    for (unsigned char c : s) {
      h ^= c;
      h *= 0x100000001b3ull;
    }
    h ^= 0xff;  // separator
    h *= 0x100000001b3ull;
  };
  mix(query_id);
  mix(range.label());
  std::uint64_t state = h ^ base_seed;
  return splitmix(state);
}

OcclusionResult occlude(const PointCloud& cloud, const OcclusionRange& range, std::uint64_t seed,
                        const std::optional<Aabb>& region) {
  OcclusionResult res;
  res.cloud = cloud;
  std::vector<std::uint32_t> eligible;
  eligible.reserve(cloud.points.size());
  for (std::uint32_t i = 0; i < cloud.points.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!p.allFinite()) continue;
    if (region && ((p.array() < region->min.array()).any() || (p.array() > region->max.array()).any())) continue;
    eligible.push_back(i);
  }
  res.eligible = eligible.size();
  std::uint64_t state = seed;
  res.target_share = range.lo + (range.hi - range.lo) * unit(state);
  if (eligible.empty()) return res;
  const std::size_t n = eligible.size();
  res.center = cloud.points[eligible[splitmix(state) % n]];

  // Sorted distances to the centre; k points are removed, k chosen in [ceil(lo n), floor(hi n)].
  std::vector<std::pair<float, std::uint32_t>> by_distance;
  by_distance.reserve(n);
  for (auto i : eligible) by_distance.emplace_back((cloud.points[i] - res.center).norm(), i);
  std::sort(by_distance.begin(), by_distance.end());
  const auto k_min = static_cast<std::size_t>(std::ceil(range.lo * n - 1e-9));
  const auto k_max = static_cast<std::size_t>(std::floor(range.hi * n + 1e-9));
  std::size_t k = static_cast<std::size_t>(std::llround(res.target_share * n));
  if (k_min <= k_max) k = std::clamp(k, k_min, k_max);
  k = std::min(k, n);
  // "Every point within the radius": the radius must separate the k-th and (k+1)-th distances. With ties
  // (duplicate points), move k to the nearest admissible value where they differ.
  // (A relative gap, not just a different float: the radius must fall strictly between the two distances.)
  auto separable = [&](std::size_t kk) {
    if (kk == 0 || kk == n) return true;
    const float a = by_distance[kk - 1].first, b = by_distance[kk].first;
    return b > a * (1.0f + 1e-5f) + 1e-9f;
  };
  if (!separable(k)) {
    const std::size_t lo = k_min <= k_max ? k_min : 0, hi = k_min <= k_max ? k_max : n;
    std::size_t best = k;
    for (std::size_t d = 1;; ++d) {
      const bool down = k >= lo + d, up = k + d <= hi;
      if (!down && !up) break;
      if (down && separable(k - d)) {
        best = k - d;
        break;
      }
      if (up && separable(k + d)) {
        best = k + d;
        break;
      }
    }
    k = best;  // when nothing is separable the k nearest (in sorted order) are removed anyway
  }
  if (k == 0)
    res.radius = 0;
  else if (k == n)
    res.radius = std::nextafter(by_distance[n - 1].first, std::numeric_limits<float>::infinity());
  else
    res.radius = 0.5f * (by_distance[k - 1].first + by_distance[k].first);

  std::vector<char> remove(cloud.points.size(), 0);
  for (std::size_t i = 0; i < k; ++i) remove[by_distance[i].second] = 1;
  res.removed = k;
  res.removed_share = static_cast<double>(k) / static_cast<double>(n);

  if (cloud.organized()) {
    const Eigen::Vector3f nan = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    for (std::size_t i = 0; i < remove.size(); ++i)
      if (remove[i]) res.cloud.points[i] = nan;
  } else {
    PointCloud out;
    out.frame_id = cloud.frame_id;
    out.sensor_origin = cloud.sensor_origin;
    out.height = 1;
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      if (remove[i]) continue;
      out.points.push_back(cloud.points[i]);
      if (cloud.hasRgb()) out.rgb.push_back(cloud.rgb[i]);
      if (cloud.hasIntensity()) out.intensity.push_back(cloud.intensity[i]);
    }
    out.width = static_cast<std::uint32_t>(out.points.size());
    res.cloud = std::move(out);
  }
  return res;
}

}  // namespace objrec::eval
