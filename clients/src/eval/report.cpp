#include "objrec/eval/report.hpp"

#include "objrec/error.hpp"
#include "objrec/pose.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace objrec::eval {

const char* const kPredictionsHeader = "id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms";
const char* const kOutcomesHeader =
    "id,level,object,predicted,outcome,score,rre_deg,rte_m,add_m,add_threshold_m,pose_correct";

namespace {

using ojson = nlohmann::ordered_json;

double roundTo(double v, int digits) {
  if (!std::isfinite(v)) return v;
  const double f = std::pow(10.0, digits);
  const double r = std::round(v * f) / f;
  return r == 0 ? 0.0 : r;  // no "-0"
}
ojson num(double v, int digits) {
  if (!std::isfinite(v)) return nullptr;
  return roundTo(v, digits);
}
ojson rate(const std::optional<double>& v) { return v ? num(*v, 4) : ojson(nullptr); }

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, roundTo(v, digits));
  return buf;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

void writeAtomically(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(ErrorCode::Io, "cannot write '" + tmp + "'");
    out << text;
    out.flush();
    if (!out) throw Error(ErrorCode::Io, "writing '" + tmp + "' failed");
  }
  fs::rename(tmp, path, ec);
  if (ec) throw Error(ErrorCode::Io, "cannot move '" + tmp + "' to '" + path + "': " + ec.message());
}

ojson summaryJson(const Summary& s, int digits) {
  ojson j;
  j["count"] = s.count;
  j["mean"] = num(s.mean, digits);
  j["median"] = num(s.median, digits);
  j["p90"] = num(s.p90, digits);
  j["max"] = num(s.max, digits);
  return j;
}

ojson latencyJson(const Summary& s) {
  ojson j;
  j["count"] = s.count;
  j["p50"] = num(s.median, 3);
  j["p90"] = num(s.p90, 3);
  j["p95"] = num(s.p95, 3);
  j["p99"] = num(s.p99, 3);
  j["max"] = num(s.max, 3);
  j["mean"] = num(s.mean, 3);
  return j;
}

ojson threshold(double t) { return std::isfinite(t) ? num(t, 6) : ojson(nullptr); }

ojson compareSide(const LevelMetrics& m) {
  ojson j;
  j["identity_accuracy"] = rate(m.identity_accuracy);
  j["tpr"] = rate(m.tpr);
  j["pose_share_correct"] = rate(m.pose_share_correct);
  j["pose_end_to_end_rate"] = rate(m.pose_end_to_end);
  j["latency_p50_ms"] = num(m.latency_ms.median, 3);
  return j;
}

std::optional<double> diff(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a || !b) return std::nullopt;
  return *a - *b;
}

}  // namespace

std::string predictionsCsv(const std::vector<QueryRecord>& records) {
  std::ostringstream out;
  out << kPredictionsHeader << "\n";
  for (const auto& rec : records) {
    const std::string id = csvField(rec.id);
    const std::string latency = fixed(rec.latency_ms, 3);
    bool any = false;
    for (const auto& d : rec.detections) {
      if (!d.accepted()) continue;
      any = true;
      const PoseTQ p = toPoseTQ(d.T_sensor_object);
      out << id << "," << csvField(d.object) << "," << fixed(p.t.x(), 6) << "," << fixed(p.t.y(), 6) << ","
          << fixed(p.t.z(), 6) << "," << fixed(p.q.x(), 7) << "," << fixed(p.q.y(), 7) << "," << fixed(p.q.z(), 7)
          << "," << fixed(p.q.w(), 7) << "," << fixed(d.fitness, 4) << "," << fixed(d.score, 4) << "," << latency
          << "\n";
    }
    if (!any) {
      // Nothing recognised: one `unknown` row, empty pose, the best rejected cluster's fitness and score.
      const Detection* best = nullptr;
      for (const auto& d : rec.detections)
        if (!best || d.score > best->score) best = &d;
      out << id << "," << kUnknownObject << ",,,,,,,," << fixed(best ? best->fitness : 0.0, 4) << ","
          << fixed(best ? best->score : 0.0, 4) << "," << latency << "\n";
    }
  }
  return out.str();
}

void writePredictionsCsv(const std::string& path, const std::vector<QueryRecord>& records) {
  writeAtomically(path, predictionsCsv(records));
}

