#include "objrec/pose.hpp"

#include "objrec/error.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace objrec {

Eigen::Isometry3d toIsometry(const PoseTQ& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pose.q.normalized().toRotationMatrix();
  T.translation() = pose.t;
  return T;
}

PoseTQ toPoseTQ(const Eigen::Isometry3d& T) {
  PoseTQ pose;
  pose.t = T.translation();
  pose.q = Eigen::Quaterniond(T.rotation()).normalized();
  if (pose.q.w() < 0) pose.q.coeffs() *= -1.0;  // one canonical sign, so outputs compare run to run
  return pose;
}

Eigen::Isometry3d rotationAbout(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& point) {
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  S.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  S.translation() = point - S.linear() * point;
  return S;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> rotationAxisOf(const Eigen::Isometry3d& S, const Eigen::Vector3d& near) {
  const Eigen::AngleAxisd aa(S.linear());
  const Eigen::Vector3d axis = aa.axis().normalized();
  // Points x with S x = x up to a slide along the axis: (I - R) x = t in the least-squares sense.
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() - S.linear();
  const Eigen::Vector3d x = A.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(S.translation());
  return {axis, x + axis * axis.dot(near - x)};
}

double rotationErrorDeg(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt) {
  const double c = std::clamp(((R_est.transpose() * R_gt).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

double translationError(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt) { return (t_est - t_gt).norm(); }

Eigen::Isometry3d parseTransform(const std::string& text) {
  std::vector<double> v;
  std::string item;
  std::stringstream ss(text);
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (item.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw Error(ErrorCode::Config, "transform '" + text + "': '" + item + "' is not a number");
    }
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (v.size() == 7) {
    PoseTQ p;
    p.t = {v[0], v[1], v[2]};
    p.q = Eigen::Quaterniond(v[6], v[3], v[4], v[5]);
    if (p.q.norm() < 1e-9) throw Error(ErrorCode::Config, "transform '" + text + "': zero quaternion");
    return toIsometry(p);
  }
  if (v.size() == 16) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[r * 4 + c];
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
      throw Error(ErrorCode::Config, "transform '" + text + "': the 3x3 block is not a rotation");
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
  }
  throw Error(ErrorCode::Config, "transform '" + text + "': expected 7 numbers (tx,ty,tz,qx,qy,qz,qw) or 16 (4x4 row-major), got " +
                                     std::to_string(v.size()));
}

}  // namespace objrec
