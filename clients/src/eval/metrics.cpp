#include "objrec/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

namespace objrec::eval {
namespace {

std::optional<double> ratio(std::size_t num, std::size_t den) {
  if (den == 0) return std::nullopt;
  return static_cast<double>(num) / static_cast<double>(den);
}

/// One matched candidate in a threshold sweep.
enum class SweepKind { TruePositive, WrongIdentity, FalseAccept, Extra };
struct SweepEntry {
  double score;
  SweepKind kind;
};

/// Sweeps the threshold over every distinct score, from +inf down (see metrics.hpp for the rates).
std::vector<CurvePoint> sweep(std::vector<SweepEntry> entries, std::size_t enrolled, std::size_t instances) {
  std::stable_sort(entries.begin(), entries.end(), [](const SweepEntry& a, const SweepEntry& b) { return a.score > b.score; });
  std::vector<CurvePoint> points;
  CurvePoint first;
  first.threshold = std::numeric_limits<double>::infinity();
  points.push_back(first);
  std::size_t tp = 0, wrong = 0, fa = 0, extra = 0;
  for (std::size_t i = 0; i < entries.size();) {
    const double s = entries[i].score;
    for (; i < entries.size() && entries[i].score == s; ++i) {
      switch (entries[i].kind) {
        case SweepKind::TruePositive: ++tp; break;
        case SweepKind::WrongIdentity: ++wrong; break;
        case SweepKind::FalseAccept: ++fa; break;
        case SweepKind::Extra: ++extra; break;
      }
    }
    CurvePoint p;
    p.threshold = s;
    p.tpr = ratio(tp, enrolled).value_or(0);
    p.fpr = ratio(wrong + fa, instances).value_or(0);
    p.precision = ratio(tp, tp + wrong + fa + extra);
    points.push_back(p);
  }
  return points;
}

std::vector<CurvePoint> thin(const std::vector<CurvePoint>& points, std::size_t max_points) {
  if (max_points < 2 || points.size() <= max_points) return points;
  std::vector<CurvePoint> out;
  const double step = static_cast<double>(points.size() - 1) / static_cast<double>(max_points - 1);
  for (std::size_t j = 0; j < max_points; ++j) out.push_back(points[static_cast<std::size_t>(std::llround(j * step))]);
  return out;
}

}  // namespace

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  p = std::clamp(p, 0.0, 1.0);
  const double h = static_cast<double>(values.size() - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

Summary summarize(const std::vector<double>& values) {
  Summary s;
  s.count = values.size();
  if (values.empty()) return s;
  std::vector<double> v = values;
  std::sort(v.begin(), v.end());
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  s.median = percentile(v, 0.5);
  s.p90 = percentile(v, 0.9);
  s.p95 = percentile(v, 0.95);
  s.p99 = percentile(v, 0.99);
  s.min = v.front();
  s.max = v.back();
  return s;
}

std::size_t ConfusionMatrix::at(const std::string& truth, const std::string& predicted) const {
  const auto r = std::find(labels.begin(), labels.end(), truth);
  const auto c = std::find(labels.begin(), labels.end(), predicted);
  if (r == labels.end() || c == labels.end()) return 0;
  return counts[static_cast<std::size_t>(r - labels.begin())][static_cast<std::size_t>(c - labels.begin())];
}

std::size_t ConfusionMatrix::rowTotal(std::size_t row) const {
  return std::accumulate(counts.at(row).begin(), counts.at(row).end(), std::size_t{0});
}

LevelMetrics computeLevelMetrics(const std::string& level, const std::vector<const QueryRecord*>& records,
                                 const std::map<std::string, ObjectGeometry>& geometry,
                                 const std::vector<std::string>& objects, const MetricsOptions& options) {
  LevelMetrics m;
  m.level = level;

  std::vector<QueryMatch> matches;
  matches.reserve(records.size());
  std::set<std::string> names(objects.begin(), objects.end());
  for (const QueryRecord* r : records) {
    matches.push_back(matchQuery(*r, geometry, options.add_threshold_share));
    for (const auto& row : r->truth) names.insert(row.object);
    for (const auto& d : r->detections)
      if (d.accepted()) names.insert(d.object);
  }
  names.erase(kUnknownObject);
  m.confusion.labels.assign(names.begin(), names.end());
  m.confusion.labels.push_back(kUnknownObject);
  const std::size_t L = m.confusion.labels.size();
  m.confusion.counts.assign(L, std::vector<std::size_t>(L, 0));
  auto labelIndex = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(m.confusion.labels.begin(), m.confusion.labels.end(), name) -
                                    m.confusion.labels.begin());
  };
  std::vector<ObjectMetrics> per_object(L - 1);
  for (std::size_t i = 0; i + 1 < L; ++i) per_object[i].object = m.confusion.labels[i];

  std::vector<SweepEntry> entries;
  std::vector<double> latency, occlusion, rre, rte, add;
  std::map<std::string, std::pair<double, std::size_t>> diag;
  std::size_t identity_hits = 0;

