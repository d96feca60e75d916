#include "objrec/eval/geometry.hpp"

#include "kdtree.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <numeric>
#include <sstream>
#include <tuple>

namespace objrec::eval {
namespace {

using detail::KdTree3;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// splitmix64: a tiny deterministic generator (same sequence on every platform).
std::uint64_t splitmix(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

using VoxelKey = std::tuple<std::int64_t, std::int64_t, std::int64_t>;
VoxelKey keyOf(const Vector3f& p, const Vector3f& origin, double voxel) {
  return {static_cast<std::int64_t>(std::floor((p.x() - origin.x()) / voxel)),
          static_cast<std::int64_t>(std::floor((p.y() - origin.y()) / voxel)),
          static_cast<std::int64_t>(std::floor((p.z() - origin.z()) / voxel))};
}

/// Voxel-grid filter (centroid per occupied voxel), output ordered by voxel key (deterministic).
Points3f voxelFilter(const Points3f& points, const Vector3f& origin, double voxel) {
  std::map<VoxelKey, std::pair<Eigen::Vector3d, int>> cells;
  for (const auto& p : points) {
    auto [it, fresh] = cells.try_emplace(keyOf(p, origin, voxel), Eigen::Vector3d::Zero(), 0);
    auto& c = it->second;
    c.first += p.cast<double>();
    ++c.second;
  }
  Points3f out;
  out.reserve(cells.size());
  for (const auto& [key, c] : cells) out.push_back((c.first / c.second).cast<float>());
  return out;
}

/// Picks, per coarse voxel, the reference point nearest to the voxel's mean: a subset of `points` (indices).
std::vector<std::uint32_t> voxelSubset(const Points3f& points, const Vector3f& origin, double voxel) {
  std::map<VoxelKey, std::vector<std::uint32_t>> cells;
  for (std::uint32_t i = 0; i < points.size(); ++i) cells[keyOf(points[i], origin, voxel)].push_back(i);
  std::vector<std::uint32_t> out;
  out.reserve(cells.size());
  for (const auto& [key, idx] : cells) {
    Vector3f mean = Vector3f::Zero();
    for (auto i : idx) mean += points[i];
    mean /= static_cast<float>(idx.size());
    std::uint32_t best = idx.front();
    for (auto i : idx)
      if ((points[i] - mean).squaredNorm() < (points[best] - mean).squaredNorm()) best = i;
    out.push_back(best);
  }
  return out;
}

double rotationAngleDeg(const Matrix3d& R) { return rotationErrorDeg(R, Matrix3d::Identity()); }

/// A vector perpendicular to `a` (unit).
Vector3d perpendicular(const Vector3d& a) {
  Vector3d p = a.unitOrthogonal();
  return p.normalized();
}

/// The search machinery over one object's points.
class SymmetrySearch {
 public:
  /// `far_share`: the share of test points allowed farther than 2 tol beyond those that already are under the
  /// identity (isolated points left in the model are far from the other half whatever S is).
  SymmetrySearch(const KdTree3& tree, const Points3f& test, const Vector3d& center, double tol, double far_share)
      : tree_(tree), test_(test), center_(center), tol_(tol) {
    const float far2 = static_cast<float>(4 * tol_ * tol_);
    std::size_t far_identity = 0;
    for (const auto& p : test_) far_identity += tree_.nearest(p).second > far2 ? 1 : 0;
    max_far_ = far_identity + static_cast<std::size_t>(far_share * static_cast<double>(test_.size()));
  }

  /// Mean distance from S*test (the first `max_points`, 0 = all) to the reference points; +inf as soon as the
  /// running sum proves it above `limit`.
  double residual(const Isometry3d& S, double limit, std::size_t max_points = 0) const {
    const std::size_t n = max_points ? std::min(max_points, test_.size()) : test_.size();
    const Matrix3d R = S.linear();
    const Vector3d t = S.translation();
    const double budget = limit * static_cast<double>(n);
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vector3f p = (R * test_[i].cast<double>() + t).cast<float>();
      sum += std::sqrt(static_cast<double>(tree_.nearest(p).second));
      if (sum > budget) return std::numeric_limits<double>::infinity();
    }
    return n ? sum / static_cast<double>(n) : 0.0;
  }

  /// The acceptance test: mean distance <= tol, and at most far_share more of the points farther than 2 tol than
  /// under the identity (a distinctive feature on a small part of the surface, a handle or a knob, breaks the
  /// symmetry even when the mean is small).
  bool accepts(const Isometry3d& S) const {
    const std::size_t n = test_.size();
    const Matrix3d R = S.linear();
    const Vector3d t = S.translation();
    const double budget = tol_ * static_cast<double>(n);
    const float far2 = static_cast<float>(4 * tol_ * tol_);
    double sum = 0;
    std::size_t far = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const float d2 = tree_.nearest((R * test_[i].cast<double>() + t).cast<float>()).second;
      sum += std::sqrt(static_cast<double>(d2));
      if (d2 > far2) ++far;
      if (sum > budget || far > max_far_) return false;
    }
    return true;
  }