std::string outcomesCsv(const std::vector<QueryRecord>& records, const std::map<std::string, ObjectGeometry>& geometry,
                        double add_threshold_share) {
  std::ostringstream out;
  out << kOutcomesHeader << "\n";
  for (const auto& rec : records) {
    const QueryMatch match = matchQuery(rec, geometry, add_threshold_share);
    for (const auto& inst : match.instances) {
      out << csvField(rec.id) << "," << csvField(rec.level) << "," << csvField(inst.true_object) << ","
          << csvField(inst.predicted) << "," << toString(inst.outcome) << ",";
      if (inst.detection >= 0) out << fixed(rec.detections[static_cast<std::size_t>(inst.detection)].score, 4);
      if (inst.pose)
        out << "," << fixed(inst.pose->rre_deg, 3) << "," << fixed(inst.pose->rte_m, 6) << ","
            << fixed(inst.pose->add_m, 6) << "," << fixed(inst.pose->add_threshold_m, 6) << ","
            << (inst.pose->correct ? 1 : 0);
      else
        out << ",,,,,";
      out << "\n";
    }
  }
  return out.str();
}

const char* const kEvidenceHeader =
    "id,level,object,candidate,identity_right,outcome,pose_correct,cluster_size,fitness,coverage,combined_score,"
    "identity_score,score,noise_m,inlier_distance_m,cluster_explained,residual_m,explained,occluded,contradicted,"
    "unobserved,free_space,margin,acceptance,depth_noise_m,unobserved_silhouette,seen_fitness";

std::string evidenceCsv(const std::vector<QueryRecord>& records, const std::map<std::string, ObjectGeometry>& geometry,
                        double add_threshold_share) {
  std::ostringstream out;
  out << kEvidenceHeader << "\n";
  for (const auto& rec : records) {
    const QueryMatch match = matchQuery(rec, geometry, add_threshold_share);
    for (const auto& inst : match.instances) {
      if (inst.detection < 0) continue;  // no cluster: nothing was measured
      const Detection& d = rec.detections[static_cast<std::size_t>(inst.detection)];
      const std::string candidate = d.candidateLabel();
      const Evidence& e = d.evidence;
      out << csvField(rec.id) << "," << csvField(rec.level) << "," << csvField(inst.true_object) << ","
          << csvField(candidate) << "," << (inst.enrolled && candidate == inst.true_object ? 1 : 0) << ","
          << toString(inst.outcome) << "," << (inst.pose ? (inst.pose->correct ? "1" : "0") : "") << ","
          << d.cluster_size << "," << fixed(d.fitness, 4) << "," << fixed(d.coverage, 4) << ","
          << fixed(d.combined_score, 4) << "," << fixed(d.identity_score, 4) << "," << fixed(d.score, 4) << ","
          << fixed(e.noise_m, 6) << "," << fixed(e.inlier_distance_m, 6) << "," << fixed(e.cluster_explained, 4) << ","
          << fixed(e.residual_m, 6) << "," << fixed(e.explained, 4) << "," << fixed(e.occluded, 4) << ","
          << fixed(e.contradicted, 4) << "," << fixed(e.unobserved, 4) << "," << fixed(e.free_space, 4) << ","
          << fixed(e.margin, 4) << "," << fixed(e.acceptance, 4) << ",";
      const auto noise = rec.diagnostics.values.find("depth_noise_m");
      if (noise != rec.diagnostics.values.end()) out << fixed(noise->second, 6);
      out << "," << fixed(e.unobserved_silhouette, 4) << "," << fixed(e.seen_fitness, 4) << "\n";
    }
  }
  return out.str();
}

const char* const kCandidatesHeader =
    "id,level,object,outcome,shortlist_hit,rank,candidate,identity_right,fitness,coverage,identity_score,score,"
    "acceptance,margin,unobserved,contradicted,pose_correct,rre_deg";

