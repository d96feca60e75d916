// objrec-underwater as a process: bad input gets a message naming the problem and a non-zero exit; eval writes
// the predictions CSV with the columns scripts outside the project read; detect takes a cylinder's radius from
// a primitive of a real model database (--db/--object).
#include "cylinder_scene.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/model_db.hpp"
#include "objrec/underwater/cylinder_fit.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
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

// Runs `args` with stdout alone in `out` (JSON) and stderr in `err`.
int run(const std::string& args, std::string* out, std::string* err) {
  const std::string base = std::filesystem::temp_directory_path() / ("objrec_uw_cli_" + std::to_string(::getpid()));
  const int rc = std::system((kTool + " " + args + " > " + base + ".out 2> " + base + ".err").c_str());
  for (auto [file, text] : {std::pair{base + ".out", out}, std::pair{base + ".err", err}}) {
    std::ifstream in(file);
    std::stringstream s;
    s << in.rdbuf();
    *text = s.str();
    std::filesystem::remove(file);
  }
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
    if (line.find(",none,") != std::string::npos) {
      EXPECT_EQ(line.substr(line.find(",none,")), ",none,,,,,");
    }
  }
  EXPECT_GE(rows, 8);  // at least one row per frame
  std::filesystem::remove(csv);
}

// --db/--object: the radius of the enrolled cylinder drives the mono pose (eq. 5: the distance is proportional to
// it), exactly as --radius would; what is not a cylinder primitive is refused by name before any image work.
TEST(Cli, DetectTakesTheCylinderRadiusFromTheModelDatabase) {
  namespace fs = std::filesystem;
  using namespace objrec::underwater::test;
  const auto dir = fs::temp_directory_path() / ("objrec_uw_cli_db_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Cylinder c = makeCylinder(1.5, 330, 250, 0.3);  // r = 50 mm
  cv::Mat truth;
  const std::string image = (dir / "pipe.png").string();
  ASSERT_TRUE(cv::imwrite(image, render(c, &truth)));
  const std::string db = (dir / "models.db").string();
  {
    auto m = objrec::ModelDatabase::open(db, objrec::OpenMode::ReadWrite, true);
    m.addPrimitive("pipe", objrec::Primitive::cylinder(c.radius, c.length));
    m.addPrimitive("thick", objrec::Primitive::cylinder(2 * c.radius));
    m.addPrimitive("crate", objrec::Primitive::box(0.4, 0.3, 0.2));
    objrec::ModelViewData mug;
    mug.object = "mug";
    mug.name = "front";
    mug.cloud.points = {{0, 0, 0}, {0.01f, 0, 0}, {0, 0.01f, 0}};
    m.addView(mug);
  }
  const std::string base = "detect --image " + image + " --camera 800,800,320,240 --set shape.working_width=0 --json";
  std::string out, err;
  auto distance = [&](const std::string& args, double* radius) {
    EXPECT_EQ(run(base + " " + args, &out, &err), 0) << args << ": " << err;
    const auto j = nlohmann::json::parse(out);
    EXPECT_EQ(j["detections"].size(), 1u) << out;
    const auto& cyl = j["detections"][0]["cylinder"];
    EXPECT_TRUE(cyl["valid"].get<bool>()) << out;
    *radius = cyl["radius_m"].get<double>();
    return cyl["distance_m"].get<double>();
  };
  double r_db = 0, r_opt = 0, r_thick = 0;
  const double d_db = distance("--db " + db + " --object pipe", &r_db);
  EXPECT_EQ(nlohmann::json::parse(out)["object"], "pipe");
  EXPECT_EQ(r_db, 0.05);
  EXPECT_NEAR(d_db / 1.5, 1.0, 0.01);  // the rendered-cylinder accuracy of underwater_mono_pose_test
  EXPECT_EQ(distance("--radius 0.05", &r_opt), d_db);
  EXPECT_EQ(r_opt, 0.05);
  EXPECT_NEAR(distance("--db " + db + " --object thick", &r_thick) / d_db, 2.0, 1e-9);
  EXPECT_EQ(r_thick, 0.1);

  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--db " + db + " --object mug", 2, "object 'mug' in " + db + " is view-based, not a primitive"},
      {"--db " + db + " --object valve", 3, "no object 'valve' (4 objects: 'crate', 'mug', 'pipe', 'thick')"},
      {"--db " + db, 2, "--db and --object go together"},
      {"--object pipe", 2, "--db and --object go together"},
      {"--db " + db + " --object pipe --radius 0.05", 2, "excludes"},
      {"--db " + (dir / "none.db").string() + " --object pipe", 3, "does not exist"},
      {"--radius -0.05", 2, "--radius must be a positive number of metres"},
  };
  for (const auto& k : cases) {
    EXPECT_EQ(run(base + " " + k.args, &out, &err), k.code) << k.args << ": " << err;
    EXPECT_NE(err.find(k.message), std::string::npos) << k.args << ": " << err;
    EXPECT_TRUE(out.empty()) << k.args << ": " << out;
  }
  EXPECT_EQ(run("detect --image " + image + " --db " + db + " --object pipe", &out, &err), 2);
  EXPECT_NE(err.find("--object needs --camera"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "none.db"));
  fs::remove_all(dir);
}

