#include "objrec/eval/plots.hpp"

#include "objrec/error.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace objrec::eval {
namespace {

const int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBlack(0, 0, 0), kWhite(255, 255, 255), kGrid(225, 225, 225), kAxis(60, 60, 60);
// tab10 palette, BGR.
const cv::Scalar kPalette[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},  {189, 103, 148},
                               {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

cv::Size textSize(const std::string& text, double scale, int thickness, int* baseline = nullptr) {
  int b = 0;
  cv::Size s = cv::getTextSize(text, kFont, scale, thickness, &b);
  if (baseline) *baseline = b;
  return s;
}

enum class Align { Left, Center, Right };
/// Draws text with its vertical centre at `y`.
void text(cv::Mat& img, const std::string& s, int x, int y, double scale, const cv::Scalar& color, int thickness = 1,
          Align align = Align::Left) {
  const cv::Size sz = textSize(s, scale, thickness);
  int x0 = x;
  if (align == Align::Center) x0 = x - sz.width / 2;
  if (align == Align::Right) x0 = x - sz.width;
  cv::putText(img, s, {x0, y + sz.height / 2}, kFont, scale, color, thickness, cv::LINE_AA);
}

/// Draws text turned by 90 degrees (reading bottom to top), centred at (cx, cy).
void textVertical(cv::Mat& img, const std::string& s, int cx, int cy, double scale, const cv::Scalar& color,
                  int thickness = 1) {
  int base = 0;
  const cv::Size sz = textSize(s, scale, thickness, &base);
  cv::Mat tile(sz.height + base + 4, sz.width + 4, CV_8UC3, kWhite);
  cv::putText(tile, s, {2, sz.height + 2}, kFont, scale, color, thickness, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(tile, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect roi(cx - turned.cols / 2, cy - turned.rows / 2, turned.cols, turned.rows);
  roi &= cv::Rect(0, 0, img.cols, img.rows);
  if (roi.area() <= 0) return;
  cv::Mat dst = img(roi);
  cv::min(dst, turned(cv::Rect(roi.x - (cx - turned.cols / 2), roi.y - (cy - turned.rows / 2), roi.width, roi.height)), dst);
}

/// Same, but with the text's end (right-hand side before turning) at y = top: labels hanging below an axis.
void textVerticalTop(cv::Mat& img, const std::string& s, int cx, int top, double scale, const cv::Scalar& color) {
  const cv::Size sz = textSize(s, scale, 1);
  textVertical(img, s, cx, top + sz.width / 2 + 2, scale, color);
}

void save(const std::string& path, const cv::Mat& img) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::Io, "cannot write plot '" + path + "': " + e.what());
  }
  if (!ok) throw Error(ErrorCode::Io, "cannot write plot '" + path + "'");
}

std::string shorten(const std::string& s, std::size_t n) { return s.size() <= n ? s : s.substr(0, n - 2) + ".."; }

/// A unit-square chart: x and y in [0, 1].
struct Chart {
  cv::Mat img;
  cv::Rect area;
  cv::Point at(double x, double y) const {
    return {area.x + static_cast<int>(std::lround(std::clamp(x, 0.0, 1.0) * area.width)),
            area.y + area.height - static_cast<int>(std::lround(std::clamp(y, 0.0, 1.0) * area.height))};
  }
};

Chart makeChart(const std::string& title, const std::string& subtitle, const std::string& xlabel,
                const std::string& ylabel) {
  Chart c;
  const int left = 100, top = 80, size = 620, right = 40, bottom = 90;
  c.img = cv::Mat(top + size + bottom, left + size + right, CV_8UC3, kWhite);
  c.area = cv::Rect(left, top, size, size);
  text(c.img, title, c.img.cols / 2, 28, 0.8, kBlack, 2, Align::Center);
  if (!subtitle.empty()) text(c.img, subtitle, c.img.cols / 2, 56, 0.5, kAxis, 1, Align::Center);
  for (int i = 0; i <= 10; ++i) {
    const double v = i / 10.0;
    cv::line(c.img, c.at(v, 0), c.at(v, 1), kGrid, 1);
    cv::line(c.img, c.at(0, v), c.at(1, v), kGrid, 1);
    const std::string label = fmt("%.1f", v);
    cv::line(c.img, c.at(v, 0), c.at(v, 0) + cv::Point(0, 6), kAxis, 1);
    cv::line(c.img, c.at(0, v), c.at(0, v) - cv::Point(6, 0), kAxis, 1);
    text(c.img, label, c.at(v, 0).x, c.at(v, 0).y + 20, 0.5, kAxis, 1, Align::Center);
    text(c.img, label, c.at(0, v).x - 10, c.at(0, v).y, 0.5, kAxis, 1, Align::Right);
  }
  cv::rectangle(c.img, c.area, kAxis, 1);
  text(c.img, xlabel, c.area.x + c.area.width / 2, c.area.y + c.area.height + 55, 0.65, kBlack, 1, Align::Center);
  textVertical(c.img, ylabel, 30, c.area.y + c.area.height / 2, 0.65, kBlack);
  return c;
}

struct LegendEntry {
  std::string label;
  cv::Scalar color;
  bool marker = false;  ///< a dot instead of a line
};

/// Legend box in a corner of the chart area: corner 0 = bottom right, 1 = bottom left.
void legend(Chart& c, const std::vector<LegendEntry>& entries, int corner) {
  if (entries.empty()) return;
  const double scale = 0.55;
  int w = 0;
  for (const auto& e : entries) w = std::max(w, textSize(e.label, scale, 1).width);
  const int row = 26, pad = 10, swatch = 34;
  const int bw = pad + swatch + 8 + w + pad, bh = pad + row * static_cast<int>(entries.size()) + pad / 2;
  const int x0 = corner == 0 ? c.area.x + c.area.width - bw - 12 : c.area.x + 12;
  const int y0 = c.area.y + c.area.height - bh - 12;
  cv::rectangle(c.img, cv::Rect(x0, y0, bw, bh), kWhite, cv::FILLED);
  cv::rectangle(c.img, cv::Rect(x0, y0, bw, bh), kAxis, 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = y0 + pad + row * static_cast<int>(i) + row / 2 - 2;
    if (entries[i].marker) {
      cv::circle(c.img, {x0 + pad + swatch / 2, y}, 6, entries[i].color, cv::FILLED, cv::LINE_AA);
      cv::circle(c.img, {x0 + pad + swatch / 2, y}, 6, kBlack, 1, cv::LINE_AA);
    } else {
      cv::line(c.img, {x0 + pad, y}, {x0 + pad + swatch, y}, entries[i].color, 3, cv::LINE_AA);
    }
    text(c.img, entries[i].label, x0 + pad + swatch + 8, y, scale, kBlack);
  }
}

void operatingPoint(Chart& c, double x, double y, const cv::Scalar& color) {
  cv::circle(c.img, c.at(x, y), 7, color, cv::FILLED, cv::LINE_AA);
  cv::circle(c.img, c.at(x, y), 7, kBlack, 2, cv::LINE_AA);
}

std::string levelName(const LevelMetrics& m) {
  return m.level == "none" ? std::string("no occlusion") : "occlusion " + m.level;
}

/// Sequential white -> dark blue colour map (BGR), t in [0, 1].
cv::Scalar heat(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const cv::Vec3d lo(255, 251, 247), mid(214, 158, 107), hi(107, 48, 8);
  const cv::Vec3d v = t < 0.5 ? lo + (mid - lo) * (t / 0.5) : mid + (hi - mid) * ((t - 0.5) / 0.5);
  return {v[0], v[1], v[2]};
}

}  // namespace

