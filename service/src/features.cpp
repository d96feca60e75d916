#include "objrec/features.hpp"

#include "objrec/error.hpp"
#include "objrec/search.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace objrec {

namespace {

// Surflet-pair histogram (Wahl et al. 2003): over pairs of keypoints, their distance and three angles.
constexpr int kPairDistanceBins = 8;
constexpr float kPairMaxDistance = 0.32f;  // [m] household objects; longer distances fall in the last bin
constexpr int kPairAngleBins = 5;
constexpr int kSurfletSize = kPairDistanceBins * kPairAngleBins * kPairAngleBins * kPairAngleBins;
constexpr std::size_t kSurfletMaxPoints = 300;  // ~45,000 pairs

bool finite(const Eigen::Vector3f& p) { return p.allFinite(); }

// Voxel key of a point; 21 bits per axis covers +-1 km at 1 mm voxels.
std::uint64_t voxelKey(const Eigen::Vector3f& p, float inv_voxel) {
  const auto cell = [&](float v) { return std::uint64_t(std::int64_t(std::floor(v * inv_voxel)) + (1 << 20)) & 0x1fffff; };
  return (cell(p.x()) << 42) | (cell(p.y()) << 21) | cell(p.z());
}

// Indices of the finite points sorted by voxel key (stable, so ties keep input order).
std::vector<std::pair<std::uint64_t, std::uint32_t>> sortedByVoxel(const Points3f& points, float voxel) {
  if (!(voxel > 0)) throw Error(ErrorCode::Config, "voxel size must be > 0, got " + std::to_string(voxel));
  const float inv = 1.f / voxel;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(points.size());
  for (std::uint32_t i = 0; i < points.size(); ++i)
    if (finite(points[i])) keyed.emplace_back(voxelKey(points[i], inv), i);
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return keyed;
}

// PCL's pair feature (pcl::computePairFeatures): the Darboux-frame angles between two oriented points.
// Returns false for coincident points or parallel geometry, which PCL skips as well.
bool pairFeatures(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                  const Eigen::Vector3f& n2, float& f1, float& f2, float& f3) {
  Eigen::Vector3f d = p2 - p1;
  const float f4 = d.norm();
  if (f4 == 0.0f) return false;
  Eigen::Vector3f u = n1, nt = n2;
  const float angle1 = n1.dot(d) / f4;
  const float angle2 = n2.dot(d) / f4;
  // The source is the point whose normal makes the smaller angle with the line (same as acos(|a1|) > acos(|a2|)).
  if (std::fabs(angle1) < std::fabs(angle2)) {
    u = n2;
    nt = n1;
    d = -d;
    f3 = -angle2;
  } else {
    f3 = angle1;
  }
  Eigen::Vector3f v = d.cross(u);
  const float v_norm = v.norm();
  if (v_norm == 0.0f) return false;
  v /= v_norm;
  const Eigen::Vector3f w = u.cross(v);
  f2 = v.dot(nt);
  f1 = std::atan2(w.dot(nt), u.dot(nt));
  return true;
}

int bin11(float x) { return std::clamp(int(std::floor(x)), 0, 10); }

}  // namespace

