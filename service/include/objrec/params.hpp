// One parameter struct per pipeline stage, with in-class defaults. The service, the CLI tools and the tests fill
// the same structs from one YAML file (config.hpp); `objrec-eval print-config` prints every field with its unit,
// valid range and meaning (the table in config.cpp is the single place where those are written down).
//
// Defaults come from the seed papers where they give one (paper 003: statistical outlier removal, FPFH radius
// sets of Table III, RANSAC initial alignment, ICP, fitness of eq. 1) and from the benchmark in README.md where
// they do not.
#pragma once

#include "objrec/cloud_io.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace objrec {

/// Scene -> object clusters (paper 003 section III, plus plane removal and clustering for multi-object scenes).
struct PreprocessParams {
  bool use_world_transform = false;  ///< apply T_world_sensor before cropping
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  bool crop_enabled = false;  ///< keep only points inside [crop_min, crop_max] (world frame when transformed)
  Eigen::Vector3f crop_min{-10.f, -10.f, -10.f};  ///< [m]
  Eigen::Vector3f crop_max{10.f, 10.f, 10.f};     ///< [m]
  /// Points whose sensor confidence (PointCloud::confidence, in [0, 1]) is below this are dropped first; a cloud
  /// without confidence keeps every point, and 0 keeps every point of any cloud. Stereo with objrec's census
  /// matcher: filled-in pixels carry 0, so any threshold drops them. 0.02 was best of {0, 0.02, 0.1, 0.2, 0.3} on the
  /// tune set of objrec-bench-stereo-recognise (48 table-top scenes; accurate: accepted as right 71.6 -> 91.4 %,
  /// fast 43.2 -> 54.3 %); on the report set accurate 70.8 -> 91.7 %, fast 54.2 -> 52.8 % (docs/stereo.md).
  float min_point_confidence = 0.02f;
  float voxel_size = 0.004f;    ///< [m] scene downsampling before outlier removal, (0.0005, 0.05]
  int outlier_mean_k = 20;      ///< neighbours of statistical outlier removal; 0 disables it
  float outlier_stddev = 2.0f;  ///< SOR: drop points whose mean neighbour distance exceeds mean + k*stddev
  /// ... or this multiple of its median (0 = that test only): veils of mixed pixels behind an edge, a tenth of a
  /// close cluster, widen the deviation until many of them pass the first test. 3 on the tuning sets (benchmark,
  /// wide; stereo and turbid2; none and 30-40 % occlusion): accepted as the right object 78.7 -> 80.8 % on average
  /// (turbid +2.6 to +7.7 points, clean stereo -1.2 to +0.6), unknown rejection 96.9 -> 95.4 %.
  float outlier_median_ratio = 3.f;
  bool remove_plane = true;     ///< remove the dominant plane (a table) before clustering
  float plane_distance = 0.007f;      ///< [m] plane inlier distance (a 6 mm spanner flat on a table must stay above it)
  float plane_min_share = 0.15f;      ///< the plane is removed only if it holds at least this share of points...
  float plane_min_extent = 0.4f;      ///< [m] ...and spans this in both directions (a box face is not a table)
  /// Veils: mixed pixels between an edge and what lies behind it line up along the viewing rays. Points whose
  /// normal makes |cos| below this with their ray are removed before clustering (PCL's ShadowPoints test;
  /// 0.1 = within 6 degrees of perpendicular); 0 keeps them. Off by default: on the generated tuning sets 0.1 cost
  /// 0.6 points of identity (1.4 at 30-40 % occlusion) and gained nothing under turbid noise.
  float veil_cos = 0.f;
  /// Noisy surfaces: when the scene's depth noise (sigma, measured along the rays) exceeds smooth_min_noise,
  /// every point is moved along its ray onto the plane of its smooth_neighbours nearest neighbours in the image
  /// (no farther than smooth_max_radius), which divides the noise by about their square root. A turbid-water or
  /// long-range cloud is then a surface, not a slab, to describe and verify. smooth_min_noise 0 = never. Thin
  /// parts (a screwdriver's shaft) lose detail, hence the threshold: the stereo benchmark's 2-3 mm stay as they are.
  float smooth_min_noise = 0.004f;    ///< [m]
  int smooth_neighbours = 32;
  float smooth_max_radius = 0.03f;    ///< [m]
  float cluster_tolerance = 0.02f;    ///< [m] Euclidean clustering distance, > voxel_size
  int cluster_min_points = 60;        ///< smaller clusters are noise
  int cluster_max_points = 500000;
  int max_clusters = 16;              ///< largest clusters kept, the rest are reported as dropped
};

