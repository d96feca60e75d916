// A small exact 3-D k-d tree for nearest-neighbour queries on model-sized point sets (a few 10^4 points).
// Internal to objrec_eval; the recogniser has its own (FLANN) search structures.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

namespace objrec::eval::detail {

class KdTree3 {
 public:
  explicit KdTree3(const std::vector<Eigen::Vector3f>& points) : points_(points), index_(points.size()) {
    std::iota(index_.begin(), index_.end(), 0u);
    if (!points_.empty()) build(0, static_cast<std::uint32_t>(points_.size()));
  }

  std::size_t size() const { return points_.size(); }
  const Eigen::Vector3f& point(std::size_t i) const { return points_[i]; }

  /// Mean distance from `q` to its k nearest points other than index `skip` (k <= 16; fewer when the tree is
  /// smaller).
  double meanKnnDistance(const Eigen::Vector3f& q, int k, int skip = -1) const {
    Knn knn;
    knn.k = std::min(k, 16);
    knn.skip = skip;
    if (!nodes_.empty()) knnSearch(0, q, knn);
    double sum = 0;
    for (int i = 0; i < knn.n; ++i) sum += std::sqrt(static_cast<double>(knn.d2[i]));
    return knn.n ? sum / knn.n : 0.0;
  }

  /// Number of points within distance `r` of `q` (q itself included when it is one of the points).
  std::size_t countWithin(const Eigen::Vector3f& q, float r) const {
    std::size_t n = 0;
    if (!nodes_.empty()) count(0, q, r * r, n);
    return n;
  }

  /// Nearest point to `q` other than index `skip`: returns {index, squared distance}; {-1, inf} when empty.
  std::pair<int, float> nearest(const Eigen::Vector3f& q, int skip = -1) const {
    Best best;
    best.skip = skip;
    if (!nodes_.empty()) search(0, q, best);
    return {best.index, best.d2};
  }

 private:
  struct Node {
    std::uint32_t begin = 0, end = 0;  // index_ range
    int left = -1, right = -1;         // children (-1: leaf)
    int dim = 0;
    float split = 0;
  };
  struct Best {
    int index = -1;
    float d2 = std::numeric_limits<float>::infinity();
    int skip = -1;
  };
  static constexpr std::uint32_t kLeafSize = 8;

  int build(std::uint32_t begin, std::uint32_t end) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.push_back({begin, end, -1, -1, 0, 0.f});
    if (end - begin <= kLeafSize) return id;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
    Eigen::Vector3f hi = -lo;
    for (std::uint32_t i = begin; i < end; ++i) {
      lo = lo.cwiseMin(points_[index_[i]]);
      hi = hi.cwiseMax(points_[index_[i]]);
    }
    int dim = 0;
    (hi - lo).maxCoeff(&dim);
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(index_.begin() + begin, index_.begin() + mid, index_.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) { return points_[a][dim] < points_[b][dim]; });
    const float split = points_[index_[mid]][dim];
    const int left = build(begin, mid);
    const int right = build(mid, end);
    Node& n = nodes_[id];
    n.dim = dim;
    n.split = split;
    n.left = left;
    n.right = right;
    return id;
  }

  struct Knn {
    int k = 8, n = 0, skip = -1;
    float d2[16];  // sorted ascending, n entries
    float worst() const { return n < k ? std::numeric_limits<float>::infinity() : d2[n - 1]; }
    void add(float v) {
      if (v >= worst()) return;
      int i = n < k ? n++ : n - 1;
      for (; i > 0 && d2[i - 1] > v; --i) d2[i] = d2[i - 1];
      d2[i] = v;
    }
  };

  void knnSearch(int id, const Eigen::Vector3f& q, Knn& knn) const {
    const Node& nd = nodes_[id];
    if (nd.left < 0) {
      for (std::uint32_t i = nd.begin; i < nd.end; ++i)
        if (static_cast<int>(index_[i]) != knn.skip) knn.add((points_[index_[i]] - q).squaredNorm());
      return;
    }
    const float diff = q[nd.dim] - nd.split;
    knnSearch(diff < 0 ? nd.left : nd.right, q, knn);
    if (diff * diff < knn.worst()) knnSearch(diff < 0 ? nd.right : nd.left, q, knn);
  }

  void count(int id, const Eigen::Vector3f& q, float r2, std::size_t& n) const {
    const Node& nd = nodes_[id];
    if (nd.left < 0) {
      for (std::uint32_t i = nd.begin; i < nd.end; ++i) n += (points_[index_[i]] - q).squaredNorm() <= r2 ? 1 : 0;
      return;
    }
    const float diff = q[nd.dim] - nd.split;
    count(diff < 0 ? nd.left : nd.right, q, r2, n);
    if (diff * diff <= r2) count(diff < 0 ? nd.right : nd.left, q, r2, n);
  }

  void search(int id, const Eigen::Vector3f& q, Best& best) const {
    const Node& n = nodes_[id];
    if (n.left < 0) {
      for (std::uint32_t i = n.begin; i < n.end; ++i) {
        const int j = static_cast<int>(index_[i]);
        if (j == best.skip) continue;
        const float d2 = (points_[j] - q).squaredNorm();
        if (d2 < best.d2) {
          best.d2 = d2;
          best.index = j;
        }
      }
      return;
    }
    const float diff = q[n.dim] - n.split;
    const int near = diff < 0 ? n.left : n.right;
    const int far = diff < 0 ? n.right : n.left;
    search(near, q, best);
    if (diff * diff < best.d2) search(far, q, best);
  }

  std::vector<Eigen::Vector3f> points_;  // a copy: the tree never dangles
  std::vector<std::uint32_t> index_;
  std::vector<Node> nodes_;
};

}  // namespace objrec::eval::detail
