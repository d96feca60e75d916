// Cluster description, candidate shortlist, RANSAC initial alignment and ICP refinement
// (paper 003 Algorithm 1). No PCL here: the searches run on the library's cached k-d trees.
#include "model_index.hpp"
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/pose.hpp"
#include "pipeline.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <random>
#include <map>
#include <numeric>
#include <set>

namespace objrec::pipeline {

namespace {

// Evenly spread subset of [0, n) with at most `max` elements.
std::vector<std::uint32_t> evenSubset(std::size_t n, std::size_t max) {
  std::vector<std::uint32_t> out;
  if (n == 0 || max == 0) return out;
  const double step = std::max(1.0, double(n) / double(max));
  for (double x = 0; x < double(n) && out.size() < max; x += step) out.push_back(std::uint32_t(x));
  return out;
}

}  // namespace

Eigen::Isometry3f rigidFromPairs(const Points3f& src, const Points3f& dst) {
  const std::size_t n = src.size();
  Eigen::Vector3d cs = Eigen::Vector3d::Zero(), cd = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) { cs += src[i].cast<double>(); cd += dst[i].cast<double>(); }
  cs /= double(n);
  cd /= double(n);
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) H += (src[i].cast<double>() - cs) * (dst[i].cast<double>() - cd).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;  // no reflections
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = cd - R * cs;
  return T.cast<float>();
}

ClusterFeatures describeCluster(const ClusterIndices& indices, const Scene& scene, const FeatureParams& features,
                                const RansacParams& ransac, float context, float noise_radius, float extent_trim) {
  ClusterFeatures c;
  c.sensor_origin = scene.T_sensor_work.inverse().translation();
  // The cluster's points with the scene's normals (re-filtered when features use coarser voxels than the scene).
  Points3f points, normals;
  for (std::uint32_t i : indices) {
    points.push_back(scene.points[i]);
    normals.push_back(scene.normals[i]);
  }
  if (features.voxel_size > 1.01f * scene.voxel_size) {
    OrientedPoints v = voxelFilter(points, normals, features.voxel_size);
    points.swap(v.points);
    normals.swap(v.normals);
  }
  c.cloud = dropInvalidNormals(points, normals);
  c.fpfh = describeSurface(c.cloud, features, std::size_t(std::max(features.max_cluster_keypoints, 3)));
  c.global = globalDescriptor(c.cloud, c.fpfh);
  c.centroid = centroid(c.cloud.points);
  c.extent = principalExtents(c.cloud.points, extent_trim);
  c.noise = surfaceNoise(c.cloud.points, noise_radius);
  c.index = std::make_shared<const PointIndex>(c.cloud.points);
  {
    // Scene points around the cluster, with normals, for RANSAC's model side.
    Aabb box = bounds(c.cloud.points);
    box.min -= Eigen::Vector3f::Constant(context);
    box.max += Eigen::Vector3f::Constant(context);
    Points3f around, around_normals;
    for (std::size_t i = 0; i < scene.points.size(); ++i) {
      const Eigen::Vector3f& p = scene.points[i];
      if ((p.array() >= box.min.array()).all() && (p.array() <= box.max.array()).all() && scene.normals[i].allFinite()) {
        around.push_back(p);
        around_normals.push_back(scene.normals[i]);
      }
    }
    c.near = ProximityGrid(around, around_normals, ransac.inlier_distance);
    c.context = OrientedPoints{std::move(around), std::move(around_normals)};
  }
  c.score_points = evenSubset(c.cloud.size(), std::size_t(std::max(ransac.score_points, 1)));
  // A fixed shuffle, so that any prefix (RANSAC's preliminary test) is spread over the whole cluster.
  std::mt19937 shuffle_rng(12345u);
  std::shuffle(c.score_points.begin(), c.score_points.end(), shuffle_rng);
  return c;
}

std::vector<std::size_t> localFeatureVotes(const ClusterFeatures& cluster, const ModelLibrary& library, int neighbours) {
  std::vector<std::size_t> votes(library.objects().size(), 0);
  const ModelLibrary::GlobalIndex& g = *library.globalIndex();
  if (cluster.fpfh.empty() || !g.keypoints || g.keypoints->size() == 0) return votes;
  const FpfhSet& cf = cluster.fpfh.front();
  const int k = std::min<int>(neighbours, int(g.keypoints->size()));
  std::vector<std::uint32_t> nn(static_cast<std::size_t>(k));
  std::vector<float> d2(static_cast<std::size_t>(k));
  std::vector<char> seen(votes.size());
  for (std::size_t i = 0; i < cf.size(); ++i) {
    const int got = g.keypoints->knn(cf.row(i), k, nn.data(), d2.data());
    std::fill(seen.begin(), seen.end(), 0);
    for (int a = 0; a < got; ++a) {
      const std::uint32_t o = g.keypoint_object[nn[std::size_t(a)]];
      if (!seen[o]) { seen[o] = 1; ++votes[o]; }
    }
  }
  return votes;
}

