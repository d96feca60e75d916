// Recognition on real recorded data from ../shared/data (skipped with a message where it is absent):
// PCL's milk carton in the Kinect scene it was cut from, and Stanford bunny scans against views built from other
// scans, with poses checked against bun.conf.
#include "objrec/cloud_io.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/view_builder.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace objrec {
namespace {

const std::string kData = OBJREC_SHARED_DATA;

bool have(const std::string& rel) { return std::filesystem::exists(kData + "/" + rel); }

TEST(RealData, MilkCartonFoundInTheSceneItWasCutFrom) {
  if (!have("pcl/milk.pcd")) GTEST_SKIP() << "no " << kData << "/pcl (recorded data is optional)";
  Config c;
  const PointCloud milk = loadCloud(kData + "/pcl/milk.pcd");
  // The carton was cut out of the scene, so its frame is the sensor frame; the Kinect is at the origin.
  ModelViewData view = buildView({milk}, Eigen::Vector3f::Zero(), c.enrolment, c.recognition.features);
  view.object = "milk";
  view.name = "cut";
  view.id = 1;
  c.recognition.preprocess.remove_plane = true;
  const Recognizer rec(c.recognition, ModelLibrary::build({view}, c.recognition, 1));
  const PointCloud scene = loadCloud(kData + "/pcl/milk_cartoon_all_small_clorox.pcd");
  ASSERT_EQ(scene.width, 640u);
  ASSERT_EQ(scene.height, 480u);
  const RecognitionOutput out = rec.recognize(scene);
  const ClusterResult* milk_result = nullptr;
  for (const auto& r : out.clusters)
    if (r.valid && r.object == "milk" && (!milk_result || r.score > milk_result->score)) milk_result = &r;
  ASSERT_NE(milk_result, nullptr) << "milk not found among " << out.clusters.size() << " clusters";
  EXPECT_GT(milk_result->fitness, 0.95);
  EXPECT_LT(milk_result->T_sensor_object.translation().norm(), 0.005) << "identity pose expected";
  EXPECT_LT(rotationErrorDeg(milk_result->T_sensor_object.rotation(), Eigen::Matrix3d::Identity()), 1.0);
  // The other objects of the scene are not milk cartons.
  int milk_count = 0;
  for (const auto& r : out.clusters) milk_count += (r.valid && r.object == "milk") ? 1 : 0;
  EXPECT_EQ(milk_count, 1);
}

// bun.conf: "bmesh FILE tx ty tz qx qy qz qw"; the scans line up with qw's sign flipped (see data/README.md).
std::map<std::string, Eigen::Isometry3d> readBunConf(const std::string& path) {
  std::map<std::string, Eigen::Isometry3d> conf;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string kw, file;
    double tx, ty, tz, qx, qy, qz, qw;
    if (!(ss >> kw >> file >> tx >> ty >> tz >> qx >> qy >> qz >> qw) || kw != "bmesh") continue;
    PoseTQ p;
    p.t = {tx, ty, tz};
    p.q = Eigen::Quaterniond(-qw, qx, qy, qz);
    conf[file] = toIsometry(p);  // T_world_scan
  }
  return conf;
}

TEST(RealData, BunnyScansRecognisedAtTheirConfPoses) {
  if (!have("stanford_bunny/bun.conf")) GTEST_SKIP() << "no " << kData << "/stanford_bunny (recorded data is optional)";
  const std::string dir = kData + "/stanford_bunny/";
  const auto conf = readBunConf(dir + "bun.conf");
  ASSERT_EQ(conf.size(), 10u);
  Config c;
  // The scanner looks along -z from about 0.6 m: put the sensor at the origin looking along +z.
  const double kRange = 0.6;
  Eigen::Isometry3d T_sensor_scan = Eigen::Isometry3d::Identity();
  T_sensor_scan.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_sensor_scan.translation() = T_sensor_scan.linear() * Eigen::Vector3d(0, 0, -kRange);

  std::vector<ModelViewData> views;
  for (const char* f : {"bun000.ply", "bun090.ply", "bun180.ply", "bun270.ply", "top2.ply"}) {
    PointCloud scan = loadCloud(dir + f);
    transformInPlace(scan.points, conf.at(f).cast<float>());  // into the world (object) frame
    const Eigen::Vector3f viewpoint = (conf.at(f) * Eigen::Vector3d(0, 0, kRange)).cast<float>();
    ModelViewData v = buildView({scan}, viewpoint, c.enrolment, c.recognition.features);
    v.object = "bunny";
    v.name = f;
    v.id = std::int64_t(views.size()) + 1;
    views.push_back(std::move(v));
  }
  const Recognizer rec(c.recognition, ModelLibrary::build(views, c.recognition, 1));
  int checked = 0;
  for (const char* f : {"bun045.ply", "bun315.ply", "ear_back.ply", "top3.ply"}) {
    PointCloud scan = loadCloud(dir + f);
    transformInPlace(scan.points, T_sensor_scan.cast<float>());
    const Eigen::Isometry3d T_true = T_sensor_scan * conf.at(f).inverse();
    const RecognitionOutput out = rec.recognize(scan);
    ASSERT_FALSE(out.clusters.empty()) << f;
    const ClusterResult& r = out.clusters[0];
    EXPECT_TRUE(r.valid) << f << ": " << r.reason;
    EXPECT_EQ(r.object, "bunny") << f;
    EXPECT_LT(rotationErrorDeg(r.T_sensor_object.rotation(), T_true.rotation()), 2.0) << f;
    EXPECT_LT(translationError(r.T_sensor_object.translation(), T_true.translation()), 0.003) << f;
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

}  // namespace
}  // namespace objrec