// --db/--object naming a box: the box's mono pose from its silhouette corners (monoBoxPose) with the enrolled
// sides. ROI_shape's peak test is opened: a hexagon's three edge directions are not the parallel pair it wants.
TEST(Cli, DetectGivesTheMonoPoseOfAnEnrolledBox) {
  namespace fs = std::filesystem;
  using namespace objrec::underwater::test;
  const auto dir = fs::temp_directory_path() / ("objrec_uw_cli_box_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Box b = makeBox(1.8, 300, 260,
                        (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()))
                            .toRotationMatrix());
  const std::string image = (dir / "crate.png").string();
  ASSERT_TRUE(cv::imwrite(image, render(b)));
  const std::string db = (dir / "models.db").string();
  {
    auto m = objrec::ModelDatabase::open(db, objrec::OpenMode::ReadWrite, true);
    m.addPrimitive("crate", objrec::Primitive::box(b.sides.x(), b.sides.y(), b.sides.z()));
    m.addPrimitive("big", objrec::Primitive::box(2 * b.sides.x(), 2 * b.sides.y(), 2 * b.sides.z()));
  }
  const std::string base = "detect --image " + image +
                           " --camera 800,800,320,240 --set shape.working_width=0 --set shape.sigma_th=1 --json --db " + db;
  std::string out, err;
  ASSERT_EQ(run(base + " --object crate", &out, &err), 0) << err;
  auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j["detections"].size(), 1u) << out;
  EXPECT_TRUE(j["detections"][0]["box"].contains("x0")) << out;  // the 2-D box keeps its key
  const auto& box = j["detections"][0]["box_pose"];
  ASSERT_TRUE(box.contains("valid")) << out;
  ASSERT_TRUE(box["valid"].get<bool>()) << out;
  EXPECT_EQ(box["corners_px"].size(), 6u);
  EXPECT_EQ(box["sides_m"], nlohmann::json::array({0.4, 0.3, 0.2}));
  const double d = box["distance_m"].get<double>();
  EXPECT_NEAR(d / 1.8, 1.0, 0.01) << out;
  const auto& T = box["T_camera_object"];
  ASSERT_EQ(T.size(), 7u);
  EXPECT_NEAR((Eigen::Vector3d(T[0], T[1], T[2]) - b.T_camera_object.translation()).norm(), 0.0, 0.02) << out;
  EXPECT_FALSE(j["detections"][0].contains("cylinder"));
  // Twice the sides: twice the distance.
  ASSERT_EQ(run(base + " --object big", &out, &err), 0) << err;
  j = nlohmann::json::parse(out);
  EXPECT_NEAR(j["detections"][0]["box_pose"]["distance_m"].get<double>() / d, 2.0, 1e-6) << out;
  // The text output prints the 2-D box as before.
  ASSERT_EQ(run("detect --image " + image + " --camera 800,800,320,240 --set shape.working_width=0 --set shape.sigma_th=1 --db " +
                    db + " --object crate",
                &out, &err),
            0)
      << err;
  EXPECT_EQ(out.rfind("box ", 0), 0u) << out;
  EXPECT_EQ(out.find("null"), std::string::npos) << out;
  fs::remove_all(dir);
}