  /// Local pattern search minimising the mean residual (first 250 test points) over a small rotation about the
  /// current image of the centre and a small translation: steps from 1 degree / tol/2 down to 1/16 of that, at
  /// most three sweeps per step (so the result stays within a few degrees of the start).
  Isometry3d refine(Isometry3d S) const {
    constexpr std::size_t kPoints = 250;
    double best = residual(S, std::numeric_limits<double>::infinity(), kPoints);
    double step_rot = 1.0 * kDeg, step_t = 0.5 * tol_;
    for (int level = 0; level < 5; ++level, step_rot /= 2, step_t /= 2) {
      bool improved = true;
      for (int sweep = 0; improved && sweep < 3; ++sweep) {
        improved = false;
        for (int k = 0; k < 12; ++k) {
          const int axis = k % 3;
          const double sign = (k / 3) % 2 ? -1.0 : 1.0;
          Isometry3d D = Isometry3d::Identity();
          if (k < 6) {
            D = rotationAbout(Vector3d::Unit(axis), sign * step_rot, S * center_);
          } else {
            D.translation() = sign * step_t * Vector3d::Unit(axis);
          }
          const Isometry3d cand = D * S;
          const double r = residual(cand, best, kPoints);
          if (r < best) {
            best = r;
            S = cand;
            improved = true;
          }
        }
      }
    }
    return S;
  }

  /// True when every rotation by a multiple of `step_deg` about the axis through `point` maps the model onto
  /// itself.
  bool continuousAbout(const Vector3d& axis, const Vector3d& point, double step_deg) const {
    for (double a = step_deg; a <= 180.0 + 1e-9; a += step_deg)
      if (!accepts(rotationAbout(axis, a * kDeg, point))) return false;
    return true;
  }

  double tol() const { return tol_; }
  const Vector3d& center() const { return center_; }

