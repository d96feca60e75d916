// Open-set metrics on tiny hand-checkable cases: percentiles, a 3-object confusion matrix, TPR/FPR,
// precision, identity accuracy, ROC/PR sweep endpoints and areas, matching in scenes, pose statistics.
#include "objrec/eval/metrics.hpp"

#include "eval_test_util.hpp"

#include <gtest/gtest.h>

namespace objrec::eval {
namespace {

GroundTruthRow row(const std::string& object, std::optional<Eigen::Vector3d> t = std::nullopt) {
  GroundTruthRow r;
  r.object = object;
  if (t) {
    PoseTQ p;
    p.t = *t;
    r.pose = p;
  }
  return r;
}

/// An accepted detection of `object` with score `score` at translation `t`.
Detection accepted(const std::string& object, double score, Eigen::Vector3d t = Eigen::Vector3d::Zero()) {
  Detection d;
  d.object = object;
  d.best_candidate = object;
  d.valid = true;
  d.score = score;
  d.fitness = score;
  d.T_sensor_object.translation() = t;
  d.cluster_centroid = t;
  return d;
}

/// A rejected detection whose best candidate was `candidate`.
Detection rejected(const std::string& candidate, double score, Eigen::Vector3d centroid = Eigen::Vector3d::Zero()) {
  Detection d;
  d.object = kUnknownObject;
  d.best_candidate = candidate;
  d.valid = false;
  d.score = score;
  d.cluster_centroid = centroid;
  return d;
}

QueryRecord query(const std::string& id, std::vector<GroundTruthRow> truth, std::vector<Detection> dets,
                  double latency = 10) {
  QueryRecord q;
  q.id = q.base_id = id;
  q.truth = std::move(truth);
  q.detections = std::move(dets);
  q.latency_ms = latency;
  return q;
}

TEST(eval_percentile, KnownLists) {
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4, 5}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 0.9), 4.6);  // h = 3.6 -> 4 + 0.6 * (5 - 4)
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(percentile({10}, 0.99), 10.0);
  EXPECT_DOUBLE_EQ(percentile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(percentile({1, 2}, 0.25), 1.25);
}

TEST(eval_percentile, SummaryOfOneToHundred) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  const Summary s = summarize(v);
  EXPECT_EQ(s.count, 100u);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_DOUBLE_EQ(s.median, 50.5);
  EXPECT_DOUBLE_EQ(s.p90, 90.1);
  EXPECT_DOUBLE_EQ(s.p95, 95.05);
  EXPECT_DOUBLE_EQ(s.p99, 99.01);
  EXPECT_DOUBLE_EQ(s.min, 1);
  EXPECT_DOUBLE_EQ(s.max, 100);
}

/// Ten single-object queries over objects a, b, c and unknown, countable by hand:
///   q1 a->a 0.9   q2 a->a 0.8   q3 a->b 0.7 (wrong)   q4 b->b 0.85   q5 b rejected (cand b 0.3)
///   q6 c->c 0.75  q7 c->a 0.65 (wrong)   q8 unknown rejected (cand a 0.2)   q9 unknown->b 0.6 (false accept)
///   q10 c, no cluster at all.
std::vector<QueryRecord> tenQueries() {
  return {query("q1", {row("a")}, {accepted("a", 0.9)}, 5),
          query("q2", {row("a")}, {accepted("a", 0.8)}, 6),
          query("q3", {row("a")}, {accepted("b", 0.7)}, 7),
          query("q4", {row("b")}, {accepted("b", 0.85)}, 8),
          query("q5", {row("b")}, {rejected("b", 0.3)}, 9),
          query("q6", {row("c")}, {accepted("c", 0.75)}, 10),
          query("q7", {row("c")}, {accepted("a", 0.65)}, 11),
          query("q8", {row(kUnknownObject)}, {rejected("a", 0.2)}, 12),
          query("q9", {row(kUnknownObject)}, {accepted("b", 0.6)}, 13),
          query("q10", {row("c")}, {}, 100)};
}

