// Real TrashCan and SUIM frames (../shared/data/underwater): a detection on a pipe frame overlapping its mask,
// the dataset reader, and the figures the defaults reach on TrashCan (training figures: the defaults were chosen
// on these frames; README, "Underwater"). Skipped with a message when the data is absent.
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/underwater.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

using namespace objrec::underwater;

namespace {

const std::string kData = std::string(OBJREC_SHARED_DATA) + "/underwater";

bool haveData() { return std::filesystem::exists(kData + "/trashcan/objects.csv"); }

// enhance + ROI_shape over every frame of `dir`, scored as objrec-underwater eval scores them.
ScoreSummary evaluate(const std::string& dir, const UnderwaterParams& p) {
  ScoreSummary total;
  for (const auto& f : readImageDataset(dir)) {
    const cv::Mat img = cv::imread(f.image_path, cv::IMREAD_COLOR);
    const RoiShapeResult r = roiShape(enhance(img, p.enhance), p.shape);
    std::vector<ScoredBox> boxes;
    cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
    for (const auto& d : r.detections) {
      boxes.push_back({d.box, d.score});
      mask |= d.mask;
    }
    total.add(scoreFrame(f.targets, boxes, loadTargetMask(f, img.size()), mask));
  }
  return total;
}

}  // namespace

TEST(RealData, ReadsTrashCanAndSuim) {
  if (!haveData()) GTEST_SKIP() << "no " << kData << " (recorded data is optional)";
  const auto tc = readImageDataset(kData + "/trashcan");
  EXPECT_EQ(tc.size(), 98u);
  int targets = 0;
  for (const auto& f : tc) targets += f.targets.empty() ? 0 : 1;
  EXPECT_EQ(targets, 58);
  const auto suim = readImageDataset(kData + "/suim");
  EXPECT_EQ(suim.size(), 8u);
  int suim_targets = 0;
  for (const auto& f : suim) suim_targets += f.targets.empty() ? 0 : 1;
  EXPECT_EQ(suim_targets, 4);  // SOURCE.md: four frames with man-made pixels
}

TEST(RealData, DetectsThePipeOfATrashCanFrameOverItsMask) {
  if (!haveData()) GTEST_SKIP() << "no " << kData << " (recorded data is optional)";
  const std::string id = "vid_000210/vid_000210_frame0000062";
  ImageFrame frame;
  for (const auto& f : readImageDataset(kData + "/trashcan"))
    if (f.id == id) frame = f;
  ASSERT_EQ(frame.targets.size(), 1u);
  const cv::Mat img = cv::imread(frame.image_path, cv::IMREAD_COLOR);
  const UnderwaterParams p;
  const RoiShapeResult r = roiShape(enhance(img, p.enhance), p.shape);
  ASSERT_EQ(r.detections.size(), 1u);
  const Detection& d = r.detections[0];
  EXPECT_GE(boxIoU(d.box, frame.targets[0]), 0.5);
  const cv::Mat truth = loadTargetMask(frame, img.size());
  const double inside = cv::countNonZero(d.mask & (truth == 255)) / double(cv::countNonZero(d.mask));
  EXPECT_GT(inside, 0.5) << "most of the detected pixels are pipe";
  ASSERT_FALSE(d.dominant_directions.empty());
  // The pipe runs from the upper right to the lower left of the frame: a direction well away from the axes.
  const double deg = d.dominant_directions[0] * 180.0 / 3.14159265358979323846;
  EXPECT_GT(std::min(std::abs(deg - 90.0), std::min(deg, 180.0 - deg)), 15.0) << deg;
}

// The figures of README "Underwater" (TrashCan, training): the defaults beat the seed's detector.
TEST(RealData, DefaultsBeatTheSeedDetectorOnTrashCan) {
  if (!haveData()) GTEST_SKIP() << "no " << kData << " (recorded data is optional)";
  const ScoreSummary improved = evaluate(kData + "/trashcan", UnderwaterParams{});
  UnderwaterParams seed;
  seed.enhance.colour.method = ColourMethod::None;
  seed.shape.clusters = 3;
  seed.shape.min_area = 0.001;
  seed.shape.reject_text = false;
  seed.shape.reject_overlay = false;
  const ScoreSummary baseline = evaluate(kData + "/trashcan", seed);
  EXPECT_EQ(improved.frames, 98);
  EXPECT_GE(improved.tp, 11);
  EXPECT_LE(improved.fp, 46);
  EXPECT_GE(improved.f(), 0.19);
  EXPECT_GT(improved.f(), baseline.f() + 0.05);
  EXPECT_GT(improved.precision(), baseline.precision());
  EXPECT_GE(improved.tn, 10);  // negatives now left empty; the seed's rule always finds something
}