/// Local features of clusters and model views (paper 003 Algorithm 1, lines 5-6).
struct FeatureParams {
  float voxel_size = 0.004f;         ///< [m] resolution of model views and of clusters, (0.0005, 0.05]
  float normal_radius = 0.012f;      ///< [m] normal estimation radius, >= 2 * voxel_size
  float keypoint_spacing = 0.008f;   ///< [m] FPFH is computed at keypoints this far apart (>= voxel_size)
  float fpfh_surface_voxel = 0.008f; ///< [m] FPFH runs on the surface voxel-filtered to this (>= voxel_size)
  int max_cluster_keypoints = 200;   ///< a cluster keeps this many keypoints, the most distinctive of twice as many
  int fpfh_max_neighbours = 48;      ///< neighbours per SPFH at most (dense neighbourhoods are thinned evenly)
  /// [m] FPFH radius set (paper 003 Table III; its test05 used 5 and 15 mm at a finer resolution). On the
  /// benchmark one radius of 20 mm with 4 views per object beat {15, 25} mm with 2 views per object at half the
  /// RANSAC cost (README, "Tuning").
  std::vector<float> fpfh_radii{0.02f};
  /// [m] scene points within the largest model's diameter of a cluster, but no farther than this, may hold parts of
  /// its object (RANSAC and ICP count them); it bounds the work when one enrolled object is very large.
  float max_context = 0.5f;
};

/// Candidate selection before RANSAC: a global descriptor per view, searched with FLANN, plus size checks.
struct ShortlistParams {
  bool enabled = true;      ///< false: every view is a candidate (the seed's exhaustive Algorithm 2 loop)
  int max_objects = 5;      ///< objects whose views go on to RANSAC (nearest by their best view)
  int views_per_object = 4; ///< nearest views of each of those objects
  /// A cluster whose answer is rejected is aligned once more against this many nearest views of each shortlisted
  /// object, with other random streams; the second answer replaces the first only when it is accepted. 0 = no
  /// second try.
  int retry_views_per_object = 0;
  /// The objects with the most votes of the cluster's local features, which join the shortlist when the global
  /// descriptor did not pick them: each cluster keypoint votes once for every object among its vote_neighbours
  /// nearest model keypoints (first FPFH radius). A global descriptor changes when part of the object is
  /// missing; local features away from the missing part do not. 0 = no votes.
  int vote_objects = 2;
  int vote_neighbours = 8;  ///< model keypoints (over every view) a cluster keypoint votes with
  /// Keypoints of each view that vote, evenly spread (0 = all): every view then has the same say, whatever its
  /// size, and a 1,000-view database keeps its vote index small.
  int vote_view_keypoints = 200;
  bool vote_approximate = true;  ///< FLANN's hierarchical k-means tree for the votes (else nanoflann, exact)
  int vote_checks = 64;          ///< leaves the k-means tree visits per cluster keypoint
  float size_margin = 0.25f;  ///< a cluster may exceed an object's extent by this share before it is ruled out
  /// The cluster's extent is measured between the extent_trim and 1 - extent_trim quantiles along each principal
  /// axis: backscatter in front of an object, or a veil of mixed pixels behind its edge, does not stretch it.
  float extent_trim = 0.02f;
};

