// Writers of objrec-eval's outputs: the predictions CSV and the report JSON. Both formats are contracts that
// scripts read; change them only by adding things.
//
// Predictions CSV, header `id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms`:
//   - one row per accepted detection (pose = T_sensor_object, quaternion x,y,z,w with w >= 0);
//   - a query with no accepted detection gets one row with object `unknown`, empty pose columns, and the
//     fitness and score of its best rejected cluster (0 when there was none or the recogniser failed);
//   - occluded variants carry the id `<id>@occl<lo>-<hi>`, e.g. `q0042@occl0.30-0.40`;
//   - translation with 6 decimals (um), quaternion 7, fitness/score 4, latency 3 (us).
//
// Outcomes CSV (--outcomes), header `id,level,object,predicted,outcome,score,rre_deg,rte_m,add_m,add_threshold_m,
// pose_correct`: one row per ground-truth row and level, after matching, so that a failing query can be found and
// replayed. `outcome` is one of correct, wrong_identity, false_reject, true_reject, false_accept; `score` is the
// matched detection's (empty when none); the pose columns are filled for correct rows with a ground-truth pose
// (symmetry-aware, as in the report), pose_correct is 1 or 0 there.
#pragma once

#include "objrec/eval/metrics.hpp"

#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// The CSV header line (without newline).
extern const char* const kPredictionsHeader;

/// The predictions CSV as text.
std::string predictionsCsv(const std::vector<QueryRecord>& records);
/// Writes the predictions CSV (via a temporary file renamed into place). Throws Error(Io).
void writePredictionsCsv(const std::string& path, const std::vector<QueryRecord>& records);

/// The outcomes CSV header line (without newline).
extern const char* const kOutcomesHeader;
/// The outcomes CSV as text; `geometry` gives the pose errors (objects missing from it get none).
std::string outcomesCsv(const std::vector<QueryRecord>& records, const std::map<std::string, ObjectGeometry>& geometry,
                        double add_threshold_share = 0.1);
/// The evidence CSV header line (without newline): what the recogniser measured of each ground-truth row's
/// matched cluster (its best candidate, accepted or not), with the row's truth, so that an acceptance model can
/// be fitted to it (objrec-fit-acceptance) and decision rules compared.
extern const char* const kEvidenceHeader;
std::string evidenceCsv(const std::vector<QueryRecord>& records, const std::map<std::string, ObjectGeometry>& geometry,
                        double add_threshold_share = 0.1);
void writeEvidenceCsv(const std::string& path, const std::vector<QueryRecord>& records,
                      const std::map<std::string, ObjectGeometry>& geometry, double add_threshold_share = 0.1);

/// The candidates CSV header line (without newline): every object scored for each ground-truth row's matched
/// cluster, winner first, with whether it is the true object and, for the true object, whether its pose is right.
/// It shows where a known object was lost: never scored (shortlist or RANSAC), scored below another object
/// (identity), or won and rejected (acceptance).
extern const char* const kCandidatesHeader;
std::string candidatesCsv(const std::vector<QueryRecord>& records, const std::map<std::string, ObjectGeometry>& geometry,
                          double add_threshold_share = 0.1);
void writeCandidatesCsv(const std::string& path, const std::vector<QueryRecord>& records,
                        const std::map<std::string, ObjectGeometry>& geometry, double add_threshold_share = 0.1);

/// Writes the outcomes CSV (via a temporary file renamed into place). Throws Error(Io).
void writeOutcomesCsv(const std::string& path, const std::vector<QueryRecord>& records,
                      const std::map<std::string, ObjectGeometry>& geometry, double add_threshold_share = 0.1);

/// The report's `definitions` section: what every rate means, in words.
nlohmann::ordered_json definitionsJson();
/// One level's metrics as JSON (layout in buildReport's comment).
nlohmann::ordered_json levelJson(const LevelMetrics& level, std::optional<double> threshold);
/// An object's geometry summary (points, diameter, spacing, ADD threshold, symmetry).
nlohmann::ordered_json objectJson(const ObjectGeometry& geometry, double add_threshold_share = 0.1);

/// Everything the report is built from.
struct ReportInputs {
  std::string dataset_path;
  std::size_t dataset_queries = 0;
  std::size_t dataset_instances = 0;
  nlohmann::json dataset_hints = nlohmann::json::object();
  std::vector<std::string> objects;                  ///< enrolled object names
  const std::map<std::string, ObjectGeometry>* geometry = nullptr;
  std::optional<double> accept_threshold;            ///< the configured threshold (for the operating point)
  std::vector<OcclusionRange> occlusion;
  std::uint64_t occlusion_seed = 0;
  MetricsOptions metrics_options;
  nlohmann::ordered_json settings = nlohmann::ordered_json::object();  ///< extra settings (db, config, ...)
  const EvaluationMetrics* metrics = nullptr;
  const EvaluationMetrics* exhaustive = nullptr;      ///< --compare-exhaustive run, optional
  std::vector<std::pair<std::string, std::string>> errors;  ///< (query id, message) of failed recogniser calls
};

/// The report, keys in this order:
///   format_version, tool, dataset{path,queries,instances,objects,hints}, settings{...}, definitions{...},
///   objects[{name,model_points,reference_points,diameter_m,point_spacing_m,add_threshold_m,symmetry{...}}],
///   summary{level,tpr,fpr,precision,identity_accuracy,unknown_rejection_rate,false_rejection_rate,
///           pose_share_correct,latency_p50_ms}  (level "none"),
///   occlusion_table[{level,removed_share_mean,queries,tp_rate_no_threshold,fp_rate_no_threshold,tpr,fpr}]
///     (the seed's Table IV),
///   levels[{level, occlusion{range,removed_share}, counts{...}, at_threshold{...}, no_threshold{...},
///           confusion_matrix{labels,rows,cols,counts}, roc{auc,points[{threshold,fpr,tpr}]},
///           precision_recall{average_precision,points[{threshold,recall,precision}]},
///           pose{truth,evaluated,correct,share_correct,end_to_end_rate,rre_deg{..},rte_m{..},add_m{..}},
///           latency_ms{count,p50,p90,p95,p99,max,mean}, shortlist{queries,hits,recall}, diagnostics{..},
///           per_object[...]}],
///   all{...same as a level...} (only with occlusion levels),
///   compare_exhaustive{levels[{level,shortlist{..},exhaustive{..},difference{..}}]} (only when run),
///   errors{count, first[{id,message}]}
/// Rates are rounded to 4 decimals, metres to 6, degrees and milliseconds to 3; undefined rates are null.
nlohmann::ordered_json buildReport(const ReportInputs& inputs);

/// Writes JSON (indented by 2, trailing newline) via a temporary file renamed into place. Throws Error(Io).
void writeJsonFile(const std::string& path, const nlohmann::ordered_json& json);

}  // namespace objrec::eval
