// Seed 000 sections 3.3-3.4: the pose of a cylinder from a (masked) stereo cloud, by RANSAC, particle swarm
// optimisation or differential evolution, each with the weighted distance of eq. 6-8 and a least-squares
// refinement on its inliers. Eigen only (no PCL, no OpenCV): points in metres in the camera frame.
//
// Contracts of every fit: non-finite points (and points whose given normal is not finite) are dropped and
// counted; fewer than `min_points` finite points, normals of another count than the points, or parameters out of
// range are Error(InvalidInput) naming the problem. The same cloud, normals and parameters (seed included) give
// the same fit. Normals are needed by eq. 8 (w < 1), by RANSAC's samples and by PSO / DE's sample_init start;
// when the caller gives none they are estimated (PCA over normal_radius, oriented towards the camera centre),
// and that time is `ms_normals`, apart from `ms_fit`. Points whose needed normal is not finite are dropped too.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace objrec {

using Cloud3f = std::vector<Eigen::Vector3f>;

/// Seed 3.4: what the three cylinder fits share. The distance of a point p_i with normal n_i to a cylinder is eq. 8,
/// d = w d_E + (1 - w) d_N, with d_E the Euclidean distance to the surface [m] (eq. 6) and d_N the angle [rad]
/// between n_i and the radial direction of p_i (eq. 7); a point is an inlier when d < threshold. Every method
/// scores a candidate by the truncated sum of eq. 8 (MSAC: sum min(d_i, threshold), the seed's inlier count
/// with a slope inside the band) and is followed by a least-squares refinement of d_E on the inliers.
/// PCL's SACMODEL_CYLINDER uses the same sum with normal_distance_weight = 1 - w.
struct CylinderFitParams {
  double weight = 0.9;            ///< w of eq. 8, 0..1 (1 = Euclidean only: no normals needed; 0.9 = PCL tutorial's 0.1 normal weight)
  double threshold = 0.01;        ///< d_thr in eq. 8's units (w m + (1 - w) rad), > 0
  double normal_radius = 0.015;   ///< [m] PCA normals over this neighbourhood when the caller gives none
  double radius_min = 0.01;       ///< [m] smallest radius searched
  double radius_max = 0.2;        ///< [m] largest radius searched
  double radius_tolerance = 0.005;  ///< [m] with a known radius: the search window R +- this, and the check of the result
  int score_points = 2000;        ///< candidates are scored on this many points drawn once (seeded); 0 = all
  int min_points = 20;            ///< fewer finite points than this: Error(InvalidInput)
  int refine_rounds = 2;          ///< least-squares rounds, each on the inliers of the previous one; 0 = no refinement
  int refine_iterations = 10;     ///< Levenberg-Marquardt iterations per round, 1..1000
  int seed = 1;                   ///< random seed: the same cloud and seed give the same fit
  /// PSO and DE start from cylinders of random oriented point pairs (RANSAC's construction) instead of uniform
  /// draws in the search box: uniform starts found the pipe in few generated clouds at the default budget (README).
  bool sample_init = true;
};

/// Seed 3.4 RANSAC: two oriented points give a cylinder (axis along n_1 x n_2, through the meeting point of the
/// normal lines projected on the plane normal to it), the best-scoring one is kept.
struct CylinderRansacParams {
  int max_iterations = 1000;      ///< hypotheses at most, 1..1e6
  int min_iterations = 50;        ///< hypotheses at least (noisy normals make many all-inlier samples poor), 1..1e6
  double confidence = 0.999;      ///< stop once an all-inlier sample has been drawn with this probability, 0..1
};

/// Seed 3.4 particle swarm optimisation over (axis point, axis polar angle, azimuth, radius), inside the cloud's
/// box grown by radius_max; the budget is particles x iterations evaluations of the score.
struct CylinderPsoParams {
  int particles = 20;             ///< swarm size, 2..10000 (20 x 50: 1,020 evaluations, as DE's default)
  int iterations = 50;            ///< swarm updates, 1..100000
  double inertia = 0.7298;        ///< velocity kept per update (Clerc's constriction), 0..2
  double cognitive = 1.49618;     ///< pull towards a particle's own best, 0..5
  double social = 1.49618;        ///< pull towards the swarm's best, 0..5
};

/// Seed 3.4 differential evolution (DE/rand/1/bin) over the same parameters and box as the swarm; the budget is
/// population x generations evaluations of the score.
struct CylinderDeParams {
  int population = 20;            ///< members, 4..10000 (20 x 50: 1,020 evaluations, as PSO's default)
  int generations = 50;           ///< generations, 1..100000
  double differential = 0.6;      ///< F, the scale of the difference vector, 0..2
  double crossover = 0.9;         ///< CR, the share of coordinates taken from the mutant, 0..1
};

/// The stereo cylinder fits (seed 3.4), in the config file under `underwater.cylinder_fit`.
struct CylinderFitConfig {
  CylinderFitParams common;
  CylinderRansacParams ransac;
  CylinderPsoParams pso;
  CylinderDeParams de;
};