OrientedPoints voxelFilter(const Points3f& points, const Points3f& normals, float voxel) {
  const bool with_normals = !normals.empty();
  if (with_normals && normals.size() != points.size())
    throw Error(ErrorCode::Internal, "voxelFilter: normals do not match points");
  const auto keyed = sortedByVoxel(points, voxel);
  OrientedPoints out;
  for (std::size_t a = 0; a < keyed.size();) {
    std::size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Vector3f nsum = Eigen::Vector3f::Zero();
    for (; b < keyed.size() && keyed[b].first == keyed[a].first; ++b) {
      sum += points[keyed[b].second].cast<double>();
      if (with_normals && finite(normals[keyed[b].second])) nsum += normals[keyed[b].second];
    }
    out.points.push_back((sum / double(b - a)).cast<float>());
    if (with_normals) {
      const float len = nsum.norm();
      out.normals.push_back(len > 1e-6f ? Eigen::Vector3f(nsum / len)
                                        : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    }
    a = b;
  }
  return out;
}

Points3f voxelFilter(const Points3f& points, float voxel) { return voxelFilter(points, {}, voxel).points; }

Points3f estimateNormals(const Points3f& points, float radius, const Eigen::Vector3f& viewpoint) {
  // PCA over the radius neighbourhood (as pcl::NormalEstimation), smallest eigenvector, flipped to the viewpoint.
  Points3f out(points.size(), Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  if (points.empty()) return out;
  const PointIndex index(points);
  const bool known_viewpoint = viewpoint.allFinite();
  const Eigen::Vector3f c = centroid(points);
  std::vector<std::pair<std::uint32_t, float>> nn;
  for (std::size_t i = 0; i < points.size(); ++i) {
    index.within(points[i], radius, nn);
    if (nn.size() < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& [j, d2] : nn) mean += points[j].cast<double>();
    mean /= double(nn.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& [j, d2] : nn) {
      const Eigen::Vector3d q = points[j].cast<double>() - mean;
      cov += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    Eigen::Vector3f n = es.eigenvectors().col(0).cast<float>().normalized();
    if (!n.allFinite()) continue;
    const Eigen::Vector3f towards = known_viewpoint ? Eigen::Vector3f(viewpoint - points[i]) : Eigen::Vector3f(points[i] - c);
    if (n.dot(towards) < 0) n = -n;
    out[i] = n;
  }
  return out;
}

std::vector<char> markStatisticalOutliers(const Points3f& points, int mean_k, float stddev,
                                          const std::vector<char>& tested, std::size_t max_statistic_points,
                                          float median_ratio) {
  const std::size_t n = points.size();
  std::vector<char> outlier(n, 0);
  if (mean_k <= 0 || n <= std::size_t(mean_k)) return outlier;
  const PointIndex index(points);
  std::vector<std::uint32_t> nn(std::size_t(mean_k) + 1);
  std::vector<float> d2(std::size_t(mean_k) + 1);
  std::vector<double> mean_distance(n, -1.0);  // -1: not searched yet
  const auto meanDistance = [&](std::size_t i) {
    if (mean_distance[i] >= 0) return mean_distance[i];
    const int found = index.knn(points[i], mean_k + 1, nn.data(), d2.data());
    double sum = 0;
    for (int k = 1; k < found; ++k) sum += std::sqrt(double(d2[std::size_t(k)]));  // the first is the point itself
    return mean_distance[i] = found > 1 ? sum / double(found - 1) : 0.0;
  };
  const std::size_t stride =
      n <= max_statistic_points ? 1 : (n + max_statistic_points - 1) / std::max<std::size_t>(1, max_statistic_points);
  double mean = 0, sq = 0;
  std::size_t m = 0;
  std::vector<double> sampled;
  for (std::size_t i = 0; i < n; i += stride, ++m) {
    const double d = meanDistance(i);
    mean += d;
    sq += d * d;
    sampled.push_back(d);
  }
  mean /= double(m);
  const double variance = m > 1 ? (sq - double(m) * mean * mean) / double(m - 1) : 0.0;
  double limit = mean + double(stddev) * std::sqrt(std::max(variance, 0.0));
  if (median_ratio > 0) {
    std::nth_element(sampled.begin(), sampled.begin() + std::ptrdiff_t(sampled.size() / 2), sampled.end());
    limit = std::min(limit, double(median_ratio) * sampled[sampled.size() / 2]);
  }
  for (std::size_t i = 0; i < n; ++i)
    if ((tested.empty() || tested[i]) && meanDistance(i) > limit) outlier[i] = 1;
  return outlier;
}

Points3f removeStatisticalOutliers(const Points3f& points, int mean_k, float stddev, float median_ratio) {
  const std::vector<char> outlier =
      markStatisticalOutliers(points, mean_k, stddev, {}, std::numeric_limits<std::size_t>::max(), median_ratio);
  Points3f out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!outlier[i]) out.push_back(points[i]);
  return out;
}

OrientedPoints dropInvalidNormals(const Points3f& points, const Points3f& normals) {
  OrientedPoints out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!finite(normals[i])) continue;
    out.points.push_back(points[i]);
    out.normals.push_back(normals[i]);
  }
  return out;
}