/// RANSAC initial alignment from FPFH correspondences with pre-rejection (paper 003 Algorithm 1 line 7).
struct RansacParams {
  int max_iterations = 3000;     ///< hypotheses per (view, radius)
  int retry_iterations = 0;      ///< hypotheses per (view, radius) of the second try (shortlist.retry_views_per_object); 0 = max_iterations
  /// Until confidence: stop once a sample of two right correspondences would have been drawn with this
  /// probability, judged from the share of cluster keypoints whose matches agree with the best hypothesis (each
  /// keypoint's right match one of its feature_neighbours); max_iterations stays the cap. 0 = the fixed budget.
  float confidence = 0.f;
  int feature_neighbours = 3;    ///< each cluster feature is matched to this many nearest model features
  bool sample_with_normals = true;  ///< 2 oriented correspondences per sample (else 3 points, as PCL/paper 003)
  float normal_tolerance_deg = 15.f;  ///< pre-rejection: pair angles must agree within this
  float edge_similarity = 0.9f;  ///< pre-rejection: sampled distances must have ratios above this
  float inlier_distance = 0.008f;  ///< [m] a transformed cluster point within this of the model is an inlier
  float stop_inlier_fraction = 0.8f;  ///< stop early once this share of scored cluster points are inliers
  int score_points = 200;        ///< cluster points used to score a hypothesis (the full cluster for ICP)
  std::uint64_t seed = 20240917; ///< random seed; each (cluster, view, radius) gets its own stream from it
};

/// ICP refinement (paper 003 Algorithm 1 line 12), point-to-plane against the object's fused model.
struct IcpParams {
  int max_iterations = 30;     ///< iterations of the final ICP
  float max_correspondence_distance = 0.01f;  ///< [m] pairs farther apart are ignored
  float convergence_translation = 1e-5f;       ///< [m] stop when an update moves less than this...
  float convergence_rotation_deg = 0.01f;     ///< ...and rotates less than this
  int max_points = 600;        ///< cluster points used (evenly subsampled) to refine the winning hypothesis
  int screening_points = 250;  ///< ... and to screen all hypotheses before the decision
  int screening_iterations = 12;  ///< iterations of the screening ICP
  int refine_candidates = 3;   ///< objects (best by RANSAC score) whose hypotheses are refined and verified
  int hypotheses_per_object = 2;  ///< distinct RANSAC poses refined per object (a flipped twin often ties)
  /// Two RANSAC poses of one object are the same pose when they differ by less than this rotation and this
  /// translation: the second is not refined.
  float distinct_rotation_deg = 10.f;
  float distinct_translation = 0.01f;  ///< [m]
};

/// Alternative poses from an object's own near-symmetries. A partial view of a mug with its handle hidden, or of a
/// spanner seen edge-on, fits a turned or flipped pose almost as well as the true one, and RANSAC may find only
/// the wrong one. When the library is built, each object's near-symmetries are found by registering its fused
/// model to itself; the winning pose is then screened under each, and the best replaces it when it scores higher.
struct AlternativeParams {
  bool enabled = true;
  float min_overlap = 0.5f;   ///< share of the model a rotation maps onto the model, for it to be a near-symmetry
  float max_overlap = 0.97f;  ///< at or above this it is an exact symmetry (the can's axis): every pose scores alike
  int max_per_object = 4;     ///< near-symmetries kept per object, most overlapping first (more did not help)
  /// Candidate near-symmetries are turns by multiples of this about the model's principal axes (rounded to divide
  /// the full turn), each refined by the model's ICP against itself. 60 misses the quarter turns of a near-cube
  /// unless the ICP slides there from 60 or 120.
  float turn_step_deg = 60.f;
  /// Also turn about the three directions the model's surface normals gather along (a box's faces): a near-cube's
  /// principal moments are nearly equal, so its principal axes need not follow its faces.
  bool normal_axes = false;
  /// Two near-symmetries closer than this rotation and translation [m] are one (the other is dropped).
  float distinct_rotation_deg = 15.f;
  float distinct_translation = 0.01f;
  float margin = 0.005f;      ///< an alternative replaces the winner only when its score is higher by this much
  /// A near-symmetry's axis is a near-revolution axis when every twelfth of a turn about it maps at least this
  /// share of the model onto itself (a mug's body: 0.85; a hammer's handle or a box's face: under 0.75).
  float revolution_min_overlap = 0.8f;
  /// Objects with a near-revolution axis (ObjectModel::near_revolution, found only when `enabled`): the winning
  /// pose is turned about it in steps of about this many degrees (rounded to divide the full turn) and each turn
  /// verified; 0 turns the sweep off, else at least 1.
  float sweep_step_deg = 20.f;
  /// Turns scoring within this of the best fit equally well (the handle is hidden somewhere behind the body); the
  /// answer is the middle of that arc, the turn least wrong wherever the handle is. An arc away from the winning
  /// pose replaces it only when it scores `margin` higher, as a twin does.
  float sweep_tolerance = 0.005f;
};

