// Stereo pairs and depth images over real DDS: the real objrec-service (on a private domain on loopback, with a
// SQLite database enrolled from generated views of the objects) gets a generated stereo pair, or a depth image,
// of catalogue objects on a textured table through objrec::Client::recognizeStereo / recognizeDepth, and must
// name the objects at their true poses; bad image inputs must come back INVALID_INPUT with a reason.
#include "support/service_fixture.hpp"
#include "support/table_scene.hpp"

#include "objrec/pose.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 60;

class StereoOverDds : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { table_ = new TableScene("stereo"); }
  static void TearDownTestSuite() { delete table_; }
  void SetUp() override {
    domain = testDomain(kDomainBase);
    ServiceOptions o;
    o.db = table_->dir / "models.db";
    o.domain = domain;
    o.log = table_->dir / ("service_" + std::to_string(domain) + ".log");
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
    for (std::size_t k = 0; k < table_->spec.objects.size(); ++k) {
      const std::string& shape = table_->spec.objects[k].shape;
      const ClusterResult* hit = nullptr;
      for (const auto& c : r.output.clusters)
        if (c.valid && c.object == shape) hit = &c;
      std::string seen;
      for (const auto& c : r.output.clusters)
        seen += c.object + "/" + c.best_candidate + " (" + std::to_string(c.cluster_size) + " pts, score " + std::to_string(c.score) + ", " + c.reason + "); ";
      ASSERT_NE(hit, nullptr) << shape << ": " << seen;
      EXPECT_LT(translationError(hit->T_sensor_object.translation(), table_->scene.T_camera_object[k].translation()), 0.015) << shape;
      if (shape == "drill") {
        EXPECT_LT(rotationErrorDeg(hit->T_sensor_object.rotation(), table_->scene.T_camera_object[k].rotation()), 5.0);
      }
    }
  }

  static TableScene* table_;
  Watchdog watchdog{std::chrono::minutes(3)};
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
  std::unique_ptr<Client> client;
};

TableScene* StereoOverDds::table_ = nullptr;

TEST_F(StereoOverDds, AStereoPairIsRecognisedAtTheTruePoses) {
  const auto& s = table_->scene;
  const RecognitionReply r = client->recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, {}, std::chrono::seconds(20));
  expectObjects(r);
  EXPECT_EQ(r.output.input_points, 640u * 480u);
  // The same pair with the world frame and crop box of the table (a fixed extrinsic sent by the robot).
  const RequestOptions o = table_->worldFrameAndCropBox();
  expectObjects(client->recognizeStereo(s.left, s.right, s.calib.left, s.calib.right, o, std::chrono::seconds(20)));
}

TEST_F(StereoOverDds, ADepthImageWithIntensityIsRecognised) {
  const auto& s = table_->scene;
  const RecognitionReply r = client->recognizeDepth(s.depth, s.calib.left, s.left, {}, std::chrono::seconds(20));
  expectObjects(r);
}

TEST_F(StereoOverDds, BadImagesAreInvalidInputWithAReason) {
  const auto& s = table_->scene;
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