std::vector<std::uint32_t> selectKeypoints(const Points3f& points, float spacing) {
  const auto keyed = sortedByVoxel(points, spacing);
  std::vector<std::uint32_t> keypoints;
  for (std::size_t a = 0; a < keyed.size();) {
    std::size_t b = a;
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (; b < keyed.size() && keyed[b].first == keyed[a].first; ++b) mean += points[keyed[b].second];
    mean /= float(b - a);
    std::uint32_t best = keyed[a].second;
    float best_d = std::numeric_limits<float>::infinity();
    for (std::size_t k = a; k < b; ++k) {
      const float d = (points[keyed[k].second] - mean).squaredNorm();
      if (d < best_d) { best_d = d; best = keyed[k].second; }
    }
    keypoints.push_back(best);
    a = b;
  }
  std::sort(keypoints.begin(), keypoints.end());
  return keypoints;
}

std::vector<FpfhSet> computeFpfh(const OrientedPoints& cloud, const std::vector<std::uint32_t>& keypoints,
                                 const std::vector<float>& radii, int max_neighbours) {
  // The definition of pcl::FPFHEstimation (Rusu et al. 2009) with the keypoints as input and the whole cloud as
  // search surface, computed for all radii at once: one neighbourhood search at the largest radius, and each
  // pair's Darboux angles computed once for every radius that contains the pair.
  std::vector<FpfhSet> sets;
  for (float r : radii) sets.push_back(FpfhSet{r, {}, {}});
  const std::size_t n = cloud.size();
  if (n == 0 || keypoints.empty() || radii.empty()) return sets;
  const std::size_t nr = radii.size();
  std::vector<float> r2(nr);
  for (std::size_t k = 0; k < nr; ++k) r2[k] = radii[k] * radii[k];
  const float rmax = *std::max_element(radii.begin(), radii.end());
  const PointIndex index(cloud.points);

  // Which points need an SPFH: every neighbour of a keypoint (within the largest radius).
  std::vector<char> needed(n, 0);
  std::vector<std::vector<std::pair<std::uint32_t, float>>> key_nn(keypoints.size());
  for (std::size_t k = 0; k < keypoints.size(); ++k) {
    index.within(cloud.points[keypoints[k]], rmax, key_nn[k]);
    for (const auto& [j, d2] : key_nn[k]) needed[j] = 1;
  }

  // SPFH (three 11-bin histograms) of each needed point at each radius, normalised like PCL: 100 / (neighbours - 1).
  // Dense neighbourhoods are thinned to `max_neighbours` pairs (every s-th neighbour in search order): the
  // histograms are normalised, so this keeps their expectation and bounds the cost of large flat clusters.
  std::vector<float> spfh(n * nr * kFpfhSize, 0.f);
  std::vector<std::pair<std::uint32_t, float>> nn;
  std::vector<int> counts(nr), stride(nr), rank(nr), used(nr);
  const int cap = std::max(max_neighbours, 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (!needed[i]) continue;
    index.within(cloud.points[i], rmax, nn);
    std::fill(counts.begin(), counts.end(), 0);
    for (const auto& [j, d2] : nn)
      if (j != i)
        for (std::size_t k = 0; k < nr; ++k) counts[k] += d2 <= r2[k] ? 1 : 0;
    for (std::size_t k = 0; k < nr; ++k) {
      stride[k] = std::max(1, (counts[k] + cap - 1) / cap);
      used[k] = (counts[k] + stride[k] - 1) / stride[k];
      rank[k] = 0;
    }
    for (const auto& [j, d2] : nn) {
      if (j == i) continue;
      bool any = false;
      std::uint32_t take = 0;  // bit k: this neighbour is used at radius k
      for (std::size_t k = 0; k < nr; ++k) {
        if (d2 > r2[k]) continue;
        if (rank[k]++ % stride[k] == 0) { take |= 1u << k; any = true; }
      }
      if (!any) continue;
      float f1, f2, f3;
      if (!pairFeatures(cloud.points[i], cloud.normals[i], cloud.points[j], cloud.normals[j], f1, f2, f3)) continue;
      const int b1 = bin11(11.f * float((f1 + M_PI) * (1.0 / (2.0 * M_PI))));
      const int b2 = bin11(11.f * float((f2 + 1.0) * 0.5));
      const int b3 = bin11(11.f * float((f3 + 1.0) * 0.5));
      for (std::size_t k = 0; k < nr; ++k) {
        if (!(take & (1u << k))) continue;
        const float incr = 100.f / float(used[k]);
        float* h = &spfh[(i * nr + k) * kFpfhSize];
        h[b1] += incr;
        h[11 + b2] += incr;
        h[22 + b3] += incr;
      }
    }
  }

  // FPFH of each keypoint: the neighbours' SPFH weighted by 1 / squared distance, each sub-histogram scaled to 100.
  for (std::size_t k = 0; k < nr; ++k) {
    FpfhSet& set = sets[k];
    for (std::size_t q = 0; q < keypoints.size(); ++q) {
      double hist[kFpfhSize] = {0};
      double sums[3] = {0, 0, 0};
      int members = 0;
      for (const auto& [j, d2] : key_nn[q]) {
        if (d2 > r2[k]) continue;
        ++members;
        if (d2 == 0.f) continue;
        const float w = 1.f / d2;
        const float* h = &spfh[(std::size_t(j) * nr + k) * kFpfhSize];
        for (int b = 0; b < kFpfhSize; ++b) {
          const float v = h[b] * w;
          hist[b] += v;
          sums[b / 11] += v;
        }
      }
      if (members < 2) continue;  // PCL gives NaN here; such keypoints are left out
      set.keypoints.push_back(keypoints[q]);
      for (int b = 0; b < kFpfhSize; ++b) {
        const double s = sums[b / 11];
        set.values.push_back(float(s != 0 ? hist[b] * (100.0 / s) : hist[b]));
      }
    }
  }
  return sets;
}