TEST(eval_metrics, ThreeObjectConfusionMatrixCountedByHand) {
  const auto records = tenQueries();
  const EvaluationMetrics em = computeMetrics(records, {}, {"a", "b", "c"});
  ASSERT_EQ(em.levels.size(), 1u);
  EXPECT_FALSE(em.all.has_value());
  const LevelMetrics& m = em.levels.front();
  const ConfusionMatrix& cm = m.confusion;
  ASSERT_EQ(cm.labels, (std::vector<std::string>{"a", "b", "c", "unknown"}));
  const std::vector<std::vector<std::size_t>> expected{
      {2, 1, 0, 0},   // a: q1 q2 right, q3 as b
      {0, 1, 0, 1},   // b: q4 right, q5 rejected
      {1, 0, 1, 1},   // c: q7 as a, q6 right, q10 nothing
      {0, 1, 0, 1}};  // unknown: q9 accepted as b, q8 rejected
  EXPECT_EQ(cm.counts, expected);
  EXPECT_EQ(cm.at("c", "a"), 1u);
  EXPECT_EQ(cm.rowTotal(2), 3u);

  EXPECT_EQ(m.queries, 10u);
  EXPECT_EQ(m.instances, 10u);
  EXPECT_EQ(m.enrolled, 8u);
  EXPECT_EQ(m.unknown, 2u);
  EXPECT_EQ(m.correct, 4u);
  EXPECT_EQ(m.wrong_identity, 2u);
  EXPECT_EQ(m.false_reject, 2u);
  EXPECT_EQ(m.true_reject, 1u);
  EXPECT_EQ(m.false_accept, 1u);
  EXPECT_EQ(m.accepted_detections, 7u);

  EXPECT_DOUBLE_EQ(*m.tpr, 4.0 / 8);                 // correct / enrolled
  EXPECT_DOUBLE_EQ(*m.recall, 4.0 / 8);
  EXPECT_DOUBLE_EQ(*m.fpr, 3.0 / 10);                // (wrong + false accept) / all instances
  EXPECT_DOUBLE_EQ(*m.precision, 4.0 / 7);           // correct / accepted
  EXPECT_DOUBLE_EQ(*m.wrong_identity_rate, 2.0 / 8);
  EXPECT_DOUBLE_EQ(*m.false_rejection_rate, 2.0 / 8);
  EXPECT_DOUBLE_EQ(*m.unknown_rejection_rate, 1.0 / 2);
  EXPECT_DOUBLE_EQ(*m.unknown_false_accept_rate, 1.0 / 2);
  // Best candidate right: q1 q2 q4 q5 q6 (q5 although rejected); wrong: q3 q7; none: q10.
  EXPECT_DOUBLE_EQ(*m.identity_accuracy, 5.0 / 8);
  EXPECT_DOUBLE_EQ(*m.closed_set_fp_rate, 3.0 / 8);

  // Per object.
  ASSERT_EQ(m.per_object.size(), 3u);
  EXPECT_EQ(m.per_object[0].object, "a");
  EXPECT_EQ(m.per_object[0].instances, 3u);
  EXPECT_EQ(m.per_object[0].predicted, 3u);  // q1 q2 q7
  EXPECT_DOUBLE_EQ(*m.per_object[0].precision, 2.0 / 3);
  EXPECT_EQ(m.per_object[1].predicted, 3u);  // q3 q4 q9
  EXPECT_DOUBLE_EQ(*m.per_object[2].tpr, 1.0 / 3);

  // Latency over the ten calls: 5..13 and 100.
  EXPECT_DOUBLE_EQ(m.latency_ms.max, 100);
  EXPECT_DOUBLE_EQ(m.latency_ms.median, 9.5);
  EXPECT_DOUBLE_EQ(m.latency_ms.mean, 18.1);
}

TEST(eval_metrics, RocAndPrecisionRecallSweepByHand) {
  const LevelMetrics m = computeMetrics(tenQueries(), {}, {"a", "b", "c"}).levels.front();
  // Scores descending: .9 TP, .85 TP, .8 TP, .75 TP, .7 W, .65 W, .6 FA, .3 TP, .2 FA (q10 has none).
  ASSERT_EQ(m.curve.size(), 10u);
  const CurvePoint& first = m.curve.front();
  EXPECT_TRUE(std::isinf(first.threshold));
  EXPECT_DOUBLE_EQ(first.tpr, 0);
  EXPECT_DOUBLE_EQ(first.fpr, 0);
  EXPECT_FALSE(first.precision.has_value());
  const CurvePoint& p4 = m.curve[4];  // threshold 0.75: four right, nothing wrong
  EXPECT_DOUBLE_EQ(p4.threshold, 0.75);
  EXPECT_DOUBLE_EQ(p4.tpr, 0.5);
  EXPECT_DOUBLE_EQ(p4.fpr, 0);
  EXPECT_DOUBLE_EQ(*p4.precision, 1.0);
  const CurvePoint& last = m.curve.back();  // everything with a candidate accepted
  EXPECT_DOUBLE_EQ(last.threshold, 0.2);
  EXPECT_DOUBLE_EQ(last.tpr, 5.0 / 8);
  EXPECT_DOUBLE_EQ(last.fpr, 4.0 / 10);
  EXPECT_DOUBLE_EQ(*last.precision, 5.0 / 9);
  // The curve ends at the closed-set identity accuracy.
  EXPECT_DOUBLE_EQ(last.tpr, *m.identity_accuracy);
  // Areas: swept ROC = 0.3 * 0.5 + 0.1 * 0.625, extended by (1 - 0.4) * 0.625; AP = 4 * (1/8) * 1 + (1/8) * (5/8).
  EXPECT_NEAR(*m.roc_auc_swept, 0.2125, 1e-12);
  EXPECT_NEAR(*m.roc_auc, 0.5875, 1e-12);
  EXPECT_NEAR(*m.average_precision, 0.578125, 1e-12);
}

