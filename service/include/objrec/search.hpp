// Nearest-neighbour search over 3-D points and over descriptor rows (nanoflann k-d trees, or FLANN's k-means tree, behind a pimpl,
// so that including this header stays cheap). Built once, then queried concurrently: queries are const and
// deterministic.
#pragma once

#include "objrec/cloud.hpp"

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace objrec {

/// k-d tree over 3-D points.
class PointIndex {
 public:
  explicit PointIndex(Points3f points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  const Points3f& points() const;
  std::size_t size() const { return points().size(); }

  /// Nearest point to `q`: its index and squared distance. Returns false when the index is empty.
  bool nearest(const Eigen::Vector3f& q, std::uint32_t& index, float& squared_distance) const;
  /// Nearest point to `q` within `radius` (inclusive). Same answer as nearest() when that one is within `radius`,
  /// false otherwise; much cheaper for far queries, since the search prunes at `radius` from the start.
  bool nearestWithin(const Eigen::Vector3f& q, float radius, std::uint32_t& index, float& squared_distance) const;
  /// nearestWithin() (nearest() when `radius` is infinite) that starts from the bound that point `hint` gives, e.g.
  /// the answer of a nearby query: the same answer, sooner when the hint is close. Any hint is valid (none: -1).
  bool nearestWithin(const Eigen::Vector3f& q, float radius, std::uint32_t hint, std::uint32_t& index,
                     float& squared_distance) const;
  /// nearestWithin() that ends the search at the first point found within `stop_squared` (a squared distance):
  /// the same answer when the nearest point is farther than that; otherwise some point at most that far.
  /// Whether the nearest lies within any distance at or above sqrt(stop_squared) is answered exactly either way.
  bool nearestWithinUntil(const Eigen::Vector3f& q, float radius, float stop_squared, std::uint32_t& index,
                          float& squared_distance) const;
  /// The same with a hint (see above); a hint within `stop_squared` (and `radius`) answers without a search.
  bool nearestWithinUntil(const Eigen::Vector3f& q, float radius, float stop_squared, std::uint32_t hint,
                          std::uint32_t& index, float& squared_distance) const;
  /// The k nearest points (nearest first); returns how many were found.
  int knn(const Eigen::Vector3f& q, int k, std::uint32_t* indices, float* squared_distances) const;
  /// Whether any point lies within `radius` of `q`.
  bool anyWithin(const Eigen::Vector3f& q, float radius) const;
  /// The same, checking point `hint` first (any value; -1 for none); a point found becomes the hint.
  bool anyWithin(const Eigen::Vector3f& q, float radius, std::uint32_t& hint) const;
  /// All points within `radius` of `q` as (index, squared distance), in no particular (but deterministic) order.
  void within(const Eigen::Vector3f& q, float radius, std::vector<std::pair<std::uint32_t, float>>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How a FeatureIndex searches. Exact is a scan of the rows or nanoflann's k-d tree; approximate is FLANN's hierarchical k-means
/// tree, which in 33 dimensions over tens of thousands of rows is many times faster and finds most true
/// neighbours. (FLANN's randomised k-d forest is not used: Debian's build seeds it from std::random_device, so
/// two builds over the same rows answer differently.)
struct FeatureSearch {
  bool approximate = false;
  bool scan = true;    ///< exact search of up to 16,384 rows by a vectorised scan (same answers as the tree, faster)
  bool avx2 = true;    ///< the scan uses AVX2 when the CPU has it (false: SSE; both give the same answers)
  int branching = 32;  ///< children per k-means node (approximate only)
  int checks = 64;     ///< leaves visited per query: more is slower and closer to exact (approximate only)
};

/// Nearest rows of `dim` floats (e.g. FPFH signatures, global descriptors). Deterministic either way: the
/// k-means tree is seeded with a fixed seed.
class FeatureIndex {
 public:
  FeatureIndex(std::vector<float> rows, int dim, FeatureSearch search = {});
  ~FeatureIndex();
  FeatureIndex(const FeatureIndex&) = delete;
  FeatureIndex& operator=(const FeatureIndex&) = delete;

  std::size_t size() const;
  int dim() const;
  /// The k nearest rows to `query` (dim floats), nearest first; returns how many were found (<= k).
  int knn(const float* query, int k, std::uint32_t* indices, float* squared_distances) const;
  /// The same for `count` queries (rows of dim floats, one after the other): query q's k nearest go to
  /// indices + q * k and squared_distances + q * k, their number to found[q]. The same answers as one knn()
  /// each; the scan computes the distances of four queries in one pass over the rows.
  void knn(const float* queries, std::size_t count, int k, std::uint32_t* indices, float* squared_distances,
           int* found) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace objrec

namespace objrec {

/// Dense grid answering "is there a point within about `distance` of q whose normal agrees with n?" in O(1):
/// RANSAC scores thousands of hypotheses per view with it, where a k-d tree query per point would dominate.
/// Each cell keeps the quantised normal of its nearest point, so that a model placed inside-out (its back
/// surface on the observed points) does not score as well as the right pose.
class ProximityGrid {
 public:
  ProximityGrid() = default;
  /// Cells are 0.75 * `distance` wide; a cell is marked when a point lies within `distance` of its centre.
  ProximityGrid(const Points3f& points, const Points3f& normals, float distance);
  /// True when q falls in a marked cell whose normal is within ~60 degrees of `n`.
  bool near(const Eigen::Vector3f& q, const Eigen::Vector3f& n) const {
    const Eigen::Vector3f g = (q - origin_) * inv_cell_;
    if (!(g.x() >= 0 && g.y() >= 0 && g.z() >= 0)) return false;
    const auto x = std::size_t(g.x()), y = std::size_t(g.y()), z = std::size_t(g.z());
    if (x >= nx_ || y >= ny_ || z >= nz_) return false;
    const std::uint8_t c = cells_[(z * ny_ + y) * nx_ + x];
    return c != 0 && n.dot(directions()[c - 1]) > 0.5f;
  }
  float distance() const { return distance_; }
  std::size_t bytes() const { return cells_.size(); }
  /// The unit directions normals are quantised to.
  static const std::vector<Eigen::Vector3f>& directions();

 private:
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  float inv_cell_ = 1.f;
  float distance_ = 0.f;
  std::size_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint8_t> cells_;  // 0 = empty, else 1 + index into directions()
};

}  // namespace objrec