std::vector<const ModelView*> shortlistViews(const ClusterFeatures& cluster, const ModelLibrary& library,
                                             const ShortlistParams& params, const std::vector<const ObjectModel*>& allowed) {
  const std::set<const ObjectModel*> allowed_set(allowed.begin(), allowed.end());
  const auto permitted = [&](const ObjectModel& o) { return allowed_set.empty() || allowed_set.count(&o) > 0; };
  // Size check: a partial view cannot be much larger than the whole object.
  const auto fits = [&](const ObjectModel& o) {
    return cluster.extent[0] <= o.diameter * (1.f + params.size_margin) &&
           cluster.extent[1] <= o.extent[0] * (1.f + params.size_margin) &&
           cluster.extent[2] <= o.extent[1] * (1.f + params.size_margin);
  };
  std::vector<const ObjectModel*> object_of(library.views().size(), nullptr);
  {
    std::size_t i = 0;
    for (const auto& o : library.objects())
      for (std::size_t k = 0; k < o->views.size(); ++k) object_of[i++] = o.get();
  }

  std::vector<const ModelView*> out;
  if (!params.enabled) {
    std::size_t i = 0;
    for (const auto& v : library.views()) {
      const ObjectModel& o = *object_of[i++];
      if (permitted(o)) out.push_back(v.get());
    }
    return out;
  }

  // Views in increasing descriptor distance; an object enters with its nearest view, until max_objects are in.
  const FeatureIndex& index = *library.globalIndex()->descriptors;
  if (index.size() == 0 || cluster.global.size() != std::size_t(index.dim())) return out;
  const int k = int(index.size());
  std::vector<std::uint32_t> idx(static_cast<std::size_t>(k));
  std::vector<float> d2(static_cast<std::size_t>(k));
  const int found = index.knn(cluster.global.data(), k, idx.data(), d2.data());
  // Objects by their nearest view's global descriptor, then those the local features vote for.
  std::vector<const ObjectModel*> chosen;
  for (int n = 0; n < found && int(chosen.size()) < params.max_objects; ++n) {
    const ObjectModel* o = object_of[idx[std::size_t(n)]];
    if (permitted(*o) && fits(*o) && std::find(chosen.begin(), chosen.end(), o) == chosen.end()) chosen.push_back(o);
  }
  if (params.vote_objects > 0) {
    const auto& objects = library.objects();
    const std::vector<std::size_t> votes = localFeatureVotes(cluster, library, params.vote_neighbours);
    std::vector<std::size_t> order(objects.size());
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return votes[a] > votes[b]; });
    // The most voted objects join when the global descriptor missed them; when it agrees, nothing is added.
    int considered = 0;
    for (std::size_t o : order) {
      if (considered >= params.vote_objects || votes[o] == 0) break;
      const ObjectModel* obj = objects[o].get();
      if (!permitted(*obj) || !fits(*obj)) continue;
      ++considered;
      if (std::find(chosen.begin(), chosen.end(), obj) == chosen.end()) chosen.push_back(obj);
    }
  }
  // Each chosen object's nearest views.
  std::map<const ObjectModel*, int> per_object;
  for (const ObjectModel* o : chosen) per_object[o] = 0;
  for (int n = 0; n < found; ++n) {
    auto it = per_object.find(object_of[idx[std::size_t(n)]]);
    if (it == per_object.end() || it->second >= params.views_per_object) continue;
    ++it->second;
    out.push_back(library.views()[idx[std::size_t(n)]].get());
  }
  return out;
}