FpfhSet mostDistinctive(const FpfhSet& set, std::size_t keep) {
  if (set.size() <= keep) return set;
  std::vector<double> mean(kFpfhSize, 0.0);
  for (std::size_t i = 0; i < set.size(); ++i)
    for (int b = 0; b < kFpfhSize; ++b) mean[std::size_t(b)] += set.row(i)[b] / double(set.size());
  std::vector<std::pair<double, std::size_t>> distance(set.size());
  for (std::size_t i = 0; i < set.size(); ++i) {
    double d = 0;
    for (int b = 0; b < kFpfhSize; ++b) d += (set.row(i)[b] - mean[std::size_t(b)]) * (set.row(i)[b] - mean[std::size_t(b)]);
    distance[i] = {-d, i};  // farthest first; ties by index
  }
  std::sort(distance.begin(), distance.end());
  std::vector<std::size_t> chosen;
  for (std::size_t k = 0; k < keep; ++k) chosen.push_back(distance[k].second);
  std::sort(chosen.begin(), chosen.end());
  FpfhSet out;
  out.radius = set.radius;
  for (std::size_t i : chosen) {
    out.keypoints.push_back(set.keypoints[i]);
    out.values.insert(out.values.end(), set.row(i), set.row(i) + kFpfhSize);
  }
  return out;
}

int globalDescriptorSize(std::size_t radii) { return int(radii) * kFpfhSize + kSurfletSize; }

