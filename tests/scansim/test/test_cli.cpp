// The objrec-scansim executable: exit codes and messages for bad input, and a small successful run.
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace objrec::scansim {
namespace {

namespace fs = std::filesystem;

testsupport::ProcessResult runCli(const std::string& args, const fs::path& dir) {
  return testsupport::runProcess(testsupport::q(OBJREC_SCANSIM_EXE) + " " + args, dir);
}

TEST(scansimCli, BadInputFailsWithAMessageAndAnExitCode) {
  test::TempDir dir("scansim-cli");
  test::writeTestMeshes(dir.path() / "meshes");
  const std::string meshes = " --meshes " + (dir.path() / "meshes").string();
  const std::string small = " --preset tiny --objects cube,slab --unknown rod --queries 2 --views 1";
  {
    std::ofstream file(dir.path() / "file");  // a file where the output folder's parent should be
    file << "x";
  }
  struct Case {
    std::string args, message;
    int code;
  };
  const std::vector<Case> cases{
      {"--views 3" + meshes, "--out", 2},
      {"--out " + dir.file("a") + " --bogus", "bogus", 2},
      {"--out " + dir.file("a") + " --views many" + meshes, "views", 2},
      {"--out " + dir.file("a") + " --preset gigantic" + meshes, "gigantic", 2},
      {"--out " + dir.file("a") + " --sensor lidar" + meshes, "unknown sensor 'lidar'", 2},
      {"--out " + dir.file("a") + " --water murky" + meshes, "murky", 2},
      {"--out " + dir.file("a") + " --occluder-fraction 1.5" + meshes, "occluder fraction", 2},
      {"--out " + dir.file("a") + " --model-filter smooth" + meshes, "unknown model filter 'smooth'", 2},
      {"--out " + dir.file("a") + small, "--meshes DIR is required", 2},
      {"--out " + dir.file("a") + small + " --meshes " + dir.file("nowhere"), "fetch-meshes.sh", 3},
      {"--out " + dir.file("a") + " --preset tiny --objects cube,teapot --unknown rod" + meshes, "teapot", 3},
      {"--out " + (dir.path() / "file" / "sub").string() + small + meshes, "cannot create", 5},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = runCli(c.args, dir.path());
    EXPECT_EQ(r.exit_code, c.code) << r.out << r.err;
    EXPECT_NE((r.out + r.err).find(c.message), std::string::npos) << r.out << r.err;
  }
}

TEST(scansimCli, WritesASmallDatasetAndRefusesToOverwriteWithoutForce) {
  test::TempDir dir("scansim-cli-ok");
  test::writeTestMeshes(dir.path() / "meshes");
  const std::string args = "--preset tiny --objects cube,slab --unknown rod --queries 3 --views 1 --meshes " +
                           (dir.path() / "meshes").string() + " --out " + dir.file("out");
  auto r = runCli(args, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("3 queries"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "queries.csv"));
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "models" / "slab" / "view_00.pcd"));
  r = runCli(args, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  r = runCli(args + " --force --quiet", dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

}  // namespace
}  // namespace objrec::scansim