Alignment ransacAlign(const ClusterFeatures& cluster, std::size_t radius_index, const ModelView& view,
                      const ObjectModel& object, const RansacParams& params, float fitness_distance, std::uint64_t seed) {
  Alignment best;
  const FpfhSet& cf = cluster.fpfh[radius_index];
  const ViewIndex& vi = *view.index;
  const FpfhSet& mf = *vi.fpfh_sets[radius_index];
  const FeatureIndex& feature_tree = *vi.fpfh[radius_index];
  best.radius = cf.radius;
  if (cf.size() < 3 || mf.size() < 3 || cluster.score_points.empty()) return best;

  // Correspondences: each cluster keypoint to its k nearest model keypoints in FPFH space.
  const int k = std::max(1, std::min<int>(params.feature_neighbours, int(mf.size())));
  const std::size_t n = cf.size();
  Points3f q(n), qn(n);
  std::vector<Eigen::Vector3f> p(n * std::size_t(k)), pn(n * std::size_t(k));
  thread_local std::vector<std::uint32_t> nn;
  thread_local std::vector<float> nd;
  thread_local std::vector<int> found;
  nn.resize(n * std::size_t(k));
  nd.resize(n * std::size_t(k));
  found.resize(n);
  feature_tree.knn(cf.row(0), n, k, nn.data(), nd.data(), found.data());
  for (std::size_t i = 0; i < n; ++i) {
    q[i] = cluster.cloud.points[cf.keypoints[i]];
    qn[i] = cluster.cloud.normals[cf.keypoints[i]];
    const int got = found[i];
    for (int a = 0; a < k; ++a) {
      const std::uint32_t m = mf.keypoints[nn[i * std::size_t(k) + std::size_t(std::min(a, got - 1))]];
      p[i * k + a] = view.data.cloud.points[m];
      pn[i * k + a] = view.data.cloud.normals[m];
    }
  }

  // A hypothesis is scored in both directions, each an O(1) grid lookup per point: the share of the cluster's
  // score points that land on the object's surface with the same facing, and the share of the object's sample
  // points facing the sensor that land on the cluster. One-sided, a partial cluster fits anywhere along a
  // cylinder or inside a bigger box; the product of the two is what picks the pose. The cluster side comes
  // first and acts as a preliminary test.
  const ProximityGrid& near_model = object.index->near;
  const ProximityGrid& near_cluster = cluster.near;
  const Points3f& cp = cluster.cloud.points;
  const Points3f& cn = cluster.cloud.normals;
  const std::vector<std::uint32_t>& sp = cluster.score_points;
  const std::vector<std::uint32_t>& mp = object.index->samples;
  const Points3f& mpts = object.fused.points;
  const Points3f& mnrm = object.fused.normals;
  const std::size_t preview = std::min<std::size_t>(sp.size(), 24);
  struct Score {
    double cluster_side = 0, model_side = 0;
    double value() const { return std::sqrt(cluster_side * model_side); }
  };
  const auto score = [&](const Eigen::Isometry3f& T_object_work, double best_so_far) {
    Score sc;
    const Eigen::Matrix3f R = T_object_work.linear();
    const auto on_model = [&](std::uint32_t i) { return near_model.near(T_object_work * cp[i], R * cn[i]) ? 1 : 0; };
    int count = 0;
    for (std::size_t i = 0; i < preview; ++i) count += on_model(sp[i]);
    // The two-sided score cannot exceed the cluster side: skip hypotheses that cannot beat half the best.
    if (double(count) / double(preview) < 0.5 * best_so_far) return sc;
    for (std::size_t i = preview; i < sp.size(); ++i) count += on_model(sp[i]);
    sc.cluster_side = double(count) / double(sp.size());
    if (sc.cluster_side < best_so_far) return sc;
    const Eigen::Isometry3f T_work_object = T_object_work.inverse();
    const Eigen::Matrix3f Ri = T_work_object.linear();
    int visible = 0, hit = 0;
    for (std::uint32_t m : mp) {
      const Eigen::Vector3f x = T_work_object * mpts[m];
      const Eigen::Vector3f n = Ri * mnrm[m];
      if (n.dot(x - cluster.sensor_origin) >= 0) continue;  // faces away from the sensor
      ++visible;
      hit += near_cluster.near(x, n) ? 1 : 0;
    }
    sc.model_side = visible ? double(hit) / double(visible) : 0.0;
    return sc;
  };

  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  std::uniform_int_distribution<int> pick_match(0, k - 1);
  const float min_edge = 2.f * params.inlier_distance;
  Score best_score;
  Eigen::Isometry3f best_T = Eigen::Isometry3f::Identity();
  int it = 0;
  Points3f src(3), dst(3);
  const float cos_tolerance = std::cos(params.normal_tolerance_deg * float(M_PI) / 180.f);
  Points3f src4(4), dst4(4);
  // Until confidence: the hypotheses needed to draw two right correspondences with that probability, from the
  // share of keypoints whose matches agree with the best hypothesis (one of k matches right: a sample is right
  // with probability (w / k)^2). Updated when the best hypothesis changes.
  long needed = params.max_iterations;
  const auto neededFor = [&](const Eigen::Isometry3f& T) {
    const float d2 = params.inlier_distance * params.inlier_distance;
    std::size_t agree = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f t = T * q[i];
      for (int a = 0; a < k; ++a)
        if ((t - p[i * k + a]).squaredNorm() < d2) { ++agree; break; }
    }
    const double right = std::pow(double(agree) / double(n) / double(k), 2.0);
    if (right <= 0) return long(params.max_iterations);
    if (right >= 1) return 1l;
    return long(std::ceil(std::log(1.0 - double(params.confidence)) / std::log(1.0 - right)));
  };
  for (; it < params.max_iterations && it < needed; ++it) {
    Eigen::Isometry3f T;
    if (params.sample_with_normals) {
      // Two oriented correspondences fix a pose. Pre-rejection: a rigid motion keeps the pair's distance and
      // the three angles between the normals and the connecting line (a point-pair feature).
      const std::size_t i = pick(rng), j = pick(rng);
      if (i == j) continue;
      const std::size_t a = i * k + std::size_t(pick_match(rng)), b = j * k + std::size_t(pick_match(rng));
      Eigen::Vector3f ds = q[j] - q[i], dd = p[b] - p[a];
      const float ls = ds.norm(), ld = dd.norm();
      if (ls < min_edge || ld < min_edge || std::min(ls, ld) < params.edge_similarity * std::max(ls, ld)) continue;
      ds /= ls;
      dd /= ld;
      const auto agree = [&](float x, float y) { return std::acos(std::clamp(x, -1.f, 1.f)) - std::acos(std::clamp(y, -1.f, 1.f)); };
      const float tol = std::acos(cos_tolerance);
      if (std::fabs(agree(qn[i].dot(ds), pn[a].dot(dd))) > tol || std::fabs(agree(qn[j].dot(ds), pn[b].dot(dd))) > tol ||
          std::fabs(agree(qn[i].dot(qn[j]), pn[a].dot(pn[b]))) > tol)
        continue;
      const float arm = 0.5f * ls;  // normals as points at a lever of half the pair's length
      src4 = {q[i], q[j], q[i] + arm * qn[i], q[j] + arm * qn[j]};
      dst4 = {p[a], p[b], p[a] + arm * pn[a], p[b] + arm * pn[b]};
      T = rigidFromPairs(src4, dst4);
    } else {
      // Paper 003 / PCL: three correspondences with the polygonal edge-length pre-rejection.
      std::size_t s[3] = {pick(rng), pick(rng), pick(rng)};
      if (s[0] == s[1] || s[0] == s[2] || s[1] == s[2]) continue;
      for (int j = 0; j < 3; ++j) {
        src[j] = q[s[j]];
        dst[j] = p[s[j] * k + std::size_t(pick_match(rng))];
      }
      bool similar = true;
      for (int a = 0; a < 3 && similar; ++a) {
        const int b = (a + 1) % 3;
        const float ls = (src[a] - src[b]).norm(), ld = (dst[a] - dst[b]).norm();
        if (ls < min_edge || ld < min_edge || std::min(ls, ld) < params.edge_similarity * std::max(ls, ld)) similar = false;
      }
      if (!similar) continue;
      T = rigidFromPairs(src, dst);
    }
    const Score sc = score(T, best_score.value());
    if (sc.value() > best_score.value()) {
      best_score = sc;
      best_T = T;
      if (sc.value() >= params.stop_inlier_fraction) { ++it; break; }
      if (params.confidence > 0) needed = neededFor(T);
    }
  }
  best.iterations = it;
  if (best_score.value() <= 0) return best;

  // Refit on the correspondences that agree with the best hypothesis; keep it if it scores no worse.
  src.clear();
  dst.clear();
  const float d2_max = params.inlier_distance * params.inlier_distance;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f t = best_T * q[i];
    int best_a = -1;
    float best_d = d2_max;
    for (int a = 0; a < k; ++a) {
      const float d = (t - p[i * k + a]).squaredNorm();
      if (d < best_d) { best_d = d; best_a = a; }
    }
    if (best_a >= 0) { src.push_back(q[i]); dst.push_back(p[i * k + best_a]); }
  }
  if (src.size() >= 6) {
    const Eigen::Isometry3f refit = rigidFromPairs(src, dst);
    const Score sc = score(refit, 0);
    if (sc.value() >= best_score.value()) {
      best_T = refit;
      best_score = sc;
    }
  }

  // Fitness (eq. 1 on the cluster's score points, against the fused model) decides between radii and views.
  int inliers = 0;
  std::uint32_t hint = std::uint32_t(-1);
  for (std::uint32_t i : sp)
    if (object.index->fused->anyWithin(best_T * cp[i], fitness_distance, hint)) ++inliers;
  best.valid = true;
  best.T_object_work = best_T;
  best.inliers = inliers;
  best.fitness = float(inliers) / float(sp.size());
  best.score = float(best_score.value());
  return best;
}