std::vector<float> globalDescriptor(const OrientedPoints& cloud, const std::vector<FpfhSet>& fpfh) {
  std::vector<float> g;
  g.reserve(std::size_t(globalDescriptorSize(fpfh.size())));
  for (const FpfhSet& set : fpfh) {
    std::vector<double> mean(kFpfhSize, 0.0);
    for (std::size_t i = 0; i < set.size(); ++i)
      for (int b = 0; b < kFpfhSize; ++b) mean[std::size_t(b)] += set.row(i)[b];
    const double total = std::accumulate(mean.begin(), mean.end(), 0.0);
    for (int b = 0; b < kFpfhSize; ++b) g.push_back(total > 0 ? float(std::sqrt(mean[std::size_t(b)] / total)) : 0.f);
  }
  // Surflet pairs over (at most kSurfletMaxPoints evenly spread) keypoints of the first radius. The pair's
  // distance carries the object's size, the angles its shape; an unordered pair uses the sorted |cosines| of
  // the normals with the connecting line, and the cosine between the normals.
  std::vector<std::uint32_t> idx;
  if (!fpfh.empty() && fpfh[0].size() > 0) idx = fpfh[0].keypoints;
  else { idx.resize(cloud.size()); std::iota(idx.begin(), idx.end(), 0u); }
  const std::size_t stride = std::max<std::size_t>(1, idx.size() / kSurfletMaxPoints);
  std::vector<double> hist(std::size_t(kSurfletSize), 0.0);
  double pairs = 0;
  const auto bin = [](float x, int bins) { return std::clamp(int(x * float(bins)), 0, bins - 1); };
  for (std::size_t a = 0; a < idx.size(); a += stride)
    for (std::size_t b = a + stride; b < idx.size(); b += stride) {
      const Eigen::Vector3f& p1 = cloud.points[idx[a]];
      const Eigen::Vector3f& p2 = cloud.points[idx[b]];
      Eigen::Vector3f d = p2 - p1;
      const float len = d.norm();
      if (len <= 0) continue;
      d /= len;
      const Eigen::Vector3f& n1 = cloud.normals[idx[a]];
      const Eigen::Vector3f& n2 = cloud.normals[idx[b]];
      float c1 = std::fabs(n1.dot(d)), c2 = std::fabs(n2.dot(d));
      if (c1 > c2) std::swap(c1, c2);
      const int h = ((bin(len / kPairMaxDistance, kPairDistanceBins) * kPairAngleBins + bin(c1, kPairAngleBins)) * kPairAngleBins +
                     bin(c2, kPairAngleBins)) * kPairAngleBins + bin((n1.dot(n2) + 1.f) / 2.f, kPairAngleBins);
      hist[std::size_t(h)] += 1;
      pairs += 1;
    }
  for (double v : hist) g.push_back(pairs > 0 ? float(std::sqrt(v / pairs)) : 0.f);
  return g;
}

std::vector<FpfhSet> describeSurface(const OrientedPoints& cloud, const FeatureParams& params, std::size_t keypoint_budget) {
  const bool coarser = params.fpfh_surface_voxel > params.voxel_size * 1.01f;
  const OrientedPoints coarse =
      coarser ? [&] {
        const OrientedPoints v = voxelFilter(cloud.points, cloud.normals, params.fpfh_surface_voxel);
        return dropInvalidNormals(v.points, v.normals);
      }()
              : OrientedPoints{};
  const OrientedPoints& surface = coarser ? coarse : cloud;
  std::vector<std::uint32_t> keypoints = selectKeypoints(surface.points, params.keypoint_spacing);
  if (keypoint_budget > 0 && keypoints.size() > 2 * keypoint_budget) {
    std::vector<std::uint32_t> thinned;
    const double step = double(keypoints.size()) / double(2 * keypoint_budget);
    for (std::size_t i = 0; i < 2 * keypoint_budget; ++i) thinned.push_back(keypoints[std::size_t(double(i) * step)]);
    keypoints.swap(thinned);
  }
  std::vector<FpfhSet> sets = computeFpfh(surface, keypoints, params.fpfh_radii, params.fpfh_max_neighbours);
  if (keypoint_budget > 0)
    for (FpfhSet& set : sets) set = mostDistinctive(set, keypoint_budget);
  if (coarser) {
    // Keypoints become the nearest real points of the fine cloud, which carry its position and normal.
    const PointIndex fine(cloud.points);
    for (FpfhSet& set : sets)
      for (std::uint32_t& k : set.keypoints) {
        std::uint32_t nearest = 0;
        float d2 = 0;
        fine.nearest(surface.points[k], nearest, d2);
        k = nearest;
      }
  }
  return sets;
}

