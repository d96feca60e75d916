// Camera poses of objrec-scansim: viewing directions over the whole sphere (uniform for queries, a deterministic
// spiral turned by a per-object rotation for model views), random roll, the object off the optical axis.
#pragma once

#include "objrec/scansim/random.hpp"
#include "objrec/scansim/raycaster.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace objrec::scansim {

/// A unit vector uniform on the sphere.
Eigen::Vector3f uniformDirection(Random& rng);

/// A rotation uniform over SO(3) (Shoemake's method).
Eigen::Quaternionf uniformRotation(Random& rng);

/// n unit directions spread evenly over the whole sphere: the spherical spiral z_i = 1 - (2 i + 1) / n with the
/// azimuth advancing by the golden angle (deterministic).
std::vector<Eigen::Vector3f> spiralDirections(int n);

/// T_object_camera of a camera at `eye` (object frame) whose optical axis (+z) points at `target`, turned by
/// `roll` [rad] about that axis (roll 0: the camera's x axis is horizontal in the object's x-y plane).
Eigen::Isometry3f cameraAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, float roll);

struct QueryPoseParams {
  float distance_min_m = 0.4f, distance_max_m = 1.2f;  ///< camera centre to object centre, uniform
  float off_axis_fov = 0.15f;  ///< the object centre is off the optical axis by up to this share of the field of view
};

/// T_camera_object of a query: the camera at a uniform distance, in a direction uniform over the sphere around
/// the object, with uniform roll, then turned about its own centre so that the object centre lies off the optical
/// axis by up to `off_axis_fov` of the horizontal and vertical fields of view.
Eigen::Isometry3f sampleQueryPose(const QueryPoseParams& p, const Camera& camera, Random& rng);

}  // namespace objrec::scansim