std::string candidatesCsv(const std::vector<QueryRecord>& records, const std::map<std::string, ObjectGeometry>& geometry,
                          double add_threshold_share) {
  std::ostringstream out;
  out << kCandidatesHeader << "\n";
  for (const auto& rec : records) {
    const QueryMatch match = matchQuery(rec, geometry, add_threshold_share);
    const std::string hit = rec.diagnostics.shortlist_hit ? (*rec.diagnostics.shortlist_hit ? "1" : "0") : "";
    for (const auto& inst : match.instances) {
      if (inst.detection < 0) continue;
      const Detection& d = rec.detections[static_cast<std::size_t>(inst.detection)];
      const GroundTruthRow& row = rec.truth[inst.row];
      const auto g = geometry.find(row.object);
      for (std::size_t k = 0; k < d.candidates.size(); ++k) {
        const CandidateScore& c = d.candidates[k];
        const bool right = inst.enrolled && c.object == inst.true_object;
        out << csvField(rec.id) << "," << csvField(rec.level) << "," << csvField(inst.true_object) << ","
            << toString(inst.outcome) << "," << hit << "," << k << "," << csvField(c.object) << "," << (right ? 1 : 0)
            << "," << fixed(c.fitness, 4) << "," << fixed(c.coverage, 4) << "," << fixed(c.identity_score, 4) << ","
            << fixed(c.score, 4) << "," << fixed(c.evidence.acceptance, 4) << "," << fixed(c.evidence.margin, 4) << ","
            << fixed(c.evidence.unobserved, 4) << "," << fixed(c.evidence.contradicted, 4) << ",";
        if (right && row.pose && g != geometry.end()) {
          const PoseError e = poseError(g->second, c.T_sensor_object, toIsometry(*row.pose), add_threshold_share);
          out << (e.correct ? 1 : 0) << "," << fixed(e.rre_deg, 3);
        } else {
          out << ",";
        }
        out << "\n";
      }
    }
  }
  return out.str();
}

void writeCandidatesCsv(const std::string& path, const std::vector<QueryRecord>& records,
                        const std::map<std::string, ObjectGeometry>& geometry, double add_threshold_share) {
  writeAtomically(path, candidatesCsv(records, geometry, add_threshold_share));
}

void writeEvidenceCsv(const std::string& path, const std::vector<QueryRecord>& records,
                      const std::map<std::string, ObjectGeometry>& geometry, double add_threshold_share) {
  writeAtomically(path, evidenceCsv(records, geometry, add_threshold_share));
}

void writeOutcomesCsv(const std::string& path, const std::vector<QueryRecord>& records,
                      const std::map<std::string, ObjectGeometry>& geometry, double add_threshold_share) {
  writeAtomically(path, outcomesCsv(records, geometry, add_threshold_share));
}

void writeJsonFile(const std::string& path, const ojson& json) { writeAtomically(path, json.dump(2) + "\n"); }

ojson definitionsJson() {
  ojson d;
  d["instance"] =
      "The unit of counting: one ground-truth row of queries.csv (one per query in the seed's protocol, one per "
      "object instance in a scene). Detections are matched to rows greedily by object name and nearest "
      "translation (accepted same-name first, then accepted any name, then rejected clusters).";
  d["outcomes"] =
      "Enrolled object: correct (accepted, right name), wrong_identity (accepted, other name) or false_reject "
      "(rejected or no cluster). Unknown object: true_reject (rejected or no cluster) or false_accept (accepted "
      "under any name).";
  d["tpr"] = "True positive rate = correct / enrolled instances (= recall, the identification rate).";
  d["fpr"] =
      "False positive rate = (wrong_identity + false_accept) / all instances: the share of instances given a "
      "wrong name. Without unknown instances and without a threshold, TPR + FPR = 100 % as in the seed.";
  d["precision"] = "correct / accepted detections (extra detections matched to no row included).";
  d["recall"] = "= TPR.";
  d["wrong_identity_rate"] = "wrong_identity / enrolled instances.";
  d["false_rejection_rate"] = "false_reject / enrolled instances (enrolled object answered 'unknown').";
  d["unknown_rejection_rate"] = "true_reject / unknown instances.";
  d["unknown_false_accept_rate"] = "false_accept / unknown instances (= 1 - unknown_rejection_rate).";
  d["identity_accuracy"] =
      "Closed-set top-1: enrolled instances whose best candidate (ignoring the threshold) is the true object / "
      "enrolled instances. The seed's 'true positive rate without threshold'; no_threshold.fp_rate is 1 minus it.";
  d["at_threshold"] = "Rates from the recogniser's own decisions (valid / object) at its configured threshold.";
  d["roc"] =
      "Threshold sweep: at threshold tau every matched detection is accepted as its best candidate when its score "
      ">= tau; points from tau = +inf (null, nothing accepted) down to the lowest score. The curve ends where every "
      "candidate is accepted, not necessarily at (1, 1); auc extends it horizontally from there to FPR = 1 (what no "
      "threshold reaches stays unreached), auc_swept is the trapezoid area under the swept part alone.";
  d["precision_recall"] =
      "Same sweep; precision is undefined (null) while nothing is accepted; average_precision = sum of "
      "(recall_i - recall_(i-1)) * precision_i.";
  d["pose"] =
      "For correct instances with a ground-truth pose. RRE = arccos((trace(R_est^T R_gt') - 1) / 2) [deg], RTE = "
      "|t_est - t_gt'| [m], ADD = mean over model points p of |T_est p - T_gt' p| [m], where T_gt' = T_gt S is the "
      "symmetric equivalent of the true pose (S ranges over the object's detected symmetries) with the smallest "
      "ADD (BOP's MSSD with the mean). A pose is correct when ADD < 10 % of the object's diameter. share_correct = "
      "correct poses / evaluated poses; end_to_end_rate = correct poses / enrolled instances with a pose.";
  d["symmetry"] =
      "Detected from the union of the object's model views: candidate rigid transforms S about the centroid "
      "(rotations by 2 pi / n, n <= 12, about the principal axes; 180-degree flips about axes in a plane of equal "
      "moments; any axis when all three moments are equal; continuous when every 5-degree step passes), axis "
      "refined, angle kept exact. The points are split into two random halves A and B; S is accepted when the mean "
      "distance from S*A to B is at most tolerance_m = baseline_m (the identity's value, i.e. what the sampling "
      "alone gives) + min(max(0.25 * point spacing, 0.5 % diameter), 2 % diameter), and at most 2 % of the points "
      "are farther than 2 * tolerance_m (so that a handle or a knob breaks the symmetry); the elements must form a "
      "group. When dataset.json names an object's symmetry class (objects.<name>.symmetry, as tests/datagen writes "
      "it), that class is used (source 'dataset.json') and the detected group is reported beside it.";
  d["latency_ms"] = "Wall time of one recogniser call per query; percentiles interpolate linearly between ranks.";
  d["shortlist_recall"] =
      "Share of queries with an enrolled object (and shortlist diagnostics) whose true object(s) were among the "
      "candidate views sent to RANSAC.";
  d["occlusion"] =
      "Seed's generator: a random point of the cloud, every point within a radius around it removed, the radius set "
      "so that the removed share lies in [LO, HI] (target drawn uniformly). Deterministic per (query id, range, "
      "seed). Occluded variants have CSV ids <id>@occl<LO>-<HI>.";
  return d;
}