Alignment icpRefine(const ClusterFeatures& cluster, const ObjectModel& object, const Alignment& initial,
                    const IcpParams& params, int max_points, int max_iterations, float fitness_distance) {
  Alignment out = initial;
  const PointIndex& model = *object.index->fused;
  const Points3f& model_points = object.fused.points;
  const Points3f& model_normals = object.fused.normals;
  // Sources are the scene points around the cluster, not only the cluster: where Euclidean clustering split an
  // object (a drill's grip behind its body), the other part still pins the pose. Points far from the model are
  // gated out by the correspondence distance.
  const OrientedPoints& source = cluster.context.empty() ? cluster.cloud : cluster.context;
  const auto src = evenSubset(source.size(), std::size_t(std::max(max_points, 1)));
  Eigen::Isometry3d T = initial.T_object_work.cast<double>();
  const double conv_rot = params.convergence_rotation_deg * M_PI / 180.0;
  // Each source point's search starts from the model point it found in the last iteration (the pose moves
  // little between iterations), or else from the previous source point's.
  std::vector<std::uint32_t> last(src.size(), std::uint32_t(-1));
  int it = 0;
  for (; it < max_iterations; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    int pairs = 0;
    std::uint32_t previous = std::uint32_t(-1);
    for (std::size_t s = 0; s < src.size(); ++s) {
      const std::uint32_t i = src[s];
      const Eigen::Vector3d x = T * source.points[i].cast<double>();
      std::uint32_t m;
      float d2;
      const std::uint32_t hint = last[s] != std::uint32_t(-1) ? last[s] : previous;
      if (!model.nearestWithin(x.cast<float>(), params.max_correspondence_distance, hint, m, d2)) continue;
      last[s] = previous = m;
      const Eigen::Vector3d nm = model_normals[m].cast<double>();
      // Pairs whose normals disagree are the far side of a thin part, or a wrong pose: not evidence.
      if (nm.dot(T.linear() * source.normals[i].cast<double>()) < 0.5) continue;
      const double r = nm.dot(x - model_points[m].cast<double>());
      Eigen::Matrix<double, 6, 1> J;
      J << x.cross(nm), nm;  // left perturbation: d r / d(omega, t)
      H += J * J.transpose();
      g += J * r;
      ++pairs;
    }
    if (pairs < 6) break;
    const Eigen::Matrix<double, 6, 1> x = -H.ldlt().solve(g);
    if (!x.allFinite()) break;
    const Eigen::Vector3d w = x.head<3>();
    Eigen::Isometry3d dT = Eigen::Isometry3d::Identity();
    if (w.norm() > 0) dT.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    dT.translation() = x.tail<3>();
    T = dT * T;
    if (x.tail<3>().norm() < params.convergence_translation && w.norm() < conv_rot) { ++it; break; }
  }
  out.T_object_work = T.cast<float>();
  out.iterations = it;
  // Quick fitness on the ICP points; the verification computes the reported one.
  int inliers = 0;
  for (std::size_t s = 0; s < src.size(); ++s)
    if (model.anyWithin(out.T_object_work * source.points[src[s]], fitness_distance, last[s])) ++inliers;
  out.inliers = inliers;
  out.fitness = src.empty() ? 0.f : float(inliers) / float(src.size());
  return out;
}

