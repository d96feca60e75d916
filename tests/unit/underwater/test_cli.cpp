// objrec-underwater as a process: bad input gets a message naming the problem and a non-zero exit; eval writes
// the predictions CSV with the columns scripts outside the project read.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

const std::string kTool = std::string(OBJREC_BINARY_DIR) + "/service/underwater/objrec-underwater";
const std::string kData = std::string(OBJREC_SHARED_DATA) + "/underwater";

// Runs `args`, returns the exit code and fills `out` with stdout + stderr.
int run(const std::string& args, std::string* out) {
  const std::string log = std::filesystem::temp_directory_path() / ("objrec_uw_cli_" + std::to_string(::getpid()) + ".log");
  const int rc = std::system((kTool + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  *out = s.str();
  std::filesystem::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(Cli, BadImagesAreRefusedByName) {
  const auto dir = std::filesystem::temp_directory_path() / ("objrec_uw_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream((dir / "empty.jpg").string()).close();
  std::ofstream((dir / "trunc.jpg").string(), std::ios::binary) << "\xFF\xD8\xFF\xE0 not the rest of a jpeg";
  std::string out;
  EXPECT_EQ(run("detect --image " + (dir / "empty.jpg").string(), &out), 2);
  EXPECT_NE(out.find("cannot be decoded"), std::string::npos) << out;
  EXPECT_EQ(run("detect --image " + (dir / "trunc.jpg").string(), &out), 2);
  EXPECT_NE(out.find("truncated JPEG"), std::string::npos) << out;
  EXPECT_EQ(run("detect --image " + (dir / "missing.jpg").string(), &out), 3);
  EXPECT_NE(out.find("does not exist"), std::string::npos) << out;
  EXPECT_EQ(run("print-config --set shape.clusters=1", &out), 6);
  EXPECT_NE(out.find("shape.clusters"), std::string::npos) << out;
  std::filesystem::remove_all(dir);
}

TEST(Cli, EvalWritesThePredictionsColumns) {
  if (!std::filesystem::exists(kData + "/suim")) GTEST_SKIP() << "no " << kData << "/suim (recorded data is optional)";
  const std::string csv = std::filesystem::temp_directory_path() / ("objrec_uw_pred_" + std::to_string(::getpid()) + ".csv");
  std::string out;
  ASSERT_EQ(run("eval --dataset " + kData + "/suim --predictions " + csv, &out), 0) << out;
  EXPECT_NE(out.find("frames   8"), std::string::npos) << out;
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header, "image,instance,x0,y0,x1,y1,score");
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    if (line.find(",none,") != std::string::npos) EXPECT_EQ(line.substr(line.find(",none,")), ",none,,,,,");
  }
  EXPECT_GE(rows, 8);  // at least one row per frame
  std::filesystem::remove(csv);
}