TEST(eval_metrics, ClosedSetWithoutThresholdGivesTheSeedsTpPlusFpOfOneHundredPercent) {
  // Every query accepted as its best candidate (threshold 0), no unknown objects: TPR + FPR = 1.
  std::vector<QueryRecord> r{query("1", {row("a")}, {accepted("a", 0.4)}), query("2", {row("a")}, {accepted("b", 0.3)}),
                             query("3", {row("b")}, {accepted("b", 0.2)}), query("4", {row("c")}, {accepted("a", 0.1)})};
  const LevelMetrics m = computeMetrics(r, {}, {"a", "b", "c"}).levels.front();
  EXPECT_DOUBLE_EQ(*m.tpr + *m.fpr, 1.0);
  EXPECT_DOUBLE_EQ(*m.tpr, 0.5);
  EXPECT_DOUBLE_EQ(*m.identity_accuracy + *m.closed_set_fp_rate, 1.0);
  EXPECT_DOUBLE_EQ(m.curve.back().tpr + m.curve.back().fpr, 1.0);
  EXPECT_FALSE(m.unknown_rejection_rate.has_value());  // no unknown instances: undefined, not 0
}

TEST(eval_matching, SceneDetectionsGoToRowsByNameThenNearestTranslation) {
  QueryRecord q = query("scene", {row("a", Eigen::Vector3d(0, 0, 1)), row("a", Eigen::Vector3d(0.5, 0, 1)),
                                  row("b", Eigen::Vector3d(1, 0, 1)), row(kUnknownObject, Eigen::Vector3d(-1, 0, 1))},
                        {accepted("a", 0.9, {0.49, 0, 1}),   // -> row 1 (nearest a)
                         accepted("a", 0.8, {0.02, 0, 1}),   // -> row 0
                         rejected("b", 0.3, {1.01, 0, 1}),   // -> row 2 (rejected)
                         accepted("c", 0.7, {-0.98, 0, 1}),  // -> row 3 (unknown): false accept
                         accepted("a", 0.6, {0.5, 0, 1.01}),    // duplicate of row 1: extra detection
                         accepted("b", 0.5, {3, 0, 0})});       // far from every row: extra detection
  const QueryMatch m = matchQuery(q, {});
  ASSERT_EQ(m.instances.size(), 4u);
  EXPECT_EQ(m.instances[0].detection, 1);
  EXPECT_EQ(m.instances[0].outcome, Outcome::Correct);
  EXPECT_EQ(m.instances[1].detection, 0);
  EXPECT_EQ(m.instances[1].outcome, Outcome::Correct);
  EXPECT_EQ(m.instances[2].detection, 2);
  EXPECT_EQ(m.instances[2].outcome, Outcome::FalseReject);
  EXPECT_EQ(m.instances[2].candidate, "b");
  EXPECT_DOUBLE_EQ(*m.instances[2].candidate_score, 0.3);
  EXPECT_EQ(m.instances[3].detection, 3);
  EXPECT_EQ(m.instances[3].outcome, Outcome::FalseAccept);
  EXPECT_EQ(m.extra_detections, (std::vector<int>{4, 5}));

  const LevelMetrics lm = computeMetrics({q}, {}, {"a", "b", "c"}).levels.front();
  EXPECT_EQ(lm.extra_detections, 2u);
  EXPECT_EQ(lm.extra_accepted, 2u);
  EXPECT_EQ(lm.accepted_detections, 5u);           // 3 matched + 2 extra
  EXPECT_DOUBLE_EQ(*lm.precision, 2.0 / 5);
  EXPECT_DOUBLE_EQ(*lm.tpr, 2.0 / 3);
  EXPECT_DOUBLE_EQ(*lm.fpr, 1.0 / 4);
}

TEST(eval_matching, WithoutPosesTheHigherScoreWinsAndSingleRowQueriesHaveNoGate) {
  // One row without a pose, a rejected cluster of the right object and an accepted one of another object.
  QueryRecord q = query("q", {row("a")}, {rejected("a", 0.45), accepted("b", 0.5)});
  QueryMatch m = matchQuery(q, {});
  EXPECT_EQ(m.instances[0].outcome, Outcome::WrongIdentity);
  EXPECT_EQ(m.instances[0].predicted, "b");
  EXPECT_EQ(m.extra_detections, std::vector<int>{0});
  // A single row with a pose: a wrong detection 2 m away is still that object's answer.
  q = query("q", {row("a", Eigen::Vector3d(0, 0, 1))}, {accepted("b", 0.5, {2, 0, 1})});
  m = matchQuery(q, {});
  EXPECT_EQ(m.instances[0].outcome, Outcome::WrongIdentity);
  EXPECT_TRUE(m.extra_detections.empty());
}

