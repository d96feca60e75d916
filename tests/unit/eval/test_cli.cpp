// Process-level test of objrec-eval: the built executable on a small generated dataset enrolled with
// objrec-enroll (the real recogniser), plus its bad-input paths and exit codes.
#include "eval_test_util.hpp"
#include "objrec/datagen/dataset.hpp"
#include "objrec/datagen/presets.hpp"
#include "objrec/error.hpp"
#include "objrec/eval/report.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace objrec::eval {
namespace {

namespace fs = std::filesystem;

using testsupport::ProcessResult;
using testsupport::q;
using testsupport::readFile;

ProcessResult run(const fs::path& dir, const std::string& exe, const std::string& args) {
  return testsupport::runProcess(q(exe) + " " + args, dir);
}

ProcessResult eval(const fs::path& dir, const std::string& args) { return run(dir, OBJREC_EVAL_EXE, args); }

TEST(eval_cli, RunsADatasetEndToEndWithOcclusionAndPlots) {
  test::TempDir tmp("cli");
  datagen::DatasetSpec spec = datagen::presetSpec("test-small");
  spec.objects = {"cereal_box", "mug"};
  spec.unknown = {"torus"};
  spec.unknown_fraction = 0.25f;
  spec.views = 2;
  spec.frames = 1;
  spec.queries = 4;
  spec.scenes = 0;
  const std::string data = (tmp.path() / "data").string();
  datagen::generateDataset(spec, data);
  const std::string db = (tmp.path() / "models.db").string();
  const ProcessResult enrol = run(tmp.path(), OBJREC_ENROLL_EXE, "--db " + q(db) + " import --dataset " + q(data));
  ASSERT_EQ(enrol.exit_code, 0) << enrol.err;

  const fs::path out = tmp.path() / "out";
  const ProcessResult r = eval(tmp.path(), "--db " + q(db) + " --dataset " + q(data) + " --predictions " +
                                     q((out / "pred.csv").string()) + " --report " + q((out / "report.json").string()) +
                                     " --outcomes " + q((out / "outcomes.csv").string()) + " --plots " +
                                     q((out / "plots").string()) + " --evidence " + q((out / "evidence.csv").string()) +
                                     " --occlude 0.3:0.4 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("4/4 queries"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("level 0.30-0.40: TPR"), std::string::npos) << r.err;

  std::istringstream csv(readFile(out / "pred.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, kPredictionsHeader);
  std::size_t rows = 0, occluded = 0;
  while (std::getline(csv, line)) {
    ++rows;
    occluded += line.find("@occl0.30-0.40,") != std::string::npos ? 1 : 0;
  }
  EXPECT_GE(rows, 8u);  // at least one row per query and level
  EXPECT_GE(occluded, 4u);

  // One outcome row per ground-truth row and level: 4 queries of one object each, twice.
  std::istringstream outcomes(readFile(out / "outcomes.csv"));
  std::getline(outcomes, line);
  EXPECT_EQ(line, kOutcomesHeader);
  std::size_t outcome_rows = 0;
  while (std::getline(outcomes, line)) ++outcome_rows;
  EXPECT_EQ(outcome_rows, 8u);

  const auto report = nlohmann::json::parse(readFile(out / "report.json"));
  EXPECT_EQ(report["dataset"]["queries"], 4);
  EXPECT_EQ(report["levels"].size(), 2u);
  EXPECT_EQ(report["settings"]["catalogue_version"], 4);
  EXPECT_EQ(report["objects"].size(), 2u);
  EXPECT_EQ(report["objects"][0]["symmetry"]["source"], "dataset.json");  // datagen names the classes
  EXPECT_EQ(report["levels"][0]["confusion_matrix"]["labels"],
            nlohmann::json({"cereal_box", "mug", "unknown"}));
  for (const char* png : {"roc.png", "precision_recall.png", "confusion.png", "confusion_0.30-0.40.png"})
    EXPECT_GT(fs::file_size(out / "plots" / png), 5000u) << png;

  // The evidence of every scored cluster, and the acceptance model fitted to it and written into a config that
  // objrec-eval then reads.
  std::istringstream evidence(readFile(out / "evidence.csv"));
  std::getline(evidence, line);
  EXPECT_EQ(line.rfind("id,level,object,candidate,identity_right,", 0), 0u) << line;
  for (const char* column : {",cluster_explained,", ",explained,", ",occluded,", ",contradicted,", ",unobserved,",
                             ",free_space,", ",margin,", ",acceptance,"})
    EXPECT_NE(line.find(column), std::string::npos) << column;
  std::size_t evidence_rows = 0;
  while (std::getline(evidence, line)) ++evidence_rows;
  EXPECT_GE(evidence_rows, 6u);
  const fs::path fitted = out / "fitted.yaml";
  const ProcessResult fit = run(tmp.path(), OBJREC_FIT_EXE, "--evidence " + q((out / "evidence.csv").string()) +
                                                                " --l2 1 --write " + q(fitted.string()));
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const std::string yaml = readFile(fitted);
  EXPECT_NE(yaml.find("decide_by: calibrated"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("w_fit:"), std::string::npos);
  const ProcessResult reread = eval(tmp.path(), "--config " + q(fitted.string()) + " --print-config");
  ASSERT_EQ(reread.exit_code, 0) << reread.err;
  EXPECT_NE(reread.out.find("decide_by: calibrated"), std::string::npos);
}

TEST(eval_cli, FitAcceptanceNamesWhatIsWrongWithItsInput) {
  test::TempDir tmp("cli_fit");
  const int invalid = exitCodeFor(ErrorCode::InvalidInput), not_found = exitCodeFor(ErrorCode::NotFound);
  ProcessResult r = run(tmp.path(), OBJREC_FIT_EXE, "--evidence " + q((tmp.path() / "none.csv").string()));
  EXPECT_EQ(r.exit_code, not_found) << r.err;
  std::ofstream(tmp.path() / "predictions.csv") << "id,object,score\nq1,mug,0.9\n";
  r = run(tmp.path(), OBJREC_FIT_EXE, "--evidence " + q((tmp.path() / "predictions.csv").string()));
  EXPECT_EQ(r.exit_code, invalid);
  EXPECT_NE(r.err.find("no column 'level'"), std::string::npos) << r.err;
  r = run(tmp.path(), OBJREC_FIT_EXE, "--evidence x.csv --features fit,nonsense");
  EXPECT_EQ(r.exit_code, invalid);
}

TEST(eval_cli, BadInputsExitWithTheirCodes) {
  test::TempDir tmp("cli_bad");
  const int invalid = exitCodeFor(ErrorCode::InvalidInput), not_found = exitCodeFor(ErrorCode::NotFound);
  ProcessResult r = eval(tmp.path(), "--dataset x --predictions p.csv --report r.json");
  EXPECT_EQ(r.exit_code, invalid);
  EXPECT_NE(r.err.find("--db is required"), std::string::npos) << r.err;
  std::ofstream(tmp.path() / "empty.db") << "";
  r = eval(tmp.path(), "--db " + q((tmp.path() / "empty.db").string()) +
                           " --dataset x --predictions p.csv --report r.json --occlude 30:40");
  EXPECT_EQ(r.exit_code, invalid);
  EXPECT_NE(r.err.find("occlusion range"), std::string::npos) << r.err;
  r = eval(tmp.path(), "--db " + q((tmp.path() / "missing.db").string()) +
                           " --dataset x --predictions p.csv --report r.json");
  EXPECT_EQ(r.exit_code, not_found);
  r = eval(tmp.path(), "--db " + q((tmp.path() / "empty.db").string()) + " --dataset " +
                           q((tmp.path() / "nope").string()) + " --predictions p.csv --report r.json");
  EXPECT_EQ(r.exit_code, not_found);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  r = eval(tmp.path(), "--no-such-option");
  EXPECT_EQ(r.exit_code, invalid);
  r = eval(tmp.path(), "--print-config");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("accept_threshold"), std::string::npos);
}

// Real range scans, leave one scan out: every Stanford bunny scan is queried against views built from the
// other nine (objrec-realscans, objrec-enroll import, objrec-eval, as the held-out benchmark runs them).
TEST(eval_cli, EveryRealBunnyScanIsRecognisedFromTheOtherScans) {
  const fs::path conf = fs::path(OBJREC_SHARED_DATA) / "stanford_bunny" / "bun.conf";
  if (!fs::exists(conf)) GTEST_SKIP() << "no " << conf << " (../shared/data is absent)";
  test::TempDir tmp("cli_realscans");
  const fs::path folds = tmp.path() / "folds";
  ProcessResult r = run(tmp.path(), OBJREC_REALSCANS_EXE, "--conf " + q(conf.string()) + " --object bunny --range 0.6 --out " +
                                                              q(folds.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int fold_count = 0;
  for (const auto& fold : fs::directory_iterator(folds)) {
    ++fold_count;
    const std::string name = fold.path().filename().string(), db = (tmp.path() / (name + ".db")).string();
    r = run(tmp.path(), OBJREC_ENROLL_EXE, "--db " + q(db) + " import --dataset " + q(fold.path().string()));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const fs::path outcomes = tmp.path() / (name + ".outcomes.csv"), evidence = tmp.path() / (name + ".evidence.csv");
    r = eval(tmp.path(), "--db " + q(db) + " --dataset " + q(fold.path().string()) + " --predictions " +
                             q((tmp.path() / (name + ".csv")).string()) + " --report " +
                             q((tmp.path() / (name + ".json")).string()) + " --outcomes " + q(outcomes.string()) +
                             " --evidence " + q(evidence.string()));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    if (name == "bunny-chin") {
      // The chin scan sees the underside, which every other scan had turned away from or hidden: the seed's
      // fitness counts it against the bunny, the seen fitness leaves it out.
      std::istringstream ev(readFile(evidence));
      std::string header, row;
      ASSERT_TRUE(std::getline(ev, header) && std::getline(ev, row));
      const auto column = [&](const std::string& key) {
        std::istringstream h(header), v(row);
        std::string k, x;
        while (std::getline(h, k, ',') && std::getline(v, x, ','))
          if (k == key) return std::stod(x);
        ADD_FAILURE() << "no column " << key;
        return 0.0;
      };
      EXPECT_LT(column("fitness"), 0.85) << row;
      EXPECT_GT(column("seen_fitness"), column("fitness") + 0.1) << row;
    }
    std::istringstream rows(readFile(outcomes));
    std::string line;
    std::getline(rows, line);
    ASSERT_EQ(line, kOutcomesHeader);
    ASSERT_TRUE(std::getline(rows, line)) << name;
    EXPECT_NE(line.find(",bunny,bunny,correct,"), std::string::npos) << name << ": " << line;
    EXPECT_EQ(line.substr(line.rfind(',') + 1), "1") << name << ": pose not correct: " << line;
  }
  EXPECT_EQ(fold_count, 10);
}

}  // namespace
}  // namespace objrec::eval