 private:
  const KdTree3& tree_;
  const Points3f& test_;
  Vector3d center_;
  double tol_;
  std::size_t max_far_ = 0;
};

/// Two symmetry elements are the same when their rotations differ by less than this: distinct elements of a
/// group with rotations of order <= 12 differ by at least 30 degrees.
constexpr double kSameElementDeg = 15.0;

/// A discrete symmetry has a finite order n <= max_order, so its angle is a multiple of 360/n degrees. Returns
/// the transform with its angle snapped to the nearest such multiple (same axis and fixed point), or nothing
/// when the angle is more than `tol_deg` away from every one (a refinement that drifted into a near-identity).
std::optional<Isometry3d> snapToFiniteOrder(const Isometry3d& S, const Vector3d& center, int max_order, double tol_deg) {
  const Eigen::AngleAxisd aa(S.linear());
  const double angle = aa.angle() * 180.0 / kPi;  // [0, 180]
  double best = 0, best_err = 1e9;
  for (int n = 2; n <= max_order; ++n)
    for (int k = 1; k <= n / 2; ++k) {
      const double a = 360.0 * k / n;
      if (std::abs(a - angle) < best_err) {
        best_err = std::abs(a - angle);
        best = a;
      }
    }
  if (best_err > tol_deg) return std::nullopt;
  const auto [axis, point] = rotationAxisOf(S, center);
  const Vector3d signed_axis = axis.dot(aa.axis()) < 0 ? Vector3d(-axis) : axis;
  return rotationAbout(signed_axis, best * kDeg, point);
}

/// `S` (a refined candidate) with the exact angle of the candidate `S0` it came from, keeping S's axis and
/// fixed point; nothing when the refinement turned the axis by more than 10 degrees or changed the angle by more
/// than 5 (it then slid towards something else).
std::optional<Isometry3d> withAngleOf(const Isometry3d& S, const Isometry3d& S0, const Vector3d& center) {
  const Eigen::AngleAxisd a(S.linear()), a0(S0.linear());
  if (std::abs(a.angle() - a0.angle()) > 5 * kDeg) return std::nullopt;
  auto [axis, point] = rotationAxisOf(S, center);
  if (axis.dot(a0.axis()) < 0) axis = -axis;
  if (axis.dot(a0.axis()) < std::cos(10 * kDeg)) return std::nullopt;
  return rotationAbout(axis, a0.angle(), point);
}

/// The powers S, S^2, ..., S^(n-1) of a snapped rotation of order n (exact rotations about the same axis).
std::vector<Isometry3d> cyclicPowers(const Isometry3d& S, const Vector3d& center, int max_order) {
  const Eigen::AngleAxisd aa(S.linear());
  const double angle = aa.angle() * 180.0 / kPi;
  int order = 1;
  for (int n = 2; n <= max_order && order == 1; ++n)
    if (std::abs(angle * n / 360.0 - std::round(angle * n / 360.0)) < 1e-6) order = n;
  const auto [axis, point] = rotationAxisOf(S, center);
  std::vector<Isometry3d> out;
  for (int m = 1; m < order; ++m) out.push_back(rotationAbout(axis, 2 * kPi * m / order, point));
  return out;
}

/// Half-sphere of roughly uniformly spread unit vectors (Fibonacci lattice).
std::vector<Vector3d> halfSphere(int n) {
  std::vector<Vector3d> out;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (i + 0.5) / n;  // (0, 1]
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    out.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return out;
}

bool contains(const std::vector<Isometry3d>& set, const Isometry3d& S, double angle_deg = kSameElementDeg) {
  for (const auto& g : set)
    if (rotationErrorDeg(g.linear(), S.linear()) < angle_deg) return true;
  return false;
}

/// Adds `S` and its powers to `group` and closes it under composition, every new product snapped to a finite
/// order and verified. Returns false, leaving `group` unchanged, when a product is not a symmetry or the group
/// would exceed `cap` elements: the elements found are then not consistent (an axis slightly off, or a near-
/// symmetry), and S is not taken.
bool tryExtendGroup(std::vector<Isometry3d>& group, const Isometry3d& S, const SymmetrySearch& search, int max_order,
                    std::size_t cap) {
  std::vector<Isometry3d> g = group;
  g.push_back(S);
  for (const auto& P : cyclicPowers(S, search.center(), max_order))
    if (!contains(g, P)) g.push_back(P);
  for (bool changed = true; changed;) {
    changed = false;
    const std::size_t n = g.size();
    for (std::size_t i = 1; i < n; ++i)
      for (std::size_t j = 1; j < n; ++j) {
        const Isometry3d P0 = g[i] * g[j];
        if (contains(g, P0)) continue;
        const std::optional<Isometry3d> P = snapToFiniteOrder(P0, search.center(), max_order, 2.5);
        if (!P || !search.accepts(*P) || g.size() >= cap) return false;
        if (contains(g, *P)) continue;
        g.push_back(*P);
        changed = true;
      }
  }
  for (std::size_t i = 1; i < g.size(); ++i)
    if (i >= group.size() && !search.accepts(g[i])) return false;  // the powers, too
  group = std::move(g);
  return true;
}

/// Unit vectors spanning the plane perpendicular to `a`, every `step_deg` over 180 degrees.
std::vector<Vector3d> ring(const Vector3d& a, double step_deg) {
  const Vector3d u = perpendicular(a), v = a.cross(u).normalized();
  std::vector<Vector3d> out;
  for (double phi = 0; phi < 180.0 - 1e-9; phi += step_deg)
    out.push_back(std::cos(phi * kDeg) * u + std::sin(phi * kDeg) * v);
  return out;
}

SymmetryGroup detectSymmetry(const KdTree3& tree, const Points3f& test, const Vector3d& center,
                             const Eigen::Vector3d& eigenvalues, const Matrix3d& eigenvectors, double tol,
                             double diameter, const SymmetryParams& params) {
  SymmetryGroup group;
  group.tolerance = tol;
  group.center = center;
  const SymmetrySearch search(tree, test, center, tol, params.far_share);
  // Candidates worth refining: a coarse axis (ring or half-sphere sample) is a few degrees off.
  const double loose = tol + params.loose_diameter_share * diameter;
  constexpr std::size_t kScreen = 100;  // test points of the first, cheap screening

  auto equalMoments = [&](int a, int b) {
    const double la = eigenvalues[a], lb = eigenvalues[b];
    return std::abs(la - lb) <= params.degenerate_moment_ratio * std::max(la, lb);
  };
  const bool all_equal = equalMoments(0, 1) && equalMoments(1, 2) && equalMoments(0, 2);

  // Continuous symmetry about an axis: first a cheap screen (a 60-degree turn about the axis through the
  // centroid), then the axis is located by refining a 180-degree turn (the turn most sensitive to where the axis
  // is: the centroid of partial views is off the axis), and every step of the fine discretisation must pass.
  auto continuousAxis = [&](const Vector3d& axis0) -> std::optional<std::pair<Vector3d, Vector3d>> {
    if (search.residual(rotationAbout(axis0, 60 * kDeg, center), loose, kScreen) > loose) return std::nullopt;
    Vector3d axis = axis0, point = center;
    const Isometry3d S0 = rotationAbout(axis0, kPi, center);
    if (const auto S = withAngleOf(search.refine(S0), S0, center)) std::tie(axis, point) = rotationAxisOf(*S, center);
    if (axis.dot(axis0) < 0) axis = -axis;
    if (!search.continuousAbout(axis, point, params.continuous_step_deg)) return std::nullopt;
    return std::make_pair(axis, point);
  };
  // Best flip (180 degrees about an axis perpendicular to `axis` through `point`), if any passes.
  auto findFlip = [&](const Vector3d& axis, const Vector3d& point) -> std::optional<Isometry3d> {
    std::vector<std::pair<double, Isometry3d>> flips;
    for (const auto& b : ring(axis, params.ring_step_deg)) {
      const Isometry3d F = rotationAbout(b, kPi, point);
      const double r = search.residual(F, loose);
      if (r <= loose) flips.emplace_back(r, F);
    }
    std::stable_sort(flips.begin(), flips.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (std::size_t i = 0; i < flips.size() && i < 5; ++i) {
      if (search.accepts(flips[i].second)) return flips[i].second;
      const auto F = withAngleOf(search.refine(flips[i].second), flips[i].second, point);
      if (F && search.accepts(*F)) return F;
    }
    return std::nullopt;
  };
  auto continuousGroup = [&](const std::pair<Vector3d, Vector3d>& axis_point) {
    group.kind = SymmetryGroup::Kind::Continuous;
    group.axis = axis_point.first;
    group.center = axis_point.second;
    group.elements.assign(1, Isometry3d::Identity());
    if (auto F = findFlip(group.axis, group.center)) group.elements.push_back(*F);
    return group;
  };

  // 1. Bodies of revolution (and spheres): continuous about a principal axis.
  std::vector<std::pair<Vector3d, Vector3d>> continuous;
  for (int i = 0; i < 3; ++i)
    if (auto c = continuousAxis(eigenvectors.col(i))) continuous.push_back(*c);
  if (continuous.size() >= 2) {
    // The centre: the point closest to the first two axes (they meet there).
    const auto& [a1, p1] = continuous[0];
    const auto& [a2, p2] = continuous[1];
    const Vector3d w = p1 - p2;
    const double b = a1.dot(a2), d = a1.dot(w), e = a2.dot(w), den = 1 - b * b;
    if (den > 1e-6) {
      const double s1 = (b * e - d) / den, s2 = (e - b * d) / den;
      group.center = 0.5 * ((p1 + s1 * a1) + (p2 + s2 * a2));
    }
    group.kind = SymmetryGroup::Kind::Spherical;
    return group;
  }
  if (continuous.size() == 1) return continuousGroup(continuous.front());

  // 2. Discrete candidates. A symmetry maps the covariance onto itself, so a principal axis with a distinct
  // moment is mapped onto itself (or reversed): the symmetries are rotations about the principal axes, flips
  // about axes in a plane of two equal moments, and, when all three moments are equal, rotations about any axis.
  std::vector<Vector3d> axes;
  for (int i = 0; i < 3; ++i) axes.push_back(eigenvectors.col(i));
  if (all_equal)
    for (const auto& a : halfSphere(params.sphere_axes)) axes.push_back(eigenvectors * a);
  // Generators only: a rotation by 2 pi k / n is a power of the one by 2 pi / n, which the closure adds.
  std::vector<double> angles;
  for (int n = 2; n <= params.max_order; ++n) angles.push_back(2 * kPi / n);

  // Screened on the first kScreen test points (spread over the object) and ordered by that residual.
  std::vector<std::pair<double, Isometry3d>> candidates;
  auto consider = [&](const Isometry3d& S) {
    const double r = search.residual(S, loose, kScreen);
    if (r <= loose) candidates.emplace_back(r, S);
  };
  for (const auto& axis : axes)
    for (double a : angles) consider(rotationAbout(axis, a, center));
  if (!all_equal)
    for (int i = 0; i < 3; ++i)
      if (equalMoments((i + 1) % 3, (i + 2) % 3))
        for (const auto& b : ring(eigenvectors.col(i), params.ring_step_deg)) consider(rotationAbout(b, kPi, center));
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });

  // 3. Refine and verify the candidates, best first, skipping those near an element or near a candidate already
  // tried; close the group after each new element so that its products are not searched for again. A compact
  // object passes the loose screening for many rotations, hence the cap on refinements.
  std::vector<Isometry3d> elements{Isometry3d::Identity()};
  std::vector<Isometry3d> tried;
  for (const auto& [r, S0] : candidates) {
    if (contains(elements, S0) || contains(tried, S0)) continue;
    if (tried.size() >= static_cast<std::size_t>(params.max_refinements)) break;
    tried.push_back(S0);
    // Refinement corrects the axis and its position (estimated from noisy moments, or sampled); the angle stays
    // the candidate's exact 2 pi / n.
    // The candidate itself unless its refinement lowers the residual on all test points by more than the
    // sampling noise of that mean (~3 % of tol): a principal axis of a uniformly sampled symmetric object is
    // exact, and a refinement on coarse samples would only tilt it.
    std::optional<Isometry3d> found;
    const double r0 = search.accepts(S0) ? search.residual(S0, loose) : std::numeric_limits<double>::infinity();
    if (std::isfinite(r0)) found = S0;
    const auto refined = withAngleOf(search.refine(S0), S0, center);
    if (refined && search.accepts(*refined) && search.residual(*refined, loose) < r0 - 0.03 * tol) found = refined;
    if (!found || contains(elements, *found)) continue;
    const Isometry3d& S = *found;
    if (all_equal) {
      // Equal moments and yet a body of revolution about a non-principal axis (e.g. a cylinder of height
      // sqrt(3) radius): continuous after all.
      if (auto c = continuousAxis(rotationAxisOf(S, center).first)) return continuousGroup(*c);
    }
    // The element joins only if, with its powers and all products, the set stays a group of symmetries.
    tryExtendGroup(elements, S, search, params.max_order, 48);
  }
  // Identity first, then by rotation angle (stable output).
  std::stable_sort(elements.begin() + 1, elements.end(), [](const Isometry3d& a, const Isometry3d& b) {
    return rotationAngleDeg(a.linear()) < rotationAngleDeg(b.linear());
  });
  group.elements = elements;
  group.kind = elements.size() > 1 ? SymmetryGroup::Kind::Discrete : SymmetryGroup::Kind::None;
  return group;
}