ojson levelJson(const LevelMetrics& m, std::optional<double> thr) {
  ojson j;
  j["level"] = m.level;
  ojson occ;
  occ["range"] = m.range ? ojson::array({m.range->lo, m.range->hi}) : ojson(nullptr);
  occ["removed_share"] = {{"mean", num(m.occlusion_share.mean, 4)},
                          {"min", num(m.occlusion_share.min, 4)},
                          {"max", num(m.occlusion_share.max, 4)}};
  j["occlusion"] = occ;

  ojson c;
  c["queries"] = m.queries;
  c["instances"] = m.instances;
  c["enrolled_instances"] = m.enrolled;
  c["unknown_instances"] = m.unknown;
  c["correct"] = m.correct;
  c["wrong_identity"] = m.wrong_identity;
  c["false_reject"] = m.false_reject;
  c["true_reject"] = m.true_reject;
  c["false_accept"] = m.false_accept;
  c["accepted_detections"] = m.accepted_detections;
  c["extra_detections"] = m.extra_detections;
  c["extra_accepted"] = m.extra_accepted;
  c["errors"] = m.errors;
  j["counts"] = c;

  ojson at;
  at["threshold"] = thr ? num(*thr, 6) : ojson(nullptr);
  at["tpr"] = rate(m.tpr);
  at["fpr"] = rate(m.fpr);
  at["precision"] = rate(m.precision);
  at["recall"] = rate(m.recall);
  at["wrong_identity_rate"] = rate(m.wrong_identity_rate);
  at["false_rejection_rate"] = rate(m.false_rejection_rate);
  at["unknown_rejection_rate"] = rate(m.unknown_rejection_rate);
  at["unknown_false_accept_rate"] = rate(m.unknown_false_accept_rate);
  j["at_threshold"] = at;

  ojson nt;
  nt["identity_accuracy"] = rate(m.identity_accuracy);
  nt["tp_rate"] = rate(m.identity_accuracy);
  nt["fp_rate"] = rate(m.closed_set_fp_rate);
  j["no_threshold"] = nt;

  ojson cm;
  cm["rows"] = "true object";
  cm["columns"] = "predicted object";
  cm["labels"] = m.confusion.labels;
  cm["counts"] = m.confusion.counts;
  j["confusion_matrix"] = cm;

  ojson roc, pr;
  roc["auc"] = rate(m.roc_auc);
  roc["auc_swept"] = rate(m.roc_auc_swept);
  pr["average_precision"] = rate(m.average_precision);
  ojson rp = ojson::array(), pp = ojson::array();
  for (const auto& p : m.curve) {
    rp.push_back({{"threshold", threshold(p.threshold)}, {"fpr", num(p.fpr, 4)}, {"tpr", num(p.tpr, 4)}});
    pp.push_back({{"threshold", threshold(p.threshold)}, {"recall", num(p.tpr, 4)}, {"precision", rate(p.precision)}});
  }
  roc["points"] = rp;
  pr["points"] = pp;
  j["roc"] = roc;
  j["precision_recall"] = pr;

  ojson pose;
  pose["truth"] = m.pose_truth;
  pose["evaluated"] = m.pose_evaluated;
  pose["correct"] = m.pose_correct;
  pose["share_correct"] = rate(m.pose_share_correct);
  pose["end_to_end_rate"] = rate(m.pose_end_to_end);
  pose["rre_deg"] = summaryJson(m.rre_deg, 3);
  pose["rte_m"] = summaryJson(m.rte_m, 6);
  pose["add_m"] = summaryJson(m.add_m, 6);
  j["pose"] = pose;

  j["latency_ms"] = latencyJson(m.latency_ms);
  j["shortlist"] = {{"queries", m.shortlist_known}, {"hits", m.shortlist_hits}, {"recall", rate(m.shortlist_recall)}};
  ojson dg = ojson::object();
  for (const auto& [k, v] : m.diagnostics_mean) dg[k] = num(v, 4);
  j["diagnostics_mean"] = dg;

  ojson po = ojson::array();
  for (const auto& o : m.per_object) {
    po.push_back({{"object", o.object},
                  {"instances", o.instances},
                  {"correct", o.correct},
                  {"wrong_identity", o.wrong},
                  {"rejected", o.rejected},
                  {"predicted", o.predicted},
                  {"tpr", rate(o.tpr)},
                  {"precision", rate(o.precision)},
                  {"pose_evaluated", o.pose_evaluated},
                  {"pose_correct", o.pose_correct},
                  {"pose_share_correct", rate(o.pose_share_correct)}});
  }
  j["per_object"] = po;
  return j;
}