/// Which number decides against the threshold: the seed's fitness, coverage, their combination, or the
/// calibrated probability of the acceptance model (AcceptanceParams).
enum class ScoreKind { Fitness, Coverage, Combined, Calibrated };

/// Fitness (paper 003 eq. 1) and the two-sided verification, and the decision.
struct ScoringParams {
  float inlier_distance = 0.005f;  ///< [m] delta_th of eq. 1: a cluster point is explained within this distance
  float visibility_cell_voxels = 1.5f;  ///< z-buffer cell for "model surface seen from the sensor", in voxels at the cluster's range
  /// The calibrated acceptance model decides by default: on held-out sensors and objects (README, "Figures") it
  /// accepts more occluded known objects than the combined score at 0.8 did, which rejected most of them.
  ScoreKind decide_by = ScoreKind::Calibrated;
  /// w of combined = fitness^(1-w) * coverage^w. Coverage falls with occlusion (the hidden part of the model
  /// is unexplained) while fitness does not, so it weighs less: 1/3 keeps 30-40 % occluded objects at 89 %
  /// true positives where sqrt(fitness * coverage) kept 63 %, with the same unknown rejection (benchmark preset).
  float coverage_weight = 1.0f / 3.0f;
  /// Between objects, visible model surface in a direction where the sensor returned nothing (occluded by
  /// something that left no points, dropped out, cut by the crop) counts this much against a model, where
  /// surface that the sensor saw past counts 1. Occlusion then does not hand the cluster to a wrong object whose
  /// surface it happens to cover better (a drill with its handle hidden is not a bottle). The winner is still
  /// accepted by its decision score. On the benchmark 0.25 names 93.2 % of 30-40 % occluded objects right where 1
  /// (the decision score) names 87.9 %, with the same unknown rejection; 0 drops identity without occlusion to
  /// 97.1 % (a cluster fits inside a large model whose surface beyond it has no return). Weighing fitness more
  /// instead (fitness^0.9 * coverage^0.1) did as well under occlusion but took books in table-top scenes for the
  /// cereal box their clusters fit inside.
  float unobserved_weight = 0.25f;
  /// Below this the cluster is "unknown", [0, 1]. For calibrated, the probability at which 97 % of the tuning sets'
  /// unknown objects are rejected (objrec-fit-acceptance --unknown-rejection 0.97: rejection measured on the data a
  /// model was fitted to overstates it elsewhere, and 0.95 is the target on held-out data); for combined, 0.8.
  float accept_threshold = 0.707f;
  /// The evidence (objrec::Evidence) is judged at an inlier distance scaled from the measured noise of the cluster
  /// and the model, sigma = sqrt(sigma_cluster^2 + sigma_model^2): noise_inlier_factor x sigma, within
  /// [min_inlier_distance, max_inlier_distance]. A constant cannot serve sensors whose noise differs by 5x.
  float noise_inlier_factor = 3.0f;
  float min_inlier_distance = 0.002f;  ///< [m]
  float max_inlier_distance = 0.012f;  ///< [m]
  float noise_radius = 0.01f;          ///< [m] neighbourhood of the local plane fits that measure the noise
  /// Unobserved model surface whose nearest cluster point faces the sensor less than this (|cos| of normal and
  /// ray) lies beyond the object's silhouette (Evidence::unobserved_silhouette): a sensor sees a surface up to
  /// where it turns away, while an occluder, or the seed's occlusion protocol, cuts a surface that still faces it.
  float silhouette_cos = 0.5f;
  /// A model view could have seen the surface at a cluster point only if the point's normal faces that view's
  /// sensor at least this much (|cos| to its ray): a sensor samples grazing surface too sparsely to say it is
  /// absent (Evidence::seen_fitness). 0.5 as silhouette_cos: where a sensor stops seeing a surface.
  float seen_facing_cos = 0.5f;
  /// A cluster point explains the model's surface (Evidence::cluster_explained) only if its normal and the
  /// nearest model point's agree at least this much (cos of the angle), as well as lying on its tangent plane.
  float normal_agreement_cos = 0.5f;
  /// ...up to sign: the two sides of a wall thinner than the normal radius (a spanner, a blade, a cup's rim) lie
  /// within the inlier distance of each other, so the nearest model point is as often on the far side, whose
  /// normal points away. With the sign, real meshes' thin parts left 3-8 % of a right object's points unexplained.
  bool normal_agreement_unsigned = true;
};

