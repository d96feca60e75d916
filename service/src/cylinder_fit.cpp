// Seed 000 section 3.4: cylinder fits to a stereo cloud by RANSAC, PSO and DE with the distance of eq. 6-8, each
// refined by least squares on its inliers.
#include "objrec/cylinder_fit.hpp"

#include "objrec/error.hpp"
#include "objrec/features.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace objrec {

const char* toString(CylinderMethod m) {
  switch (m) {
    case CylinderMethod::Ransac: return "ransac";
    case CylinderMethod::Pso: return "pso";
    case CylinderMethod::De: return "de";
  }
  return "?";
}

double euclideanDistance(const Cylinder& c, const Eigen::Vector3d& p) {
  return std::abs(c.direction.cross(c.point - p).norm() / c.direction.norm() - c.radius);
}

double normalDistance(const Cylinder& c, const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  const Eigen::Vector3d d = c.direction;
  const Eigen::Vector3d proj = p - c.point - ((p.dot(d) - c.point.dot(d)) / d.squaredNorm()) * d;  // eq. 7
  const double denom = n.norm() * proj.norm();
  if (!(denom > 0)) return M_PI / 2;
  const double alpha = std::acos(std::clamp(n.dot(proj) / denom, -1.0, 1.0));
  return std::min(alpha, M_PI - alpha);
}

double weightedDistance(const Cylinder& c, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double w) {
  return w * euclideanDistance(c, p) + (1 - w) * normalDistance(c, p, n);  // eq. 8
}

double axisAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0));
}

double axisOffset(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& at) {
  const Eigen::Vector3d da = a.direction.normalized(), db = b.direction.normalized();
  const Eigen::Vector3d on_a = a.point + (at - a.point).dot(da) * da;
  const Eigen::Vector3d v = on_a - b.point;
  return (v - v.dot(db) * db).norm();
}

void validateCylinderFitConfig(const CylinderFitConfig& c) {
  auto bad = [](const std::string& key, const std::string& what) {
    throw Error(ErrorCode::InvalidInput, "cylinder fit: '" + key + "' " + what);
  };
  const auto& f = c.common;
  if (!(f.weight >= 0 && f.weight <= 1)) bad("weight", "must be in 0..1");
  if (!(f.threshold > 0)) bad("threshold", "must be > 0");
  if (!(f.normal_radius > 0)) bad("normal_radius", "must be > 0 m");
  if (!(f.radius_min >= 0 && f.radius_min < f.radius_max)) bad("radius_min", "must be >= 0 and below radius_max");
  if (!(f.radius_tolerance >= 0)) bad("radius_tolerance", "must be >= 0 m");
  if (f.score_points < 0) bad("score_points", "must be >= 0");
  if (f.min_points < 3) bad("min_points", "must be >= 3");
  if (f.refine_rounds < 0 || f.refine_iterations < 1) bad("refine_rounds/refine_iterations", "must be >= 0 / >= 1");
  if (c.ransac.max_iterations < 1 || c.ransac.min_iterations < 1) bad("ransac.max_iterations/min_iterations", "must be >= 1");
  if (!(c.ransac.confidence > 0 && c.ransac.confidence < 1)) bad("ransac.confidence", "must be in (0, 1)");
  if (c.pso.particles < 2 || c.pso.iterations < 1) bad("pso.particles/iterations", "must be >= 2 / >= 1");
  if (c.de.population < 4 || c.de.generations < 1) bad("de.population/generations", "must be >= 4 / >= 1");
  if (!(c.de.crossover >= 0 && c.de.crossover <= 1)) bad("de.crossover", "must be in 0..1");
}

namespace {

using Clock = std::chrono::steady_clock;
using Vec3 = Eigen::Vector3d;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// The finite points (and normals) as doubles.
struct Data {
  std::vector<Vec3> p, n;  // n empty when w == 1
  std::size_t size() const { return p.size(); }
};

// The searched model, with a unit direction.
struct Model {
  Vec3 point, dir;
  double r;
};

// acos on [0, 1] by Abramowitz & Stegun 4.4.45, within 7e-5 rad (0.004 degrees): the search evaluates eq. 7
// millions of times, and std::acos was most of its time.
inline double acosUnit(double x) {
  return std::sqrt(1 - x) * (1.5707288 + x * (-0.2121144 + x * (0.0742610 - 0.0187293 * x)));
}

// Scores a model over `idx` (empty = all points) by eq. 8 truncated at thr (MSAC); counts the inliers.
struct Scorer {
  const Data& data;
  double w, thr;

