// Object geometry for pose evaluation: model points, diameter, automatically detected symmetries, and the
// symmetry-aware pose errors RRE, RTE and ADD (docs/dataset-format.md, "Pose error").
//
// Symmetry-aware ADD (as BOP's MSSD, with the mean instead of the maximum):
//   ADD_sym(T_est, T_gt) = min over symmetries S of  mean_{p in model} || T_est p - T_gt S p ||
// where S ranges over rigid transforms of the object frame with S * model ~ model. The pose is correct when
// ADD_sym < add_threshold_share * diameter (10 % by default). RRE and RTE are reported against the same
// minimising equivalent T_gt * S. This is NOT ADD-S (nearest model point instead of the same point), which
// accepts a compact object rotated by 150 degrees about its centre.
#pragma once

#include "objrec/cloud.hpp"

#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// How symmetries are searched for; the defaults suit voxel-filtered model views of table-top objects.
struct SymmetryParams {
  int max_fine_points = 20000;   ///< model points kept (voxel grid) as the reference set for nearest neighbours
  int max_test_points = 1500;    ///< points transformed when testing a candidate symmetry (subset of the above)
  int max_order = 12;            ///< rotations by 2*pi/n about each candidate axis, n = 2..max_order (powers by closure)
  double continuous_step_deg = 5;   ///< continuous symmetry: every multiple of this angle up to 180 must pass
  double ring_step_deg = 2;         ///< flip axes sampled in a plane when two principal moments are equal
  int sphere_axes = 400;            ///< candidate axes (half sphere) when all three principal moments are equal
  double degenerate_moment_ratio = 0.15;  ///< moments closer than this (relative) are treated as equal
  int max_refinements = 40;         ///< candidate symmetries refined at most (best screening residual first)
  /// Acceptance of a candidate S. The model points are split into two disjoint random halves A and B; the
  /// residual of S is the mean distance from S*p (p in a spread subset of A) to the nearest point of B. The
  /// identity's residual, `baseline`, is what the sampling alone produces (about one point spacing); S is a
  /// symmetry when
  ///   residual(S) <= tol = baseline + min(max(excess_spacing_factor * spacing, excess_diameter_share * diameter),
  ///                                       max_excess_diameter_share * diameter)
  /// and at most `far_share` of the points are farther than 2 tol (a distinctive feature on a small part of the
  /// surface, a handle, a knob, a hammer's claw, breaks the symmetry even when the mean is small). The elements
  /// accepted must form a group (powers and products verified too); the rest are dropped. Partially observed
  /// concave objects (a cup seen from a few sides) may lose a symmetry this way: erring on that side counts a
  /// flipped pose as wrong, never a wrong pose as right.
  double excess_spacing_factor = 0.25;
  double excess_diameter_share = 0.005;
  double max_excess_diameter_share = 0.02;
  double loose_diameter_share = 0.03;  ///< candidates within tol + this share of the diameter get refined
  double far_share = 0.02;
};

/// The symmetry group found for an object. Transforms act on the object frame (p -> S p).
struct SymmetryGroup {
  enum class Kind { None, Discrete, Continuous, Spherical };
  Kind kind = Kind::None;
  /// Discrete: every element (identity first). Continuous: the elements modulo rotation about the axis
  /// (identity, plus one 180-degree flip about a perpendicular axis when the object has one).
  std::vector<Eigen::Isometry3d> elements{Eigen::Isometry3d::Identity()};
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< Continuous: unit axis direction (object frame)
  Eigen::Vector3d center = Eigen::Vector3d::Zero(); ///< Continuous/Spherical: a point on the axis / the centre
  double tolerance = 0;   ///< [m] acceptance tolerance used (see SymmetryParams)
  double baseline = 0;    ///< [m] residual of the identity between the two halves of the model points

