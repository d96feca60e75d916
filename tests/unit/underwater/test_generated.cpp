// Generated underwater image sets (objrec-datagen --preset underwater, tests/datagen/underwater.hpp): the same
// seed gives the same files, masks and boxes agree with the true pose, a rendered pipe's mono pose from its true
// contour is within tolerance, and turbid water takes the red away first.
#include "objrec/datagen/underwater.hpp"
#include "objrec/error.hpp"
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/underwater.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <unistd.h>

namespace fs = std::filesystem;
namespace dg = objrec::datagen;
using namespace objrec::underwater;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("objrec_underwater_gen_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string readBytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

dg::UnderwaterSpec smallSpec(const std::string& water, int images, std::uint64_t seed = 7) {
  dg::UnderwaterSpec s;
  s.water = water;
  s.images = images;
  s.seed = seed;
  return s;
}

/// The set of `spec` written once per test binary run (keyed by water, images and seed).
const fs::path& generated(const dg::UnderwaterSpec& spec) {
  struct Cache : std::map<std::string, fs::path> {
    ~Cache() {
      for (const auto& [k, dir] : *this) fs::remove_all(dir);
    }
  };
  static Cache cache;
  const std::string key = spec.water + "_" + std::to_string(spec.images) + "_" + std::to_string(spec.seed);
  auto it = cache.find(key);
  if (it == cache.end()) {
    const fs::path dir = tempDir(key);
    dg::generateUnderwaterDataset(spec, dir.string());
    it = cache.emplace(key, dir).first;
  }
  return it->second;
}

/// objects.csv rows as column -> value maps.
std::vector<std::map<std::string, std::string>> readRows(const fs::path& dir) {
  std::ifstream in(dir / "objects.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) header.push_back(c);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    cells.resize(header.size());
    std::map<std::string, std::string> r;
    for (std::size_t i = 0; i < header.size(); ++i) r[header[i]] = cells[i];
    rows.push_back(r);
  }
  return rows;
}

Eigen::Matrix3d cameraMatrix(const dg::UnderwaterSpec& s) {
  Eigen::Matrix3d K;
  K << s.camera.fx, 0, s.camera.cx, 0, s.camera.fy, s.camera.cy, 0, 0, 1;
  return K;
}

}  // namespace

TEST(UnderwaterGen, TheSameSeedGivesTheSameFilesAndAnotherSeedOthers) {
  const auto spec = smallSpec("turbid1", 4);
  const fs::path a = generated(spec), b = tempDir("again"), c = tempDir("seed8");
  dg::generateUnderwaterDataset(spec, b.string());
  auto other = spec;
  other.seed = 8;
  dg::generateUnderwaterDataset(other, c.string());
  int files = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    ++files;
    EXPECT_EQ(readBytes(e.path()), readBytes(b / e.path().filename())) << e.path().filename();
  }
  EXPECT_EQ(files, 4 * 3 + 4);  // png, mask, right per frame; objects.csv, camera.yaml, stereo.yaml, generator.json
  EXPECT_NE(readBytes(a / "f0000.png"), readBytes(c / "f0000.png"));
  EXPECT_NE(readBytes(a / "objects.csv"), readBytes(c / "objects.csv"));
  fs::remove_all(b);
  fs::remove_all(c);
}

