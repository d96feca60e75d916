#include "objrec/search.hpp"

#include <flann/flann.hpp>
#include <nanoflann.hpp>

#include <algorithm>
#include <immintrin.h>
#include <limits>
#include <mutex>

#include <cmath>

namespace objrec {

namespace {

struct PointAdaptor {
  Points3f pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][int(d)]; }
  template <class BBox> bool kdtree_get_bbox(BBox&) const { return false; }
};

struct RowAdaptor {
  std::vector<float> rows;
  int dim = 0;
  std::size_t kdtree_get_point_count() const { return dim ? rows.size() / std::size_t(dim) : 0; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return rows[i * std::size_t(dim) + d]; }
  template <class BBox> bool kdtree_get_bbox(BBox&) const { return false; }
};

using PointTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointAdaptor>, PointAdaptor, 3,
                                                      std::uint32_t>;
using RowTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, RowAdaptor>, RowAdaptor, -1,
                                                    std::uint32_t>;

}  // namespace

struct PointIndex::Impl {
  PointAdaptor data;
  PointTree tree;
  explicit Impl(Points3f p) : data{std::move(p)}, tree(3, data, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

PointIndex::PointIndex(Points3f points) : impl_(std::make_unique<Impl>(std::move(points))) {}
PointIndex::~PointIndex() = default;

const Points3f& PointIndex::points() const { return impl_->data.pts; }

bool PointIndex::nearest(const Eigen::Vector3f& q, std::uint32_t& index, float& squared_distance) const {
  if (impl_->data.pts.empty()) return false;
  nanoflann::KNNResultSet<float, std::uint32_t> result(1);
  result.init(&index, &squared_distance);
  return impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
}

bool PointIndex::nearestWithin(const Eigen::Vector3f& q, float radius, std::uint32_t& index,
                               float& squared_distance) const {
  if (impl_->data.pts.empty() || !(radius >= 0)) return false;
  nanoflann::KNNResultSet<float, std::uint32_t> result(1);
  result.init(&index, &squared_distance);
  // The result set's worst distance starts at the radius (nanoflann keeps points strictly closer than it, so
  // one ulp above keeps the bound inclusive): subtrees beyond it are never entered.
  squared_distance = std::nextafter(radius * radius, std::numeric_limits<float>::infinity());
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
  return result.size() > 0;
}

int PointIndex::knn(const Eigen::Vector3f& q, int k, std::uint32_t* indices, float* squared_distances) const {
  if (impl_->data.pts.empty() || k <= 0) return 0;
  return int(impl_->tree.knnSearch(q.data(), std::size_t(k), indices, squared_distances));
}

namespace {

// nanoflann's k = 1 result set (KNNResultSet) with a bound from the start, that also ends the search at the first
// point within `stop` (squared). Until then it keeps what KNNResultSet keeps, in the same traversal, so the
// search finds the same nearest point; once it stops, what it holds is within `stop`, and so is the nearest.
struct NearestUntil {
  float worst;  // squared; points strictly closer are taken
  float stop;   // squared; a point at most this far ends the search
  std::uint32_t index = 0;
  std::size_t count = 0;
  std::size_t size() const { return count; }
  bool full() const { return count > 0; }
  float worstDist() const { return worst; }
  bool addPoint(float dist, std::uint32_t i) {
    // Within one leaf nanoflann compares with the bound the leaf started with; like KNNResultSet, keep only
    // strictly closer points, so that of equal distances the first one stays.
    if (count == 0 || dist < worst) {
      worst = dist;
      index = i;
      count = 1;
    }
    return !(dist <= stop);
  }
};

}  // namespace

namespace {

// The squared distance as nanoflann's L2_Simple_Adaptor sums it (dimension order).
float treeDistance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  float sum = 0;
  for (int d = 0; d < 3; ++d) {
    const float diff = a[d] - b[d];
    sum += diff * diff;
  }
  return sum;
}

// The search's starting bound: within `radius` (inclusive; infinite: any distance) and, with a hint, a little
// above the hint's distance (above any rounding of it), which still holds the nearest point.
float startBound(const Points3f& pts, const Eigen::Vector3f& q, float radius, std::uint32_t hint) {
  float bound = std::isinf(radius) ? std::numeric_limits<float>::max()
                                   : std::nextafter(radius * radius, std::numeric_limits<float>::infinity());
  if (hint < pts.size())
    bound = std::min(bound, std::nextafter(treeDistance(pts[hint], q) * (1.f + 1e-5f), std::numeric_limits<float>::infinity()));
  return bound;
}

}  // namespace

bool PointIndex::nearestWithinUntil(const Eigen::Vector3f& q, float radius, float stop_squared, std::uint32_t& index,
                                    float& squared_distance) const {
  return nearestWithinUntil(q, radius, stop_squared, std::uint32_t(-1), index, squared_distance);
}

bool PointIndex::nearestWithinUntil(const Eigen::Vector3f& q, float radius, float stop_squared, std::uint32_t hint,
                                    std::uint32_t& index, float& squared_distance) const {
  const Points3f& pts = impl_->data.pts;
  if (pts.empty() || !(radius >= 0)) return false;
  if (hint < pts.size()) {
    // A hint well within the stop distance (a margin above any rounding) answers without a search.
    const float d2 = treeDistance(pts[hint], q);
    if (d2 <= stop_squared * (1.f - 1e-5f) && d2 <= radius * radius * (1.f - 1e-5f)) {
      index = hint;
      squared_distance = d2;
      return true;
    }
  }
  NearestUntil result{startBound(pts, q, radius, hint), stop_squared};
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
  if (!result.count) return false;
  index = result.index;
  squared_distance = result.worst;
  return true;
}

bool PointIndex::nearestWithin(const Eigen::Vector3f& q, float radius, std::uint32_t hint, std::uint32_t& index,
                               float& squared_distance) const {
  const Points3f& pts = impl_->data.pts;
  if (pts.empty() || !(radius >= 0)) return false;
  // The search keeps points strictly closer than its bound, and the nearest is at most as far as the hint: it
  // finds the same point, visiting fewer nodes.
  NearestUntil result{startBound(pts, q, radius, hint), -1.f};
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
  if (!result.count) return false;
  index = result.index;
  squared_distance = result.worst;
  return true;
}

bool PointIndex::anyWithin(const Eigen::Vector3f& q, float radius) const {
  std::uint32_t i;
  float d2;
  // The first point strictly closer than the bound answers it: nearestWithin finds one exactly when it does.
  return nearestWithinUntil(q, radius, std::numeric_limits<float>::infinity(), i, d2);
}

bool PointIndex::anyWithin(const Eigen::Vector3f& q, float radius, std::uint32_t& hint) const {
  std::uint32_t i;
  float d2;
  if (!nearestWithinUntil(q, radius, std::numeric_limits<float>::infinity(), hint, i, d2)) return false;
  hint = i;
  return true;
}

void PointIndex::within(const Eigen::Vector3f& q, float radius, std::vector<std::pair<std::uint32_t, float>>& out) const {
  out.clear();
  if (impl_->data.pts.empty()) return;
  impl_->tree.radiusSearch(q.data(), radius * radius, out, nanoflann::SearchParams(32, 0.f, false));
}

namespace {

// Squared distances from `query` to every row of `blocks` blocks of 8 rows (dimension-major inside a block).
// Each lane sums its squared differences in dimension order with separate multiply and add, as nanoflann's
// L2_Simple_Adaptor does, so the distances are bit for bit those of the k-d tree. AVX2 where the CPU has it
// (without FMA, which would round differently), SSE otherwise.
// Four blocks go through the dimensions together: each lane's sum still runs in dimension order, but four
// independent sums hide the latency of the additions, which one sum a block waits on.
__attribute__((target("avx2"))) void blockDistancesAvx2(const float* blocked, std::size_t blocks, std::size_t dim,
                                                        const float* query, float* out) {
  const std::size_t stride = dim * 8;
  std::size_t b = 0;
  for (; b + 4 <= blocks; b += 4, blocked += 4 * stride) {
    __m256 s0 = _mm256_setzero_ps(), s1 = _mm256_setzero_ps(), s2 = _mm256_setzero_ps(), s3 = _mm256_setzero_ps();
    for (std::size_t d = 0; d < dim; ++d) {
      const __m256 q = _mm256_set1_ps(query[d]);
      const __m256 d0 = _mm256_sub_ps(q, _mm256_loadu_ps(blocked + d * 8));
      const __m256 d1 = _mm256_sub_ps(q, _mm256_loadu_ps(blocked + stride + d * 8));
      const __m256 d2 = _mm256_sub_ps(q, _mm256_loadu_ps(blocked + 2 * stride + d * 8));
      const __m256 d3 = _mm256_sub_ps(q, _mm256_loadu_ps(blocked + 3 * stride + d * 8));
      s0 = _mm256_add_ps(s0, _mm256_mul_ps(d0, d0));
      s1 = _mm256_add_ps(s1, _mm256_mul_ps(d1, d1));
      s2 = _mm256_add_ps(s2, _mm256_mul_ps(d2, d2));
      s3 = _mm256_add_ps(s3, _mm256_mul_ps(d3, d3));
    }
    _mm256_storeu_ps(out + b * 8, s0);
    _mm256_storeu_ps(out + b * 8 + 8, s1);
    _mm256_storeu_ps(out + b * 8 + 16, s2);
    _mm256_storeu_ps(out + b * 8 + 24, s3);
  }
  for (; b < blocks; ++b, blocked += stride) {
    __m256 sum = _mm256_setzero_ps();
    for (std::size_t d = 0; d < dim; ++d) {
      const __m256 diff = _mm256_sub_ps(_mm256_set1_ps(query[d]), _mm256_loadu_ps(blocked + d * 8));
      sum = _mm256_add_ps(sum, _mm256_mul_ps(diff, diff));
    }
    _mm256_storeu_ps(out + b * 8, sum);
  }
}

// Four queries against every row: each block is loaded once for all four (the scan of ~600 rows of 33 floats
// streams from L2), each lane's sum in dimension order as above.
__attribute__((target("avx2"))) void blockDistances4Avx2(const float* blocked, std::size_t blocks, std::size_t dim,
                                                         const float* const* queries, float* const* out) {
  const float *q0 = queries[0], *q1 = queries[1], *q2 = queries[2], *q3 = queries[3];
  for (std::size_t b = 0; b < blocks; ++b, blocked += dim * 8) {
    __m256 s0 = _mm256_setzero_ps(), s1 = _mm256_setzero_ps(), s2 = _mm256_setzero_ps(), s3 = _mm256_setzero_ps();
    for (std::size_t d = 0; d < dim; ++d) {
      const __m256 row = _mm256_loadu_ps(blocked + d * 8);
      const __m256 d0 = _mm256_sub_ps(_mm256_set1_ps(q0[d]), row);
      const __m256 d1 = _mm256_sub_ps(_mm256_set1_ps(q1[d]), row);
      const __m256 d2 = _mm256_sub_ps(_mm256_set1_ps(q2[d]), row);
      const __m256 d3 = _mm256_sub_ps(_mm256_set1_ps(q3[d]), row);
      s0 = _mm256_add_ps(s0, _mm256_mul_ps(d0, d0));
      s1 = _mm256_add_ps(s1, _mm256_mul_ps(d1, d1));
      s2 = _mm256_add_ps(s2, _mm256_mul_ps(d2, d2));
      s3 = _mm256_add_ps(s3, _mm256_mul_ps(d3, d3));
    }
    _mm256_storeu_ps(out[0] + b * 8, s0);
    _mm256_storeu_ps(out[1] + b * 8, s1);
    _mm256_storeu_ps(out[2] + b * 8, s2);
    _mm256_storeu_ps(out[3] + b * 8, s3);
  }
}

void blockDistancesSse(const float* blocked, std::size_t blocks, std::size_t dim, const float* query, float* out) {
  for (std::size_t b = 0; b < blocks; ++b, blocked += dim * 8) {
    __m128 lo = _mm_setzero_ps(), hi = _mm_setzero_ps();
    for (std::size_t d = 0; d < dim; ++d) {
      const __m128 q = _mm_set1_ps(query[d]);
      const __m128 dl = _mm_sub_ps(q, _mm_loadu_ps(blocked + d * 8));
      const __m128 dh = _mm_sub_ps(q, _mm_loadu_ps(blocked + d * 8 + 4));
      lo = _mm_add_ps(lo, _mm_mul_ps(dl, dl));
      hi = _mm_add_ps(hi, _mm_mul_ps(dh, dh));
    }
    _mm_storeu_ps(out + b * 8, lo);
    _mm_storeu_ps(out + b * 8 + 4, hi);
  }
}

// Exact k nearest rows by a scan of every row. In 30-odd dimensions a k-d tree visits most leaves anyway.
class RowScan {
 public:
  static constexpr std::size_t kLanes = 8;