namespace {

// Share of (a spread subset of) the model that D maps onto the model.
float selfOverlap(const ObjectModel& object, const Eigen::Isometry3f& D, float inlier_distance) {
  const PointIndex& model = *object.index->fused;
  std::size_t hit = 0;
  for (std::uint32_t i : object.index->samples) hit += model.anyWithin(D * object.fused.points[i], inlier_distance);
  return float(hit) / float(std::max<std::size_t>(object.index->samples.size(), 1));
}

// The turn by `angle` [rad] about `axis`, as a transform of the object frame.
Eigen::Isometry3f turnAbout(const RevolutionAxis& axis, double angle) {
  return Eigen::Isometry3f(rotationAbout(axis.direction.cast<double>(), angle, axis.point.cast<double>()).cast<float>());
}

// Three orthogonal directions along which the model's surface normals gather, up to sign (a box's face normals),
// from the object's sample points: the normal shared by the most samples within 15 degrees, then the one most
// shared among those at right angles to it (within 15 degrees), made orthogonal; the third completes them.
Eigen::Matrix3f normalAxes(const ObjectModel& object) {
  const Points3f& normals = object.fused.normals;
  const std::vector<std::uint32_t>& samples = object.index->samples;
  const float close = std::cos(15.f * float(M_PI) / 180.f), square = std::sin(15.f * float(M_PI) / 180.f);
  // The sign-aligned mean of the sample normals within 15 degrees of the most shared one, among those `eligible`.
  const auto dominant = [&](const auto& eligible) {
    std::size_t best = 0, best_count = 0;
    for (std::size_t a = 0; a < samples.size(); ++a) {
      const Eigen::Vector3f& na = normals[samples[a]];
      if (!eligible(na)) continue;
      std::size_t count = 0;
      for (std::uint32_t b : samples) count += std::fabs(na.dot(normals[b])) >= close ? 1 : 0;
      if (count > best_count) { best = a; best_count = count; }  // the first of equal counts
    }
    const Eigen::Vector3f& seed = normals[samples[best]];
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (std::uint32_t b : samples) {
      const float d = seed.dot(normals[b]);
      if (std::fabs(d) >= close) sum += d >= 0 ? normals[b] : Eigen::Vector3f(-normals[b]);
    }
    return Eigen::Vector3f(sum.norm() > 0 ? sum.normalized() : seed);
  };
  Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();
  if (samples.empty()) return axes;
  const Eigen::Vector3f a = dominant([](const Eigen::Vector3f&) { return true; });
  Eigen::Vector3f b = dominant([&](const Eigen::Vector3f& n) { return std::fabs(n.dot(a)) <= square; });
  b -= b.dot(a) * a;
  if (b.norm() < 1e-3f) b = a.unitOrthogonal();
  b.normalize();
  axes.col(0) = a;
  axes.col(1) = b;
  axes.col(2) = a.cross(b);
  return axes;
}

}  // namespace

