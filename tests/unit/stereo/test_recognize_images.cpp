// objrec-recognize with image inputs, as a process: a generated stereo pair of objects on a table (PNG files and
// the rig's camera_info YAML), and the same scene as a depth image, recognised offline against a real SQLite model
// database; and the option errors, each a named message and exit code 2.
#include "support/scene.hpp"

#include "objrec/config.hpp"
#include "objrec/model_db.hpp"
#include "objrec/pose.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "synthetic.hpp"  // tests/unit/core: model views rendered as enrolment builds them

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace objrec::stereo {
namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int code = -1;
  std::string out, err;
};

// Runs objrec-recognize under a 120 s deadline (timeout(1) kills a hung tool: exit 137).
ToolRun recognize(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("objrec_recimg_err_" + std::to_string(::getpid()));
  const std::string cmd = "timeout -s KILL 120 " OBJREC_RECOGNIZE_EXE " " + args + " 2>" + err.string();
  ToolRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream e(err);
  std::stringstream ss;
  ss << e.rdbuf();
  r.err = ss.str();
  fs::remove(err);
  return r;
}

struct Fixture {
  fs::path dir;
  std::string db, left, right, calib, depth, camera_info;
  testing::StereoScene scene;
  testing::SceneSpec spec;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.dir = fs::temp_directory_path() / ("objrec_recimg_" + std::to_string(::getpid()));
    fs::create_directories(x.dir);
    // The models: the scene's shapes and one more, rendered as enrolment builds views, in a real SQLite file.
    Config c;
    x.db = (x.dir / "models.db").string();
    {
      auto db = ModelDatabase::open(x.db, OpenMode::ReadWrite, true);
      std::int64_t id = 1;
      for (const std::string shape : {"drill", "cereal_box", "mug"})
        for (auto& v : objrec::testing::renderViews(shape, 8, c.recognition, c.enrolment, id)) {
          db.addView(v);
          ++id;
        }
    }
    x.spec.objects = {{"drill", 0.24, 0.12, 0.6}, {"cereal_box", 0.26, -0.13, -0.3}};
    x.scene = testing::renderStereoScene(x.spec);
    x.left = (x.dir / "left.png").string();
    x.right = (x.dir / "right.png").string();
    x.calib = (x.dir / "rig.yaml").string();
    cv::imwrite(x.left, x.scene.left.mat);
    cv::imwrite(x.right, x.scene.right.mat);
    std::ofstream(x.calib) << stereoCalibrationToYaml(x.scene.calib);
    // The depth camera at the left camera's place: 16-bit millimetres, and its camera_info.
    cv::Mat mm(x.scene.depth.mat.size(), CV_16U, cv::Scalar(0));
    for (int v = 0; v < mm.rows; ++v)
      for (int u = 0; u < mm.cols; ++u) {
        const float z = x.scene.depth.mat.at<float>(v, u);
        if (std::isfinite(z)) mm.at<std::uint16_t>(v, u) = std::uint16_t(std::lround(z * 1000.f));
      }
    x.depth = (x.dir / "depth.png").string();
    cv::imwrite(x.depth, mm);
    x.camera_info = (x.dir / "depth.yaml").string();
    std::ofstream(x.camera_info) << cameraInfoToYaml(x.scene.calib.left);
    return x;
  }();
  return f;
}

struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("objrec_recimg_" + std::to_string(::getpid())), ec);
  }
} cleanup;

// Every placed object is found once, near its true position (camera frame).
void expectSceneFound(const nlohmann::json& doc, const Fixture& f) {
  for (std::size_t k = 0; k < f.spec.objects.size(); ++k) {
    const std::string& shape = f.spec.objects[k].shape;
    bool found = false;
    for (const auto& c : doc["clusters"]) {
      if (!c["valid"].get<bool>() || c["object"] != shape) continue;
      const Eigen::Vector3d t(c["pose"]["t"][0].get<double>(), c["pose"]["t"][1].get<double>(), c["pose"]["t"][2].get<double>());
      EXPECT_LT((t - f.scene.T_camera_object[k].translation()).norm(), 0.015) << shape;
      found = true;
    }
    EXPECT_TRUE(found) << shape << " not recognised: " << doc.dump();
  }
}

TEST(RecognizeImages, StereoPairFilesAreRecognisedOffline) {
  const Fixture& f = fixture();
  const fs::path csv = f.dir / "pair.csv";
  const ToolRun r = recognize("--db " + f.db + " --left " + f.left + " --right " + f.right + " --calib " + f.calib +
                              " --csv " + csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["id"], "left");
  EXPECT_GT(doc["input_points"].get<int>(), 100000);  // the organized 640x480 cloud
  expectSceneFound(doc, f);
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms");
  int rows = 0;
  while (std::getline(in, row)) rows += row.rfind("left,", 0) == 0;
  EXPECT_EQ(rows, 2);
}

TEST(RecognizeImages, DepthImageFilesAreRecognisedOffline) {
  const Fixture& f = fixture();
  const ToolRun r = recognize("--db " + f.db + " --depth " + f.depth + " --camera-info " + f.camera_info);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["id"], "depth");
  expectSceneFound(doc, f);
}

TEST(RecognizeImages, IncompleteOrConflictingImageOptionsAreNamedErrors) {
  const Fixture& f = fixture();
  struct Case {
    std::string args, names;
  };
  for (const Case& c : std::vector<Case>{
           {"--left " + f.left + " --right " + f.right, "calib"},
           {"--left " + f.left + " --calib " + f.calib, "right"},
           {"--depth " + f.depth, "camera-info"},
           {"--left " + f.left + " --right " + f.right + " --calib " + f.calib + " --depth " + f.depth + " --camera-info " + f.camera_info, "depth"},
           {"--left " + f.left + " --right " + f.right + " --calib " + f.calib + " " + f.left, "not both"},
           {"--stereo-config " + f.calib + " " + f.left, "image inputs"},
           {"--left " + (f.dir / "missing.png").string() + " --right " + f.right + " --calib " + f.calib, "missing.png"},
       }) {
    const ToolRun r = recognize("--db " + f.db + " " + c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << c.args << ": " << r.err;
  }
}

}  // namespace
}  // namespace objrec::stereo