  RowScan(const std::vector<float>& rows, int dim, bool avx2)
      : dim_(std::size_t(dim)), size_(dim ? rows.size() / std::size_t(dim) : 0),
        avx2_(avx2 && __builtin_cpu_supports("avx2")), distances_(avx2_ ? blockDistancesAvx2 : blockDistancesSse) {
    blocks_ = (size_ + kLanes - 1) / kLanes;
    blocked_.assign(blocks_ * dim_ * kLanes, 0.f);
    for (std::size_t r = 0; r < size_; ++r)
      for (std::size_t d = 0; d < dim_; ++d) blocked_[(r / kLanes * dim_ + d) * kLanes + r % kLanes] = rows[r * dim_ + d];
  }

  int knn(const float* query, int k, std::uint32_t* indices, float* squared_distances) const {
    thread_local std::vector<float> all;
    all.resize(blocks_ * kLanes);
    distances_(blocked_.data(), blocks_, dim_, query, all.data());
    return select(all.data(), k, indices, squared_distances);
  }

  // `count` queries (rows of dim floats); the k nearest of query q go to indices / squared_distances + q * k.
  void knn(const float* queries, std::size_t count, int k, std::uint32_t* indices, float* squared_distances,
           int* found) const {
    std::size_t q = 0;
    if (avx2_) {
      thread_local std::vector<float> all;
      all.resize(4 * blocks_ * kLanes);
      for (; q + 4 <= count; q += 4) {
        const float* in[4];
        float* out[4];
        for (int j = 0; j < 4; ++j) {
          in[j] = queries + (q + std::size_t(j)) * dim_;
          out[j] = all.data() + std::size_t(j) * blocks_ * kLanes;
        }
        blockDistances4Avx2(blocked_.data(), blocks_, dim_, in, out);
        for (std::size_t j = 0; j < 4; ++j)
          found[q + j] = select(out[j], k, indices + (q + j) * std::size_t(k), squared_distances + (q + j) * std::size_t(k));
      }
    }
    for (; q < count; ++q)
      found[q] = knn(queries + q * dim_, k, indices + q * std::size_t(k), squared_distances + q * std::size_t(k));
  }

