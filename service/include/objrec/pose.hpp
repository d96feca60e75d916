// Rigid-pose helpers shared by the pipeline, the tools and the evaluation. Transforms are named by frames:
// T_a_b maps points in frame b to frame a (p_a = T_a_b * p_b).
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <string>
#include <utility>

namespace objrec {

/// Pose as written in datasets and results: translation [m] and unit quaternion (x, y, z, w).
struct PoseTQ {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

Eigen::Isometry3d toIsometry(const PoseTQ& pose);
PoseTQ toPoseTQ(const Eigen::Isometry3d& T);

/// Relative rotation error in degrees: arccos((trace(R_est^T R_gt) - 1) / 2).
double rotationErrorDeg(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt);
/// Relative translation error in metres.
double translationError(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt);

/// The turn by `angle` [rad] about the line through `point` along `axis` (need not be unit).
Eigen::Isometry3d rotationAbout(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& point);
/// The screw axis of a rigid motion S that turns: its unit direction, and the point on it nearest `near`.
std::pair<Eigen::Vector3d, Eigen::Vector3d> rotationAxisOf(const Eigen::Isometry3d& S, const Eigen::Vector3d& near);

/// Parses "a,b,c,..." of 16 numbers (row-major 4x4) or 7 numbers (tx,ty,tz,qx,qy,qz,qw); throws Error(Config).
Eigen::Isometry3d parseTransform(const std::string& text);

}  // namespace objrec