TEST(eval_metrics, RecogniserErrorCountsAsNothingRecognised) {
  QueryRecord q = query("q", {row("a")}, {});
  q.error = "cloud has 0 finite points";
  const LevelMetrics m = computeMetrics({q}, {}, {"a"}).levels.front();
  EXPECT_EQ(m.errors, 1u);
  EXPECT_EQ(m.false_reject, 1u);
  EXPECT_EQ(m.curve.size(), 1u);  // no candidate: only the +inf point
}

TEST(eval_metrics, PoseStatisticsOverCorrectInstancesWithGeometry) {
  std::map<std::string, ObjectGeometry> geometry{{"L", buildObjectGeometry("L", test::lShape(0.10, 0.06, 0.02, 0.01, 0.004))}};
  auto at = [](double x) { return Eigen::Vector3d(x, 0, 0.5); };
  std::vector<QueryRecord> r{
      query("1", {row("L", at(0))}, {accepted("L", 0.9, at(0.001))}),   // 1 mm: correct pose
      query("2", {row("L", at(0))}, {accepted("L", 0.9, at(0.003))}),   // 3 mm: correct pose
      query("3", {row("L", at(0))}, {accepted("L", 0.9, at(0.050))}),   // 5 cm: wrong pose
      query("4", {row("L", at(0))}, {rejected("L", 0.1)}),              // no pose to judge
      query("5", {row("L")}, {accepted("L", 0.9, at(0.0))})};          // no ground-truth pose
  const LevelMetrics m = computeMetrics(r, geometry, {"L"}).levels.front();
  EXPECT_EQ(m.pose_truth, 4u);
  EXPECT_EQ(m.pose_evaluated, 3u);
  EXPECT_EQ(m.pose_correct, 2u);
  EXPECT_DOUBLE_EQ(*m.pose_share_correct, 2.0 / 3);
  EXPECT_DOUBLE_EQ(*m.pose_end_to_end, 2.0 / 4);
  EXPECT_NEAR(m.rte_m.median, 0.003, 1e-9);
  EXPECT_NEAR(m.add_m.max, 0.050, 1e-9);  // a pure translation: ADD = offset
  EXPECT_NEAR(m.rre_deg.max, 0.0, 1e-6);
}

TEST(eval_metrics, LevelsAreSplitInRunOrder) {
  std::vector<QueryRecord> r = tenQueries();
  const OcclusionRange range{0.3, 0.4};
  for (auto q : tenQueries()) {
    q.level = range.label();
    q.id += range.idSuffix();
    q.occlusion_share = 0.35;
    q.detections.clear();  // everything lost under occlusion
    r.push_back(q);
  }
  const EvaluationMetrics em = computeMetrics(r, {}, {"a", "b", "c"}, {range});
  ASSERT_EQ(em.levels.size(), 2u);
  EXPECT_EQ(em.levels[0].level, "none");
  EXPECT_EQ(em.levels[1].level, "0.30-0.40");
  ASSERT_TRUE(em.levels[1].range.has_value());
  EXPECT_DOUBLE_EQ(em.levels[1].occlusion_share.mean, 0.35);
  EXPECT_DOUBLE_EQ(*em.levels[1].tpr, 0.0);
  EXPECT_DOUBLE_EQ(*em.levels[1].unknown_rejection_rate, 1.0);
  ASSERT_TRUE(em.all.has_value());
  EXPECT_EQ(em.all->queries, 20u);
  EXPECT_DOUBLE_EQ(*em.all->tpr, 4.0 / 16);
}

TEST(eval_metrics, ShortlistRecallAndDiagnostics) {
  auto r = tenQueries();
  r[0].diagnostics.shortlist_hit = true;
  r[1].diagnostics.shortlist_hit = false;
  r[7].diagnostics.shortlist_hit = false;  // an unknown query: not counted
  r[0].diagnostics.values["views"] = 4;
  r[1].diagnostics.values["views"] = 8;
  const LevelMetrics m = computeMetrics(r, {}, {"a", "b", "c"}).levels.front();
  EXPECT_EQ(m.shortlist_known, 2u);
  EXPECT_EQ(m.shortlist_hits, 1u);
  EXPECT_DOUBLE_EQ(*m.shortlist_recall, 0.5);
  EXPECT_DOUBLE_EQ(m.diagnostics_mean.at("views"), 6.0);
}

}  // namespace
}  // namespace objrec::eval