void drawRoc(const std::string& path, const std::vector<const LevelMetrics*>& levels, std::optional<double> threshold) {
  std::string sub = "open set: TPR = correct / enrolled, FPR = wrong names / all instances";
  Chart c = makeChart("ROC curve", sub, "false positive rate (FPR)", "true positive rate (TPR)");
  std::vector<LegendEntry> entries;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelMetrics& m = *levels[i];
    const cv::Scalar color = kPalette[i % 10];
    std::vector<cv::Point> pts;
    for (const auto& p : m.curve) pts.push_back(c.at(p.fpr, p.tpr));
    if (pts.size() >= 2) cv::polylines(c.img, pts, false, color, 2, cv::LINE_AA);
    std::string label = levelName(m);
    if (m.roc_auc) label += fmt(" (AUC %.3f)", *m.roc_auc);
    entries.push_back({label, color});
  }
  for (std::size_t i = 0; i < levels.size(); ++i)
    if (levels[i]->tpr && levels[i]->fpr) operatingPoint(c, *levels[i]->fpr, *levels[i]->tpr, kPalette[i % 10]);
  if (!levels.empty())
    entries.push_back({threshold ? fmt("operating point (threshold %.2f)", *threshold) : "operating point",
                       cv::Scalar(160, 160, 160), true});
  legend(c, entries, 0);
  save(path, c.img);
}

