// The pictures a person looks at first: ROC curve, precision-recall curve and confusion matrix as PNG images
// (drawn with OpenCV; OpenCV stays out of this header).
#pragma once

#include "objrec/eval/metrics.hpp"

#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// ROC (FPR vs TPR) of every level in one chart, with AUC in the legend and the configured operating point
/// (the recogniser's own decisions) marked. Throws Error(Io) when the file cannot be written.
void drawRoc(const std::string& path, const std::vector<const LevelMetrics*>& levels, std::optional<double> threshold);

/// Precision-recall curves of every level in one chart (AP in the legend, operating point marked).
void drawPrecisionRecall(const std::string& path, const std::vector<const LevelMetrics*>& levels,
                         std::optional<double> threshold);

/// Confusion matrix heat map: colour = share of the true object's row, count in each cell, object names on
/// both axes, row totals on the right.
void drawConfusion(const std::string& path, const LevelMetrics& level, std::optional<double> threshold);

/// One curve of a sweep: its points (x, y in [0, 1]) in sweep order, each with an optional label (the swept
/// value) written beside it, and the operating point marked when given.
struct SweepCurve {
  std::string name;
  std::vector<std::pair<double, double>> points;
  std::vector<std::string> labels;  ///< empty, or one per point ("" = none)
  std::optional<std::pair<double, double>> operating;
};

/// A unit-square chart of sweep curves, drawn as the ROC and precision-recall charts are (same axes, grid,
/// legend and operating-point marker); `legend_corner` 0 = bottom right, 1 = bottom left. Error(Io) when the
/// file cannot be written.
void drawSweep(const std::string& path, const std::string& title, const std::string& subtitle, const std::string& xlabel,
               const std::string& ylabel, const std::vector<SweepCurve>& curves, const std::string& operating_label,
               int legend_corner);

/// Writes roc.png, precision_recall.png and confusion.png (level "none"), plus confusion_<level>.png for every
/// other level, into `dir` (created when missing). Returns the paths written.
std::vector<std::string> writePlots(const std::string& dir, const EvaluationMetrics& metrics,
                                    std::optional<double> threshold);

}  // namespace objrec::eval