  for (std::size_t qi = 0; qi < records.size(); ++qi) {
    const QueryRecord& rec = *records[qi];
    const QueryMatch& match = matches[qi];
    ++m.queries;
    if (rec.error) ++m.errors;
    latency.push_back(rec.latency_ms);
    occlusion.push_back(rec.occlusion_share);
    bool has_enrolled = false;
    for (const auto& inst : match.instances) {
      ++m.instances;
      const std::size_t t = labelIndex(inst.true_object), p = labelIndex(inst.predicted);
      ++m.confusion.counts[t][p];
      if (inst.predicted != kUnknownObject) {
        ++m.accepted_detections;
        ++per_object[p].predicted;
      }
      if (inst.enrolled) {
        has_enrolled = true;
        ++m.enrolled;
        ObjectMetrics& om = per_object[t];
        ++om.instances;
        if (inst.candidate == inst.true_object) ++identity_hits;
        switch (inst.outcome) {
          case Outcome::Correct: ++m.correct; ++om.correct; break;
          case Outcome::WrongIdentity: ++m.wrong_identity; ++om.wrong; break;
          default: ++m.false_reject; ++om.rejected; break;
        }
        if (inst.candidate_score)
          entries.push_back({*inst.candidate_score, inst.candidate == inst.true_object ? SweepKind::TruePositive
                                                                                        : SweepKind::WrongIdentity});
        if (rec.truth[inst.row].pose && geometry.count(inst.true_object)) {
          ++m.pose_truth;
          if (inst.pose) {
            ++m.pose_evaluated;
            ++om.pose_evaluated;
            rre.push_back(inst.pose->rre_deg);
            rte.push_back(inst.pose->rte_m);
            add.push_back(inst.pose->add_m);
            if (inst.pose->correct) {
              ++m.pose_correct;
              ++om.pose_correct;
            }
          }
        }
      } else {
        ++m.unknown;
        if (inst.outcome == Outcome::FalseAccept) ++m.false_accept; else ++m.true_reject;
        if (inst.candidate_score) entries.push_back({*inst.candidate_score, SweepKind::FalseAccept});
      }
    }
    for (int di : match.extra_detections) {
      const Detection& d = rec.detections[static_cast<std::size_t>(di)];
      ++m.extra_detections;
      if (d.accepted()) {
        ++m.extra_accepted;
        ++m.accepted_detections;
        ++per_object[labelIndex(d.object)].predicted;
      }
      if (d.hasCandidate()) entries.push_back({d.score, SweepKind::Extra});
    }
    if (has_enrolled && rec.diagnostics.shortlist_hit) {
      ++m.shortlist_known;
      if (*rec.diagnostics.shortlist_hit) ++m.shortlist_hits;
    }
    for (const auto& [k, v] : rec.diagnostics.values) {
      diag[k].first += v;
      ++diag[k].second;
    }
  }

  // Rates at the configured threshold (the recogniser's decisions).
  m.tpr = ratio(m.correct, m.enrolled);
  m.recall = m.tpr;
  m.fpr = ratio(m.wrong_identity + m.false_accept, m.instances);
  m.precision = ratio(m.correct, m.accepted_detections);
  m.wrong_identity_rate = ratio(m.wrong_identity, m.enrolled);
  m.false_rejection_rate = ratio(m.false_reject, m.enrolled);
  m.unknown_rejection_rate = ratio(m.true_reject, m.unknown);
  m.unknown_false_accept_rate = ratio(m.false_accept, m.unknown);
  m.identity_accuracy = ratio(identity_hits, m.enrolled);
  if (m.identity_accuracy) m.closed_set_fp_rate = 1.0 - *m.identity_accuracy;

  // Threshold sweep (ROC and precision-recall).
  const std::vector<CurvePoint> curve = sweep(entries, m.enrolled, m.instances);
  if (m.enrolled > 0 && m.instances > 0) {
    double auc = 0, ap = 0;
    for (std::size_t i = 1; i < curve.size(); ++i) {
      auc += (curve[i].fpr - curve[i - 1].fpr) * (curve[i].tpr + curve[i - 1].tpr) / 2;
      ap += (curve[i].tpr - curve[i - 1].tpr) * curve[i].precision.value_or(0);
    }
    m.roc_auc_swept = auc;
    m.roc_auc = auc + (1.0 - curve.back().fpr) * curve.back().tpr;
    m.average_precision = ap;
  }
  m.curve = thin(curve, options.max_curve_points);

  m.rre_deg = summarize(rre);
  m.rte_m = summarize(rte);
  m.add_m = summarize(add);
  m.pose_share_correct = ratio(m.pose_correct, m.pose_evaluated);
  m.pose_end_to_end = ratio(m.pose_correct, m.pose_truth);
  m.latency_ms = summarize(latency);
  m.occlusion_share = summarize(occlusion);
  m.shortlist_recall = ratio(m.shortlist_hits, m.shortlist_known);
  for (const auto& [k, v] : diag) m.diagnostics_mean[k] = v.first / static_cast<double>(v.second);
  for (auto& om : per_object) {
    om.tpr = ratio(om.correct, om.instances);
    om.precision = ratio(om.correct, om.predicted);
    om.pose_share_correct = ratio(om.pose_correct, om.pose_evaluated);
  }
  m.per_object = std::move(per_object);
  return m;
}

EvaluationMetrics computeMetrics(const std::vector<QueryRecord>& records,
                                 const std::map<std::string, ObjectGeometry>& geometry,
                                 const std::vector<std::string>& objects, const std::vector<OcclusionRange>& ranges,
                                 const MetricsOptions& options) {
  std::vector<std::string> order{"none"};
  for (const auto& r : ranges) order.push_back(r.label());
  std::map<std::string, std::vector<const QueryRecord*>> by_level;
  std::vector<const QueryRecord*> all;
  for (const auto& r : records) {
    if (std::find(order.begin(), order.end(), r.level) == order.end()) order.push_back(r.level);
    by_level[r.level].push_back(&r);
    all.push_back(&r);
  }
  EvaluationMetrics out;
  for (const auto& level : order) {
    auto it = by_level.find(level);
    if (it == by_level.end()) continue;
    LevelMetrics m = computeLevelMetrics(level, it->second, geometry, objects, options);
    for (const auto& r : ranges)
      if (r.label() == level) m.range = r;
    out.levels.push_back(std::move(m));
  }
  if (out.levels.size() > 1) out.all = computeLevelMetrics("all", all, geometry, objects, options);
  return out;
}

}  // namespace objrec::eval