ojson objectJson(const ObjectGeometry& g, double add_threshold_share) {
  ojson j;
  j["name"] = g.name;
  j["model_points"] = g.input_points;
  j["reference_points"] = g.points.size();
  j["points_source"] = g.points_source;
  j["diameter_m"] = num(g.diameter, 6);
  j["point_spacing_m"] = num(g.spacing, 6);
  j["add_threshold_m"] = num(add_threshold_share * g.diameter, 6);
  j["outliers_removed"] = g.outliers_removed;
  const char* kinds[] = {"none", "discrete", "continuous", "spherical"};
  auto group = [&](const SymmetryGroup& sg, bool elements) {
    ojson s;
    s["kind"] = kinds[static_cast<int>(sg.kind)];
    s["order"] = sg.order();
    s["description"] = sg.describe();
    if (sg.kind == SymmetryGroup::Kind::Continuous)
      s["axis"] = {num(sg.axis.x(), 4), num(sg.axis.y(), 4), num(sg.axis.z(), 4)};
    if (elements) {
      ojson el = ojson::array();
      for (const auto& S : sg.elements) {
        const Eigen::AngleAxisd aa(S.linear());
        el.push_back({{"angle_deg", num(aa.angle() * 180.0 / M_PI, 2)},
                      {"axis", {num(aa.axis().x(), 4), num(aa.axis().y(), 4), num(aa.axis().z(), 4)}}});
      }
      s["elements"] = el;
    }
    return s;
  };
  ojson s = group(g.symmetry, true);
  s["source"] = g.symmetry_source;
  if (!g.symmetry_hint.empty()) s["hint"] = g.symmetry_hint;
  s["tolerance_m"] = num(g.detected.tolerance, 6);
  s["baseline_m"] = num(g.detected.baseline, 6);
  if (g.symmetry_source != "detected") {
    s["detected"] = group(g.detected, false);
    s["detected_agrees"] = g.detected.kind == g.symmetry.kind && g.detected.order() == g.symmetry.order();
  }
  j["symmetry"] = s;
  return j;
}

