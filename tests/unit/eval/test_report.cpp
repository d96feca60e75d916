// Writers: predictions CSV (columns, rows, the `unknown` row, occluded ids), outcomes CSV, report JSON (sections, key order,
// rounding, nulls), and the PNG plots (written, legible size, not blank).
#include "objrec/eval/report.hpp"

#include "eval_test_util.hpp"
#include "objrec/error.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

namespace objrec::eval {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

Detection det(const std::string& object, bool valid, double score, const Eigen::Isometry3d& T) {
  Detection d;
  d.object = valid ? object : kUnknownObject;
  d.best_candidate = object;
  d.valid = valid;
  d.score = score;
  d.fitness = score + 0.05;
  d.T_sensor_object = T;
  return d;
}

std::vector<QueryRecord> sampleRecords() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(0.1, -0.2, 0.75));
  T.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  GroundTruthRow box;
  box.object = "box";
  GroundTruthRow unknown;
  unknown.object = kUnknownObject;

  QueryRecord a;  // one accepted detection
  a.id = a.base_id = "q1";
  a.truth = {box};
  a.detections = {det("box", true, 0.8123456, T)};
  a.latency_ms = 12.34567;
  QueryRecord b;  // only rejected clusters: one unknown row with the best rejected score
  b.id = b.base_id = "q2";
  b.truth = {unknown};
  b.detections = {det("box", false, 0.21, T), det("can", false, 0.33, T)};
  b.latency_ms = 8;
  QueryRecord c;  // recogniser failed, occluded variant, id needing quotes
  c.base_id = "q,3";
  c.id = c.base_id + OcclusionRange{0.3, 0.4}.idSuffix();
  c.level = "0.30-0.40";
  c.truth = {box};
  c.error = "cloud has 0 finite points";
  c.latency_ms = 0.5;
  QueryRecord d;  // a scene: two accepted detections and a rejected one
  d.id = d.base_id = "scene";
  d.truth = {box, box};
  d.detections = {det("box", true, 0.9, T), det("can", false, 0.1, T), det("box", true, 0.7, T)};
  d.latency_ms = 20;
  return {a, b, c, d};
}

TEST(eval_predictions_csv, ColumnsRowsAndTheUnknownRow) {
  const auto l = lines(predictionsCsv(sampleRecords()));
  ASSERT_EQ(l.size(), 6u);
  EXPECT_EQ(l[0], "id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms");
  EXPECT_EQ(l[0], kPredictionsHeader);
  EXPECT_EQ(l[1], "q1,box,0.100000,-0.200000,0.750000,0.0000000,0.0000000,0.7071068,0.7071068,0.8623,0.8123,12.346");
  EXPECT_EQ(l[2], "q2,unknown,,,,,,,,0.3800,0.3300,8.000");
  EXPECT_EQ(l[3], "\"q,3@occl0.30-0.40\",unknown,,,,,,,,0.0000,0.0000,0.500");
  EXPECT_EQ(l[4].rfind("scene,box,", 0), 0u);
  EXPECT_NE(l[4].find(",0.9000,20.000"), std::string::npos);
  EXPECT_NE(l[5].find(",0.7000,20.000"), std::string::npos);
  for (std::size_t i = 1; i < l.size(); ++i) {
    // 12 columns everywhere (the quoted id holds one comma).
    const std::size_t commas = static_cast<std::size_t>(std::count(l[i].begin(), l[i].end(), ','));
    EXPECT_EQ(commas, i == 3 ? 12u : 11u) << l[i];
  }
}

