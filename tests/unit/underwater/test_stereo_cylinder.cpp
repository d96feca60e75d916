// A cylinder from a generated underwater stereo pair (stereo_cylinder.hpp, photometric_cylinder.hpp) and seed
// Table 4 in objrec-eval --images: on a small set of generated pipes (objrec-datagen's underwater preset, clear
// water, 1-2 m) the photometric refinement brings a perturbed cylinder back to the true radius and axis, the
// whole chain (block matching, the masked cloud, RANSAC, the refinement) meets the radius and axis
// targets where the cloud fit alone does not, objrec-eval --images reports Table 4 for the four methods, and bad
// input is refused by name.
#include "objrec/datagen/underwater.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/stereo.hpp"
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/frame.hpp"
#include "objrec/underwater/stereo_cylinder.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
namespace dg = objrec::datagen;
using namespace objrec::underwater;

namespace {

const std::string kEval = std::string(OBJREC_BINARY_DIR) + "/clients/src/eval/objrec-eval";

// Clear water, pipes only, seed 11 (no setting was chosen on it): written once per test binary run.
const fs::path& pipeSet() {
  struct Dir {
    fs::path path;
    ~Dir() { fs::remove_all(path); }
  };
  static Dir dir;
  if (dir.path.empty()) {
    dg::UnderwaterSpec s;
    s.water = "clear";
    s.images = 8;
    s.seed = 11;
    s.negative_fraction = 0;
    s.box_fraction = 0;
    dir.path = fs::temp_directory_path() / ("objrec_stereo_cylinder_" + std::to_string(::getpid()));
    fs::remove_all(dir.path);
    dg::generateUnderwaterDataset(s, dir.path.string());
  }
  return dir.path;
}

struct Pipe {
  cv::Mat left, right, mask;
  Cylinder truth;
};

std::vector<Pipe> pipes(cv::Matx44d* Q) {
  const fs::path& dir = pipeSet();
  *Q = objrec::stereo::Rectifier(objrec::stereo::loadStereoCalibration((dir / "stereo.yaml").string())).Q();
  std::vector<Pipe> out;
  for (const auto& f : readImageDataset(dir.string()))
    for (std::size_t t = 0; t < f.cylinders.size(); ++t) {
      if (!f.cylinders[t]) continue;
      Pipe p;
      p.left = readColourImage(f.image_path);
      p.right = readColourImage(f.image_path.substr(0, f.image_path.rfind('.')) + ".right.png");
      p.mask = loadTargetMask(f, p.left.size()) == 255;
      p.truth.point = f.cylinders[t]->point;
      p.truth.direction = f.cylinders[t]->direction;
      p.truth.radius = f.cylinders[t]->radius;
      out.push_back(p);
    }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& cmd, std::string* out, std::string* err) {
  const std::string base = fs::temp_directory_path() / ("objrec_stcyl_" + std::to_string(::getpid()));
  const int rc = std::system((cmd + " > " + base + ".out 2> " + base + ".err").c_str());
  *out = slurp(base + ".out");
  *err = slurp(base + ".err");
  fs::remove(base + ".out");
  fs::remove(base + ".err");
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

// From the true cylinder with its radius 8 mm too large, its axis 6 mm too far and 3 degrees off, the refinement
// comes back: radius within 3 mm and axis within 2 degrees of the truth on every pipe, and a lower cost.
TEST(StereoCylinder, PhotometricRefinementUndoesAPerturbation) {
  cv::Matx44d Q;
  const auto ps = pipes(&Q);
  ASSERT_GE(ps.size(), 5u);
  const RectifiedRig rig = rigFromQ(Q);
  EXPECT_NEAR(rig.f, 800, 1e-6);
  EXPECT_NEAR(rig.baseline, 0.12, 1e-6);
  const StereoCylinderParams p;
  const CylinderFitParams fit;
  for (const auto& pipe : ps) {
    Cylinder start = pipe.truth;
    start.radius += 0.008;
    start.point += 0.006 * start.point.normalized();
    const Eigen::Vector3d side = start.direction.cross(start.point).normalized();
    start.direction = Eigen::AngleAxisd(3 * M_PI / 180, side) * start.direction;
    const PhotometricRefinement r = refineCylinderPhotometric(pipe.left, pipe.right, pipe.mask, rig, start, p, fit);
    ASSERT_TRUE(r.valid) << r.reason;
    EXPECT_LT(r.cost_after, r.cost_before);
    EXPECT_LT(std::abs(r.cylinder.radius - pipe.truth.radius), 0.003) << "radius " << r.cylinder.radius << " true " << pipe.truth.radius;
    EXPECT_LT(axisAngle(r.cylinder.direction, pipe.truth.direction) * 180 / M_PI, 2.0);
    EXPECT_GT(r.hit_share, 0.95);
  }
}

// The whole chain with the defaults: the cloud fit alone misses the 3 mm radius target (the window matcher's bias),
// the refined cylinder meets it and the 2 degree axis target (medians).
TEST(StereoCylinder, TheRefinedChainMeetsTheRadiusAndAxisTargets) {
  cv::Matx44d Q;
  const auto ps = pipes(&Q);
  const UnderwaterParams params;
  const StereoCylinderEstimator est(params.stereo_cylinder, params.cylinder_fit);
  std::vector<double> before, after, axis;
  for (const auto& pipe : ps) {
    const StereoCylinderCloud cloud = est.cloud(pipe.left, pipe.right, pipe.mask, Q);
    const StereoCylinderResult r = est.fit(cloud, pipe.left, pipe.right, pipe.mask, Q, StereoFitMethod::Ransac);
    if (!r.valid) continue;
    before.push_back(std::abs(r.fit.cylinder.radius - pipe.truth.radius) * 1e3);
    after.push_back(std::abs(r.cylinder.radius - pipe.truth.radius) * 1e3);
    axis.push_back(axisAngle(r.cylinder.direction, pipe.truth.direction) * 180 / M_PI);
  }
  ASSERT_GE(after.size(), ps.size() - 1);
  EXPECT_GT(median(before), 3.0);
  EXPECT_LE(median(after), 3.0);
  EXPECT_LE(median(axis), 2.0);
}

TEST(StereoCylinder, BadInputIsRefusedByName) {
  cv::Matx44d Q;
  const auto ps = pipes(&Q);
  ASSERT_FALSE(ps.empty());
  const UnderwaterParams params;
  const StereoCylinderEstimator est(params.stereo_cylinder, params.cylinder_fit);
  const Pipe& p = ps.front();
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const objrec::Error& e) {
      EXPECT_EQ(e.code(), objrec::ErrorCode::InvalidInput);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { est.cloud(p.left, p.right, cv::Mat::zeros(10, 10, CV_8UC1), Q); }).find("the mask is 10x10"), std::string::npos);
  EXPECT_NE(message([&] { est.cloud(p.left, p.right, cv::Mat::zeros(p.left.size(), CV_8UC1), Q); }).find("the mask is empty"),
            std::string::npos);
  EXPECT_NE(message([&] { est.cloud(p.left, cv::Mat(), p.mask, Q); }).find("the right 0x0"), std::string::npos);
  EXPECT_NE(message([&] { rigFromQ(cv::Matx44d::zeros()); }).find("no positive focal length"), std::string::npos);
  EXPECT_THROW(parseStereoFitMethod("lsq"), objrec::Error);
  // A mask with too few points is an invalid result with its reason, not a crash.
  cv::Mat tiny = cv::Mat::zeros(p.left.size(), CV_8UC1);
  const cv::Rect b = cv::boundingRect(p.mask);
  tiny(cv::Rect(b.x + b.width / 2, b.y + b.height / 2, 3, 3)) = 255;
  const StereoCylinderCloud c = est.cloud(p.left, p.right, tiny, Q);
  const StereoCylinderResult r = est.fit(c, p.left, p.right, tiny, Q, StereoFitMethod::Ransac);
  EXPECT_FALSE(r.valid);
  EXPECT_NE(r.reason.find("points with a normal"), std::string::npos) << r.reason;
}