std::string vec(const Vector3d& v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "(" << v.x() << "," << v.y() << "," << v.z() << ")";
  return s.str();
}

/// Golden-section minimisation of f on [a, b].
template <typename F>
double goldenMin(F f, double a, double b, int iterations) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < iterations; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  return fc < fd ? c : d;
}

}  // namespace

std::optional<SymmetryGroup> symmetryFromName(const std::string& name, const Vector3d& center) {
  SymmetryGroup g;
  g.center = center;
  const Vector3d z = Vector3d::UnitZ();
  auto cyclic = [&](int n) {
    for (int k = 1; k < n; ++k) g.elements.push_back(rotationAbout(z, 2 * kPi * k / n, center));
  };
  int n = 0;
  if (name == "none") {
    g.kind = SymmetryGroup::Kind::None;
  } else if (name == "sphere") {
    g.kind = SymmetryGroup::Kind::Spherical;
  } else if (name == "revolution_z" || name == "revolution_z+flip") {
    g.kind = SymmetryGroup::Kind::Continuous;
    g.axis = z;
    if (name == "revolution_z+flip") g.elements.push_back(rotationAbout(Vector3d::UnitX(), kPi, center));
  } else if (name == "octahedral") {
    // The 24 rotation matrices with entries in {-1, 0, 1}.
    g.kind = SymmetryGroup::Kind::Discrete;
    g.elements.clear();
    g.elements.push_back(Isometry3d::Identity());
    const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& p : perm)
      for (int signs = 0; signs < 8; ++signs) {
        Matrix3d R = Matrix3d::Zero();
        for (int r = 0; r < 3; ++r) R(r, p[r]) = (signs >> r) & 1 ? -1.0 : 1.0;
        if (R.determinant() < 0 || R.isIdentity()) continue;
        Isometry3d S = Isometry3d::Identity();
        S.linear() = R;
        S.translation() = center - R * center;
        g.elements.push_back(S);
      }
  } else if (name.size() == 4 && name[0] == 'c' && name.substr(2) == "_z" && (n = name[1] - '0') >= 2 && n <= 9) {
    g.kind = SymmetryGroup::Kind::Discrete;
    cyclic(n);
  } else if (name.size() == 5 && name[0] == 'c' && name.substr(3) == "_z" && (n = std::atoi(name.substr(1, 2).c_str())) >= 10 && n <= 12) {
    g.kind = SymmetryGroup::Kind::Discrete;
    cyclic(n);
  } else if (name.size() >= 2 && name[0] == 'd' && (n = std::atoi(name.c_str() + 1)) >= 2 && n <= 12 &&
             name == "d" + std::to_string(n)) {
    g.kind = SymmetryGroup::Kind::Discrete;
    cyclic(n);
    for (int k = 0; k < n; ++k) {
      const double phi = kPi * k / n;
      g.elements.push_back(rotationAbout(Vector3d(std::cos(phi), std::sin(phi), 0), kPi, center));
    }
  } else {
    return std::nullopt;
  }
  return g;
}