// fit-cylinder on bad clouds: a clear message and exit 2 (3 for a missing file), never a crash; on a generated pipe
// the JSON carries every method's radius, axis, inlier share, iterations and time, and a known radius is checked.
TEST(Cli, FitCylinderRefusesBadCloudsAndReportsEveryMethod) {
  const auto dir = std::filesystem::temp_directory_path() / ("objrec_uw_cyl_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  objrec::saveCloud((dir / "nan.pcd").string(), objrec::Points3f(300, Eigen::Vector3f(nan, nan, nan)));
  objrec::saveCloud((dir / "few.pcd").string(), objrec::Points3f{{0, 0, 1}, {0.1f, 0, 1}, {0, 0.1f, 1}});
  std::ofstream((dir / "empty.pcd").string()).close();
  const auto pipe = objrec::underwater::makeSyntheticCylinder(objrec::underwater::SyntheticCylinderParams{}, 4);
  objrec::saveCloud((dir / "pipe.pcd").string(), pipe.points);
  cv::imwrite((dir / "mask.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(255)));
  std::string out, err;
  EXPECT_EQ(run("fit-cylinder --cloud " + (dir / "missing.pcd").string(), &out), 3) << out;
  EXPECT_NE(run("fit-cylinder --cloud " + (dir / "empty.pcd").string(), &out), 0) << out;
  EXPECT_EQ(run("fit-cylinder --cloud " + (dir / "nan.pcd").string(), &out), 2) << out;
  EXPECT_NE(out.find("0 of its 300 points are finite"), std::string::npos) << out;
  EXPECT_EQ(run("fit-cylinder --cloud " + (dir / "few.pcd").string() + " --method pso", &out), 2) << out;
  EXPECT_NE(out.find("needs at least 20"), std::string::npos) << out;
  EXPECT_EQ(run("fit-cylinder --cloud " + (dir / "pipe.pcd").string() + " --mask " + (dir / "mask.png").string(), &out), 2) << out;
  EXPECT_NE(out.find("not organized"), std::string::npos) << out;
  EXPECT_EQ(run("fit-cylinder --cloud " + (dir / "pipe.pcd").string() + " --radius -1", &out), 2) << out;
  // The mask restricts an organized cloud (PCL's 640x480 mug): an empty mask leaves no point, a wrong size is refused.
  const std::string mug = std::string(OBJREC_SHARED_DATA) + "/pcl/table_scene_mug_stereo_textured.pcd";
  if (std::filesystem::exists(mug)) {
    cv::imwrite((dir / "none.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)));
    EXPECT_EQ(run("fit-cylinder --cloud " + mug + " --mask " + (dir / "none.png").string(), &out), 2) << out;
    EXPECT_NE(out.find("inside the mask"), std::string::npos) << out;
    EXPECT_EQ(run("fit-cylinder --cloud " + mug + " --mask " + (dir / "mask.png").string(), &out), 2) << out;
    EXPECT_NE(out.find("is 64x48, the cloud 640x480"), std::string::npos) << out;
  }

  ASSERT_EQ(run("fit-cylinder --json --cloud " + (dir / "pipe.pcd").string() + " --radius " + std::to_string(pipe.truth.radius), &out, &err), 0)
      << err;
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j["fits"].size(), 4u);
  for (const auto& f : j["fits"]) {
    SCOPED_TRACE(f["method"].get<std::string>());
    EXPECT_TRUE(f["valid"].get<bool>()) << f.dump();
    EXPECT_TRUE(f["radius_ok"].get<bool>());
    EXPECT_NEAR(f["radius_m"].get<double>(), pipe.truth.radius, 3e-3);
    const Eigen::Vector3d d(f["axis_direction"][0], f["axis_direction"][1], f["axis_direction"][2]);
    EXPECT_LT(objrec::underwater::axisAngle(d, pipe.truth.direction), 2 * M_PI / 180);
    EXPECT_GT(f["inlier_share"].get<double>(), 0.25);  // this pipe is at 1.9 m: depth noise ~8 mm against a 10 mm band
    EXPECT_GT(f["ms_fit"].get<double>(), 0);
    EXPECT_TRUE(f.contains("iterations") && f.contains("axis_point_m"));
  }
  std::filesystem::remove_all(dir);
}
