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

/// Writes roc.png, precision_recall.png and confusion.png (level "none"), plus confusion_<level>.png for every
/// other level, into `dir` (created when missing). Returns the paths written.
std::vector<std::string> writePlots(const std::string& dir, const EvaluationMetrics& metrics,
                                    std::optional<double> threshold);

}  // namespace objrec::eval