enum class CylinderMethod { Ransac, Pso, De };
const char* toString(CylinderMethod m);

/// A cylinder: the axis c(t) = point + t direction, and the radius (seed 3.4's 7 parameters).
struct Cylinder {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();         ///< [m] on the axis
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();    ///< unit
  double radius = 0;                                       ///< [m]
};

/// What a fit returns: the cylinder and how good it is.
struct CylinderFit {
  CylinderMethod method = CylinderMethod::Ransac;
  /// The axis point is the one nearest the inliers' centroid; the direction's sign points away from the camera
  /// centre (direction . point >= 0), so two fits of one cylinder compare directly.
  Cylinder cylinder;
  std::size_t points = 0;       ///< finite points fitted
  std::size_t dropped = 0;      ///< non-finite points (or normals) dropped
  std::size_t inliers = 0;      ///< points with eq. 8 below threshold, after refinement
  double inlier_share = 0;      ///< inliers / points
  double rms = 0;               ///< [m] RMS of d_E (eq. 6) over the inliers
  int iterations = 0;           ///< RANSAC hypotheses, PSO iterations or DE generations run
  long long evaluations = 0;    ///< candidate cylinders scored (the budget)
  double ms_fit = 0;            ///< [ms] search + refinement, one thread
  double ms_normals = 0;        ///< [ms] normal estimation when the fit had to estimate them, else 0
  std::optional<double> known_radius;  ///< [m] the radius it was told, when told
  bool radius_ok = true;        ///< with a known radius: |radius - known| <= radius_tolerance
  bool valid = false;           ///< a cylinder was found (and, with a known radius, radius_ok)
  std::string reason;           ///< why not valid
};

/// Eq. 6: | |d x (c_p - p)| / |d| - r |, in metres.
double euclideanDistance(const Cylinder& c, const Eigen::Vector3d& p);
/// Eq. 7: min(alpha, pi - alpha) [rad], alpha the angle between `n` and the radial vector proj(p, c).
double normalDistance(const Cylinder& c, const Eigen::Vector3d& p, const Eigen::Vector3d& n);
/// Eq. 8: w d_E + (1 - w) d_N.
double weightedDistance(const Cylinder& c, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double w);

/// Fits a cylinder to `points` (with `normals`, the same count, or empty) by `method`. `known_radius` [m]
/// (an enrolled primitive's) restricts the search to known +- radius_tolerance and is checked on the result.
CylinderFit fitCylinder(const Cloud3f& points, const Cloud3f& normals, CylinderMethod method, const CylinderFitConfig& config,
                        std::optional<double> known_radius = std::nullopt);

/// Fills the report every fit gives (fitCylinder's and fitCylinderPcl's): `found` moved to the axis point nearest the
/// inliers' centroid with its direction pointing away from the camera centre, then the inliers' count, their share of
/// the `fitted_points`, their RMS, validity and, when fit.known_radius is set, the check of the radius.
void reportCylinderFit(Cylinder found, const std::vector<Eigen::Vector3d>& inlier_points, std::size_t fitted_points,
                       const CylinderFitParams& common, CylinderFit& fit);

/// Throws Error(InvalidInput) for parameters out of their ranges (params.hpp), naming the field.
void validateCylinderFitConfig(const CylinderFitConfig& config);

/// The angle [rad, 0..pi/2] between two axes (lines: the directions' signs do not matter).
double axisAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
/// [m] distance from `at` projected on axis a, to axis b: how far apart two axes are near `at`.
double axisOffset(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& at);

// ---- Generated clouds with known truth (bench and tests) -----------------------------------------------------

/// A stereo camera looking at a pipe: what the generator draws from.
struct SyntheticCylinderParams {
  double radius_min = 0.04, radius_max = 0.06;      ///< [m]
  double distance_min = 1.0, distance_max = 2.0;    ///< [m] camera centre to the pipe's middle
  double length = 0.6;                              ///< [m] of the pipe around its middle
  double max_tilt_deg = 45;                         ///< axis out of the image plane by up to this [deg]
  int points = 20000;                               ///< surface points (before outliers)
  double focal_px = 800, baseline = 0.12;           ///< stereo rig: depth noise sigma_z = z^2 sigma_d / (f b)
  double disparity_sigma_px = 0.2;                  ///< [px] disparity noise
  double outlier_share = 0.1;                       ///< extra points: half uniform in the box, half behind the pipe
};

struct SyntheticCylinderCloud {
  Cloud3f points;      ///< surface points then outliers, camera frame
  Cylinder truth;      ///< point = the pipe's middle
  std::size_t surface_points = 0;
};

/// The visible half of a pipe as a camera sees it: surface points drawn with the density of pixels (foreshortened,
/// falling with z^2), moved along their rays by stereo depth noise, plus outliers. Deterministic in `seed`.
SyntheticCylinderCloud makeSyntheticCylinder(const SyntheticCylinderParams& p, unsigned seed);

}  // namespace objrec