std::string descriptorSignature(const FeatureParams& p) {
  std::ostringstream s;
  s << "fpfh-v1 voxel=" << p.voxel_size << " normal=" << p.normal_radius << " surface=" << p.fpfh_surface_voxel
    << " spacing=" << p.keypoint_spacing << " neighbours=" << p.fpfh_max_neighbours << " radii=";
  for (std::size_t i = 0; i < p.fpfh_radii.size(); ++i) s << (i ? "," : "") << p.fpfh_radii[i];
  s << " global=" << globalDescriptorSize(p.fpfh_radii.size());
  return s.str();
}

void computeViewDescriptors(ModelViewData& view, const FeatureParams& params) {
  if (view.cloud.normals.size() != view.cloud.points.size())
    throw Error(ErrorCode::Internal, "view '" + view.object + "/" + view.name + "' has no normals");
  view.fpfh = describeSurface(view.cloud, params, 0);
  view.global_descriptor = globalDescriptor(view.cloud, view.fpfh);
  view.descriptor_signature = descriptorSignature(params);
}

float surfaceNoise(const Points3f& points, float radius, std::size_t max_points) {
  if (points.size() < 10 || max_points == 0) return 0.f;
  const PointIndex index(points);
  const std::size_t stride = std::max<std::size_t>(1, points.size() / max_points);
  std::vector<float> residuals;
  std::vector<std::pair<std::uint32_t, float>> nn;
  for (std::size_t i = 0; i < points.size(); i += stride) {
    index.within(points[i], radius, nn);
    if (nn.size() < 6) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& [j, d2] : nn) mean += points[j].cast<double>();
    mean /= double(nn.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& [j, d2] : nn) {
      const Eigen::Vector3d q = points[j].cast<double>() - mean;
      cov += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    const Eigen::Vector3d n = es.eigenvectors().col(0);
    // The plane's fit absorbs part of the point's own offset: scale back by sqrt(n / (n - 3)).
    const double k = double(nn.size());
    residuals.push_back(float(std::abs(n.dot(points[i].cast<double>() - mean)) * std::sqrt(k / (k - 3.0))));
  }
  if (residuals.size() < 10) return 0.f;
  auto mid = residuals.begin() + std::ptrdiff_t(residuals.size() / 2);
  std::nth_element(residuals.begin(), mid, residuals.end());
  return 1.4826f * *mid;
}

namespace {

// Points in image coordinates (u, v) scaled by `scale` metres, so that a 3-D index searches the image.
struct ImagePoints {
  Points3f uv;      ///< (u * scale, v * scale, 0)
  std::vector<float> depth;
  Points3f sensor;  ///< the points in the sensor frame
};

ImagePoints toImage(const Points3f& points, const Eigen::Isometry3f& T_sensor_points, float scale) {
  ImagePoints im;
  for (const auto& p : points) {
    const Eigen::Vector3f s = T_sensor_points * p;
    const float z = s.z() > 1e-4f ? s.z() : 1e-4f;
    im.uv.emplace_back(s.x() / z * scale, s.y() / z * scale, 0.f);
    im.depth.push_back(s.z());
    im.sensor.push_back(s);
  }
  return im;
}

// The depth of plane `abc` (z = a + b u + c v, u and v relative to `uv0`) at point `j`, minus the point's depth.
double depthPlaneOffset(const Eigen::Vector3d& abc, const ImagePoints& im, std::uint32_t j, const Eigen::Vector2f& uv0) {
  return abc[0] + abc[1] * (im.uv[j].x() - uv0.x()) + abc[2] * (im.uv[j].y() - uv0.y()) - im.depth[j];
}

// Least-squares plane z = a + b u + c v (u, v relative to `uv0`) over the points idx[k] with use[k] set (all of
// them when `use` is empty). False when fewer than 6 points count or the fit is not finite.
bool solveDepthPlane(const ImagePoints& im, const std::uint32_t* idx, std::size_t n, const std::vector<char>& use,
                     const Eigen::Vector2f& uv0, Eigen::Vector3d& abc, int& used) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  used = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!use.empty() && !use[k]) continue;
    const Eigen::Vector3d row(1.0, im.uv[idx[k]].x() - uv0.x(), im.uv[idx[k]].y() - uv0.y());
    A += row * row.transpose();
    b += row * double(im.depth[idx[k]]);
    ++used;
  }
  if (used < 6) return false;
  abc = A.ldlt().solve(b);
  return abc.allFinite();
}