  /// Number of discrete elements (for Continuous: of the quotient, 1 or 2; Spherical: 1).
  std::size_t order() const { return elements.size(); }
  /// Number of elements (identity included) that are rotations about `axis` (either direction, within
  /// `tol_deg`): 4 for the long axis of a square-sectioned box. Continuous about `axis`: 0 (infinite).
  int foldAbout(const Eigen::Vector3d& axis, double tol_deg = 3.0) const;
  /// "none", "discrete, 8 elements (4 rotations about (0,0,1))", "continuous about (0,0,1) with flip", ...
  std::string describe() const;
};

/// Everything the evaluation needs to know about one object's shape.
struct ObjectGeometry {
  std::string name;
  Points3f points;          ///< reference points (voxel-filtered union of the model views, or the dataset's
                            ///< reference surface), object frame
  Points3f eval_points;     ///< subset used for ADD (<= max_test_points)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double diameter = 0;      ///< [m] largest distance between two model points (exact on the reference points)
  double spacing = 0;       ///< [m] median nearest-neighbour distance of the reference points
  std::size_t input_points = 0;  ///< finite points before filtering
  std::size_t outliers_removed = 0;  ///< reference points dropped as isolated (sensor outliers, flying pixels)
  SymmetryGroup symmetry;   ///< what pose errors use: `detected`, or the dataset's hint when it gives one
  SymmetryGroup detected;   ///< found from the model points
  std::string symmetry_source = "detected";  ///< "detected" or "dataset.json"
  std::string symmetry_hint;                 ///< the dataset's class name, when it gives one
  /// Where `points` came from: "model views", or "reference/<name>.pcd" (a dataset's true surface of the object,
  /// as objrec-scansim writes it; sensor artefacts in the views then set neither diameter nor symmetry).
  std::string points_source = "model views";
};

/// A symmetry group from a class name, as tests/datagen writes them in dataset.json
/// ({"objects": {"<name>": {"symmetry": "<class>"}}}), about `center` (datagen: the bounding-box centre, i.e. the
/// object frame's origin, z up): "none", "cN_z" (N-fold about z, N <= 12), "dN" (N-fold about z and N flips about
/// horizontal axes; "d2" = the three flips of a box), "revolution_z", "revolution_z+flip", "octahedral" (the 24
/// rotations of a cube), "sphere". nullopt for anything else ("unknown" for real meshes).
std::optional<SymmetryGroup> symmetryFromName(const std::string& name,
                                              const Eigen::Vector3d& center = Eigen::Vector3d::Zero());

/// Builds an object's geometry from its model points (object frame): filters, measures and detects symmetries.
/// Throws Error(InvalidInput) when fewer than 10 finite points remain.
ObjectGeometry buildObjectGeometry(const std::string& name, const Points3f& model_points,
                                   const SymmetryParams& params = {});

/// Largest distance between two points: exact over `points` (O(n^2), meant for <= a few thousand points).
double diameterOf(const Points3f& points);

/// Mean over `points` of || T_a p - T_b p || (plain ADD, no symmetry).
double addDistance(const Points3f& points, const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b);

/// Pose error of an estimate against the ground truth, symmetry-aware.
struct PoseError {
  double rre_deg = 0;    ///< rotation error [deg] against the closest symmetric equivalent of T_gt
  double rte_m = 0;      ///< translation error [m] against the same equivalent
  double add_m = 0;      ///< symmetry-aware ADD [m]
  double rre_raw_deg = 0;   ///< against T_gt as labelled (no symmetry)
  double rte_raw_m = 0;
  double add_raw_m = 0;
  double add_threshold_m = 0;  ///< add_threshold_share * diameter
  bool correct = false;        ///< add_m < add_threshold_m
  Eigen::Isometry3d T_equivalent = Eigen::Isometry3d::Identity();  ///< T_gt * S for the minimising S
};

/// Symmetry-aware pose error; `add_threshold_share` is the share of the diameter below which ADD is correct.
PoseError poseError(const ObjectGeometry& geometry, const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_gt,
                    double add_threshold_share = 0.1);

}  // namespace objrec::eval