TEST(UnderwaterGen, MasksAndBoxesAgreeWithTheTruePose) {
  const auto spec = smallSpec("clear", 12);
  const fs::path dir = generated(spec);
  const auto frames = readImageDataset(dir.string());
  const auto rows = readRows(dir);
  ASSERT_EQ(frames.size(), 12u);
  ASSERT_EQ(rows.size(), 12u);
  int pipes = 0, negatives = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const ImageFrame& f = frames[i];
    const cv::Mat img = cv::imread(f.image_path, cv::IMREAD_COLOR);
    ASSERT_EQ(img.size(), cv::Size(640, 480));
    ASSERT_EQ(cv::imread(f.image_path.substr(0, f.image_path.size() - 4) + ".right.png", cv::IMREAD_COLOR).size(), img.size());
    const cv::Mat mask = loadTargetMask(f, img.size());
    if (r.at("instance") == "none") {
      ++negatives;
      EXPECT_TRUE(f.targets.empty());
      EXPECT_EQ(cv::countNonZero(mask), 0) << f.id;
      continue;
    }
    ASSERT_EQ(f.targets.size(), 1u);
    EXPECT_EQ(cv::boundingRect(mask == 255), f.targets[0]) << f.id;
    EXPECT_EQ(cv::countNonZero(mask == 255), std::stoi(r.at("pixels"))) << f.id;
    EXPECT_GE(cv::countNonZero(mask == 255), int(spec.min_target_pixels * 640 * 480)) << f.id;
    if (r.at("instance") != "pipe") {
      EXPECT_FALSE(f.cylinders[0].has_value());
      continue;
    }
    ++pipes;
    ASSERT_TRUE(f.cylinders[0].has_value());
    const CylinderTruth& c = *f.cylinders[0];
    EXPECT_GE(c.radius, spec.radius_min_m - 1e-6);
    EXPECT_LE(c.radius, spec.radius_max_m + 1e-6);
    // Every mask pixel's ray passes within the radius of the true axis (plus half a pixel at that depth), and
    // the true axis's middle, in front of the camera, projects near the mask's pixels.
    const Eigen::Matrix3d Kinv = cameraMatrix(spec).inverse();
    int outside = 0, total = 0;
    for (int v = 0; v < mask.rows; v += 2)
      for (int u = 0; u < mask.cols; u += 2) {
        if (mask.at<uchar>(v, u) != 255) continue;
        ++total;
        const Eigen::Vector3d ray = (Kinv * Eigen::Vector3d(u, v, 1)).normalized();
        const Eigen::Vector3d n = ray.cross(c.direction);
        const double dist = std::abs(n.normalized().dot(c.point));  // line-to-line distance
        const double tol = 0.5 * c.point.norm() / spec.camera.fx + 1e-3;
        outside += dist > c.radius + tol;
      }
    EXPECT_GT(total, 0);
    EXPECT_EQ(outside, 0) << f.id << ": " << outside << " of " << total << " mask pixels miss the true pipe";
    const double d = std::stod(r.at("distance"));
    const Eigen::Vector3d nearest = c.point - c.direction * c.point.dot(c.direction);
    EXPECT_NEAR(d, nearest.norm(), 1e-5);
    EXPECT_GT(c.point.z(), 0);
    EXPECT_LE((c.point).norm(), spec.distance_max_m + 1e-4);
    EXPECT_GE((c.point).norm(), spec.distance_min_m - 1e-4);
  }
  EXPECT_GT(pipes, 0);
  EXPECT_GT(negatives, 0);
}

TEST(UnderwaterGen, ARenderedPipesMonoPoseFromItsTrueContourIsWithinTolerance) {
  const auto spec = smallSpec("clear", 12);
  const fs::path dir = generated(spec);
  const auto frames = readImageDataset(dir.string());
  const RoiShapeParams shape;
  std::vector<double> errors;
  for (const auto& f : frames) {
    if (f.cylinders.empty() || !f.cylinders[0]) continue;
    const cv::Mat img = cv::imread(f.image_path, cv::IMREAD_COLOR);
    const cv::Mat mask = loadTargetMask(f, img.size()) == 255;
    const Detection d = regionFromMask(mask, shape);
    ASSERT_TRUE(d.valid) << f.id;
    const auto lines = cylinderContourLines(d, img);
    ASSERT_TRUE(lines.has_value()) << f.id;
    MonoCylinderParams cyl;
    cyl.radius = f.cylinders[0]->radius;
    const CylinderPose pose = monoCylinderPose(lines->first, lines->second, cameraMatrix(spec), cyl);
    ASSERT_TRUE(pose.valid) << f.id << ": " << pose.reason;
    const auto& c = *f.cylinders[0];
    const double d_true = (c.point - c.direction * c.point.dot(c.direction)).norm();
    errors.push_back(std::abs(pose.distance - d_true) / d_true);
    const double axis_deg = std::acos(std::min(1.0, std::abs(pose.axis_direction.dot(c.direction)))) * 180 / M_PI;
    EXPECT_LT(axis_deg, 10.0) << f.id;
    EXPECT_LT(errors.back(), 0.10) << f.id;
  }
  ASSERT_GE(errors.size(), 4u);
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.03);  // the mono target at the clearest level
}