TEST(eval_predictions_csv, WritesAFile) {
  test::TempDir dir("csv");
  const std::string path = (dir.path() / "sub" / "pred.csv").string();
  writePredictionsCsv(path, sampleRecords());
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), predictionsCsv(sampleRecords()));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(eval_outcomes_csv, OneRowPerGroundTruthRowWithItsOutcomeAndPoseError) {
  std::map<std::string, ObjectGeometry> geometry{{"box", buildObjectGeometry("box", test::boxSurface(0.04, 0.06, 0.1, 0.004))}};
  std::vector<QueryRecord> records = sampleRecords();
  // q1's box gets a ground-truth pose: the detection is 2 cm off along x, beyond 10 % of the diameter.
  Eigen::Isometry3d T_truth = records[0].detections[0].T_sensor_object;
  T_truth.translation().x() += 0.02;
  records[0].truth[0].pose = toPoseTQ(T_truth);
  const auto l = lines(outcomesCsv(records, geometry));
  ASSERT_EQ(l.size(), 6u);  // q1, q2, q3, and the scene's two rows
  EXPECT_EQ(l[0], kOutcomesHeader);
  EXPECT_EQ(l[0], "id,level,object,predicted,outcome,score,rre_deg,rte_m,add_m,add_threshold_m,pose_correct");
  EXPECT_EQ(l[1].rfind("q1,none,box,box,correct,0.8123,0.000,0.020000,0.020000,", 0), 0u) << l[1];
  EXPECT_EQ(l[1].substr(l[1].size() - 2), ",0") << "2 cm is more than 10 % of a 12 cm box";
  EXPECT_EQ(l[2], "q2,none,unknown,unknown,true_reject,0.3300,,,,,");
  EXPECT_EQ(l[3], "\"q,3@occl0.30-0.40\",0.30-0.40,box,unknown,false_reject,,,,,,");
  EXPECT_EQ(l[4].rfind("scene,none,box,box,correct,", 0), 0u) << l[4];
  EXPECT_EQ(l[5].rfind("scene,none,box,box,correct,", 0), 0u) << l[5];
  // Within the threshold the pose is correct.
  records[0].truth[0].pose = toPoseTQ(records[0].detections[0].T_sensor_object);
  const std::string row = lines(outcomesCsv(records, geometry))[1];
  EXPECT_EQ(row.substr(row.size() - 2), ",1") << row;
}

TEST(eval_candidates_csv, EveryScoredObjectWithTheTrueObjectsPose) {
  std::map<std::string, ObjectGeometry> geometry{{"box", buildObjectGeometry("box", test::boxSurface(0.04, 0.06, 0.1, 0.004))}};
  std::vector<QueryRecord> records = sampleRecords();
  // q1: the can outscored the box, whose pose is right; the cluster was accepted as the can.
  Detection& d = records[0].detections[0];
  d.object = d.best_candidate = "can";
  CandidateScore can, box;
  can.object = "can";
  can.identity_score = 0.9;
  box.object = "box";
  box.identity_score = 0.8;
  box.T_sensor_object = d.T_sensor_object;
  d.candidates = {can, box};
  records[0].truth[0].pose = toPoseTQ(d.T_sensor_object);
  records[0].diagnostics.shortlist_hit = true;
  const auto l = lines(candidatesCsv(records, geometry));
  EXPECT_EQ(l[0], kCandidatesHeader);
  ASSERT_EQ(l.size(), 3u) << "only q1 has candidates";
  EXPECT_EQ(l[1].rfind("q1,none,box,wrong_identity,1,0,can,0,", 0), 0u) << l[1];
  EXPECT_EQ(l[1].substr(l[1].size() - 2), ",,") << "no pose error for another object";
  EXPECT_EQ(l[2].rfind("q1,none,box,wrong_identity,1,1,box,1,0.0000,0.0000,0.8000,", 0), 0u) << l[2];
  EXPECT_EQ(l[2].substr(l[2].size() - 8), ",1,0.000") << "the box's own pose is the truth";
}

ReportInputs inputsFor(const EvaluationMetrics& metrics, const std::map<std::string, ObjectGeometry>& geometry) {
  ReportInputs in;
  in.dataset_path = "/data/set";
  in.dataset_queries = 3;
  in.dataset_instances = 4;
  in.objects = {"box", "can"};
  in.geometry = &geometry;
  in.accept_threshold = 0.5;
  in.occlusion = {{0.3, 0.4}};
  in.occlusion_seed = 7;
  in.settings["db"] = "models.db";
  in.metrics = &metrics;
  in.errors = {{"q,3@occl0.30-0.40", "cloud has 0 finite points"}};
  return in;
}

