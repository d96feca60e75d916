// The engine of objrec-eval: runs every query of a dataset through a recogniser callable (unoccluded, and once
// per occlusion range), records what came back, and computes the metrics and the report. The callable is a
// plain function so that the tool passes the real Recognizer and tests pass deterministic functions.
#pragma once

#include "objrec/cloud_io.hpp"
#include "objrec/eval/dataset.hpp"
#include "objrec/eval/geometry.hpp"
#include "objrec/eval/metrics.hpp"
#include "objrec/eval/occlusion.hpp"
#include "objrec/eval/records.hpp"
#include "objrec/result.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// Recognises one query cloud (sensor frame). `query_id` is the CSV id: the dataset id, with
/// OcclusionRange::idSuffix() appended for occluded variants. May throw; the error is recorded for the query
/// (which then counts as "nothing recognised") and the evaluation goes on.
using RecognizeFn = std::function<RecognitionOutput(const PointCloud& cloud, const std::string& query_id)>;

/// Loads a cloud file (default objrec::loadCloud; the tool passes objrec::loadCloudChecked, which refuses the PCD
/// files that PCL 1.13's reader crashes on).
using CloudLoader = std::function<PointCloud(const std::string& path, const InputLimits& limits)>;

/// Optional: extra diagnostics of one answer, e.g. whether the true object was shortlisted. Gets the answer and
/// the query's ground truth; not timed.
using DiagnoseFn = std::function<QueryDiagnostics(const RecognitionOutput& output, const QueryEntry& query)>;

struct EvalOptions {
  std::vector<OcclusionRange> occlusion;   ///< besides the unoccluded set, one occluded set per range
  std::uint64_t occlusion_seed = 1;        ///< with the query id and the range, fixes every occlusion
  bool occlude_inside_crop_box = true;     ///< occlusion share counts only points in dataset.json's crop_box
  std::optional<double> accept_threshold;  ///< the recogniser's configured threshold (reported, marked on plots)
  MetricsOptions metrics;
  SymmetryParams symmetry;
  bool use_symmetry_hints = true;          ///< dataset.json's per-object symmetry class wins over detection
  InputLimits limits;                      ///< passed to the cloud loader
  CloudLoader load_cloud;                  ///< empty: objrec::loadCloud
  /// Object geometry for pose errors. Empty: built from the dataset's model views (loadGeometries).
  std::map<std::string, ObjectGeometry> geometry;
  int progress_every = 25;                 ///< progress line every this many queries; 0 = never
  std::ostream* progress = nullptr;        ///< where progress goes (the tool passes &std::cerr)
  nlohmann::ordered_json settings = nlohmann::ordered_json::object();  ///< copied into the report's settings
};

struct EvalResult {
  std::vector<QueryRecord> records;              ///< dataset order; per query: "none", then each range
  std::vector<QueryRecord> exhaustive_records;   ///< same layout, when an exhaustive callable was given
  std::map<std::string, ObjectGeometry> geometry;
  EvaluationMetrics metrics;
  std::optional<EvaluationMetrics> exhaustive_metrics;
  MetricsOptions metrics_options;                ///< the options the metrics were computed with
  nlohmann::ordered_json report;
};

/// Builds the geometry (points, diameter, symmetries) of every object of the dataset from its model views.
/// With `use_symmetry_hints`, an object whose dataset.json entry names its symmetry class
/// ({"objects": {"<name>": {"symmetry": "d2"}}}, as tests/datagen writes it; see symmetryFromName) gets that
/// group for its pose errors; the detected one is kept beside it (ObjectGeometry::detected) for the report.
std::map<std::string, ObjectGeometry> loadGeometries(const Dataset& dataset, const SymmetryParams& params = {},
                                                     bool use_symmetry_hints = true, const CloudLoader& load = {});

/// Runs the evaluation:
///   1. geometry of every model object (unless given in options);
///   2. per query: load the cloud (options.load_cloud; a load failure throws, naming the file), then for the
///      unoccluded cloud and each occlusion range: occlude, call `recognize` and time it, convert the answer,
///      call `diagnose`, and (when `exhaustive` is set) the same for the exhaustive callable;
///   3. metrics per level, and the report.
EvalResult runEvaluation(const Dataset& dataset, const RecognizeFn& recognize, const EvalOptions& options = {},
                         const RecognizeFn& exhaustive = {}, const DiagnoseFn& diagnose = {});

/// Converts one recogniser answer into a record (no timing, no diagnostics).
QueryRecord toRecord(const RecognitionOutput& output, const QueryEntry& query);

/// Where objrec-eval writes its outputs; empty paths are skipped.
struct OutputPaths {
  std::string predictions_csv;
  std::string report_json;
  std::string outcomes_csv;
  std::string evidence_csv;
  std::string candidates_csv;
  std::string plots_dir;
};

/// Writes the predictions CSV, the report JSON, the outcomes CSV and the plots. Returns the files written.
std::vector<std::string> writeOutputs(const EvalResult& result, const OutputPaths& paths,
                                      std::optional<double> accept_threshold);

}  // namespace objrec::eval
