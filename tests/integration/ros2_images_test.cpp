// The ROS 2 image topics, as a ROS 2 camera driver with rmw_cyclonedds would publish them: nothing of objrec's
// DDS layer, only the Cyclone C API and the generated sensor_msgs / vision_msgs types on the DDS topics of
// /objrec/{left,right}/{image_raw,camera_info} and /objrec/depth/{image,camera_info,intensity} with ROS 2's
// default QoS. The real objrec-service (private domain on loopback, SQLite database enrolled from generated views)
// must group the messages of one header stamp, recognise the generated table-top scene at its true poses and
// answer on /objrec/detections with the image's header; a broken set gets an empty array, mismatched stamps are
// never combined.
#include "support/ros2_detections.hpp"
#include "support/service_fixture.hpp"
#include "support/table_scene.hpp"

#include "objrec/pose.hpp"

#include "sensor_msgs.h"

#include <dds/dds.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 76;

enum ImageTopic { kLeft, kRight, kDepth, kIntensity, kImageTopics };
enum InfoTopic { kLeftInfo, kRightInfo, kDepthInfo, kInfoTopics };
const char* const kImageNames[kImageTopics] = {"rt/objrec/left/image_raw", "rt/objrec/right/image_raw",
                                               "rt/objrec/depth/image", "rt/objrec/depth/intensity"};
const char* const kInfoNames[kInfoTopics] = {"rt/objrec/left/camera_info", "rt/objrec/right/camera_info",
                                             "rt/objrec/depth/camera_info"};

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

/// A sensor_msgs/Image borrowing a continuous cv::Mat's pixels.
struct RosImage {
  sensor_msgs_msg_dds__Image_ msg{};
  std::string frame, encoding;
  cv::Mat mat;
  RosImage(const stereo::Image& image, const std::string& frame_id, std::int32_t sec, std::uint32_t nanosec)
      : frame(frame_id), encoding(stereo::toString(image.encoding)), mat(image.mat.clone()) {
    msg.header.stamp.sec = sec;
    msg.header.stamp.nanosec = nanosec;
    msg.header.frame_id = frame.data();
    msg.height = std::uint32_t(mat.rows);
    msg.width = std::uint32_t(mat.cols);
    msg.encoding = encoding.data();
    msg.is_bigendian = false;
    msg.step = std::uint32_t(mat.step[0]);
    msg.data._buffer = mat.data;
    msg.data._length = msg.data._maximum = std::uint32_t(mat.step[0] * mat.rows);
    msg.data._release = false;
  }
};

/// A sensor_msgs/CameraInfo of a calibration.
struct RosCameraInfo {
  sensor_msgs_msg_dds__CameraInfo_ msg{};
  std::string frame, model;
  std::vector<double> d;
  RosCameraInfo(const stereo::CameraInfo& c, const std::string& frame_id, std::int32_t sec, std::uint32_t nanosec)
      : frame(frame_id), model(c.distortion_model), d(c.D) {
    msg.header.stamp.sec = sec;
    msg.header.stamp.nanosec = nanosec;
    msg.header.frame_id = frame.data();
    msg.height = c.height;
    msg.width = c.width;
    msg.distortion_model = model.data();
    msg.d._buffer = d.data();
    msg.d._length = msg.d._maximum = std::uint32_t(d.size());
    msg.d._release = false;
    std::memcpy(msg.k, c.K.data(), sizeof msg.k);
    std::memcpy(msg.r, c.R.data(), sizeof msg.r);
    std::memcpy(msg.p, c.P.data(), sizeof msg.p);
  }
};

/// The ROS 2 camera node of these tests: writers of the image and camera_info topics besides the detections reader.
class RosCameraNode : public Ros2Participant {
 public:
  explicit RosCameraNode(int domain) : Ros2Participant(domain) {
    for (int i = 0; i < kImageTopics; ++i) image_writers_[i] = writer(sensor_msgs_msg_dds__Image__desc, kImageNames[i]);
    for (int i = 0; i < kInfoTopics; ++i) info_writers_[i] = writer(sensor_msgs_msg_dds__CameraInfo__desc, kInfoNames[i]);
  }

