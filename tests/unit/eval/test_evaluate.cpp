// The driver end to end on a tiny dataset folder, with a deterministic recogniser built from the ground truth
// with deliberate errors, so that every number of the report can be checked by hand.
#include "objrec/eval/evaluate.hpp"

#include "eval_fixture.hpp"
#include "objrec/eval/report.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace objrec::eval {
namespace {

using test::Fixture;
namespace fs = std::filesystem;

TEST(eval_driver, WholeRunWithOcclusionExhaustiveComparisonAndDiagnostics) {
  Fixture f;
  const Dataset ds = loadDataset(f.dir.str());
  std::map<std::string, std::size_t> sizes;
  std::ostringstream progress;
  EvalOptions opt;
  opt.occlusion = parseOcclusionRanges("0.1:0.2,0.3:0.4");
  opt.occlusion_seed = 5;
  opt.accept_threshold = 0.5;
  opt.progress = &progress;
  opt.progress_every = 4;
  opt.settings["db"] = "test.db";
  const DiagnoseFn diagnose = [](const RecognitionOutput&, const QueryEntry& q) {
    QueryDiagnostics d;
    d.shortlist_hit = q.id != "ell_wrong";
    d.shortlist_size = 4;
    d.values["clusters"] = 1;
    return d;
  };
  const EvalResult r = runEvaluation(ds, f.recogniser(false, &sizes), opt, f.recogniser(true), diagnose);

  // Records: 9 queries x 3 levels, per query "none" first, ids with the occlusion suffix.
  ASSERT_EQ(r.records.size(), 27u);
  ASSERT_EQ(r.exhaustive_records.size(), 27u);
  EXPECT_EQ(r.records[0].id, "box_ok");
  EXPECT_EQ(r.records[1].id, "box_ok@occl0.10-0.20");
  EXPECT_EQ(r.records[2].id, "box_ok@occl0.30-0.40");
  EXPECT_EQ(r.records[2].level, "0.30-0.40");
  EXPECT_GE(r.records[2].occlusion_share, 0.3);
  EXPECT_LE(r.records[2].occlusion_share, 0.4);
  EXPECT_LT(sizes.at("box_ok@occl0.30-0.40"), sizes.at("box_ok"));
  EXPECT_NEAR(1.0 - double(sizes.at("box_ok@occl0.30-0.40")) / sizes.at("box_ok"), r.records[2].occlusion_share, 1e-9);
  EXPECT_TRUE(r.records[21].error.has_value());  // broken
  EXPECT_EQ(*r.records[21].error, "cloud too small");
  EXPECT_NE(progress.str().find("objrec-eval: 4/9 queries"), std::string::npos) << progress.str();
  EXPECT_NE(progress.str().find("objrec-eval: 9/9 queries"), std::string::npos);

  // Geometry: the box is D2-symmetric, the L is not.
  EXPECT_EQ(r.geometry.at("box").symmetry.order(), 4u);
  EXPECT_EQ(r.geometry.at("ell").symmetry.order(), 1u);

  // Level "none", counted by hand: enrolled instances box_ok box_flip box_off ell_wrong ell_rej broken + scene
  // (2) = 8; unknown 2. Correct: box_ok box_flip box_off + 2 in the scene = 5; wrong: ell_wrong; rejected:
  // ell_rej, broken; unknown: other_rej rejected, other_fa accepted.
  ASSERT_EQ(r.metrics.levels.size(), 3u);
  const LevelMetrics& m = r.metrics.levels[0];
  EXPECT_EQ(m.instances, 10u);
  EXPECT_EQ(m.enrolled, 8u);
  EXPECT_EQ(m.correct, 5u);
  EXPECT_EQ(m.wrong_identity, 1u);
  EXPECT_EQ(m.false_reject, 2u);
  EXPECT_EQ(m.true_reject, 1u);
  EXPECT_EQ(m.false_accept, 1u);
  EXPECT_EQ(m.errors, 1u);
  EXPECT_DOUBLE_EQ(*m.tpr, 5.0 / 8);
  EXPECT_DOUBLE_EQ(*m.fpr, 2.0 / 10);
  EXPECT_DOUBLE_EQ(*m.precision, 5.0 / 7);
  EXPECT_DOUBLE_EQ(*m.identity_accuracy, 6.0 / 8);  // + ell_rej's best candidate
  EXPECT_DOUBLE_EQ(*m.unknown_rejection_rate, 0.5);
  EXPECT_EQ(m.confusion.at("ell", "box"), 1u);
  EXPECT_EQ(m.confusion.at(kUnknownObject, "ell"), 1u);
  // Poses: 5 evaluated (box_ok, box_flip, box_off, scene x2); the flip is correct through the symmetry.
  EXPECT_EQ(m.pose_evaluated, 5u);
  EXPECT_EQ(m.pose_correct, 4u);
  EXPECT_NEAR(m.rte_m.max, 0.03, 1e-4);
  // The flip's RRE is measured against its symmetric equivalent (raw: 180 degrees); symmetry axes estimated
  // from 1500 random samples are good to about half a degree.
  EXPECT_LT(m.rre_deg.max, 2.0);
  // 6 queries with an enrolled object and diagnostics ("broken" threw first), ell_wrong missed.
  EXPECT_DOUBLE_EQ(*m.shortlist_recall, 5.0 / 6);
  EXPECT_DOUBLE_EQ(m.diagnostics_mean.at("clusters"), 1.0);

  // The exhaustive run fixes ell_wrong.
  ASSERT_TRUE(r.exhaustive_metrics.has_value());
  EXPECT_DOUBLE_EQ(*r.exhaustive_metrics->levels[0].identity_accuracy, 7.0 / 8);

  // Report.
  const auto& rep = r.report;
  EXPECT_EQ(rep["dataset"]["queries"], 9);
  EXPECT_EQ(rep["dataset"]["instances"], 10);
  EXPECT_EQ(rep["settings"]["db"], "test.db");
  EXPECT_EQ(rep["levels"].size(), 3u);
  EXPECT_TRUE(rep.contains("all"));
  EXPECT_EQ(rep["errors"]["count"], 6);  // "broken" at each level, in both runs
  EXPECT_EQ(rep["compare_exhaustive"]["levels"][0]["shortlist_minus_exhaustive"]["identity_accuracy"], -0.125);
  EXPECT_EQ(rep["occlusion_table"][2]["level"], "0.30-0.40");
}

TEST(eval_driver, SameSeedSameOcclusionsOtherSeedOthers) {
  Fixture f;
  const Dataset ds = loadDataset(f.dir.str());
  EvalOptions opt;
  opt.occlusion = parseOcclusionRanges("0.2:0.3");
  std::map<std::string, std::size_t> a, b, c;
  runEvaluation(ds, f.recogniser(false, &a), opt);
  runEvaluation(ds, f.recogniser(false, &b), opt);
  opt.occlusion_seed = 99;
  runEvaluation(ds, f.recogniser(false, &c), opt);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(eval_driver, DatasetSymmetryHintsOverrideDetection) {
  Fixture f;
  // Claim the (D2-symmetric) box has no symmetry: its flipped answer then counts as a wrong pose.
  std::ofstream(f.dir.path() / "dataset.json") << R"({"objects": {"box": {"symmetry": "none"}, "ell": {"symmetry": "unknown"}}})";
  const Dataset ds = loadDataset(f.dir.str());
  const EvalResult r = runEvaluation(ds, f.recogniser(false));
  const ObjectGeometry& box = r.geometry.at("box");
  EXPECT_EQ(box.symmetry_source, "dataset.json");
  EXPECT_EQ(box.symmetry_hint, "none");
  EXPECT_EQ(box.symmetry.order(), 1u);
  EXPECT_EQ(box.detected.order(), 4u);
  EXPECT_EQ(r.geometry.at("ell").symmetry_source, "detected");  // "unknown" is no class: detection stands
  EXPECT_EQ(r.metrics.levels[0].pose_correct, 3u);              // box_flip is now wrong
  const auto& obj = r.report["objects"][0];
  EXPECT_EQ(obj["name"], "box");
  EXPECT_EQ(obj["symmetry"]["source"], "dataset.json");
  EXPECT_EQ(obj["symmetry"]["detected"]["order"], 4);
  EXPECT_EQ(obj["symmetry"]["detected_agrees"], false);
  EvalOptions opt;
  opt.use_symmetry_hints = false;
  EXPECT_EQ(runEvaluation(ds, f.recogniser(false), opt).metrics.levels[0].pose_correct, 4u);
}

TEST(eval_driver, AnUnreadableQueryCloudStopsTheRunNamingTheFile) {
  Fixture f;
  // A header without points. (A file without any PCD header crashes PCL 1.13's PCDReader itself.)
  std::ofstream(f.dir.path() / "queries/box_off.pcd") << "VERSION .7\nFIELDS x y z\n";
  const Dataset ds = loadDataset(f.dir.str());
  try {
    runEvaluation(ds, f.recogniser(false));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("box_off.pcd"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace objrec::eval