/// The acceptance model (objrec/acceptance.hpp): P(right object) = sigma(bias + weights . features), features in
/// the order of acceptanceFeatureNames(). Fitted by objrec-fit-acceptance on objrec-eval --evidence files of the
/// generated tuning sets (README, "Figures"); used when scoring.decide_by is calibrated.
/// Defaults: fitted on the 8 tuning sets (benchmark and wide presets, stereo and turbid1-3 noise, every occlusion
/// level) with objrec-fit-acceptance --unknown-rejection 0.97 --l2 0.01. Surface, free space and size came out with
/// the wrong sign (acceptanceFeatureSigns) and were dropped. What remains: the identity margin, unexplained-but-
/// visible surface and the residual in noise sigmas weigh most; a look-alike fits the cluster, but leaves more of
/// its own surface unobserved and fits it less tightly.
struct AcceptanceParams {
  double bias = 0.7794967;
  ///                              fit     surface  unobserved  free_space  residual   margin  size silhouette seed_fit seen_fit
  std::array<double, 10> weights{0.9750128, 0.0, -6.992158, 0.0, -3.487334, 9.690441, 0.0, 0.0, 0.0, 0.0};
  /// The margin the model is given when no other object was scored (a one-object database, a shortlist of one):
  /// nothing was measured, so a value between the unknown objects' typical margin (0.06) and the right objects'
  /// (0.18) on the tuning sets, their 75th and 25th percentiles.
  double lone_margin = 0.1;
};

/// Clusters that are parts of one object. Euclidean clustering splits an object whose visible parts are apart in
/// depth (a drill's grip behind its body), or whose middle an occluder hides (a pipe behind a post).
struct GroupingParams {
  /// A cluster this share of whose points lies on another detection's model (within scoring.inlier_distance) is a
  /// part of that object: an accepted detection absorbs it, and a rejected one is recognised again with it.
  float min_explained_share = 0.8f;
  /// Recognise a rejected cluster again together with the rejected clusters its best pose explains: the parts of
  /// an object that an occluder split are each too small to be accepted alone. The joined answer replaces the
  /// parts only when it is accepted.
  bool join_fragments = true;
};