  /// Waits until every writer and the reader are matched with the service.
  bool waitForService(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      bool all = true;
      dds_publication_matched_status_t p;
      for (dds_entity_t w : image_writers_) all = all && CHECK_DDS(dds_get_publication_matched_status(w, &p)) == 0 && p.current_count > 0;
      for (dds_entity_t w : info_writers_) all = all && CHECK_DDS(dds_get_publication_matched_status(w, &p)) == 0 && p.current_count > 0;
      if (readerMatched() && all) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

  void publish(ImageTopic t, const RosImage& m) { CHECK_DDS(dds_write(image_writers_[t], &m.msg)); }
  void publish(InfoTopic t, const RosCameraInfo& m) { CHECK_DDS(dds_write(info_writers_[t], &m.msg)); }

 private:
  dds_entity_t image_writers_[kImageTopics] = {0}, info_writers_[kInfoTopics] = {0};
};

class Ros2Images : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { table_ = new TableScene("ros2-images"); }
  static void TearDownTestSuite() { delete table_; }
  void SetUp() override { startService({}); }
  void startService(std::vector<std::string> extra) {
    domain = testDomain(kDomainBase);
    ServiceOptions o;
    o.db = table_->dir / "models.db";
    o.domain = domain;
    o.extra = std::move(extra);
    o.log = table_->dir / ("service_" + std::to_string(domain) + ".log");
    node.reset();
    if (service) service->stop();
    service = std::make_unique<ServiceProcess>(o);
    node = std::make_unique<RosCameraNode>(domain);
    ASSERT_TRUE(node->waitForService(20s)) << service->log();
  }
  void TearDown() override {
    node.reset();
    if (service) {
      EXPECT_EQ(service->stop(), 0) << service->log();
    }
  }

  /// The four messages of a stereo set; `right_stamp_ns` other than `nanosec` gives the right image another stamp.
  void publishStereo(std::int32_t sec, std::uint32_t nanosec, const stereo::Image& right,
                     std::optional<std::uint32_t> right_stamp_ns = std::nullopt) {
    const auto& s = table_->scene;
    node->publish(kLeft, RosImage(s.left, "left_optical", sec, nanosec));
    node->publish(kLeftInfo, RosCameraInfo(s.calib.left, "left_optical", sec, nanosec));
    node->publish(kRightInfo, RosCameraInfo(s.calib.right, "right_optical", sec, nanosec));
    node->publish(kRight, RosImage(right, "right_optical", sec, right_stamp_ns.value_or(nanosec)));
  }

  // Every placed object (or those of `only`) named at its pose (the poses are in the left camera's frame).
  void expectObjects(const RosCameraNode::Array& a, const std::vector<std::string>& only = {}) {
    for (std::size_t k = 0; k < table_->spec.objects.size(); ++k) {
      const std::string& shape = table_->spec.objects[k].shape;
      if (!only.empty() && std::find(only.begin(), only.end(), shape) == only.end()) continue;
      const RosCameraNode::Detection* hit = nullptr;
      std::string seen;
      for (const auto& d : a.detections) {
        seen += d.class_id + " ";
        if (d.class_id == shape) hit = &d;
      }
      ASSERT_NE(hit, nullptr) << shape << " not among: " << seen << "\n" << service->log();
      EXPECT_GT(hit->score, 0.0);
      EXPECT_LT(translationError(hit->position, table_->scene.T_camera_object[k].translation()), 0.015) << shape;
      if (shape == "drill") {
        EXPECT_LT(rotationErrorDeg(hit->orientation.normalized().toRotationMatrix(), table_->scene.T_camera_object[k].rotation()), 5.0);
      }
    }
  }