std::vector<Eigen::Isometry3f> nearSymmetries(const ObjectModel& object, const IcpParams& icp,
                                              const AlternativeParams& params, float inlier_distance) {
  std::vector<Eigen::Isometry3f> out;
  if (!params.enabled || params.max_per_object <= 0 || object.fused.size() < 10) return out;
  // Candidates: turns by multiples of turn_step_deg (rounded to divide the full turn) about the model's principal
  // axes through its centroid, each refined by ICP of the model against itself. Axes and centre need not be exact:
  // the ICP finds the true ones. Multiples of 60 degrees miss a near-cube's quarter turns when the ICP from 60 or
  // 120 slides to 0 or 180; a step of 30 or 45 starts at 90.
  const Eigen::Vector3f c = centroid(object.fused.points);
  const Eigen::Matrix3f principal = principalAxes(object.fused.points, c);
  // A near-cube's principal moments are nearly equal, so its principal axes need not follow its faces: its face
  // normals are then candidate axes too.
  std::vector<Eigen::Vector3f> axes = {principal.col(0), principal.col(1), principal.col(2)};
  if (params.normal_axes) {
    const Eigen::Matrix3f faces = normalAxes(object);
    for (int a = 0; a < 3; ++a) axes.push_back(faces.col(a));
  }
  ClusterFeatures self;
  self.cloud = object.fused;
  struct Found {
    Eigen::Isometry3f S;
    float overlap;
  };
  std::vector<Found> found;
  const int steps = std::max(2, int(std::lround(360.0 / std::clamp(double(params.turn_step_deg), 1.0, 180.0))));
  for (std::size_t a = 0; a < axes.size(); ++a)
    for (int step = 1; step < steps; ++step) {
      Alignment start;
      start.valid = true;
      start.T_object_work.linear() = Eigen::AngleAxisf(float(step * 2 * M_PI / steps), axes[a]).toRotationMatrix();
      start.T_object_work.translation() = c - start.T_object_work.linear() * c;
      const Alignment fit = icpRefine(self, object, start, icp, icp.max_points, icp.max_iterations, inlier_distance);
      const float turn = Eigen::AngleAxisf(fit.T_object_work.linear()).angle();
      // Back at the identity, or an exact symmetry whose twin would score the same: nothing to try.
      if (turn < 20.f * float(M_PI) / 180.f || fit.fitness < params.min_overlap || fit.fitness >= params.max_overlap) continue;
      found.push_back({fit.T_object_work, fit.fitness});
    }
  std::stable_sort(found.begin(), found.end(), [](const Found& x, const Found& y) { return x.overlap > y.overlap; });
  const auto overlap = [&](const Eigen::Isometry3f& D) { return selfOverlap(object, D, inlier_distance); };
  // Two twins are one when they differ by little, or by an exact symmetry (a bottle flipped about any
  // horizontal axis).
  for (const Found& f : found) {
    bool same = false;
    for (const Eigen::Isometry3f& kept : out) {
      const Eigen::Isometry3f D = f.S * kept.inverse();
      same = same || (Eigen::AngleAxisf(D.linear()).angle() < params.distinct_rotation_deg * float(M_PI) / 180.f &&
                      D.translation().norm() < params.distinct_translation) ||
             overlap(D) >= params.max_overlap;
    }
    if (!same && int(out.size()) < params.max_per_object) out.push_back(f.S);
  }
  return out;
}