// Seed Table 4 in objrec-eval --images: per mask (detection, true) and method (RANSAC, PSO, DE, PCL) the fits and the
// radius mean / std / max; the true-mask rows meet the radius target, and the table's figures are its list's.
TEST(StereoCylinder, EvalImagesReportsTable4ForEachMethod) {
  const fs::path& dir = pipeSet();
  const fs::path out_dir = fs::temp_directory_path() / ("objrec_stcyl_eval_" + std::to_string(::getpid()));
  fs::create_directories(out_dir);
  std::string out, err;
  const std::string base = kEval + " --images " + dir.string() + " --sigma-sweep none --predictions " + (out_dir / "p.csv").string() +
                           " --report " + (out_dir / "r.json").string();
  ASSERT_EQ(run(base, &out, &err), 0) << err;
  const auto r = nlohmann::json::parse(slurp((out_dir / "r.json").string()));
  const auto& t4 = r["table4_stereo_radius"];
  ASSERT_EQ(t4["available"], true) << t4.dump();
  EXPECT_NE(out.find("Table 4"), std::string::npos) << out;
  const int targets = t4["targets"].get<int>();
  EXPECT_GE(targets, 5);
  for (const char* m : {"ransac", "pso", "de", "pcl"}) {
    const auto& row = t4["true_mask"][m];
    ASSERT_TRUE(row.is_object()) << m;
    EXPECT_EQ(row["fits"].get<int>(), targets) << m;
    EXPECT_GE(row["valid"].get<int>(), targets - 1) << m;
    EXPECT_LE(row["abs_error_median_mm"].get<double>(), 3.0) << m << " " << row.dump();
    EXPECT_LE(row["axis_error_median_deg"].get<double>(), 2.0) << m << " " << row.dump();
    EXPECT_GE(row["radius_max_mm"].get<double>(), row["radius_mean_mm"].get<double>()) << m;
    // The row is its list's: the mean of the valid true-mask radii of this method.
    double sum = 0;
    int n = 0;
    for (const auto& x : t4["fits_list"])
      if (x["mask"] == "true" && x["method"] == m && x["valid"] == true) sum += x["radius_m"].get<double>() * 1e3, ++n;
    ASSERT_EQ(n, row["valid"].get<int>());
    EXPECT_NEAR(row["radius_mean_mm"].get<double>(), sum / n, 1e-2) << m;
  }
  EXPECT_EQ(t4["detection_mask"]["ransac"]["fits"].get<int>(), t4["detected"].get<int>());
  // One method only, none, and a bad name.
  ASSERT_EQ(run(base + " --stereo-methods ransac", &out, &err), 0) << err;
  const auto r1 = nlohmann::json::parse(slurp((out_dir / "r.json").string()));
  EXPECT_TRUE(r1["table4_stereo_radius"]["true_mask"].contains("ransac"));
  EXPECT_FALSE(r1["table4_stereo_radius"]["true_mask"].contains("pso"));
  ASSERT_EQ(run(base + " --stereo-methods none", &out, &err), 0) << err;
  EXPECT_EQ(nlohmann::json::parse(slurp((out_dir / "r.json").string()))["table4_stereo_radius"]["available"], false);
  EXPECT_EQ(run(base + " --stereo-methods ransac,lsq", &out, &err), 2);
  EXPECT_NE(err.find("--stereo-methods: 'lsq' is not"), std::string::npos) << err;
  fs::remove_all(out_dir);
}