void drawPrecisionRecall(const std::string& path, const std::vector<const LevelMetrics*>& levels,
                         std::optional<double> threshold) {
  Chart c = makeChart("Precision-recall curve", "precision = correct / accepted, recall = correct / enrolled",
                      "recall", "precision");
  std::vector<LegendEntry> entries;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const LevelMetrics& m = *levels[i];
    const cv::Scalar color = kPalette[i % 10];
    std::vector<cv::Point> pts;
    for (const auto& p : m.curve)
      if (p.precision) pts.push_back(c.at(p.tpr, *p.precision));
    if (pts.size() >= 2) cv::polylines(c.img, pts, false, color, 2, cv::LINE_AA);
    if (pts.size() == 1) cv::circle(c.img, pts.front(), 4, color, cv::FILLED, cv::LINE_AA);
    std::string label = levelName(m);
    if (m.average_precision) label += fmt(" (AP %.3f)", *m.average_precision);
    entries.push_back({label, color});
  }
  for (std::size_t i = 0; i < levels.size(); ++i)
    if (levels[i]->recall && levels[i]->precision)
      operatingPoint(c, *levels[i]->recall, *levels[i]->precision, kPalette[i % 10]);
  if (!levels.empty())
    entries.push_back({threshold ? fmt("operating point (threshold %.2f)", *threshold) : "operating point",
                       cv::Scalar(160, 160, 160), true});
  legend(c, entries, 1);
  save(path, c.img);
}

void drawConfusion(const std::string& path, const LevelMetrics& level, std::optional<double> threshold) {
  const ConfusionMatrix& cm = level.confusion;
  const int n = static_cast<int>(cm.labels.size());
  std::vector<std::string> names;
  for (const auto& l : cm.labels) names.push_back(shorten(l, 24));
  const double name_scale = 0.55, count_scale = 0.5;
  std::size_t max_count = 1;
  int name_w = 0;
  for (int r = 0; r < n; ++r) {
    name_w = std::max(name_w, textSize(names[r], name_scale, 1).width);
    max_count = std::max(max_count, cm.rowTotal(static_cast<std::size_t>(r)));
  }
  const int cell = std::max({46, textSize(std::to_string(max_count), count_scale, 1).width + 14,
                             textSize("100%", 0.38, 1).width + 12});
  const int left = 60 + name_w + 16, top = 96;
  const int grid = cell * n;
  const int totals_w = 70, bar_w = 110;
  const int bottom = name_w + 70;
  const std::string title = "Confusion matrix, " + levelName(level);
  std::string sub = "rows: true object, columns: predicted; colour = share of the row";
  if (threshold) sub += fmt(", threshold %.2f", *threshold);
  const int width = std::max({left + grid + totals_w + bar_w + 20, 560, textSize(title, 0.75, 2).width + 40,
                              textSize(sub, 0.5, 1).width + 40});
  cv::Mat img(top + grid + bottom, width, CV_8UC3, kWhite);
  text(img, title, width / 2, 28, 0.75, kBlack, 2, Align::Center);
  text(img, sub, width / 2, 58, 0.5, kAxis, 1, Align::Center);

  for (int r = 0; r < n; ++r) {
    const std::size_t total = cm.rowTotal(static_cast<std::size_t>(r));
    for (int col = 0; col < n; ++col) {
      const std::size_t v = cm.counts[r][col];
      const double share = total ? static_cast<double>(v) / static_cast<double>(total) : 0.0;
      const cv::Rect box(left + col * cell, top + r * cell, cell, cell);
      cv::rectangle(img, box, heat(share), cv::FILLED);
      cv::rectangle(img, box, kGrid, 1);
      const cv::Scalar ink = share > 0.55 ? kWhite : kBlack;
      if (v > 0 || r == col) {
        text(img, std::to_string(v), box.x + cell / 2, box.y + cell / 2 - (total ? 6 : 0), count_scale, ink,
             r == col ? 2 : 1, Align::Center);
        if (total)
          text(img, fmt("%.0f%%", 100 * share), box.x + cell / 2, box.y + cell / 2 + 12, 0.38, ink, 1, Align::Center);
      }
    }
    // Diagonal outline: the right answers.
    cv::rectangle(img, cv::Rect(left + r * cell, top + r * cell, cell, cell), kAxis, 2);
    text(img, names[r], left - 10, top + r * cell + cell / 2, name_scale, kBlack, 1, Align::Right);
    text(img, std::to_string(total), left + grid + totals_w / 2, top + r * cell + cell / 2, count_scale, kAxis, 1,
         Align::Center);
  }
  for (int col = 0; col < n; ++col)
    textVerticalTop(img, names[col], left + col * cell + cell / 2, top + grid + 8, name_scale, kBlack);
  cv::rectangle(img, cv::Rect(left, top, grid, grid), kAxis, 1);
  text(img, "total", left + grid + totals_w / 2, top - 12, 0.5, kAxis, 1, Align::Center);
  text(img, "predicted object", left + grid / 2, top + grid + name_w + 40, 0.65, kBlack, 1, Align::Center);
  textVertical(img, "true object", 24, top + grid / 2, 0.65, kBlack);

  // Colour bar.
  const int bx = left + grid + totals_w + 20, by = top, bh = std::max(grid, 120), bw = 22;
  for (int y = 0; y < bh; ++y) cv::line(img, {bx, by + y}, {bx + bw, by + y}, heat(1.0 - double(y) / (bh - 1)), 1);
  cv::rectangle(img, cv::Rect(bx, by, bw, bh), kAxis, 1);
  for (int k = 0; k <= 4; ++k) {
    const int y = by + (bh - 1) * k / 4;
    cv::line(img, {bx + bw, y}, {bx + bw + 5, y}, kAxis, 1);
    text(img, fmt("%.0f%%", 100.0 - 25.0 * k), bx + bw + 8, y, 0.42, kAxis);
  }
  if (img.rows < by + bh + 20) cv::copyMakeBorder(img, img, 0, by + bh + 20 - img.rows, 0, 0, cv::BORDER_CONSTANT, kWhite);
  save(path, img);
}

