// Results carry their own quality: every cluster's answer says which object, where (T_sensor_object), how well
// it fits (fitness, coverage, score, inliers), how long each stage took, and whether it is valid and why not.
#pragma once

#include "objrec/cloud.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace objrec {

/// Name given to a cluster that matches no enrolled object well enough.
inline const std::string kUnknownObject = "unknown";

/// Wall-clock time spent in each stage [ms]. For a cluster, preprocess is the share of the whole scene.
struct StageTimings {
  double preprocess_ms = 0;  ///< conversion, world transform, crop, voxel, outlier and plane removal, clustering
  double features_ms = 0;    ///< cluster normals and FPFH
  double shortlist_ms = 0;   ///< global descriptor search and size checks
  double ransac_ms = 0;      ///< correspondences and RANSAC over all candidate views and radii
  double icp_ms = 0;         ///< ICP refinement of the best hypotheses
  double verify_ms = 0;      ///< fitness and coverage of the refined hypotheses
  double primitives_ms = 0;  ///< fits and verification of the enrolled primitives (0 when none is enrolled)
  double total_ms = 0;

  /// Adds every stage's time of `other` (total_ms too).
  StageTimings& operator+=(const StageTimings& other) {
    preprocess_ms += other.preprocess_ms;
    features_ms += other.features_ms;
    shortlist_ms += other.shortlist_ms;
    ransac_ms += other.ransac_ms;
    icp_ms += other.icp_ms;
    verify_ms += other.verify_ms;
    primitives_ms += other.primitives_ms;
    total_ms += other.total_ms;
    return *this;
  }
  /// The sum of the stages' times.
  double stagesMs() const {
    return preprocess_ms + features_ms + shortlist_ms + ransac_ms + icp_ms + verify_ms + primitives_ms;
  }
};

/// What the sensor saw of an aligned model, the evidence for and against it (the hypothesis verification of Papazov
/// & Burschka 2010 and Aldoma et al. 2012). Each visible model point (facing the sensor, in front of the model's own
/// surface) is explained (a scene point lies on it), occluded (a scene point lies in front of it), contradicted (the
/// sensor saw past it: its return on that ray lies farther) or unobserved (no return in that direction). Only
/// contradicted surface is evidence against the object: a sensor that saw a third of it saw nothing against the rest.
/// The four shares are of the visible surface weighted by the cosine of the viewing angle, and sum to 1.
struct Evidence {
  double noise_m = 0;            ///< measured noise of the cluster and the model together, as a sigma [m]
  double inlier_distance_m = 0;  ///< the inlier distance used below, scaled from noise_m (ScoringParams)
  double cluster_explained = 0;  ///< share of cluster points on the model's surface within inlier_distance_m
  double residual_m = 0;         ///< RMS distance of those points to the model's surface [m]
  double explained = 0, occluded = 0, contradicted = 0, unobserved = 0;
  /// The part of `unobserved` that lies beyond the cluster's silhouette, next to cluster surface that had turned
  /// away from the sensor (ScoringParams::silhouette_cos). The rest lies beyond an edge where the seen surface
  /// still faced the sensor: a cut by an occluder that left no points. Only this part argues against the model.
  double unobserved_silhouette = 0;
  /// The seed's fitness over the cluster points that some model view could have seen: a point that every view
  /// with a known viewpoint had hidden behind its own surface, or turned away from, is surface the model never
  /// saw (a real scan from below against views from above), not surface that is not there, and is left out.
  /// Equal to the fitness when no view has a viewpoint.
  double seen_fitness = 0;
  double free_space = 0;         ///< explained / (explained + contradicted): 1 when nothing seen contradicts the model
  double margin = 0;             ///< identity-score lead over the next object (of the winning candidate); 0 if none was scored
  double acceptance = 0;         ///< calibrated probability that this is the right object (AcceptanceParams)
};

/// What was measured of a cluster matched to an enrolled primitive (PrimitiveParams).
struct PrimitiveMeasure {
  std::string shape;          ///< "cylinder" ("" when the answer is not a primitive)
  double radius = 0;          ///< [m] fitted radius
  double enrolled_radius = 0; ///< [m] the enrolled cylinder's
  double visible_length = 0;  ///< [m] the cluster's extent along the axis (the visible segment)
  double fit_inlier_share = 0;  ///< share of the cluster within eq. 8's threshold after the fit
  double fit_ms = 0;          ///< [ms] the fit alone
};

