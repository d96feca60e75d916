// The PNG plots (written, legible size, not blank) and writeOutputs, which ties the writers together. A binary of
// its own: OpenCV's image codecs take a fifth of a second to load, paid by every test process that links them.
#include "eval_fixture.hpp"
#include "objrec/error.hpp"
#include "objrec/eval/plots.hpp"
#include "objrec/eval/report.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <set>

namespace objrec::eval {
namespace {

namespace fs = std::filesystem;
using test::Fixture;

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

/// A PNG that exists, is big enough to read, and is not blank (many colours, real contrast).
void expectLegiblePng(const std::string& path, int min_w, int min_h) {
  ASSERT_TRUE(fs::exists(path)) << path;
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << path;
  EXPECT_GE(img.cols, min_w) << path;
  EXPECT_GE(img.rows, min_h) << path;
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 30.0) << path;
  std::set<int> colours;
  for (int y = 0; y < img.rows; y += 2)
    for (int x = 0; x < img.cols; x += 2) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      colours.insert(p[0] << 16 | p[1] << 8 | p[2]);
    }
  EXPECT_GT(colours.size(), 20u) << path;
}

TEST(eval_plots, RocPrAndConfusionPngsAreWrittenAndNotBlank) {
  test::TempDir dir("plots");
  // Ten queries over three objects, one level plus an occluded copy with lower scores.
  std::vector<QueryRecord> records;
  const char* objects[] = {"horse", "big_detergent", "chocolate"};
  for (int i = 0; i < 30; ++i) {
    QueryRecord q;
    q.id = q.base_id = "q" + std::to_string(i);
    GroundTruthRow row;
    row.object = i % 10 == 9 ? kUnknownObject : objects[i % 3];
    q.truth = {row};
    const std::string guess = i % 7 == 3 ? objects[(i + 1) % 3] : objects[i % 3];
    q.detections = {det(guess, (i % 5) != 4, 0.3 + 0.02 * i, Eigen::Isometry3d::Identity())};
    q.latency_ms = 10 + i;
    records.push_back(q);
    q.level = "0.30-0.40";
    q.id += "@occl0.30-0.40";
    q.detections[0].score *= 0.8;
    records.push_back(q);
  }
  const EvaluationMetrics m = computeMetrics(records, {}, {"horse", "big_detergent", "chocolate"}, {{0.3, 0.4}});
  const auto files = writePlots((dir.path() / "plots").string(), m, 0.5);
  ASSERT_EQ(files.size(), 4u);
  expectLegiblePng((dir.path() / "plots/roc.png").string(), 600, 600);
  expectLegiblePng((dir.path() / "plots/precision_recall.png").string(), 600, 600);
  expectLegiblePng((dir.path() / "plots/confusion.png").string(), 400, 300);
  expectLegiblePng((dir.path() / "plots/confusion_0.30-0.40.png").string(), 400, 300);
}

TEST(eval_plots, UnwritablePathIsAnIoError) {
  LevelMetrics m;
  m.confusion.labels = {"a", "unknown"};
  m.confusion.counts = {{1, 0}, {0, 1}};
  try {
    drawConfusion("/nonexistent/dir/c.png", m, std::nullopt);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Io);
  }
}

TEST(eval_driver, WritesPredictionsReportAndPlots) {
  Fixture f;
  const Dataset ds = loadDataset(f.dir.str());
  EvalOptions opt;
  opt.occlusion = parseOcclusionRanges("0.3:0.4");
  const EvalResult r = runEvaluation(ds, f.recogniser(false), opt);
  OutputPaths out;
  out.predictions_csv = (f.dir.path() / "out/pred.csv").string();
  out.report_json = (f.dir.path() / "out/report.json").string();
  out.plots_dir = (f.dir.path() / "out/plots").string();
  const auto files = writeOutputs(r, out, 0.5);
  EXPECT_EQ(files.size(), 2u + 4u);  // csv, json, roc, pr, two confusion matrices

  std::ifstream csv(out.predictions_csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(csv, l);) lines.push_back(l);
  // Per level: box_ok box_flip box_off ell_wrong other_fa (1 each), scene (2), and unknown rows for ell_rej,
  // other_rej, broken: 10 rows, times two levels, plus the header.
  ASSERT_EQ(lines.size(), 21u);
  EXPECT_EQ(lines[0], kPredictionsHeader);
  EXPECT_EQ(lines[1].rfind("box_ok,box,", 0), 0u);
  EXPECT_EQ(lines[2].rfind("box_ok@occl0.30-0.40,box,", 0), 0u);
  std::size_t unknown_rows = 0;
  for (const auto& l : lines) unknown_rows += l.find(",unknown,,,,,,,,") != std::string::npos ? 1 : 0;
  EXPECT_EQ(unknown_rows, 6u);

  std::ifstream js(out.report_json);
  const auto report = nlohmann::json::parse(js);
  EXPECT_EQ(report["tool"], "objrec-eval");
  EXPECT_EQ(report["levels"][1]["level"], "0.30-0.40");
  EXPECT_TRUE(fs::exists(f.dir.path() / "out/plots/confusion_0.30-0.40.png"));
}

}  // namespace
}  // namespace objrec::eval
