#include "objrec/scansim/poses.hpp"

#include "objrec/error.hpp"

#include <cmath>

namespace objrec::scansim {

Eigen::Vector3f uniformDirection(Random& rng) {
  const double z = rng.uniform(-1.0, 1.0), phi = rng.uniform(0.0, 2 * M_PI);
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  return Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z).cast<float>();
}

Eigen::Quaternionf uniformRotation(Random& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(0.0, 2 * M_PI), u3 = rng.uniform(0.0, 2 * M_PI);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  Eigen::Quaterniond q(b * std::cos(u3), a * std::sin(u2), a * std::cos(u2), b * std::sin(u3));  // w, x, y, z
  return q.normalized().cast<float>();
}

std::vector<Eigen::Vector3f> spiralDirections(int n) {
  if (n < 1) throw Error(ErrorCode::InvalidInput, "need at least one view direction");
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    out.emplace_back(float(r * std::cos(golden * i)), float(r * std::sin(golden * i)), float(z));
  }
  return out;
}

Eigen::Isometry3f cameraAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, float roll) {
  const Eigen::Vector3f z = (target - eye).normalized();
  // x: horizontal (perpendicular to the object's z and the optical axis); along z's own axis take the object's x.
  Eigen::Vector3f x = z.cross(Eigen::Vector3f::UnitZ());
  if (x.norm() < 1e-3f) x = Eigen::Vector3f::UnitX() - z.x() * z;
  x.normalize();
  const Eigen::Vector3f y = z.cross(x);
  Eigen::Matrix3f R;
  R << x, y, z;
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = R * Eigen::AngleAxisf(roll, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  T.translation() = eye;
  return T;
}

Eigen::Isometry3f sampleQueryPose(const QueryPoseParams& p, const Camera& camera, Random& rng) {
  if (!(p.distance_min_m > 0 && p.distance_max_m >= p.distance_min_m))
    throw Error(ErrorCode::InvalidInput, "query distance range must satisfy 0 < min <= max");
  if (!(p.off_axis_fov >= 0 && p.off_axis_fov < 0.5f)) throw Error(ErrorCode::InvalidInput, "off-axis share must be in [0, 0.5)");
  const float distance = float(rng.uniform(p.distance_min_m, p.distance_max_m));
  const Eigen::Vector3f from = uniformDirection(rng);
  const float roll = float(rng.uniform(0.0, 2 * M_PI));
  const Eigen::Isometry3f T_object_camera = cameraAt(distance * from, Eigen::Vector3f::Zero(), roll);
  // The camera turns about its own centre: the object keeps its distance and the side it is seen from.
  const float ax = float(rng.uniform(-1.0, 1.0)) * p.off_axis_fov * camera.fovX();
  const float ay = float(rng.uniform(-1.0, 1.0)) * p.off_axis_fov * camera.fovY();
  const Eigen::Vector3f centre_dir = Eigen::Vector3f(std::tan(ax), std::tan(ay), 1.f).normalized();
  const Eigen::Matrix3f turn = Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), centre_dir).toRotationMatrix();
  Eigen::Isometry3f T_camera_object = T_object_camera.inverse();
  T_camera_object.linear() = turn * T_camera_object.linear();
  T_camera_object.translation() = turn * T_camera_object.translation();
  return T_camera_object;
}

}  // namespace objrec::scansim