int SymmetryGroup::foldAbout(const Eigen::Vector3d& axis, double tol_deg) const {
  const Vector3d a = axis.normalized();
  if (kind == Kind::Spherical) return 0;
  if (kind == Kind::Continuous && std::abs(this->axis.dot(a)) > std::cos(tol_deg * kDeg)) return 0;
  int n = 0;
  for (const auto& S : elements) {
    const Eigen::AngleAxisd aa(S.linear());
    if (std::abs(aa.angle()) < 1e-6) {
      ++n;  // identity
      continue;
    }
    if (std::abs(aa.axis().dot(a)) > std::cos(tol_deg * kDeg)) ++n;
  }
  return n;
}

std::string SymmetryGroup::describe() const {
  std::ostringstream s;
  switch (kind) {
    case Kind::None: return "none (identity only)";
    case Kind::Spherical: return "spherical (every rotation about the centre)";
    case Kind::Continuous:
      s << "continuous about axis " << vec(axis) << (elements.size() > 1 ? ", with a 180-degree flip" : "");
      return s.str();
    case Kind::Discrete: {
      // The axis with the most rotations about it.
      int best = 1;
      Vector3d best_axis = Vector3d::UnitZ();
      for (const auto& S : elements) {
        const Eigen::AngleAxisd aa(S.linear());
        if (std::abs(aa.angle()) < 1e-6) continue;
        const int n = foldAbout(aa.axis());
        if (n > best) {
          best = n;
          best_axis = aa.axis();
        }
      }
      s << "discrete, " << elements.size() << " elements (at most " << best << "-fold, about " << vec(best_axis) << ")";
      return s.str();
    }
  }
  return "?";
}

double diameterOf(const Points3f& points) {
  double best = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j) best = std::max(best, double((points[i] - points[j]).squaredNorm()));
  return std::sqrt(best);
}

double addDistance(const Points3f& points, const Isometry3d& T_a, const Isometry3d& T_b) {
  if (points.empty()) return 0;
  double sum = 0;
  for (const auto& p : points) {
    const Vector3d q = p.cast<double>();
    sum += (T_a * q - T_b * q).norm();
  }
  return sum / static_cast<double>(points.size());
}