  /// The next answer: it comes, carries this header and names every placed object at its pose.
  void expectAnswer(std::int32_t sec, std::uint32_t nanosec, const std::string& frame_id) {
    RosCameraNode::Array out;
    ASSERT_TRUE(node->take(out, 30s)) << service->log();
    EXPECT_EQ(out.sec, sec);
    EXPECT_EQ(out.nanosec, nanosec);
    EXPECT_EQ(out.frame_id, frame_id);
    expectObjects(out);
  }

  static TableScene* table_;
  Watchdog watchdog{std::chrono::minutes(3)};
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
  std::unique_ptr<RosCameraNode> node;
};

TableScene* Ros2Images::table_ = nullptr;

TEST_F(Ros2Images, AStereoSetOfOneStampIsRecognisedWithTheLeftHeader) {
  publishStereo(1700000100, 42u, table_->scene.right);
  expectAnswer(1700000100, 42u, "left_optical");
}

TEST_F(Ros2Images, MismatchedStampsAreNeverCombined) {
  // Left, both camera_infos at .100, the right image at .101: no complete set, no answer.
  publishStereo(1700000200, 100u, table_->scene.right, 101u);
  RosCameraNode::Array out;
  EXPECT_FALSE(node->take(out, 3s)) << "answered a set of mixed stamps: " << out.sec << "." << out.nanosec;
  // A complete later set is answered; the two incomplete, older sets are dropped and logged.
  publishStereo(1700000201, 7u, table_->scene.right);
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000201);
  EXPECT_EQ(out.nanosec, 7u);
  expectObjects(out);
  EXPECT_FALSE(node->take(out, 1s)) << "a second answer, stamp " << out.sec << "." << out.nanosec;
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped kind=stereo"), 2u) << service->log();
}

TEST_F(Ros2Images, AtMostEightIncompleteSetsWaitAndTheOldestIsDropped) {
  // Ten left images alone: the service keeps the newest eight, drops the two oldest, answers nothing.
  for (std::uint32_t i = 0; i < 10; ++i) node->publish(kLeft, RosImage(table_->scene.left, "left_optical", 1700000600, i));
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (count(service->log(), "event=ros_images_dropped") < 2 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(50ms);
  RosCameraNode::Array out;
  EXPECT_FALSE(node->take(out, 1s));
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped kind=stereo stamp=1700000600.000000000"), 1u) << service->log();
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped kind=stereo stamp=1700000600.000000001"), 1u) << service->log();
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped"), 2u) << service->log();
  // A complete newer set is answered; the eight waiting ones are older, so they go too.
  publishStereo(1700000601, 0u, table_->scene.right);
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000601);
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped"), 10u) << service->log();
  // The status topic counts them too.
  Client client(clientOptions(domain));
  std::this_thread::sleep_for(1500ms);  // let the status topic catch up
  const auto status = client.status(3s);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->ros_image_sets, 1u);
  EXPECT_EQ(status->ros_image_sets_dropped, 10u);
  ASSERT_EQ(service->stop(), 0);
  EXPECT_EQ(count(service->log(), "ros_image_sets=1 ros_image_sets_dropped=10"), 1u) << service->log();
  service.reset();
}

TEST_F(Ros2Images, ADepthSetWithIntensityIsRecognisedWithTheDepthHeader) {
  const auto& s = table_->scene;
  // Intensity first, then the camera_info, the depth image last: the order within a stamp does not matter.
  node->publish(kIntensity, RosImage(s.left, "depth_optical", 1700000300, 5u));
  node->publish(kDepthInfo, RosCameraInfo(s.calib.left, "depth_optical", 1700000300, 5u));
  node->publish(kDepth, RosImage(s.depth, "depth_optical", 1700000300, 5u));
  expectAnswer(1700000300, 5u, "depth_optical");
}

