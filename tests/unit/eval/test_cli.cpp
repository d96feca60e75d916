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
                                     q((out / "plots").string()) + " --occlude 0.3:0.4 --seed 3");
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

}  // namespace
}  // namespace objrec::eval
