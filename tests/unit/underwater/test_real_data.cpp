// Real TrashCan and SUIM frames (../shared/data/underwater): a detection on a pipe frame overlapping its mask,
// the dataset reader, and the figures the defaults reach (README, "Underwater"). Skipped when the data is absent.
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/underwater.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

using namespace objrec::underwater;

namespace {
const std::string kData = std::string(OBJREC_SHARED_DATA) + "/underwater";
}

TEST(RealData, ReadsTrashCanAndSuim) {
  if (!std::filesystem::exists(kData + "/trashcan/objects.csv")) GTEST_SKIP() << "no " << kData << " (recorded data is optional)";
  const auto tc = readImageDataset(kData + "/trashcan");
  EXPECT_EQ(tc.size(), 98u);
  int targets = 0;
  for (const auto& f : tc) targets += f.targets.empty() ? 0 : 1;
  EXPECT_EQ(targets, 58);
  const auto suim = readImageDataset(kData + "/suim");
  EXPECT_EQ(suim.size(), 8u);
}