namespace {

// Over the target frames of a set: the target's mean BGR, and its contrast |target - ring around it| / ring in grey.
struct TargetLook {
  cv::Scalar bgr;
  double contrast = 0;
};

TargetLook look(const fs::path& dir) {
  TargetLook out;
  int n = 0;
  for (const auto& f : readImageDataset(dir.string())) {
    if (f.targets.empty()) continue;
    const cv::Mat img = cv::imread(f.image_path, cv::IMREAD_COLOR);
    const cv::Mat target = loadTargetMask(f, img.size()) == 255;
    cv::Mat ring;
    cv::dilate(target, ring, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(31, 31)));
    ring &= ~target;
    cv::Mat grey;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    const double t = cv::mean(grey, target)[0], r = cv::mean(grey, ring)[0];
    out.contrast += std::abs(t - r) / std::max(1.0, r);
    out.bgr += cv::mean(img, target);
    ++n;
  }
  out.contrast /= std::max(1, n);
  out.bgr *= 1.0 / std::max(1, n);
  return out;
}

}  // namespace

TEST(UnderwaterGen, TurbidWaterLowersTheContrastAndFarTargetsLoseTheirRedFirst) {
  // The same scenes (the layout does not depend on the water) at three levels: the target fades into the veil.
  auto spec = smallSpec("clear", 6, 11);
  spec.negative_fraction = 0;
  const double clear = look(generated(spec)).contrast;
  spec.water = "turbid1";
  const double t1 = look(generated(spec)).contrast;
  spec.water = "turbid3";
  const double t3 = look(generated(spec)).contrast;
  EXPECT_GT(clear, t1);
  EXPECT_GT(t1, t3);
  // In clear water, the same targets seen from 3-4 m are bluer-greener than from 1-1.2 m (red is absorbed first).
  auto near = smallSpec("clear", 6, 12), far = near;
  near.negative_fraction = far.negative_fraction = 0;
  near.distance_min_m = 1.0f, near.distance_max_m = 1.2f;
  far.distance_min_m = 3.0f, far.distance_max_m = 4.0f;
  const fs::path near_dir = tempDir("near"), far_dir = tempDir("far");
  dg::generateUnderwaterDataset(near, near_dir.string());
  dg::generateUnderwaterDataset(far, far_dir.string());
  const cv::Scalar n = look(near_dir).bgr, f = look(far_dir).bgr;
  EXPECT_LT(f[2] / f[1], 0.9 * n[2] / n[1]) << "far R/G " << f[2] / f[1] << ", near " << n[2] / n[1];
  fs::remove_all(near_dir);
  fs::remove_all(far_dir);
}

TEST(UnderwaterGen, BadSpecsAreRefusedNamingTheField) {
  auto spec = smallSpec("murky", 2);
  EXPECT_THROW(dg::validateUnderwaterSpec(spec), objrec::Error);
  spec = smallSpec("2", 2);
  EXPECT_NO_THROW(dg::validateUnderwaterSpec(spec));
  spec.negative_fraction = 0.8f;
  spec.box_fraction = 0.5f;
  try {
    dg::validateUnderwaterSpec(spec);
    FAIL() << "fractions over 1 accepted";
  } catch (const objrec::Error& e) {
    EXPECT_NE(std::string(e.what()).find("box_fraction"), std::string::npos) << e.what();
  }
  const fs::path dir = generated(smallSpec("clear", 4, 7));
  EXPECT_THROW(dg::generateUnderwaterDataset(smallSpec("clear", 1), dir.string()), objrec::Error);  // not empty
}