// solveDepthPlane over `idx`, refitted twice on the neighbours within `gate` of the last fit (or 2.5 x its
// residuals' spread, if wider). `use` and `res` are scratch buffers. Returns false when it cannot be fitted; `at`
// is the fitted depth at `uv0`.
bool fitDepthPlane(const ImagePoints& im, const std::vector<std::uint32_t>& idx, const Eigen::Vector2f& uv0, float gate,
                   float& at, std::vector<char>& use, std::vector<float>& res) {
  use.assign(idx.size(), 1);
  res.resize(idx.size());
  Eigen::Vector3d abc = Eigen::Vector3d::Zero();
  for (int pass = 0; pass < 3; ++pass) {
    int n = 0;
    if (!solveDepthPlane(im, idx.data(), idx.size(), use, uv0, abc, n)) return false;
    if (pass == 2) break;
    double sum2 = 0;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      res[k] = float(std::abs(depthPlaneOffset(abc, im, idx[k], uv0)));
      if (use[k]) sum2 += double(res[k]) * res[k];
    }
    const float keep = std::max(gate, 2.5f * float(std::sqrt(sum2 / n)));
    for (std::size_t k = 0; k < idx.size(); ++k) use[k] = res[k] <= keep;
  }
  at = float(abc[0]);
  return true;
}

}  // namespace

float depthNoise(const Points3f& points, const Eigen::Isometry3f& T_sensor_points, int neighbours, std::size_t max_points) {
  if (points.size() < std::size_t(std::max(neighbours, 10)) || max_points == 0) return 0.f;
  const ImagePoints im = toImage(points, T_sensor_points, 1000.f);
  const PointIndex index(im.uv);
  const std::size_t stride = std::max<std::size_t>(1, points.size() / max_points);
  std::vector<std::uint32_t> nn(static_cast<std::size_t>(neighbours));
  std::vector<float> d2(static_cast<std::size_t>(neighbours)), spreads;
  for (std::size_t i = 0; i < points.size(); i += stride) {
    const int got = index.knn(im.uv[i], neighbours, nn.data(), d2.data());
    // The plane over the neighbourhood, and the spread of its residuals.
    const Eigen::Vector2f uv0 = im.uv[i].head<2>();
    Eigen::Vector3d abc;
    int used = 0;
    if (got < 6 || !solveDepthPlane(im, nn.data(), std::size_t(got), {}, uv0, abc, used)) continue;
    double sum2 = 0;
    for (int k = 0; k < got; ++k) {
      const double r = depthPlaneOffset(abc, im, nn[std::size_t(k)], uv0);
      sum2 += r * r;
    }
    spreads.push_back(float(std::sqrt(sum2 / double(got - 3))));
  }
  if (spreads.size() < 10) return 0.f;
  // Neighbourhoods across an edge, a veil of mixed pixels or a thin part seen from its side spread far more than
  // the noise, and can be most of a small object's: a low percentile (the 10th) is what smooth surfaces give,
  // scaled by 1.36 back to the sigma of Gaussian noise (test DepthNoiseMeasuresTheSigmaAlongTheRays checks it).
  auto q = spreads.begin() + std::ptrdiff_t(spreads.size() / 10);
  std::nth_element(spreads.begin(), q, spreads.end());
  return 1.36f * *q;
}