/// Enrolled parametric primitives (issue 11 section 2; objects without views, objrec/primitive.hpp). Each cluster is
/// tested against every enrolled cylinder by seed 000's RANSAC cylinder fit (eq. 6-8 with the scene's normals, the
/// search narrowed to the enrolled radius +- radius_tolerance, then least squares) and the fit is verified like a
/// view's pose: fitness (share of cluster points on the fitted surface), coverage and evidence (the visible half of
/// the fitted cylinder over the visible segment, explained / occluded / contradicted / unobserved), decision score
/// fitness^(1-w) x coverage^w (w = scoring.coverage_weight). With no primitive enrolled nothing of this runs.
/// Boxes are stored but not matched yet.
struct PrimitiveParams {
  bool enabled = true;               ///< test clusters against the enrolled primitives
  float radius_tolerance = 0.004f;   ///< [m] a fitted radius within this of an enrolled cylinder's matches it, (0, 0.1]
  float length_tolerance = 0.02f;    ///< [m] the visible segment may exceed an enrolled length by this, >= 0
  /// [m] a cluster point within this of the fitted surface is on it (fitness, coverage); raised to
  /// scoring.noise_inlier_factor sigmas of the measured depth noise, up to scoring.max_inlier_distance.
  float inlier_distance = 0.005f;
  /// Accepted only with at least this share of the cluster on the surface, 0..1, and a decision score of at least
  /// accept_threshold. Both chosen on rendered objects (objrec-bench-primitives scan, README "Primitives"): the
  /// non-cylinders reached fitness 0.77 (a drill) and score 0.84, the cylinders' clusters fitness 0.80 (a can with
  /// its lid in view) and score 0.86.
  float min_fitness = 0.78f;
  float accept_threshold = 0.8f;
  /// A primitive replaces the view-based pipeline's accepted answer only when its fitness is higher by this: a
  /// view model holds the object's detail (a mug's handle), a primitive only its main shape, which look-alikes share.
  float view_margin = 0.1f;
  int min_points = 60;               ///< smaller clusters are not fitted
  /// A cluster wider than this many radii + 2 cm (its middle principal extent) is not fitted to that cylinder: a
  /// cylinder's cluster is 2 radii across, plus a handle and noise. 0 = fit every cluster. It saves the fit on
  /// boxes, tables and scenes' large clusters; it changes no answer on the rendered objects (README).
  float max_width_radii = 3.f;
  int fit_iterations = 500;          ///< RANSAC hypotheses at most (seed 000 3.4), 1..1e6
  float fit_threshold = 0.01f;       ///< eq. 8 inlier threshold (w m + (1 - w) rad), > 0
  float fit_weight = 0.9f;           ///< w of eq. 8, 0..1
  int fit_score_points = 1000;       ///< cluster points scoring each hypothesis; 0 = all
  int seed = 1;                      ///< random seed of the fit (each cluster and primitive gets its own stream)
};

/// The whole recognition pipeline.
struct RecognitionParams {
  PreprocessParams preprocess;
  FeatureParams features;
  ShortlistParams shortlist;
  RansacParams ransac;
  IcpParams icp;
  AlternativeParams alternatives;
  GroupingParams grouping;
  PrimitiveParams primitives;
  ScoringParams scoring;
  AcceptanceParams acceptance;
  InputLimits input;
  int threads = 1;  ///< worker threads for one request; results do not depend on it. 0 = all cores
};

/// Building a model view from frames (enrolment).
struct EnrolmentParams {
  float voxel_size = 0.004f;      ///< [m] must match features.voxel_size of recognition
  int outlier_mean_k = 20;        ///< statistical outlier removal on the accumulated frames; 0 disables
  float outlier_stddev = 2.0f;
  float outlier_median_ratio = 0.f;  ///< ... or this multiple of its median (PreprocessParams::outlier_median_ratio)
  bool register_to_object = false;  ///< align a new view to the object's enrolled views before storing it
  float register_min_fitness = 0.6f;  ///< registration below this fitness is refused
  int min_points = 100;           ///< a view with fewer points after filtering is refused
  /// Veils (mixed pixels along the rays behind an edge) are removed from a view whose viewpoint is known: points
  /// whose normal makes |cos| below this with the ray from the viewpoint (PreprocessParams::veil_cos); 0 keeps them.
  float veil_cos = 0.f;
  /// How long a change waits for the model database's write lock while another process holds it (an operator's
  /// `objrec-enroll --db`, a backup) before it is refused with ErrorCode::Busy (the service answers BUSY).
  int db_busy_timeout_ms = 5000;
  /// The model database may grow to at most this size (SQLite's max_page_count); a change that needs more is
  /// refused as if the disk were full and leaves the file as it was. 0 = no limit but the disk's.
  double db_max_mib = 0;
};

/// Everything a config file holds.
struct Config {
  RecognitionParams recognition;
  EnrolmentParams enrolment;
};

const char* toString(ScoreKind kind);

}  // namespace objrec
