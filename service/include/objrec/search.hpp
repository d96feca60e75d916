// Exact nearest-neighbour search over 3-D points and over descriptor rows (nanoflann k-d trees behind a pimpl,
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
  /// Whether any point lies within `radius` of `q`.
  bool anyWithin(const Eigen::Vector3f& q, float radius) const;
  /// All points within `radius` of `q` as (index, squared distance), in no particular (but deterministic) order.
  void within(const Eigen::Vector3f& q, float radius, std::vector<std::pair<std::uint32_t, float>>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// k-d tree over rows of `dim` floats (e.g. FPFH signatures, global descriptors).
class FeatureIndex {
 public:
  FeatureIndex(std::vector<float> rows, int dim);
  ~FeatureIndex();
  FeatureIndex(const FeatureIndex&) = delete;
  FeatureIndex& operator=(const FeatureIndex&) = delete;

  std::size_t size() const;
  int dim() const;
  /// The k nearest rows to `query` (dim floats), nearest first; returns how many were found (<= k).
  int knn(const float* query, int k, std::uint32_t* indices, float* squared_distances) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace objrec