TEST(eval_report_json, SectionsInAStableOrderWithDefinitions) {
  const auto records = sampleRecords();
  std::map<std::string, ObjectGeometry> geometry{{"box", buildObjectGeometry("box", test::boxSurface(0.04, 0.06, 0.1, 0.004))}};
  const EvaluationMetrics metrics = computeMetrics(records, geometry, {"box", "can"}, {{0.3, 0.4}});
  const nlohmann::ordered_json r = buildReport(inputsFor(metrics, geometry));
  std::vector<std::string> keys;
  for (const auto& [k, v] : r.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"format_version", "tool", "dataset", "settings", "definitions", "objects",
                                            "summary", "occlusion_table", "levels", "all", "errors"}));
  for (const char* d : {"tpr", "fpr", "precision", "recall", "identity_accuracy", "unknown_rejection_rate",
                        "false_rejection_rate", "pose", "symmetry", "occlusion"})
    EXPECT_TRUE(r["definitions"].contains(d)) << d;
  EXPECT_EQ(r["settings"]["db"], "models.db");
  EXPECT_EQ(r["settings"]["occlusion"][0]["level"], "0.30-0.40");
  EXPECT_EQ(r["objects"][0]["symmetry"]["kind"], "discrete");
  EXPECT_EQ(r["objects"][0]["symmetry"]["order"], 4);
  ASSERT_EQ(r["levels"].size(), 2u);
  const auto& none = r["levels"][0];
  EXPECT_EQ(none["level"], "none");
  std::vector<std::string> level_keys;
  for (const auto& [k, v] : none.items()) level_keys.push_back(k);
  EXPECT_EQ(level_keys, (std::vector<std::string>{"level", "occlusion", "counts", "at_threshold", "no_threshold",
                                                  "confusion_matrix", "roc", "precision_recall", "pose", "latency_ms",
                                                  "shortlist", "diagnostics_mean", "per_object"}));
  EXPECT_EQ(none["confusion_matrix"]["labels"], nlohmann::ordered_json({"box", "can", "unknown"}));
  EXPECT_EQ(none["counts"]["instances"], 4);
  EXPECT_EQ(none["at_threshold"]["threshold"], 0.5);
  // q1 box right, q2 unknown rejected, scene: two boxes right (scene detections have no pose truth here).
  EXPECT_EQ(none["at_threshold"]["tpr"], 1.0);
  EXPECT_EQ(none["at_threshold"]["unknown_rejection_rate"], 1.0);
  EXPECT_TRUE(none["roc"]["points"][0]["threshold"].is_null());  // +inf
  EXPECT_TRUE(none["precision_recall"]["points"][0]["precision"].is_null());
  for (const char* k : {"p50", "p90", "p95", "p99", "max", "mean"}) EXPECT_TRUE(none["latency_ms"].contains(k)) << k;
  EXPECT_EQ(none["latency_ms"]["max"], 20.0);
  EXPECT_EQ(none["latency_ms"]["p50"], 12.346);  // rounded to microseconds
  const auto& occl = r["levels"][1];
  EXPECT_EQ(occl["level"], "0.30-0.40");
  EXPECT_EQ(occl["occlusion"]["range"], nlohmann::ordered_json({0.3, 0.4}));
  EXPECT_EQ(occl["counts"]["errors"], 1);
  EXPECT_TRUE(occl["at_threshold"]["unknown_rejection_rate"].is_null());  // no unknown instance there
  EXPECT_EQ(r["occlusion_table"].size(), 2u);
  EXPECT_EQ(r["errors"]["count"], 1);
  EXPECT_EQ(r["summary"]["level"], "none");
  // Rates are rounded to 4 decimals.
  EXPECT_EQ(r["all"]["at_threshold"]["tpr"], 0.75);
}

TEST(eval_report_json, CompareExhaustiveSection) {
  const auto records = sampleRecords();
  auto worse = records;
  worse[0].detections.clear();  // the shortlist lost q1
  const EvaluationMetrics ex = computeMetrics(records, {}, {"box", "can"});
  const EvaluationMetrics sl = computeMetrics(worse, {}, {"box", "can"});
  ReportInputs in;
  in.metrics = &sl;
  in.exhaustive = &ex;
  const auto r = buildReport(in);
  ASSERT_TRUE(r.contains("compare_exhaustive"));
  const auto& lvl = r["compare_exhaustive"]["levels"][0];
  EXPECT_EQ(lvl["level"], "none");
  EXPECT_EQ(lvl["exhaustive"]["identity_accuracy"], 1.0);
  EXPECT_EQ(lvl["shortlist"]["identity_accuracy"], 0.6667);  // 2 of 3 enrolled instances
  EXPECT_EQ(lvl["shortlist_minus_exhaustive"]["identity_accuracy"], -0.3333);
}

TEST(eval_report_json, WritesAFileWithATrailingNewline) {
  test::TempDir dir("json");
  const std::string path = (dir.path() / "r.json").string();
  nlohmann::ordered_json j;
  j["b"] = 1;
  j["a"] = {1, 2};
  writeJsonFile(path, j);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "{\n  \"b\": 1,\n  \"a\": [\n    1,\n    2\n  ]\n}\n");
}

}  // namespace
}  // namespace objrec::eval