ObjectGeometry buildObjectGeometry(const std::string& name, const Points3f& model_points, const SymmetryParams& params) {
  ObjectGeometry g;
  g.name = name;
  Points3f finite;
  finite.reserve(model_points.size());
  for (const auto& p : model_points)
    if (p.allFinite()) finite.push_back(p);
  g.input_points = finite.size();
  if (finite.size() < 10)
    throw Error(ErrorCode::InvalidInput, "object '" + name + "': " + std::to_string(finite.size()) +
                                             " finite model points, need at least 10 for pose evaluation");
  const Aabb box = bounds(finite);
  const double diag = std::max(1e-6, static_cast<double>(box.size().norm()));

  // Reference points: a voxel grid fine enough to keep the shape, coarse enough for max_fine_points.
  double voxel = diag / 300.0;
  g.points = voxelFilter(finite, box.min, voxel);
  while (g.points.size() > static_cast<std::size_t>(params.max_fine_points)) {
    voxel *= 1.25;
    g.points = voxelFilter(finite, box.min, voxel);
  }
  // Outliers (sensor artefacts kept in the views) would set the diameter and, being isolated, win a voxel of
  // their own in every spread subset: drop points whose mean distance to their 8 nearest neighbours exceeds
  // three times the median of that distance (statistical outlier removal with a robust reference; regions seen
  // by one view only are sparser than overlaps, but not three times).
  {
    const KdTree3 raw(g.points);
    std::vector<double> mean_knn(g.points.size());
    for (std::size_t i = 0; i < g.points.size(); ++i) mean_knn[i] = raw.meanKnnDistance(g.points[i], 8, static_cast<int>(i));
    std::vector<double> sorted = mean_knn;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = 3 * sorted[sorted.size() / 2];
    Points3f kept;
    for (std::size_t i = 0; i < g.points.size(); ++i)
      if (mean_knn[i] <= limit) kept.push_back(g.points[i]);
    if (kept.size() >= 10 && kept.size() >= g.points.size() / 2) {
      g.outliers_removed = g.points.size() - kept.size();
      g.points = std::move(kept);
    }
  }
  const KdTree3 tree(g.points);
  std::uint64_t state = 0x5EED0BEC7ull;

  // A coarser, spread-out subset of the reference points (at most max_test_points) in a fixed pseudo-random
  // order, so that an early exit of a residual has seen the whole object.
  auto spreadSubset = [&](const Points3f& pts) {
    std::vector<std::uint32_t> subset(pts.size());
    std::iota(subset.begin(), subset.end(), 0u);
    double coarse = voxel;
    while (subset.size() > static_cast<std::size_t>(params.max_test_points)) {
      coarse *= 1.25;
      subset = voxelSubset(pts, box.min, coarse);
    }
    for (std::size_t i = subset.size(); i > 1; --i) std::swap(subset[i - 1], subset[splitmix(state) % i]);
    return subset;
  };
  const std::vector<std::uint32_t> subset = spreadSubset(g.points);
  for (auto i : subset) g.eval_points.push_back(g.points[i]);

  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : g.points) c += p.cast<double>();
  g.centroid = c / static_cast<double>(g.points.size());

  // Spacing: median distance of a test point to its nearest other reference point.
  std::vector<double> nn;
  nn.reserve(subset.size());
  for (auto i : subset) {
    const auto [j, d2] = tree.nearest(g.points[i], static_cast<int>(i));
    if (j >= 0) nn.push_back(std::sqrt(static_cast<double>(d2)));
  }
  std::nth_element(nn.begin(), nn.begin() + nn.size() / 2, nn.end());
  g.spacing = nn.empty() ? 0 : nn[nn.size() / 2];

  // Diameter: exact over the test points, then improved by farthest-point passes over the reference points.
  std::size_t ia = 0, ib = 0;
  double best = 0;
  for (std::size_t i = 0; i < g.eval_points.size(); ++i)
    for (std::size_t j = i + 1; j < g.eval_points.size(); ++j) {
      const double d2 = (g.eval_points[i] - g.eval_points[j]).squaredNorm();
      if (d2 > best) {
        best = d2;
        ia = subset[i];
        ib = subset[j];
      }
    }
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t* end : {&ia, &ib}) {
      std::size_t* other = end == &ia ? &ib : &ia;
      for (std::size_t k = 0; k < g.points.size(); ++k) {
        const double d2 = (g.points[k] - g.points[*other]).squaredNorm();
        if (d2 > best) {
          best = d2;
          *end = k;
        }
      }
    }
  g.diameter = std::sqrt(best);

  // Symmetry search on two disjoint halves of the reference points: test points from one half are compared
  // with the other half, so that the identity's residual measures what the sampling alone produces (about one
  // point spacing) and a transform is judged by what it adds to that.
  Points3f half_a, half_b;
  for (const auto& p : g.points) (splitmix(state) & 1 ? half_a : half_b).push_back(p);
  if (half_a.empty() || half_b.empty()) half_a = half_b = g.points;
  const KdTree3 tree_b(half_b);
  Points3f test;
  for (auto i : spreadSubset(half_a)) test.push_back(half_a[i]);
  double baseline = 0;
  for (const auto& p : test) baseline += std::sqrt(static_cast<double>(tree_b.nearest(p).second));
  baseline /= static_cast<double>(test.size());

  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : g.points) {
    const Eigen::Vector3d d = p.cast<double>() - g.centroid;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(g.points.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const double excess = std::min(std::max(params.excess_spacing_factor * g.spacing, params.excess_diameter_share * g.diameter),
                                 params.max_excess_diameter_share * g.diameter);
  g.symmetry = detectSymmetry(tree_b, test, g.centroid, eig.eigenvalues(), eig.eigenvectors(), baseline + excess,
                              g.diameter, params);
  g.symmetry.baseline = baseline;
  g.detected = g.symmetry;
  return g;
}

PoseError poseError(const ObjectGeometry& geometry, const Isometry3d& T_est, const Isometry3d& T_gt,
                    double add_threshold_share) {
  const Points3f& pts = geometry.eval_points.empty() ? geometry.points : geometry.eval_points;
  PoseError e;
  e.add_raw_m = addDistance(pts, T_est, T_gt);
  e.rre_raw_deg = rotationErrorDeg(T_est.linear(), T_gt.linear());
  e.rte_raw_m = translationError(T_est.translation(), T_gt.translation());
  e.add_threshold_m = add_threshold_share * geometry.diameter;

  const SymmetryGroup& sym = geometry.symmetry;
  double best = std::numeric_limits<double>::infinity();
  Isometry3d best_T = T_gt;
  auto tryEquivalent = [&](const Isometry3d& T_eq) {
    const double add = addDistance(pts, T_est, T_eq);
    if (add < best) {
      best = add;
      best_T = T_eq;
    }
    return add;
  };
  switch (sym.kind) {
    case SymmetryGroup::Kind::None:
    case SymmetryGroup::Kind::Discrete:
      for (const auto& S : sym.elements) tryEquivalent(T_gt * S);
      break;
    case SymmetryGroup::Kind::Continuous:
      for (const auto& D : sym.elements) {
        auto f = [&](double theta) { return addDistance(pts, T_est, T_gt * rotationAbout(sym.axis, theta, sym.center) * D); };
        double theta0 = 0, f0 = std::numeric_limits<double>::infinity();
        for (int k = 0; k < 72; ++k) {
          const double v = f(k * 5 * kDeg);
          if (v < f0) {
            f0 = v;
            theta0 = k * 5 * kDeg;
          }
        }
        const double theta = goldenMin(f, theta0 - 5 * kDeg, theta0 + 5 * kDeg, 40);
        tryEquivalent(T_gt * rotationAbout(sym.axis, theta0, sym.center) * D);
        tryEquivalent(T_gt * rotationAbout(sym.axis, theta, sym.center) * D);
      }
      break;
    case SymmetryGroup::Kind::Spherical: {
      tryEquivalent(T_gt);
      // The rotation about the centre that turns T_gt's orientation into T_est's.
      Isometry3d S = Isometry3d::Identity();
      S.linear() = T_gt.linear().transpose() * T_est.linear();
      S.translation() = sym.center - S.linear() * sym.center;
      tryEquivalent(T_gt * S);
      break;
    }
  }
  e.add_m = best;
  e.T_equivalent = best_T;
  e.rre_deg = rotationErrorDeg(T_est.linear(), best_T.linear());
  e.rte_m = translationError(T_est.translation(), best_T.translation());
  e.correct = e.add_m < e.add_threshold_m;
  return e;
}

}  // namespace objrec::eval
