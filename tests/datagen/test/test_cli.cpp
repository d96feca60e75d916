// The objrec-datagen executable: exit codes and messages for bad input, and a successful small run.
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <sys/wait.h>

namespace objrec::datagen {
namespace {

struct CliRun {
  int code = -1;
  std::string output;  // stdout and stderr
};

CliRun runCli(const std::string& args) {
  const std::string cmd = std::string("'") + OBJREC_DATAGEN_EXE + "' " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(datagenCli, ListsShapes) {
  const CliRun r = runCli("--list-shapes");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("cereal_box"), std::string::npos);
  EXPECT_NE(r.output.find("turbid3"), std::string::npos);
}

TEST(datagenCli, BadOptionsFailWithAMessage) {
  test::TempDir dir("cli-bad");
  struct Case {
    std::string args, message;
    int code;
  };
  const std::vector<Case> cases{
      {"--out " + dir.str() + "/a --views abc", "views", 2},
      {"--out " + dir.str() + "/a --bogus", "bogus", 2},
      {"--views 3", "--out", 2},
      {"--out " + dir.str() + "/a --objects mug,teapot", "unknown object 'teapot'", 3},
      {"--out " + dir.str() + "/a --noise murky", "murky", 2},
      {"--out " + dir.str() + "/a --preset gigantic", "gigantic", 2},
      {"--out " + dir.str() + "/a --query-distance 0.5", "--query-distance", 2},
      {"--out " + dir.str() + "/file/sub --preset test-small", "cannot create", 5},
      {"--out " + dir.str() + "/a --noise-param fog=1", "unknown noise parameter 'fog'", 2},
      {"--out " + dir.str() + "/a --noise-param outlier_fraction=lots", "not a number", 2},
      {"--out " + dir.str() + "/a --scene-elevation 50,10", "scene camera elevation", 2},
  };
  test::writeFile(dir.path() / "file", "x");
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const CliRun r = runCli(c.args);
    EXPECT_EQ(r.code, c.code) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
  }
}

TEST(datagenCli, GeneratesTestSmallAndOptionsOverrideThePreset) {
  test::TempDir dir("cli-ok");
  const CliRun r = runCli("--preset test-small --out " + dir.str() + "/ds --queries 3 --scenes 1 --unknown none --seed 9");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = test::readCsv(dir.path() / "ds" / "queries.csv");
  std::size_t isolated = 0, unknown = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) isolated += rows[i][0][0] == 'q', unknown += rows[i][1] == "unknown";
  EXPECT_EQ(isolated, 3u);
  EXPECT_EQ(unknown, 0u);
  const CliRun again = runCli("--preset test-small --out " + dir.str() + "/ds");
  EXPECT_EQ(again.code, 2) << "a non-empty folder needs --force";
  EXPECT_EQ(runCli("--preset test-small --out " + dir.str() + "/ds --force --quiet").code, 0);
}

TEST(datagenCli, UnderwaterPresetWritesOneImageSetPerLevelAndRefusesBadOptions) {
  test::TempDir dir("cli-underwater");
  const CliRun r = runCli("--preset underwater --turbidity clear,3 --images 2 --negatives 0 --seed 4 --mono --out " + dir.str() + "/uw");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* level : {"clear", "turbid3"}) {
    const auto base = dir.path() / "uw" / level;
    EXPECT_TRUE(std::filesystem::exists(base / "f0001.png")) << level;
    EXPECT_TRUE(std::filesystem::exists(base / "f0001.mask.png")) << level;
    EXPECT_FALSE(std::filesystem::exists(base / "f0001.right.png")) << "--mono writes no right image";
    EXPECT_TRUE(std::filesystem::exists(base / "camera.yaml")) << level;
    const auto rows = test::readCsv(base / "objects.csv");
    ASSERT_EQ(rows.size(), 3u) << level;
    EXPECT_EQ(rows[0][13], "radius");
    for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_NE(rows[i][1], "none") << "--negatives 0";
  }
  struct Case {
    std::string args, message;
  };
  for (const Case& c : std::vector<Case>{{"--turbidity murky", "murky"},
                                         {"--images 0", "images"},
                                         {"--distance 2,1", "distance"},
                                         {"--negatives 0.9 --boxes 0.5", "box_fraction"}}) {
    SCOPED_TRACE(c.args);
    const CliRun bad = runCli("--preset underwater " + c.args + " --out " + dir.str() + "/bad");
    EXPECT_EQ(bad.code, 2) << bad.output;
    EXPECT_NE(bad.output.find(c.message), std::string::npos) << bad.output;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "bad" / "objects.csv"));
  }
}

}  // namespace
}  // namespace objrec::datagen