std::optional<RevolutionAxis> nearRevolutionAxis(const ObjectModel& object, const AlternativeParams& params,
                                                 float inlier_distance) {
  // A near-symmetry that is a turn about some axis is a candidate; it is a revolution axis when every twelfth
  // of a full turn about it keeps most of the model, yet not all of them are exact.
  const Eigen::Vector3d centre = centroid(object.fused.points).cast<double>();
  for (const Eigen::Isometry3f& S : object.near_symmetries) {
    const Eigen::AngleAxisf turn(S.linear());
    if (turn.angle() < 1e-3f) continue;
    const auto [direction, point] = rotationAxisOf(S.cast<double>(), centre);
    RevolutionAxis axis;
    axis.direction = direction.cast<float>();
    axis.point = point.cast<float>();
    bool all_overlap = true, all_exact = true;
    for (int k = 1; k < 12 && all_overlap; ++k) {
      const float o = selfOverlap(object, turnAbout(axis, k * M_PI / 6), inlier_distance);
      all_overlap = o >= params.revolution_min_overlap;
      all_exact = all_exact && o >= params.max_overlap;
    }
    if (all_overlap && !all_exact) return axis;
  }
  return std::nullopt;
}

ScoredPose refineAndScore(const ClusterFeatures& cluster, const PointIndex& scene_index, const DepthBuffer& scene_depth,
                          const ObjectModel& object, const Alignment& start, const RecognitionParams& params, int points,
                          int iterations, StageTimings& timings) {
  ScoredPose p;
  p.alignment = start;
  if (iterations > 0) {
    const StageClock clock(timings.icp_ms);
    p.alignment = icpRefine(cluster, object, start, params.icp, points, iterations, params.scoring.inlier_distance);
  }
  const StageClock clock(timings.verify_ms);
  p.verification = verify(cluster, scene_index, object, p.alignment.T_object_work, scene_depth, params.scoring,
                          params.features.voxel_size);
  p.score = decisionScore(p.verification, params.scoring);
  p.identity_score = identityScore(p.verification, params.scoring);
  return p;
}