TEST_F(Ros2Images, ADepthSetWhoseIntensityNeverComesIsRecognisedFromDepthAlone) {
  // The node advertises intensity but sends none: each depth set waits for it until eight newer sets are pending,
  // then is recognised from its depth image alone instead of being dropped.
  // Paced like a camera: in a burst, nine small camera_infos can all arrive before the first 1.2 MB image, and
  // then the oldest set is pushed out without its image (dropped, as it should be, but not what is tested here).
  const auto& s = table_->scene;
  for (std::uint32_t i = 0; i < 9; ++i) {
    node->publish(kDepthInfo, RosCameraInfo(s.calib.left, "depth_optical", 1700000700, i));
    node->publish(kDepth, RosImage(s.depth, "depth_optical", 1700000700, i));
    std::this_thread::sleep_for(50ms);
  }
  expectAnswer(1700000700, 0u, "depth_optical");
  RosCameraNode::Array out;
  EXPECT_FALSE(node->take(out, 1s)) << "the eight newer sets still wait for their intensity";
  EXPECT_EQ(count(service->log(), "event=ros_depth_without_intensity stamp=1700000700.000000000"), 1u) << service->log();
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped"), 0u) << service->log();
}

TEST_F(Ros2Images, ARightImageOfAnotherSizeGetsAnEmptyArrayAndTheServiceGoesOn) {
  cv::Mat small;
  cv::resize(table_->scene.right.mat, small, {320, 240});
  publishStereo(1700000400, 1u, {small, stereo::Encoding::Mono8});
  RosCameraNode::Array out;
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000400);
  EXPECT_EQ(out.nanosec, 1u);
  EXPECT_EQ(out.frame_id, "left_optical");
  EXPECT_TRUE(out.detections.empty());
  ASSERT_TRUE(service->running());
  const std::string log = service->log();
  EXPECT_EQ(count(log, "event=ros_bad_images kind=stereo"), 1u) << log;
  EXPECT_NE(log.find("320x240"), std::string::npos) << log;

  publishStereo(1700000401, 2u, table_->scene.right);
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000401);
  expectObjects(out);
}

TEST_F(Ros2Images, TheStereoConfigsFixedExtrinsicPlacesTheCropBox) {
  // The world frame from --stereo-config (a fixed extrinsic: the table's frame), the crop box from --config: the
  // half of the table with y < 0 holds the cereal box only, so the drill must not be found.
  const Eigen::Isometry3d T_world_camera = table_->scene.T_camera_world.inverse();
  const Eigen::Quaterniond q(T_world_camera.rotation());
  const Eigen::Vector3d t = T_world_camera.translation();
  char pose[256];
  std::snprintf(pose, sizeof pose, "[%.9f, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f]", t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  const std::string stereo_yaml = table_->dir / "stereo.yaml", config_yaml = table_->dir / "config.yaml";
  writeFile(stereo_yaml, std::string("stereo:\n  world:\n    source: fixed\n    T_world_camera: ") + pose + "\n");
  writeFile(config_yaml, "recognition:\n  preprocess:\n    crop_enabled: true\n    crop_min: [0.1, -0.35, 0.005]\n"
                         "    crop_max: [0.5, 0.0, 0.4]\n");
  startService({"--stereo-config", stereo_yaml, "--config", config_yaml});
  publishStereo(1700000500, 9u, table_->scene.right);
  RosCameraNode::Array out;
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000500);
  expectObjects(out, {"cereal_box"});
  for (const auto& d : out.detections) EXPECT_NE(d.class_id, "drill") << "outside the crop box";
}

TEST_F(Ros2Images, ABadStereoConfigIsAConfigErrorNamingTheKey) {
  node.reset();
  service->stop();
  const std::string bad = table_->dir / "bad_stereo.yaml";
  writeFile(bad, "stereo:\n  matcher:\n    disparity_range: 17\n");
  ServiceOptions o;
  o.db = table_->dir / "models.db";
  o.domain = testDomain(kDomainBase);
  o.extra = {"--stereo-config", bad};
  o.log = table_->dir / "bad_stereo.log";
  service = std::make_unique<ServiceProcess>(o);
  EXPECT_EQ(service->waitExit(20s), 6) << service->log();
  EXPECT_NE(service->log().find("disparity_range"), std::string::npos) << service->log();
  service.reset();  // exited already
}

}  // namespace
}  // namespace objrec::itest
