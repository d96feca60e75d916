// The seed's synthetic occlusion generator (paper 003, section V, Table IV): choose a random point of the
// cloud and remove every point within a radius around it, the radius chosen so that the removed share of
// points lies in a requested range.
#pragma once

#include "objrec/cloud.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// A range of removed shares, e.g. [0.3, 0.4] for "30-40 % occlusion".
struct OcclusionRange {
  double lo = 0;
  double hi = 0;
  /// "0.30-0.40" (at least two decimals, more when needed to keep the value); the report's level name.
  std::string label() const;
  /// "@occl0.30-0.40": appended to a query id in the predictions CSV for the occluded variant.
  std::string idSuffix() const { return "@occl" + label(); }
};

/// Parses "LO:HI[,LO:HI...]" (shares in [0, 1], LO <= HI), e.g. "0.1:0.2,0.2:0.3,0.3:0.4".
/// Throws Error(InvalidInput) naming the offending item.
std::vector<OcclusionRange> parseOcclusionRanges(const std::string& text);

/// What occlude() did.
struct OcclusionResult {
  PointCloud cloud;              ///< the occluded cloud (organized clouds keep their layout: removed -> NaN)
  double target_share = 0;       ///< share drawn uniformly in [lo, hi]
  double removed_share = 0;      ///< removed / eligible points (in [lo, hi] unless the cloud is too small)
  std::size_t eligible = 0;      ///< finite points considered (inside `region` when given)
  std::size_t removed = 0;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();  ///< the chosen point
  float radius = 0;              ///< [m] every eligible point closer than this to `center` was removed
};

/// Deterministic seed for one (query id, range, base seed): FNV-1a over the id and the label, mixed with
/// the base seed. The same triple gives the same occlusion on every platform (no std distributions).
std::uint64_t occlusionSeed(const std::string& query_id, const OcclusionRange& range, std::uint64_t base_seed);

/// Occludes `cloud`: draws the target share s ~ U[lo, hi] and a centre among the eligible points (finite, and
/// inside `region` when given, so that background outside a crop box does not count), sorts the eligible points
/// by distance to the centre, and sets the radius between the k-th and (k+1)-th distance with k = round(s * n)
/// clamped to [ceil(lo * n), floor(hi * n)] (moved to the nearest k where the two distances differ, so that
/// "every point within the radius" removes exactly k points). Points outside `region` are never removed.
/// A cloud with no eligible points is returned unchanged (removed_share 0).
OcclusionResult occlude(const PointCloud& cloud, const OcclusionRange& range, std::uint64_t seed,
                        const std::optional<Aabb>& region = std::nullopt);

}  // namespace objrec::eval