/// One scored hypothesis, kept for diagnostics and for ROC analysis.
struct CandidateScore {
  std::string object;
  std::int64_t view_id = 0;
  std::string view_name;
  float radius = 0;        ///< [m] FPFH radius whose RANSAC alignment won for this view
  double fitness = 0;      ///< paper 003 eq. 1 after ICP
  double coverage = 0;     ///< share of the model surface, as seen from the sensor, explained by the cluster
  double score = 0;        ///< what the decision uses (ScoringParams::decide_by)
  double identity_score = 0;  ///< what chooses between objects (ScoringParams::unobserved_weight)
  Evidence evidence;
  Eigen::Isometry3d T_sensor_object = Eigen::Isometry3d::Identity();
  PrimitiveMeasure primitive;  ///< set (shape not empty) when the candidate is an enrolled primitive
};

/// The answer for one object cluster.
struct ClusterResult {
  bool valid = false;          ///< true: `object` is recognised at `T_sensor_object`
  std::string reason;          ///< why not valid ("score 0.31 below threshold 0.50", "no candidate view", ...)
  std::string object = kUnknownObject;  ///< recognised object, or "unknown"
  std::string best_candidate;  ///< best-scoring object even when rejected ("" if none was scored)
  std::int64_t view_id = 0;    ///< view whose alignment won
  std::string view_name;
  Eigen::Isometry3d T_sensor_object = Eigen::Isometry3d::Identity();  ///< p_sensor = T * p_object
  double fitness = 0;          ///< paper 003 eq. 1: share of cluster points with a model point within delta_th
  double coverage = 0;         ///< share of the visible model surface with a cluster point within delta_th
  double score = 0;            ///< the decision score, compared with the threshold (ScoringParams::decide_by)
  double combined_score = 0;   ///< fitness^(1-w) x coverage^w, whatever decide_by is (the score before calibration)
  double identity_score = 0;   ///< what chose the object among the candidates
  Evidence evidence;           ///< what the sensor saw of the winning pose
  int inliers = 0;             ///< cluster points explained by the model (the numerator of fitness)
  double rmse = 0;             ///< [m] RMS distance of the inliers
  float radius = 0;            ///< [m] FPFH radius of the winning RANSAC alignment
  std::size_t cluster_size = 0;  ///< points in the (voxel-filtered) cluster, including merged parts
  Eigen::Vector3f cluster_centroid = Eigen::Vector3f::Zero();  ///< sensor frame [m]
  Aabb cluster_box;            ///< sensor frame [m]
  int shortlist_size = 0;      ///< candidate views that went to RANSAC
  std::vector<std::string> shortlist_objects;  ///< their objects, sorted (to measure the shortlist's recall)
  StageTimings timings;
  std::vector<CandidateScore> candidates;  ///< refined hypotheses, best first
  /// Set (shape not empty) when `best_candidate` is an enrolled primitive: then view_id is 0, view_name and radius
  /// are empty, and T_sensor_object has z along the fitted axis, its origin on the axis in the middle of the
  /// visible segment, x from the sensor towards the axis (a cylinder's turn about z and its flip are not observable).
  PrimitiveMeasure primitive;
};

/// The answer for one input cloud.
struct RecognitionOutput {
  std::vector<ClusterResult> clusters;  ///< one per object cluster, largest cluster first
  std::size_t input_points = 0;         ///< points in the input (including invalid ones)
  std::size_t finite_points = 0;        ///< of which finite
  /// of which dropped for a sensor confidence below PreprocessParams::min_point_confidence (not sent over DDS)
  std::size_t low_confidence_points = 0;
  std::size_t dropped_clusters = 0;     ///< clusters beyond max_clusters
  std::size_t merged_clusters = 0;      ///< clusters merged into a detection whose model explains them
  std::uint64_t catalogue_version = 0;  ///< catalogue the answer was computed against
  double depth_noise_m = 0;             ///< the scene's depth noise measured along the rays (sigma) [m]
  bool smoothed = false;                ///< the scene was smoothed along the rays (PreprocessParams::smooth_min_noise)
  StageTimings timings;                 ///< whole request
  std::string frame_id;                 ///< frame of the poses (the input's sensor frame)
};

}  // namespace objrec