 private:
  // The k smallest of the rows' distances `all`, nearest first; an equal distance goes after the rows already
  // kept. Once k are kept, a block of 8 rows none of which is closer than the k-th is passed over at once.
  int select(const float* all, int k, std::uint32_t* indices, float* squared_distances) const {
    k = std::min<int>(k, int(size_));
    int count = 0;
    for (std::size_t r = 0; r < size_; ++r) {
      if (count == k && r % kLanes == 0 && r + kLanes <= size_) {
        const float worst = squared_distances[k - 1];
        bool closer = false;
        for (std::size_t j = 0; j < kLanes; ++j) closer |= all[r + j] < worst;
        if (!closer) {
          r += kLanes - 1;
          continue;
        }
      }
      const float dist = all[r];
      if (count == k && !(dist < squared_distances[k - 1])) continue;
      int i = count < k ? count++ : k - 1;
      for (; i > 0 && squared_distances[i - 1] > dist; --i) {
        squared_distances[i] = squared_distances[i - 1];
        indices[i] = indices[i - 1];
      }
      squared_distances[i] = dist;
      indices[i] = std::uint32_t(r);
    }
    return count;
  }

 private:
  std::size_t dim_, size_, blocks_ = 0;
  bool avx2_;
  void (*distances_)(const float*, std::size_t, std::size_t, const float*, float*);
  std::vector<float> blocked_;
};

// objrec-bench-search measured the scan 1.4x faster than the k-d tree at 9,600 FPFH rows (2.6x at ~590, 6x at
// 48); beyond this it is unmeasured, so the tree keeps larger indexes.
constexpr std::size_t kMaxScannedRows = 16384;

}  // namespace

struct FeatureIndex::Impl {
  RowAdaptor data;
  std::unique_ptr<RowScan> scan;                          // exact, up to kMaxScannedRows rows
  std::unique_ptr<RowTree> tree;                          // exact, more rows
  std::unique_ptr<flann::Index<flann::L2<float>>> kmeans_tree;  // approximate
  int checks = 0;