ojson buildReport(const ReportInputs& in) {
  ojson r;
  r["format_version"] = 1;
  r["tool"] = "objrec-eval";
  r["dataset"] = {{"path", in.dataset_path},
                  {"queries", in.dataset_queries},
                  {"instances", in.dataset_instances},
                  {"objects", in.objects},
                  {"hints", ojson::parse(in.dataset_hints.dump())}};
  ojson s;
  s["accept_threshold"] = in.accept_threshold ? num(*in.accept_threshold, 6) : ojson(nullptr);
  ojson occ = ojson::array();
  for (const auto& o : in.occlusion) occ.push_back({{"level", o.label()}, {"lo", o.lo}, {"hi", o.hi}});
  s["occlusion"] = occ;
  s["occlusion_seed"] = in.occlusion_seed;
  s["add_threshold_share_of_diameter"] = in.metrics_options.add_threshold_share;
  for (const auto& [k, v] : in.settings.items()) s[k] = v;
  r["settings"] = s;
  r["definitions"] = definitionsJson();

  ojson objs = ojson::array();
  if (in.geometry)
    for (const auto& [name, g] : *in.geometry) objs.push_back(objectJson(g, in.metrics_options.add_threshold_share));
  r["objects"] = objs;

  if (in.metrics && !in.metrics->levels.empty()) {
    const LevelMetrics& base = in.metrics->levels.front();
    ojson sum;
    sum["level"] = base.level;
    sum["tpr"] = rate(base.tpr);
    sum["fpr"] = rate(base.fpr);
    sum["precision"] = rate(base.precision);
    sum["identity_accuracy"] = rate(base.identity_accuracy);
    sum["unknown_rejection_rate"] = rate(base.unknown_rejection_rate);
    sum["false_rejection_rate"] = rate(base.false_rejection_rate);
    sum["pose_share_correct"] = rate(base.pose_share_correct);
    sum["pose_end_to_end_rate"] = rate(base.pose_end_to_end);
    sum["latency_p50_ms"] = num(base.latency_ms.median, 3);
    r["summary"] = sum;

    ojson table = ojson::array();
    ojson levels = ojson::array();
    for (const auto& m : in.metrics->levels) {
      table.push_back({{"level", m.level},
                       {"removed_share_mean", num(m.occlusion_share.mean, 4)},
                       {"queries", m.queries},
                       {"tp_rate_no_threshold", rate(m.identity_accuracy)},
                       {"fp_rate_no_threshold", rate(m.closed_set_fp_rate)},
                       {"tpr", rate(m.tpr)},
                       {"fpr", rate(m.fpr)}});
      levels.push_back(levelJson(m, in.accept_threshold));
    }
    r["occlusion_table"] = table;
    r["levels"] = levels;
    if (in.metrics->all) r["all"] = levelJson(*in.metrics->all, in.accept_threshold);
  }

  if (in.metrics && in.exhaustive) {
    ojson cmp = ojson::array();
    for (const auto& m : in.metrics->levels)
      for (const auto& e : in.exhaustive->levels) {
        if (e.level != m.level) continue;
        ojson d;
        d["identity_accuracy"] = rate(diff(m.identity_accuracy, e.identity_accuracy));
        d["tpr"] = rate(diff(m.tpr, e.tpr));
        d["pose_share_correct"] = rate(diff(m.pose_share_correct, e.pose_share_correct));
        d["pose_end_to_end_rate"] = rate(diff(m.pose_end_to_end, e.pose_end_to_end));
        d["latency_p50_ms"] = num(m.latency_ms.median - e.latency_ms.median, 3);
        cmp.push_back({{"level", m.level},
                       {"shortlist", compareSide(m)},
                       {"exhaustive", compareSide(e)},
                       {"shortlist_minus_exhaustive", d},
                       {"shortlist_recall", rate(m.shortlist_recall)}});
      }
    r["compare_exhaustive"] = {{"note", "exhaustive = shortlist disabled (every view goes to RANSAC); a negative "
                                        "shortlist_minus_exhaustive accuracy is what the shortlist costs"},
                               {"levels", cmp}};
  }

  ojson errs = ojson::array();
  for (std::size_t i = 0; i < in.errors.size() && i < 50; ++i)
    errs.push_back({{"id", in.errors[i].first}, {"message", in.errors[i].second}});
  r["errors"] = {{"count", in.errors.size()}, {"first", errs}};
  return r;
}

}  // namespace objrec::eval