  // Eq. 8 for point i, or thr when it is clearly beyond it (the angle is only computed when it can matter).
  double distance(const Model& m, std::size_t i) const {
    const Vec3 v = data.p[i] - m.point;
    const Vec3 radial = v - v.dot(m.dir) * m.dir;  // proj(p_i, c) of eq. 7
    const double rho = radial.norm();
    const double de = std::abs(rho - m.r);          // eq. 6
    double d = w * de;
    if (d >= thr || w == 1) return d;
    if (!(rho > 0)) return thr;
    const double cosine = std::min(1.0, std::abs(data.n[i].dot(radial)) / rho);
    return d + (1 - w) * acosUnit(cosine);        // eq. 7-8: min(alpha, pi - alpha) = acos |cos alpha|
  }
  double score(const Model& m, const std::vector<std::uint32_t>& idx, std::size_t* inliers) const {
    double s = 0;
    std::size_t in = 0;
    for (std::uint32_t i : idx) {
      const double d = distance(m, i);
      if (d < thr) {
        s += d;
        ++in;
      } else {
        s += thr;
      }
    }
    if (inliers) *inliers = in;
    return s;
  }
};

void orthonormalBasis(const Vec3& d, Vec3& e1, Vec3& e2) {
  e1 = (std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(d).normalized();
  e2 = d.cross(e1);
}

// Seed 3.4 / PCL's construction from two oriented points: the axis is along n1 x n2 and passes where the two
// normal lines meet once projected on the plane normal to it; the radius is the mean distance of both points.
bool modelFromPair(const Vec3& p1, const Vec3& n1, const Vec3& p2, const Vec3& n2, Model& m) {
  Vec3 d = n1.cross(n2);
  const double s = d.norm();
  if (s < 1e-3) return false;  // parallel normals: no axis
  d /= s;
  const Vec3 q1 = p1 - p1.dot(d) * d, q2 = p2 - p2.dot(d) * d;
  const Vec3 b = q2 - q1;
  const double a11 = n1.dot(n1), a12 = -n1.dot(n2), a21 = n1.dot(n2), a22 = -n2.dot(n2);
  const double det = a11 * a22 - a12 * a21;
  if (std::abs(det) < 1e-12) return false;
  const double r1 = b.dot(n1), r2 = b.dot(n2);
  const double t1 = (r1 * a22 - a12 * r2) / det;
  m.point = q1 + t1 * n1;
  m.dir = d;
  m.r = 0.5 * ((q1 - m.point).norm() + (q2 - m.point).norm());
  return std::isfinite(m.r);
}

// Inliers of `m` over all points.
std::vector<std::uint32_t> inliersOf(const Scorer& sc, const Model& m) {
  std::vector<std::uint32_t> in;
  for (std::uint32_t i = 0; i < sc.data.size(); ++i)
    if (sc.distance(m, i) < sc.thr) in.push_back(i);
  return in;
}

// Levenberg-Marquardt on sum (|radial_i| - r)^2 (eq. 6 squared) over `in`: axis point moves in the plane normal
// to the axis, the direction by a tangent step, and the radius (unless fixed).
Model refine(const Data& data, const std::vector<std::uint32_t>& in, Model m, int iterations) {
  if (in.size() < 5) return m;
  // Start from the axis point nearest the inliers' centroid: the direction's step then turns about it.
  Vec3 c = Vec3::Zero();
  for (auto i : in) c += data.p[i];
  c /= double(in.size());
  m.point += (c - m.point).dot(m.dir) * m.dir;
  auto cost = [&](const Model& x) {
    double s = 0;
    for (auto i : in) {
      const Vec3 v = data.p[i] - x.point;
      const double e = (v - v.dot(x.dir) * x.dir).norm() - x.r;
      s += e * e;
    }
    return s;
  };
  double f = cost(m), lambda = 1e-3;
  for (int it = 0; it < iterations; ++it) {
    Vec3 e1, e2;
    orthonormalBasis(m.dir, e1, e2);
    Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
    for (auto i : in) {
      const Vec3 v = data.p[i] - m.point;
      const double t = v.dot(m.dir);
      const Vec3 radial = v - t * m.dir;
      const double rho = radial.norm();
      if (!(rho > 1e-12)) continue;
      const Vec3 u = radial / rho;
      Eigen::Matrix<double, 5, 1> J;
      J << -u.dot(e1), -u.dot(e2), -t * u.dot(e1), -t * u.dot(e2), -1;
      H += J * J.transpose();
      g += J * (rho - m.r);
    }
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 5, 1> step = A.ldlt().solve(-g);
      if (!step.allFinite()) break;
      Model n = m;
      n.point = m.point + step(0) * e1 + step(1) * e2;
      n.dir = (m.dir + step(2) * e1 + step(3) * e2).normalized();
      n.r = m.r + step(4);
      const double fn = cost(n);
      if (fn < f && n.r > 0) {
        const double gain = f - fn;
        m = n;
        f = fn;
        lambda = std::max(1e-9, lambda * 0.1);
        improved = true;
        if (gain < 1e-8 * f) return m;  // converged: the cost moves by less than 1e-8 of itself
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return m;
}

// The search box of PSO and DE: x = (axis point xyz, polar angle, azimuth, radius).
constexpr int kDim = 6;
using Vec6 = Eigen::Matrix<double, kDim, 1>;

Model decode(const Vec6& x) {
  Model m;
  m.point = x.head<3>();
  m.dir = Vec3(std::sin(x(3)) * std::cos(x(4)), std::sin(x(3)) * std::sin(x(4)), std::cos(x(3)));
  m.r = x(5);
  return m;
}

// The inverse of decode, with the axis point moved to the one nearest `centre` (inside the search box).
Vec6 encode(const Model& m, const Vec3& centre) {
  Vec3 d = m.dir.normalized();
  if (std::atan2(d.y(), d.x()) < 0) d = -d;  // azimuth in [0, pi]
  Vec6 x;
  x.head<3>() = m.point + (centre - m.point).dot(d) * d;
  x(3) = std::acos(std::clamp(d.z(), -1.0, 1.0));
  x(4) = std::atan2(d.y(), d.x());
  x(5) = m.r;
  return x;
}

struct Box {
  Vec6 lo, hi;
  Vec6 range() const { return hi - lo; }
  Vec6 clamp(const Vec6& x) const { return x.cwiseMax(lo).cwiseMin(hi); }
};

Box searchBox(const Data& data, double rmin, double rmax) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& p : data.p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Box b;
  b.lo << lo - Vec3::Constant(rmax), 0, 0, rmin;
  b.hi << hi + Vec3::Constant(rmax), M_PI, M_PI, rmax;
  return b;
}

double uniform(std::mt19937& rng) { return double(rng() >> 5) * (1.0 / 134217728.0); }  // [0, 1), same everywhere

Vec6 randomIn(const Box& b, std::mt19937& rng) {
  Vec6 x;
  for (int k = 0; k < kDim; ++k) x(k) = b.lo(k) + uniform(rng) * (b.hi(k) - b.lo(k));
  return x;
}

struct SearchOut {
  Model model;
  int iterations = 0;
  long long evaluations = 0;
  bool found = false;
};

SearchOut ransac(const Data& data, const Scorer& sc, const std::vector<std::uint32_t>& idx, const CylinderRansacParams& p,
                 double rmin, double rmax, std::mt19937& rng) {
  SearchOut out;
  double best = std::numeric_limits<double>::infinity();
  long long needed = p.max_iterations;
  const std::size_t n = data.size();
  const double log_fail = std::log(1 - p.confidence);
  for (int it = 0; it < p.max_iterations && (it < p.min_iterations || it < needed); ++it) {
    out.iterations = it + 1;
    const std::uint32_t i = rng() % n;
    std::uint32_t j = rng() % (n - 1);
    if (j >= i) ++j;
    Model m;
    if (!modelFromPair(data.p[i], data.n[i], data.p[j], data.n[j], m)) continue;
    if (m.r < rmin || m.r > rmax) continue;
    std::size_t in = 0;
    const double s = sc.score(m, idx, &in);
    ++out.evaluations;
    if (s < best) {
      best = s;
      out.model = m;
      out.found = true;
      const double eps = double(in) / double(idx.size());
      const double miss = 1 - eps * eps;  // a sample of two is all-inlier with probability eps^2
      needed = miss <= 0 ? 0 : miss >= 1 ? p.max_iterations : (long long)std::ceil(log_fail / std::log(miss));
    }
  }
  return out;
}

// The first population of PSO and DE: uniform in the box, or (sample_init) cylinders of random oriented point
// pairs by RANSAC's construction, clamped into the box (pairs that give none fall back to a uniform draw).
struct Initialiser {
  const Data& data;
  const Box& box;
  bool from_samples;
  Vec3 centre;
  double rmin, rmax;
  Vec6 operator()(std::mt19937& rng) const {
    if (from_samples) {
      const std::size_t n = data.size();
      for (int attempt = 0; attempt < 20; ++attempt) {
        const std::uint32_t i = rng() % n;
        std::uint32_t j = rng() % (n - 1);
        if (j >= i) ++j;
        Model m;
        if (modelFromPair(data.p[i], data.n[i], data.p[j], data.n[j], m) && m.r >= rmin && m.r <= rmax)
          return box.clamp(encode(m, centre));
      }
    }
    return randomIn(box, rng);
  }
};

SearchOut pso(const Scorer& sc, const std::vector<std::uint32_t>& idx, const Box& box, const Initialiser& init,
              const CylinderPsoParams& p, std::mt19937& rng) {
  SearchOut out;
  const int np = p.particles;
  const Vec6 vmax = 0.2 * box.range();
  std::vector<Vec6> x(np), v(np), best_x(np);
  std::vector<double> best_f(np);
  Vec6 g = Vec6::Zero();
  double gf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < np; ++i) {
    x[i] = init(rng);
    // Sampled particles start at rest (they already lie near surfaces of the cloud); uniform ones with a random velocity.
    for (int k = 0; k < kDim; ++k) v[i](k) = init.from_samples ? 0.0 : (uniform(rng) * 2 - 1) * vmax(k);
    best_x[i] = x[i];
    best_f[i] = sc.score(decode(x[i]), idx, nullptr);
    ++out.evaluations;
    if (best_f[i] < gf) {
      gf = best_f[i];
      g = x[i];
    }
  }
  for (int it = 0; it < p.iterations; ++it) {
    out.iterations = it + 1;
    for (int i = 0; i < np; ++i) {
      for (int k = 0; k < kDim; ++k) {
        const double r1 = uniform(rng), r2 = uniform(rng);
        v[i](k) = p.inertia * v[i](k) + p.cognitive * r1 * (best_x[i](k) - x[i](k)) + p.social * r2 * (g(k) - x[i](k));
        v[i](k) = std::clamp(v[i](k), -vmax(k), vmax(k));
      }
      x[i] = box.clamp(x[i] + v[i]);
      const double f = sc.score(decode(x[i]), idx, nullptr);
      ++out.evaluations;
      if (f < best_f[i]) {
        best_f[i] = f;
        best_x[i] = x[i];
        if (f < gf) {
          gf = f;
          g = x[i];
        }
      }
    }
  }
  out.model = decode(g);
  out.found = std::isfinite(gf);
  return out;
}

SearchOut differentialEvolution(const Scorer& sc, const std::vector<std::uint32_t>& idx, const Box& box, const Initialiser& init,
                                const CylinderDeParams& p, std::mt19937& rng) {
  SearchOut out;
  const int np = p.population;
  std::vector<Vec6> x(np);
  std::vector<double> f(np);
  for (int i = 0; i < np; ++i) {
    x[i] = init(rng);
    f[i] = sc.score(decode(x[i]), idx, nullptr);
    ++out.evaluations;
  }
  for (int gen = 0; gen < p.generations; ++gen) {
    out.iterations = gen + 1;
    for (int i = 0; i < np; ++i) {
      int a, b, c;
      do a = int(rng() % np); while (a == i);
      do b = int(rng() % np); while (b == i || b == a);
      do c = int(rng() % np); while (c == i || c == a || c == b);
      const int forced = int(rng() % kDim);
      Vec6 trial = x[i];
      for (int k = 0; k < kDim; ++k) {
        if (k != forced && uniform(rng) >= p.crossover) continue;
        double y = x[a](k) + p.differential * (x[b](k) - x[c](k));
        // Out of the box: halfway between the base vector and the bound it crossed.
        if (y < box.lo(k)) y = 0.5 * (x[a](k) + box.lo(k));
        if (y > box.hi(k)) y = 0.5 * (x[a](k) + box.hi(k));
        trial(k) = y;
      }
      const double ft = sc.score(decode(trial), idx, nullptr);
      ++out.evaluations;
      if (ft <= f[i]) {
        x[i] = trial;
        f[i] = ft;
      }
    }
  }
  const int best = int(std::min_element(f.begin(), f.end()) - f.begin());
  out.model = decode(x[best]);
  out.found = true;
  return out;
}

}  // namespace

void reportCylinderFit(Cylinder found, const std::vector<Eigen::Vector3d>& inlier_points, std::size_t fitted_points,
                       const CylinderFitParams& cp, CylinderFit& fit) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : inlier_points) c += p;
  if (!inlier_points.empty()) c /= double(inlier_points.size());
  found.point += (c - found.point).dot(found.direction) * found.direction;
  if (found.direction.dot(found.point) < 0) found.direction = -found.direction;
  fit.cylinder = found;
  fit.inliers = inlier_points.size();
  fit.inlier_share = double(inlier_points.size()) / double(fitted_points);
  double ss = 0;
  for (const auto& p : inlier_points) ss += std::pow(euclideanDistance(found, p), 2);
  fit.rms = inlier_points.empty() ? 0 : std::sqrt(ss / double(inlier_points.size()));
  fit.valid = inlier_points.size() >= std::size_t(cp.min_points);
  if (!fit.valid) fit.reason = "only " + std::to_string(inlier_points.size()) + " inliers";
  if (fit.known_radius) {
    fit.radius_ok = std::abs(found.radius - *fit.known_radius) <= cp.radius_tolerance;
    if (!fit.radius_ok && fit.valid) {
      fit.valid = false;
      fit.reason = "radius " + std::to_string(found.radius) + " m is not within " + std::to_string(cp.radius_tolerance) +
                   " m of the known " + std::to_string(*fit.known_radius) + " m";
    }
  }
}

