#include "objrec/search.hpp"

#include <nanoflann.hpp>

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

bool PointIndex::anyWithin(const Eigen::Vector3f& q, float radius) const {
  std::uint32_t i;
  float d2;
  return nearest(q, i, d2) && d2 <= radius * radius;
}

void PointIndex::within(const Eigen::Vector3f& q, float radius, std::vector<std::pair<std::uint32_t, float>>& out) const {
  out.clear();
  if (impl_->data.pts.empty()) return;
  impl_->tree.radiusSearch(q.data(), radius * radius, out, nanoflann::SearchParams(32, 0.f, false));
}

struct FeatureIndex::Impl {
  RowAdaptor data;
  RowTree tree;
  Impl(std::vector<float> rows, int dim)
      : data{std::move(rows), dim}, tree(dim, data, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

FeatureIndex::FeatureIndex(std::vector<float> rows, int dim) : impl_(std::make_unique<Impl>(std::move(rows), dim)) {}
FeatureIndex::~FeatureIndex() = default;

std::size_t FeatureIndex::size() const { return impl_->data.kdtree_get_point_count(); }
int FeatureIndex::dim() const { return impl_->data.dim; }

int FeatureIndex::knn(const float* query, int k, std::uint32_t* indices, float* squared_distances) const {
  if (size() == 0 || k <= 0) return 0;
  return int(impl_->tree.knnSearch(query, std::size_t(k), indices, squared_distances));
}

}  // namespace objrec
