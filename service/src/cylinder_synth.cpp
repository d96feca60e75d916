// Generated stereo clouds of a pipe with known truth (makeSyntheticCylinder), for the cylinder-fit bench and tests.
#include "objrec/cylinder_fit.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace objrec {

namespace {

using Vec3 = Eigen::Vector3d;

// Portable draws (the standard distributions differ between libraries): [0, 1) and N(0, 1).
struct Draw {
  std::mt19937 rng;
  double uniform() { return double(rng() >> 5) * (1.0 / 134217728.0); }
  double between(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
  }
};

}  // namespace

SyntheticCylinderCloud makeSyntheticCylinder(const SyntheticCylinderParams& p, unsigned seed) {
  Draw g{std::mt19937(seed)};
  SyntheticCylinderCloud out;
  const double r = g.between(p.radius_min, p.radius_max), D = g.between(p.distance_min, p.distance_max);
  // The pipe's middle on a ray within the central 400 x 300 px of a 640 x 480 image.
  const Vec3 ray = Vec3(g.between(-200, 200) / p.focal_px, g.between(-150, 150) / p.focal_px, 1).normalized();
  const Vec3 c = D * ray;
  // Axis: a direction in the plane normal to the ray, turned out of it (towards the ray) by up to max_tilt.
  Vec3 a1 = Vec3::UnitY().cross(ray).normalized(), a2 = ray.cross(a1);
  const double psi = g.between(0, M_PI), tilt = g.between(-p.max_tilt_deg, p.max_tilt_deg) * M_PI / 180;
  const Vec3 inplane = std::cos(psi) * a1 + std::sin(psi) * a2;
  const Vec3 d = (std::cos(tilt) * inplane + std::sin(tilt) * ray).normalized();
  out.truth = {c, d, r};
  Vec3 e1 = (std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(d).normalized(), e2 = d.cross(e1);
  const double z_near = std::max(0.1, c.z() - 0.5 * p.length - r);
  // Visible surface with the density of pixels: accepted with the foreshortening cos and (z_near / z)^2.
  const double sigma_scale = p.disparity_sigma_px / (p.focal_px * p.baseline);
  long long guard = 0;
  while (int(out.points.size()) < p.points && ++guard < 1000LL * p.points) {
    const double t = g.between(-0.5 * p.length, 0.5 * p.length), th = g.between(0, 2 * M_PI);
    const Vec3 normal = std::cos(th) * e1 + std::sin(th) * e2;
    const Vec3 q = c + t * d + r * normal;
    const double facing = -normal.dot(q) / q.norm();
    if (facing <= 0) continue;
    if (g.uniform() > facing * std::pow(z_near / q.z(), 2)) continue;
    const double sz = q.z() * q.z() * sigma_scale;  // stereo: sigma_z = z^2 sigma_d / (f b)
    out.points.push_back((q * ((q.z() + sz * g.normal()) / q.z())).cast<float>());
  }
  out.surface_points = out.points.size();
  // Outliers: half uniform in the pipe's box grown by 5 cm, half the background behind it seen through the mask.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (const auto& q : out.points) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  lo.array() -= 0.05f;
  hi.array() += 0.05f;
  const int outliers = int(std::lround(p.outlier_share * double(out.surface_points)));
  for (int i = 0; i < outliers && out.surface_points > 0; ++i) {
    if (i % 2 == 0) {
      out.points.emplace_back(float(g.between(lo.x(), hi.x())), float(g.between(lo.y(), hi.y())), float(g.between(lo.z(), hi.z())));
    } else {
      const Eigen::Vector3f q = out.points[g.rng() % out.surface_points];
      out.points.push_back(q * float((q.z() + g.between(0.1, 0.5)) / q.z()));
    }
  }
  return out;
}

}  // namespace objrec