CylinderFit fitCylinder(const Cloud3f& points, const Cloud3f& normals, CylinderMethod method, const CylinderFitConfig& config,
                        std::optional<double> known_radius) {
  validateCylinderFitConfig(config);
  const CylinderFitParams& cp = config.common;
  const char* who = "cylinder fit";
  if (points.empty()) throw Error(ErrorCode::InvalidInput, std::string(who) + ": the cloud is empty");
  if (!normals.empty() && normals.size() != points.size())
    throw Error(ErrorCode::InvalidInput, std::string(who) + ": " + std::to_string(normals.size()) + " normals for " +
                                             std::to_string(points.size()) + " points");
  if (known_radius && !(*known_radius > 0 && std::isfinite(*known_radius)))
    throw Error(ErrorCode::InvalidInput, std::string(who) + ": the known radius must be > 0 m (got " + std::to_string(*known_radius) + ")");

  CylinderFit fit;
  fit.method = method;
  fit.known_radius = known_radius;
  // Eq. 8 needs normals unless w = 1; RANSAC's two-point construction needs them anyway.
  const bool need_normals = cp.weight < 1 || method == CylinderMethod::Ransac || cp.sample_init;

  // Finite points; normals given, or estimated by PCA (oriented towards the camera centre) and timed apart.
  Cloud3f finite;
  finite.reserve(points.size());
  for (const auto& p : points)
    if (p.allFinite()) finite.push_back(p);
  Cloud3f est;
  if (need_normals && normals.empty() && finite.size() >= std::size_t(cp.min_points)) {
    const auto t0 = Clock::now();
    est = estimateNormals(finite, float(cp.normal_radius), Eigen::Vector3f::Zero());
    fit.ms_normals = msSince(t0);
  }
  Data data;
  data.p.reserve(finite.size());
  data.n.reserve(finite.size());
  for (std::size_t i = 0, k = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    const std::size_t j = k++;
    Eigen::Vector3f n = Eigen::Vector3f::Zero();
    if (need_normals) {
      n = normals.empty() ? (j < est.size() ? est[j] : Eigen::Vector3f::Constant(NAN)) : normals[i];
      if (!n.allFinite() || !(n.norm() > 0)) continue;
      n.normalize();
    }
    data.p.push_back(points[i].cast<double>());
    data.n.push_back(n.cast<double>());
  }
  fit.points = data.size();
  fit.dropped = points.size() - data.size();
  if (data.size() < std::size_t(cp.min_points))
    throw Error(ErrorCode::InvalidInput, std::string(who) + ": only " + std::to_string(data.size()) + " of " +
                                             std::to_string(points.size()) + " points are finite" +
                                             (need_normals && finite.size() >= std::size_t(cp.min_points) ? " with a normal" : "") +
                                             "; a fit needs at least " + std::to_string(cp.min_points));

  std::mt19937 rng(std::uint32_t(cp.seed));
  const auto t_search = Clock::now();
  // The scoring sample: score_points indices drawn once without replacement (partial Fisher-Yates).
  std::vector<std::uint32_t> all(data.size());
  std::iota(all.begin(), all.end(), 0u);
  std::vector<std::uint32_t> idx = all;
  if (cp.score_points > 0 && std::size_t(cp.score_points) < idx.size()) {
    for (std::size_t i = 0; i < std::size_t(cp.score_points); ++i) std::swap(idx[i], idx[i + rng() % (idx.size() - i)]);
    idx.resize(cp.score_points);
    std::sort(idx.begin(), idx.end());
  }
  double rmin = cp.radius_min, rmax = cp.radius_max;
  if (known_radius) {
    rmin = std::max(0.0, *known_radius - cp.radius_tolerance);
    rmax = *known_radius + cp.radius_tolerance;
  }
  const Scorer sc{data, cp.weight, cp.threshold};
  const Box box = searchBox(data, rmin, rmax);
  Vec3 centre = Vec3::Zero();
  for (const auto& p : data.p) centre += p;
  centre /= double(data.size());
  const Initialiser init{data, box, cp.sample_init, centre, rmin, rmax};
  SearchOut s;
  switch (method) {
    case CylinderMethod::Ransac: s = ransac(data, sc, idx, config.ransac, rmin, rmax, rng); break;
    case CylinderMethod::Pso: s = pso(sc, idx, box, init, config.pso, rng); break;
    case CylinderMethod::De: s = differentialEvolution(sc, idx, box, init, config.de, rng); break;
  }
  fit.iterations = s.iterations;
  fit.evaluations = s.evaluations;
  if (!s.found) {
    fit.ms_fit = msSince(t_search);
    fit.reason = "no candidate cylinder within the radius limits";
    return fit;
  }
  // Least squares on the inliers, round after round (each round's inliers by eq. 8 over every point).
  Model m = s.model;
  std::vector<std::uint32_t> in = inliersOf(sc, m);
  for (int round = 0; round < cp.refine_rounds; ++round) {
    const Model r = refine(data, in, m, cp.refine_iterations);
    // A round that leaves the radius limits (a few inliers on a flat patch fit any large cylinder) or loses half
    // the inliers ran off: keep the model before it.
    if (r.r < cp.radius_min || r.r > cp.radius_max) break;
    std::vector<std::uint32_t> rin = inliersOf(sc, r);
    if (rin.size() < in.size() / 2) break;
    m = r;
    in = std::move(rin);
  }
  fit.ms_fit = msSince(t_search);

  Cylinder found;
  found.point = m.point;
  found.direction = m.dir;
  found.radius = m.r;
  std::vector<Vec3> inlier_points;
  inlier_points.reserve(in.size());
  for (auto i : in) inlier_points.push_back(data.p[i]);
  reportCylinderFit(found, inlier_points, data.size(), cp, fit);
  return fit;
}

}  // namespace objrec
