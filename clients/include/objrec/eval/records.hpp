// Per-query evaluation records and the matching of detections to ground-truth rows.
#pragma once

#include "objrec/eval/dataset.hpp"
#include "objrec/eval/geometry.hpp"
#include "objrec/result.hpp"

#include <Eigen/Geometry>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// One cluster answer in the form the metrics need (a copy of the ClusterResult fields that matter).
struct Detection {
  std::string object = kUnknownObject;   ///< recognised object, or "unknown" when rejected
  std::string best_candidate;            ///< best-scoring object even when rejected ("" = none was scored)
  bool valid = false;                    ///< the recogniser accepted it
  Eigen::Isometry3d T_sensor_object = Eigen::Isometry3d::Identity();
  Eigen::Vector3d cluster_centroid = Eigen::Vector3d::Zero();  ///< sensor frame [m]
  double fitness = 0;
  double coverage = 0;
  double score = 0;
  double combined_score = 0;
  double identity_score = 0;
  std::size_t cluster_size = 0;
  Evidence evidence;
  std::string reason;
  std::vector<CandidateScore> candidates;  ///< every object scored for the cluster, winner first

  /// Accepted as an enrolled object: valid and object != "unknown".
  bool accepted() const { return valid && object != kUnknownObject; }
  /// The label used when sweeping thresholds: best_candidate, or object when best_candidate is empty.
  std::string candidateLabel() const;
  /// Whether a candidate was scored at all (otherwise this detection is never accepted in a sweep).
  bool hasCandidate() const { return !candidateLabel().empty() && candidateLabel() != kUnknownObject; }
};

/// Converts one recogniser answer.
Detection toDetection(const ClusterResult& cluster);

/// Extra per-query diagnostics a caller may provide (all optional).
struct QueryDiagnostics {
  /// Whether every enrolled true object of the query was among the candidate views sent to RANSAC.
  std::optional<bool> shortlist_hit;
  std::optional<int> shortlist_size;     ///< candidate views sent to RANSAC (largest over clusters)
  std::map<std::string, double> values;  ///< free-form numbers, averaged per level in the report
};

/// Everything recorded for one run of one query (one occlusion level).
struct QueryRecord {
  std::string id;        ///< CSV id: the dataset id, plus OcclusionRange::idSuffix() for occluded variants
  std::string base_id;   ///< the dataset id
  std::string level = "none";   ///< "none" or OcclusionRange::label()
  double occlusion_share = 0;   ///< removed share of points (0 for "none")
  std::vector<GroundTruthRow> truth;
  std::vector<Detection> detections;   ///< in the recogniser's order (largest cluster first)
  double latency_ms = 0;               ///< wall time of the recogniser call
  std::optional<std::string> error;    ///< the recogniser threw: its message (no detections then)
  QueryDiagnostics diagnostics;
};

/// Outcome of one ground-truth row.
enum class Outcome {
  Correct,        ///< enrolled object, accepted with the right name
  WrongIdentity,  ///< enrolled object, accepted as another object
  FalseReject,    ///< enrolled object, rejected (or no cluster at all)
  TrueReject,     ///< unknown object, rejected (or no cluster)
  FalseAccept,    ///< unknown object, accepted as an enrolled object
};
const char* toString(Outcome outcome);

/// One ground-truth row after matching.
struct InstanceResult {
  std::size_t row = 0;          ///< index into QueryRecord::truth
  std::string true_object;
  bool enrolled = false;        ///< true_object != "unknown"
  std::string predicted = kUnknownObject;  ///< accepted object name, or "unknown"
  int detection = -1;           ///< matched index into QueryRecord::detections, -1 = none
  Outcome outcome = Outcome::FalseReject;
  /// For threshold sweeps: the matched detection's candidate label and score (nullopt: never accepted).
  std::string candidate;
  std::optional<double> candidate_score;
  std::optional<PoseError> pose;  ///< Correct rows with a ground-truth pose and known geometry
};

/// A query after matching.
struct QueryMatch {
  std::vector<InstanceResult> instances;   ///< one per ground-truth row, in row order
  std::vector<int> extra_detections;       ///< detections matched to no row (spurious or duplicates)
};

/// Matches detections to ground-truth rows, greedily, each pass taking the pair with the smallest translation
/// distance first (ties: higher score, then lower detection index, then lower row index):
///   1. accepted detections to rows of the same object;
///   2. every remaining detection, accepted or rejected, to every remaining row: an accepted one gives a wrong
///      identity (or a false accept of an "unknown" row), a rejected one a rejection that keeps its best
///      candidate for the threshold sweeps.
/// In a scene (more than one row) a pair is admissible in either pass only when the distance is at most
/// max(gate_m, diameter of the row's object); a single-row query (the seed's protocol) has no gate: its clusters
/// are views of that one object.
/// Distance: |t_detection - t_row| where t_detection is the pose translation of an accepted detection and the
/// cluster centroid of a rejected one; a row without a pose is at distance 0 from everything. Rows left over
/// had no cluster (rejected, no candidate); detections left over are extra detections.
/// Pose errors are computed for Correct rows with a pose when `geometry` has the object.
QueryMatch matchQuery(const QueryRecord& record, const std::map<std::string, ObjectGeometry>& geometry,
                      double add_threshold_share = 0.1, double gate_m = 0.15);

}  // namespace objrec::eval