Points3f smoothAlongRays(const Points3f& points, const Eigen::Isometry3f& T_sensor_points, int neighbours,
                         float max_footprint, float sigma) {
  Points3f out = points;
  if (points.size() < 6 || neighbours < 6) return out;
  const ImagePoints im = toImage(points, T_sensor_points, 1.f);
  const PointIndex index(im.uv);
  const Eigen::Isometry3f T_points_sensor = T_sensor_points.inverse();
  std::vector<std::uint32_t> nn(static_cast<std::size_t>(neighbours)), idx;
  std::vector<float> d2(static_cast<std::size_t>(neighbours)), res;
  std::vector<char> use;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float reach = max_footprint / std::max(im.depth[i], 1e-3f);
    const int got = index.knn(im.uv[i], neighbours, nn.data(), d2.data());
    idx.clear();
    for (int k = 0; k < got; ++k)
      if (d2[std::size_t(k)] <= reach * reach) idx.push_back(nn[std::size_t(k)]);
    float at;
    if (!fitDepthPlane(im, idx, im.uv[i].head<2>(), 3.f * sigma, at, use, res) || !(at > 1e-3f)) continue;
    if (std::abs(at - im.depth[i]) > 4.f * sigma) continue;  // an edge or a stray point: leave it
    out[i] = T_points_sensor * (im.sensor[i] * (at / im.depth[i]));
  }
  return out;
}

std::vector<char> markVeilPoints(const Points3f& points, const Points3f& normals, const Eigen::Vector3f& sensor,
                                 float min_cos) {
  std::vector<char> veil(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!normals[i].allFinite()) continue;
    const Eigen::Vector3f ray = points[i] - sensor;
    const float len = ray.norm();
    if (len > 0 && std::abs(normals[i].dot(ray)) < min_cos * len) veil[i] = 1;
  }
  return veil;
}

OrientedPoints dropMarked(const Points3f& points, const Points3f& normals, const std::vector<char>& marked) {
  OrientedPoints out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (marked[i]) continue;
    out.points.push_back(points[i]);
    out.normals.push_back(normals[i]);
  }
  return out;
}

Eigen::Matrix3f principalAxes(const Points3f& points, const Eigen::Vector3f& centre) {
  Eigen::Matrix3f cov = Eigen::Matrix3f::Zero();
  for (const auto& p : points) cov += (p - centre) * (p - centre).transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f>(cov).eigenvectors();
}

Eigen::Vector3f principalExtents(const Points3f& points, float trim) {
  if (points.size() < 2) return Eigen::Vector3f::Zero();
  const Eigen::Vector3f c = centroid(points);
  const Eigen::Matrix3f axes = principalAxes(points, c);
  Eigen::Vector3f ext;
  if (trim <= 0) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
    Eigen::Vector3f hi = -lo;
    for (const auto& p : points) {
      const Eigen::Vector3f q = axes.transpose() * (p - c);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    ext = hi - lo;
  } else {
    // Quantiles along each axis: a few stray points (backscatter, mixed pixels) do not stretch the box.
    std::vector<float> along(points.size());
    const auto cut = std::size_t(std::floor(std::min(trim, 0.49f) * float(points.size())));
    for (int a = 0; a < 3; ++a) {
      for (std::size_t i = 0; i < points.size(); ++i) along[i] = axes.col(a).dot(points[i] - c);
      std::nth_element(along.begin(), along.begin() + std::ptrdiff_t(cut), along.end());
      const float lo = along[cut];
      std::nth_element(along.begin(), along.end() - 1 - std::ptrdiff_t(cut), along.end());
      ext[a] = along[points.size() - 1 - cut] - lo;
    }
  }
  std::sort(ext.data(), ext.data() + 3, std::greater<float>());
  return ext;
}

}  // namespace objrec
