// Stereo pairs and depth images over real DDS: the real objrec-service (on a private domain on loopback, with a
// SQLite database enrolled from generated views of the objects) gets a generated stereo pair, or a depth image,
// of catalogue objects on a textured table through objrec::Client::recognizeStereo / recognizeDepth, and must
// name the objects at their true poses; bad image inputs must come back INVALID_INPUT with a reason.
#include "support/service_fixture.hpp"

#include "support/scene.hpp"  // tests/unit/stereo: the generated table-top stereo scene

#include "objrec/pose.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 60;

class StereoOverDds : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("stereo");
    datagen::DatasetSpec spec = smallSpec({"drill", "cereal_box"}, 0);
    spec.views = 12;
    spec.frames = 4;
    makeDatabase(spec, *dir_);
    stereo::testing::SceneSpec scene;
    scene.objects = {{"drill", 0.24, 0.12, 0.6}, {"cereal_box", 0.26, -0.13, -0.3}};
    scene_spec_ = new stereo::testing::SceneSpec(scene);
    scene_ = new stereo::testing::StereoScene(stereo::testing::renderStereoScene(scene));
  }
  static void TearDownTestSuite() {
    delete scene_;
    delete scene_spec_;
    delete dir_;
  }
  void SetUp() override {
    domain = testDomain(kDomainBase);
    ServiceOptions o;
    o.db = *dir_ / "models.db";
    o.domain = domain;
    o.log = *dir_ / ("service_" + std::to_string(domain) + ".log");
    service = std::make_unique<ServiceProcess>(o);
    client = std::make_unique<Client>(clientOptions(domain));
    ASSERT_TRUE(client->waitForService(std::chrono::seconds(20))) << service->log();
  }
  void TearDown() override {
    client.reset();
    if (service) {
      EXPECT_EQ(service->stop(), 0) << service->log();
    }
  }

  // Every placed object recognised at its pose (the poses are in the left camera's frame).
  void expectObjects(const RecognitionReply& r) {
    ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message;
    for (std::size_t k = 0; k < scene_spec_->objects.size(); ++k) {
      const std::string& shape = scene_spec_->objects[k].shape;
      const ClusterResult* hit = nullptr;
      for (const auto& c : r.output.clusters)
        if (c.valid && c.object == shape) hit = &c;
      std::string seen;
      for (const auto& c : r.output.clusters)
        seen += c.object + "/" + c.best_candidate + " (" + std::to_string(c.cluster_size) + " pts, score " + std::to_string(c.score) + ", " + c.reason + "); ";
      ASSERT_NE(hit, nullptr) << shape << ": " << seen;
      EXPECT_LT(translationError(hit->T_sensor_object.translation(), scene_->T_camera_object[k].translation()), 0.015) << shape;
      if (shape == "drill") {
        EXPECT_LT(rotationErrorDeg(hit->T_sensor_object.rotation(), scene_->T_camera_object[k].rotation()), 5.0);
      }
    }
  }

  static TempDir* dir_;
  static stereo::testing::SceneSpec* scene_spec_;
  static stereo::testing::StereoScene* scene_;
  Watchdog watchdog{std::chrono::minutes(3)};
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
  std::unique_ptr<Client> client;
};

TempDir* StereoOverDds::dir_ = nullptr;
stereo::testing::SceneSpec* StereoOverDds::scene_spec_ = nullptr;
stereo::testing::StereoScene* StereoOverDds::scene_ = nullptr;

TEST_F(StereoOverDds, AStereoPairIsRecognisedAtTheTruePoses) {
  const auto& s = *scene_;
  const RecognitionReply r = client->recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, {}, std::chrono::seconds(20));
  expectObjects(r);
  EXPECT_EQ(r.output.input_points, 640u * 480u);
  // The same pair with the world frame and crop box of the table (a fixed extrinsic sent by the robot).
  RequestOptions o;
  o.T_world_sensor = s.T_camera_world.inverse();
  Aabb box;
  box.min = Eigen::Vector3f(0.1f, -0.35f, 0.005f);
  box.max = Eigen::Vector3f(0.5f, 0.35f, 0.4f);
  o.crop_box = box;
  expectObjects(client->recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, o, std::chrono::seconds(20)));
}

TEST_F(StereoOverDds, ADepthImageWithIntensityIsRecognised) {
  const auto& s = *scene_;
  const RecognitionReply r = client->recognizeDepth(s.depth, s.calib.left, s.left, {}, std::chrono::seconds(20));
  expectObjects(r);
}

TEST_F(StereoOverDds, BadImagesAreInvalidInputWithAReason) {
  const auto& s = *scene_;
  auto expectInvalid = [](const RecognitionReply& r, const std::string& needle) {
    EXPECT_EQ(r.status, ReplyStatus::InvalidInput) << toString(r.status) << ": " << r.message;
    EXPECT_NE(r.message.find(needle), std::string::npos) << r.message;
  };
  // A right image of another size.
  cv::Mat small;
  cv::resize(s.right.mat, small, {320, 240});
  expectInvalid(client->recognizeStereo(s.left, {small, stereo::Encoding::Mono8}, s.calib.left, s.calib.right), "320x240");
  // A calibration with a zero focal length.
  stereo::CameraInfo bad = s.calib.right;
  bad.K[0] = 0;
  expectInvalid(client->recognizeStereo(s.left, s.right, s.calib.left, bad), "fx and fy must be positive");
  // A depth image whose camera_info is for another size.
  stereo::CameraInfo other = s.calib.left;
  other.width = 320;
  expectInvalid(client->recognizeDepth(s.depth, other, {}), "camera_info is for 320x480");
  // A colour image as the depth image.
  expectInvalid(client->recognizeDepth(s.left, s.calib.left, {}), "16UC1");
  // The service still answers good requests afterwards.
  EXPECT_EQ(client->recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, {}, std::chrono::seconds(20)).status, ReplyStatus::Ok);
}

}  // namespace
}  // namespace objrec::itest