std::optional<ScoredPose> bestTwin(const ClusterFeatures& cluster, const PointIndex& scene_index,
                                   const DepthBuffer& scene_depth, const ObjectModel& object, const ScoredPose& pose,
                                   const RecognitionParams& params, StageTimings& timings) {
  // The combined score is at most fitness^(1-w): a twin whose screening fitness cannot lift it above the
  // current score is not verified (the slack allows for the screening subset's sampling).
  const double margin = params.alternatives.margin;
  double min_fitness = 0;
  if (params.scoring.decide_by != ScoreKind::Coverage) {
    const double w = params.scoring.decide_by == ScoreKind::Fitness ? 0.0 : params.scoring.coverage_weight;
    min_fitness = std::pow(std::min(1.0, pose.score + margin), 1.0 / std::max(1e-6, 1.0 - w)) - 0.05;
  }
  std::optional<ScoredPose> top;
  for (const Eigen::Isometry3f& S : object.near_symmetries) {
    // A cluster point that lands on model point p under T_object_work lands on model point S p under the twin.
    Alignment start = pose.alignment;
    start.T_object_work = S * pose.alignment.T_object_work;
    Alignment screened;
    {
      const StageClock clock(timings.icp_ms);
      screened = icpRefine(cluster, object, start, params.icp, params.icp.screening_points,
                           params.icp.screening_iterations, params.scoring.inlier_distance);
    }
    if (screened.fitness < min_fitness) continue;
    const ScoredPose twin = refineAndScore(cluster, scene_index, scene_depth, object, screened, params, 0, 0, timings);
    if (!top || twin.score > top->score) top = twin;  // the first of equal scores: a fixed order
  }
  if (!top || top->score <= pose.score + margin) return std::nullopt;
  top = refineAndScore(cluster, scene_index, scene_depth, object, top->alignment, params, params.icp.max_points,
                       params.icp.max_iterations, timings);
  if (top->score <= pose.score + margin) return std::nullopt;
  return top;
}

std::optional<ScoredPose> middleOfEqualTurns(const ClusterFeatures& cluster, const PointIndex& scene_index,
                                             const DepthBuffer& scene_depth, const ObjectModel& object,
                                             const ScoredPose& pose, const RecognitionParams& params,
                                             StageTimings& timings) {
  const AlternativeParams& alt = params.alternatives;
  if (!object.near_revolution || !(alt.sweep_step_deg >= 1)) return std::nullopt;
  const int n = std::max(3, int(std::lround(360.0 / std::min(alt.sweep_step_deg, 120.f))));
  const double step = 2 * M_PI / n;
  // Turn k moves the model by k * step about its axis; turn 0 is the pose itself.
  const auto turned = [&](double angle) {
    Alignment a = pose.alignment;
    a.T_object_work = turnAbout(*object.near_revolution, angle) * pose.alignment.T_object_work;
    return a;
  };
  std::vector<ScoredPose> turns(std::size_t(n), pose);
  for (int k = 1; k < n; ++k)
    turns[std::size_t(k)] = refineAndScore(cluster, scene_index, scene_depth, object, turned(k * step), params, 0, 0, timings);
  const auto score = [&](int k) { return turns[std::size_t(((k % n) + n) % n)].score; };
  int best = 0;  // the first of equal maxima
  for (int k = 1; k < n; ++k)
    if (score(k) > score(best)) best = k;
  const double floor = score(best) - alt.sweep_tolerance;
  int lo = best, hi = best;
  while (hi - lo + 1 < n && score(hi + 1) >= floor) ++hi;
  while (hi - lo + 1 < n && score(lo - 1) >= floor) --lo;
  if (hi - lo + 1 >= n) return std::nullopt;  // every turn fits alike: the view cannot tell, keep the pose
  // The middle is (lo + hi) / 2 turns: at turn 0 the pose is already there.
  if (((lo + hi) % (2 * n) + 2 * n) % (2 * n) == 0) return std::nullopt;
  // An arc that does not hold the pose is another fit, not a better place on the same one: like a twin, it
  // must score higher by the margin.
  const bool holds_pose = (lo <= 0 && 0 <= hi) || (lo <= n && n <= hi);  // lo > -n, hi < 2n
  ScoredPose middle = (lo + hi) % 2 == 0
                          ? turns[std::size_t((((lo + hi) / 2) % n + n) % n)]
                          : refineAndScore(cluster, scene_index, scene_depth, object, turned(0.5 * (lo + hi) * step),
                                           params, 0, 0, timings);
  // The full ICP mends a small error of the axis; if it slides off the middle (towards a better-constrained
  // neighbour) it undoes the point of this step, so its result counts only when it stays within half a step.
  const ScoredPose refined = refineAndScore(cluster, scene_index, scene_depth, object, middle.alignment, params,
                                            params.icp.max_points, params.icp.max_iterations, timings);
  const Eigen::Isometry3f slide = refined.alignment.T_object_work * middle.alignment.T_object_work.inverse();
  if (refined.score >= middle.score && Eigen::AngleAxisf(slide.linear()).angle() < 0.5 * step) middle = refined;
  if (middle.score < floor) return std::nullopt;
  if (!holds_pose && middle.score <= pose.score + alt.margin) return std::nullopt;
  return middle;
}

}  // namespace objrec::pipeline
