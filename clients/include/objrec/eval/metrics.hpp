// Open-set recognition metrics (paper 003 section V: confusion matrix, TP/FP rates, ROC, precision-recall,
// Table IV per occlusion level) plus pose errors, latency and shortlist recall.
//
// The unit of counting is a ground-truth instance (a row of queries.csv; one per query in the seed's protocol).
// After matching (records.hpp) every instance has exactly one outcome:
//   enrolled object:  Correct (accepted, right name) | WrongIdentity (accepted, other name) | FalseReject
//   unknown object:   TrueReject (rejected / nothing found)                                  | FalseAccept
// With E enrolled instances, U unknown instances, N = E + U, and A all accepted detections (extras included):
//   TPR       = Correct / E                        (= recall, the identification rate)
//   FPR       = (WrongIdentity + FalseAccept) / N  (every instance can be falsely accepted: an enrolled one
//                                                   under a wrong name, an unknown one under any name)
//   precision = Correct / A
//   wrong_identity_rate = WrongIdentity / E, false_rejection_rate = FalseReject / E,
//   unknown_rejection_rate = TrueReject / U, unknown_false_accept_rate = FalseAccept / U
//   identity_accuracy = enrolled instances whose best candidate (ignoring the threshold) is the true object / E
// The seed reports closed-set rates without a threshold: every query gets the best-fitness name, TP + FP = 100 %.
// Here that is identity_accuracy and closed_set_fp_rate = 1 - identity_accuracy; and on a dataset without
// unknown instances, TPR + FPR at threshold 0 (everything accepted) is likewise 100 %.
// ROC and precision-recall sweep a threshold tau over the scores of the matched detections' best candidates,
// accepting a candidate when score >= tau, so that thresholds can be compared after one run; the rates at the
// configured threshold use the recogniser's own decisions (valid / object) instead.
#pragma once

#include "objrec/eval/occlusion.hpp"
#include "objrec/eval/records.hpp"

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// Percentile with linear interpolation between closest ranks (numpy's default, Hyndman-Fan type 7):
/// h = (n - 1) * p, value = v[floor(h)] + (h - floor(h)) * (v[floor(h) + 1] - v[floor(h)]). `p` in [0, 1].
/// `values` need not be sorted. Returns 0 for an empty list.
double percentile(std::vector<double> values, double p);

/// Distribution summary of a list of numbers (all 0 when empty).
struct Summary {
  std::size_t count = 0;
  double mean = 0, median = 0, p90 = 0, p95 = 0, p99 = 0, min = 0, max = 0;
};
Summary summarize(const std::vector<double>& values);

/// Rows: true object, columns: predicted object; the labels are the enrolled objects sorted, then "unknown".
struct ConfusionMatrix {
  std::vector<std::string> labels;
  std::vector<std::vector<std::size_t>> counts;  ///< counts[true][predicted]
  std::size_t at(const std::string& truth, const std::string& predicted) const;
  std::size_t rowTotal(std::size_t row) const;
};

/// One threshold of the sweep. The first point has threshold +inf (nothing accepted).
struct CurvePoint {
  double threshold = 0;
  double tpr = 0;                    ///< = recall
  double fpr = 0;
  std::optional<double> precision;   ///< undefined while nothing is accepted
};

/// Per-object breakdown.
struct ObjectMetrics {
  std::string object;
  std::size_t instances = 0, correct = 0, wrong = 0, rejected = 0;
  std::size_t predicted = 0;          ///< accepted detections carrying this name (extras included)
  std::size_t pose_evaluated = 0, pose_correct = 0;
  std::optional<double> tpr, precision, pose_share_correct;
};

/// Everything measured on one set of records (one occlusion level, or all of them).
struct LevelMetrics {
  std::string level = "none";
  std::optional<OcclusionRange> range;
  Summary occlusion_share;         ///< removed share of points per query

  std::size_t queries = 0, instances = 0, enrolled = 0, unknown = 0;
  std::size_t correct = 0, wrong_identity = 0, false_reject = 0, true_reject = 0, false_accept = 0;
  std::size_t accepted_detections = 0;  ///< all accepted detections, extras included
  std::size_t extra_detections = 0;     ///< detections matched to no row (accepted or not)
  std::size_t extra_accepted = 0;       ///< of which accepted
  std::size_t errors = 0;               ///< queries on which the recogniser threw

  ConfusionMatrix confusion;
  std::optional<double> tpr, fpr, precision, recall;
  std::optional<double> wrong_identity_rate, false_rejection_rate;
  std::optional<double> unknown_rejection_rate, unknown_false_accept_rate;
  std::optional<double> identity_accuracy, closed_set_fp_rate;

  std::vector<CurvePoint> curve;        ///< thresholds descending (ROC: fpr/tpr; PR: tpr/precision)
  /// Area under the ROC, the curve extended horizontally from its last point (everything accepted) to FPR = 1:
  /// what no threshold reaches stays unreached. 1 = perfect; a closed-set run without errors ends at (0, 1).
  std::optional<double> roc_auc;
  std::optional<double> roc_auc_swept;  ///< trapezoids over the swept points only
  std::optional<double> average_precision;  ///< sum of (recall_i - recall_{i-1}) * precision_i

  std::size_t pose_truth = 0;       ///< enrolled instances with a pose and known geometry
  std::size_t pose_evaluated = 0;   ///< of which Correct (so that a pose error exists)
  std::size_t pose_correct = 0;     ///< of which ADD_sym < 10 % diameter
  Summary rre_deg, rte_m, add_m;    ///< over pose_evaluated, symmetry-aware
  std::optional<double> pose_share_correct;  ///< pose_correct / pose_evaluated
  std::optional<double> pose_end_to_end;     ///< pose_correct / pose_truth (identity and pose right)

  Summary latency_ms;               ///< per query (recogniser call)

  std::size_t shortlist_known = 0, shortlist_hits = 0;  ///< queries with an enrolled object and diagnostics
  std::optional<double> shortlist_recall;
  std::map<std::string, double> diagnostics_mean;

  std::vector<ObjectMetrics> per_object;
};

struct MetricsOptions {
  double add_threshold_share = 0.1;   ///< pose correct when ADD_sym < this share of the diameter
  std::size_t max_curve_points = 201; ///< longer sweeps are thinned evenly (first and last point kept)
};

/// Metrics of the whole evaluation, split by level.
struct EvaluationMetrics {
  std::vector<LevelMetrics> levels;   ///< "none" first, then the occlusion ranges in the order run
  std::optional<LevelMetrics> all;    ///< every record together, when there is more than one level
};

/// Computes the metrics of one set of records; `objects` are the enrolled object names for the confusion
/// matrix (names predicted or named in the truth are added when missing).
LevelMetrics computeLevelMetrics(const std::string& level, const std::vector<const QueryRecord*>& records,
                                 const std::map<std::string, ObjectGeometry>& geometry,
                                 const std::vector<std::string>& objects, const MetricsOptions& options = {});

/// Splits `records` by QueryRecord::level (in order of first appearance) and computes each level.
EvaluationMetrics computeMetrics(const std::vector<QueryRecord>& records,
                                 const std::map<std::string, ObjectGeometry>& geometry,
                                 const std::vector<std::string>& objects,
                                 const std::vector<OcclusionRange>& ranges = {}, const MetricsOptions& options = {});

}  // namespace objrec::eval
