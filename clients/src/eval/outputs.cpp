// writeOutputs: the one place that ties the writers together. Kept apart from evaluate.cpp so that running an
// evaluation does not pull OpenCV (the plots) into a program that does not draw.
#include "objrec/eval/evaluate.hpp"
#include "objrec/eval/plots.hpp"
#include "objrec/eval/report.hpp"

namespace objrec::eval {

std::vector<std::string> writeOutputs(const EvalResult& result, const OutputPaths& paths,
                                      std::optional<double> accept_threshold) {
  std::vector<std::string> written;
  if (!paths.predictions_csv.empty()) {
    writePredictionsCsv(paths.predictions_csv, result.records);
    written.push_back(paths.predictions_csv);
  }
  if (!paths.report_json.empty()) {
    writeJsonFile(paths.report_json, result.report);
    written.push_back(paths.report_json);
  }
  if (!paths.outcomes_csv.empty()) {
    writeOutcomesCsv(paths.outcomes_csv, result.records, result.geometry, result.metrics_options.add_threshold_share);
    written.push_back(paths.outcomes_csv);
  }
  if (!paths.evidence_csv.empty()) {
    writeEvidenceCsv(paths.evidence_csv, result.records, result.geometry, result.metrics_options.add_threshold_share);
    written.push_back(paths.evidence_csv);
  }
  if (!paths.candidates_csv.empty()) {
    writeCandidatesCsv(paths.candidates_csv, result.records, result.geometry, result.metrics_options.add_threshold_share);
    written.push_back(paths.candidates_csv);
  }
  if (!paths.plots_dir.empty())
    for (auto& p : writePlots(paths.plots_dir, result.metrics, accept_threshold)) written.push_back(p);
  return written;
}

}  // namespace objrec::eval