void drawSweep(const std::string& path, const std::string& title, const std::string& subtitle, const std::string& xlabel,
               const std::string& ylabel, const std::vector<SweepCurve>& curves, const std::string& operating_label,
               int legend_corner) {
  Chart c = makeChart(title, subtitle, xlabel, ylabel);
  std::vector<LegendEntry> entries;
  bool any_operating = false;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const SweepCurve& k = curves[i];
    const cv::Scalar color = kPalette[i % 10];
    std::vector<cv::Point> pts;
    for (const auto& [x, y] : k.points) pts.push_back(c.at(x, y));
    if (pts.size() >= 2) cv::polylines(c.img, pts, false, color, 2, cv::LINE_AA);
    for (std::size_t j = 0; j < pts.size(); ++j) {
      cv::circle(c.img, pts[j], 3, color, cv::FILLED, cv::LINE_AA);
      if (j < k.labels.size() && !k.labels[j].empty()) text(c.img, k.labels[j], pts[j].x + 6, pts[j].y - 8, 0.4, kAxis);
    }
    entries.push_back({k.name, color});
  }
  for (std::size_t i = 0; i < curves.size(); ++i)
    if (curves[i].operating) {
      operatingPoint(c, curves[i].operating->first, curves[i].operating->second, kPalette[i % 10]);
      any_operating = true;
    }
  if (any_operating) entries.push_back({operating_label, cv::Scalar(160, 160, 160), true});
  legend(c, entries, legend_corner);
  save(path, c.img);
}

std::vector<std::string> writePlots(const std::string& dir, const EvaluationMetrics& metrics,
                                    std::optional<double> threshold) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw Error(ErrorCode::Io, "cannot create plot folder '" + dir + "'");
  std::vector<const LevelMetrics*> levels;
  for (const auto& m : metrics.levels) levels.push_back(&m);
  std::vector<std::string> written;
  if (levels.empty()) return written;
  const std::string roc = (fs::path(dir) / "roc.png").string();
  const std::string pr = (fs::path(dir) / "precision_recall.png").string();
  drawRoc(roc, levels, threshold);
  drawPrecisionRecall(pr, levels, threshold);
  written.push_back(roc);
  written.push_back(pr);
  for (const auto* m : levels) {
    const std::string name = m == levels.front() ? "confusion.png" : "confusion_" + m->level + ".png";
    const std::string p = (fs::path(dir) / name).string();
    drawConfusion(p, *m, threshold);
    written.push_back(p);
  }
  return written;
}

}  // namespace objrec::eval