  Impl(std::vector<float> rows, int dim, const FeatureSearch& search) : data{std::move(rows), dim} {
    if (!search.approximate || data.kdtree_get_point_count() == 0) {
      if (search.scan && data.kdtree_get_point_count() <= kMaxScannedRows) {
        scan = std::make_unique<RowScan>(data.rows, dim, search.avx2);
        return;
      }
      tree = std::make_unique<RowTree>(dim, data, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      return;
    }
    checks = std::max(1, search.checks);
    const flann::Matrix<float> m(data.rows.data(), data.kdtree_get_point_count(), std::size_t(dim));
    // k-means++ draws its centres from std::rand: seed it and build one tree at a time, so that the same rows
    // always give the same tree.
    static std::mutex build_mutex;
    std::lock_guard<std::mutex> lock(build_mutex);
    flann::seed_random(20240917u);
    kmeans_tree = std::make_unique<flann::Index<flann::L2<float>>>(
        m, flann::KMeansIndexParams(std::max(2, search.branching), 11, flann::FLANN_CENTERS_KMEANSPP));
    kmeans_tree->buildIndex();
  }
};

FeatureIndex::FeatureIndex(std::vector<float> rows, int dim, FeatureSearch search)
    : impl_(std::make_unique<Impl>(std::move(rows), dim, search)) {}
FeatureIndex::~FeatureIndex() = default;

std::size_t FeatureIndex::size() const { return impl_->data.kdtree_get_point_count(); }
int FeatureIndex::dim() const { return impl_->data.dim; }

void FeatureIndex::knn(const float* queries, std::size_t count, int k, std::uint32_t* indices, float* squared_distances,
                       int* found) const {
  if (impl_->scan && k > 0) return impl_->scan->knn(queries, count, k, indices, squared_distances, found);
  const std::size_t dim = std::size_t(impl_->data.dim);
  for (std::size_t q = 0; q < count; ++q)
    found[q] = knn(queries + q * dim, k, indices + q * std::size_t(std::max(k, 0)), squared_distances + q * std::size_t(std::max(k, 0)));
}

int FeatureIndex::knn(const float* query, int k, std::uint32_t* indices, float* squared_distances) const {
  if (size() == 0 || k <= 0) return 0;
  if (impl_->scan) return impl_->scan->knn(query, k, indices, squared_distances);
  if (impl_->tree) return int(impl_->tree->knnSearch(query, std::size_t(k), indices, squared_distances));
  k = std::min<int>(k, int(size()));
  std::vector<std::size_t> idx(static_cast<std::size_t>(k));
  flann::Matrix<std::size_t> mi(idx.data(), 1, std::size_t(k));
  flann::Matrix<float> md(squared_distances, 1, std::size_t(k));
  const flann::Matrix<float> mq(const_cast<float*>(query), 1, std::size_t(impl_->data.dim));
  flann::SearchParams sp(impl_->checks);
  sp.cores = 1;  // the caller parallelises
  const int found = impl_->kmeans_tree->knnSearch(mq, mi, md, std::size_t(k), sp);
  for (int i = 0; i < found; ++i) indices[i] = std::uint32_t(idx[std::size_t(i)]);
  return found;
}

}  // namespace objrec

namespace objrec {

const std::vector<Eigen::Vector3f>& ProximityGrid::directions() {
  // 128 directions on a Fibonacci sphere: neighbours are ~18 degrees apart.
  static const std::vector<Eigen::Vector3f> dirs = [] {
    std::vector<Eigen::Vector3f> d;
    const int n = 128;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
      const double z = 1.0 - (i + 0.5) * 2.0 / n;
      const double r = std::sqrt(1.0 - z * z);
      d.emplace_back(float(r * std::cos(golden * i)), float(r * std::sin(golden * i)), float(z));
    }
    return d;
  }();
  return dirs;
}

ProximityGrid::ProximityGrid(const Points3f& points, const Points3f& normals, float distance) : distance_(distance) {
  const Aabb box = bounds(points);
  if (!box.valid() || !(distance > 0) || normals.size() != points.size()) return;
  const float cell = 0.75f * distance;
  inv_cell_ = 1.f / cell;
  origin_ = box.min - Eigen::Vector3f::Constant(distance + cell);
  const Eigen::Vector3f extent = box.max - origin_ + Eigen::Vector3f::Constant(distance + cell);
  nx_ = std::size_t(std::ceil(extent.x() * inv_cell_)) + 1;
  ny_ = std::size_t(std::ceil(extent.y() * inv_cell_)) + 1;
  nz_ = std::size_t(std::ceil(extent.z() * inv_cell_)) + 1;
  cells_.assign(nx_ * ny_ * nz_, 0);
  std::vector<float> nearest(cells_.size(), std::numeric_limits<float>::infinity());
  const auto& dirs = directions();
  const int reach = int(std::ceil(distance * inv_cell_)) + 1;
  const float limit2 = distance * distance;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Eigen::Vector3f& p = points[k];
    if (!p.allFinite() || !normals[k].allFinite()) continue;
    std::uint8_t code = 1;
    float best = -2.f;
    for (std::size_t d = 0; d < dirs.size(); ++d) {
      const float c = dirs[d].dot(normals[k]);
      if (c > best) { best = c; code = std::uint8_t(d + 1); }
    }
    const Eigen::Vector3f g = (p - origin_) * inv_cell_;
    const int cx = int(g.x()), cy = int(g.y()), cz = int(g.z());
    // A plane, row or cell farther than `distance` along one axis alone cannot be within it: skipped before the
    // full distance (which is never below one axis's square), so 27-odd of the 343 cells are computed.
    const auto axisFar = [&](int i, int axis) {
      const float d = origin_[axis] + (float(i) + 0.5f) * cell - p[axis];
      return d * d > limit2;
    };
    for (int z = std::max(0, cz - reach); z <= std::min(int(nz_) - 1, cz + reach); ++z) {
      if (axisFar(z, 2)) continue;
      for (int y = std::max(0, cy - reach); y <= std::min(int(ny_) - 1, cy + reach); ++y) {
        if (axisFar(y, 1)) continue;
        for (int x = std::max(0, cx - reach); x <= std::min(int(nx_) - 1, cx + reach); ++x) {
          if (axisFar(x, 0)) continue;
          const Eigen::Vector3f centre = origin_ + (Eigen::Vector3f(float(x), float(y), float(z)) + Eigen::Vector3f::Constant(0.5f)) * cell;
          const float d2 = (centre - p).squaredNorm();
          const std::size_t i = (std::size_t(z) * ny_ + std::size_t(y)) * nx_ + std::size_t(x);
          if (d2 > limit2 || d2 >= nearest[i]) continue;
          nearest[i] = d2;
          cells_[i] = code;
        }
      }
    }
  }
}

}  // namespace objrec
