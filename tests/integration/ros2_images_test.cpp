// The ROS 2 image topics, as a ROS 2 camera driver with rmw_cyclonedds would publish them: nothing of objrec's
// DDS layer, only the Cyclone C API and the generated sensor_msgs / vision_msgs types on the DDS topics of
// /objrec/{left,right}/{image_raw,camera_info} and /objrec/depth/{image,camera_info,intensity} with ROS 2's
// default QoS. The real objrec-service (private domain on loopback, SQLite database enrolled from generated views)
// must group the messages of one header stamp, recognise the generated table-top scene at its true poses and
// answer on /objrec/detections with the image's header; a broken set gets an empty array, mismatched stamps are
// never combined.
#include "support/service_fixture.hpp"

#include "support/scene.hpp"  // tests/unit/stereo: the generated table-top stereo scene

#include "objrec/pose.hpp"

#include "sensor_msgs.h"
#include "vision_msgs.h"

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

#define CHECK_DDS(call)                                                                      \
  [&] {                                                                                      \
    const auto rc_ = (call);                                                                 \
    if (rc_ < 0) throw std::runtime_error(std::string(#call) + ": " + dds_strretcode(rc_)); \
    return rc_;                                                                              \
  }()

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

/// A bare ROS 2-style participant: loopback only (as the service's --interface lo), ROS 2 default QoS.
class RosCameraNode {
 public:
  explicit RosCameraNode(int domain) {
    const std::string xml =
        "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
        "<AllowMulticast>false</AllowMulticast><MaxMessageSize>65500B</MaxMessageSize></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"
        "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
    domain_ = CHECK_DDS(dds_create_domain(dds_domainid_t(domain), xml.c_str()));
    participant_ = CHECK_DDS(dds_create_participant(dds_domainid_t(domain), nullptr, nullptr));
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
    for (int i = 0; i < kImageTopics; ++i) {
      const dds_entity_t t = CHECK_DDS(dds_create_topic(participant_, &sensor_msgs_msg_dds__Image__desc, kImageNames[i], nullptr, nullptr));
      image_writers_[i] = CHECK_DDS(dds_create_writer(participant_, t, qos, nullptr));
    }
    for (int i = 0; i < kInfoTopics; ++i) {
      const dds_entity_t t = CHECK_DDS(dds_create_topic(participant_, &sensor_msgs_msg_dds__CameraInfo__desc, kInfoNames[i], nullptr, nullptr));
      info_writers_[i] = CHECK_DDS(dds_create_writer(participant_, t, qos, nullptr));
    }
    const dds_entity_t detections = CHECK_DDS(dds_create_topic(
        participant_, &vision_msgs_msg_dds__Detection3DArray__desc, "rt/objrec/detections", nullptr, nullptr));
    reader_ = CHECK_DDS(dds_create_reader(participant_, detections, qos, nullptr));
    dds_delete_qos(qos);
  }
  ~RosCameraNode() {
    dds_delete(participant_);
    dds_delete(domain_);
  }

  /// Waits until every writer and the reader are matched with the service.
  bool waitForService(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      bool all = true;
      dds_publication_matched_status_t p;
      for (dds_entity_t w : image_writers_) all = all && CHECK_DDS(dds_get_publication_matched_status(w, &p)) == 0 && p.current_count > 0;
      for (dds_entity_t w : info_writers_) all = all && CHECK_DDS(dds_get_publication_matched_status(w, &p)) == 0 && p.current_count > 0;
      dds_subscription_matched_status_t s;
      CHECK_DDS(dds_get_subscription_matched_status(reader_, &s));
      if (all && s.current_count > 0) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

  void publish(ImageTopic t, const RosImage& m) { CHECK_DDS(dds_write(image_writers_[t], &m.msg)); }
  void publish(InfoTopic t, const RosCameraInfo& m) { CHECK_DDS(dds_write(info_writers_[t], &m.msg)); }

  struct Detection {
    std::string class_id;
    double score;
    Eigen::Vector3d position;
    Eigen::Quaterniond orientation;
  };
  struct Array {
    std::int32_t sec = 0;
    std::uint32_t nanosec = 0;
    std::string frame_id;
    std::vector<Detection> detections;
  };
  /// The next Detection3DArray (a copy of what is needed), or false after `timeout`.
  bool take(Array& out, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      void* buf[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t n = CHECK_DDS(dds_take(reader_, buf, &info, 1, 1));
      if (n > 0) {
        bool got = false;
        if (info.valid_data) {
          const auto* m = static_cast<const vision_msgs_msg_dds__Detection3DArray_*>(buf[0]);
          out = Array{m->header.stamp.sec, m->header.stamp.nanosec, m->header.frame_id ? m->header.frame_id : "", {}};
          for (std::uint32_t i = 0; i < m->detections._length; ++i) {
            const auto& d = m->detections._buffer[i];
            if (d.results._length == 0) continue;
            const auto& h = d.results._buffer[0];
            const auto& p = h.pose.pose;
            out.detections.push_back({h.hypothesis.class_id ? h.hypothesis.class_id : "", h.hypothesis.score,
                                      {p.position.x, p.position.y, p.position.z},
                                      Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)});
          }
          got = true;
        }
        dds_return_loan(reader_, buf, n);
        if (got) return true;
        continue;
      }
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }

 private:
  dds_entity_t domain_ = 0, participant_ = 0, reader_ = 0;
  dds_entity_t image_writers_[kImageTopics] = {0}, info_writers_[kInfoTopics] = {0};
};

class Ros2Images : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("ros2-images");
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
  void SetUp() override { startService({}); }
  void startService(std::vector<std::string> extra) {
    const int domain = testDomain(kDomainBase);
    ServiceOptions o;
    o.db = *dir_ / "models.db";
    o.domain = domain;
    o.extra = std::move(extra);
    o.log = *dir_ / ("service_" + std::to_string(domain) + ".log");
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
    const auto& s = *scene_;
    node->publish(kLeft, RosImage(s.left, "left_optical", sec, nanosec));
    node->publish(kLeftInfo, RosCameraInfo(s.calib.left, "left_optical", sec, nanosec));
    node->publish(kRightInfo, RosCameraInfo(s.calib.right, "right_optical", sec, nanosec));
    node->publish(kRight, RosImage(right, "right_optical", sec, right_stamp_ns.value_or(nanosec)));
  }

  // Every placed object (or those of `only`) named at its pose (the poses are in the left camera's frame).
  void expectObjects(const RosCameraNode::Array& a, const std::vector<std::string>& only = {}) {
    for (std::size_t k = 0; k < scene_spec_->objects.size(); ++k) {
      const std::string& shape = scene_spec_->objects[k].shape;
      if (!only.empty() && std::find(only.begin(), only.end(), shape) == only.end()) continue;
      const RosCameraNode::Detection* hit = nullptr;
      std::string seen;
      for (const auto& d : a.detections) {
        seen += d.class_id + " ";
        if (d.class_id == shape) hit = &d;
      }
      ASSERT_NE(hit, nullptr) << shape << " not among: " << seen << "\n" << service->log();
      EXPECT_GT(hit->score, 0.0);
      EXPECT_LT(translationError(hit->position, scene_->T_camera_object[k].translation()), 0.015) << shape;
      if (shape == "drill") {
        EXPECT_LT(rotationErrorDeg(hit->orientation.normalized().toRotationMatrix(), scene_->T_camera_object[k].rotation()), 5.0);
      }
    }
  }

  static TempDir* dir_;
  static stereo::testing::SceneSpec* scene_spec_;
  static stereo::testing::StereoScene* scene_;
  Watchdog watchdog{std::chrono::minutes(3)};
  std::unique_ptr<ServiceProcess> service;
  std::unique_ptr<RosCameraNode> node;
};

TempDir* Ros2Images::dir_ = nullptr;
stereo::testing::SceneSpec* Ros2Images::scene_spec_ = nullptr;
stereo::testing::StereoScene* Ros2Images::scene_ = nullptr;

TEST_F(Ros2Images, AStereoSetOfOneStampIsRecognisedWithTheLeftHeader) {
  publishStereo(1700000100, 42u, scene_->right);
  RosCameraNode::Array out;
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000100);
  EXPECT_EQ(out.nanosec, 42u);
  EXPECT_EQ(out.frame_id, "left_optical");
  expectObjects(out);
}

TEST_F(Ros2Images, MismatchedStampsAreNeverCombined) {
  // Left, both camera_infos at .100, the right image at .101: no complete set, no answer.
  publishStereo(1700000200, 100u, scene_->right, 101u);
  RosCameraNode::Array out;
  EXPECT_FALSE(node->take(out, 3s)) << "answered a set of mixed stamps: " << out.sec << "." << out.nanosec;
  // A complete later set is answered; the two incomplete, older sets are dropped and logged.
  publishStereo(1700000201, 7u, scene_->right);
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000201);
  EXPECT_EQ(out.nanosec, 7u);
  expectObjects(out);
  EXPECT_FALSE(node->take(out, 1s)) << "a second answer, stamp " << out.sec << "." << out.nanosec;
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped kind=stereo"), 2u) << service->log();
}

TEST_F(Ros2Images, AtMostEightIncompleteSetsWaitAndTheOldestIsDropped) {
  // Ten left images alone: the service keeps the newest eight, drops the two oldest, answers nothing.
  for (std::uint32_t i = 0; i < 10; ++i) node->publish(kLeft, RosImage(scene_->left, "left_optical", 1700000600, i));
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (count(service->log(), "event=ros_images_dropped") < 2 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(50ms);
  RosCameraNode::Array out;
  EXPECT_FALSE(node->take(out, 1s));
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped kind=stereo stamp=1700000600.000000000"), 1u) << service->log();
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped kind=stereo stamp=1700000600.000000001"), 1u) << service->log();
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped"), 2u) << service->log();
  // A complete newer set is answered; the eight waiting ones are older, so they go too.
  publishStereo(1700000601, 0u, scene_->right);
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000601);
  EXPECT_EQ(count(service->log(), "event=ros_images_dropped"), 10u) << service->log();
  ASSERT_EQ(service->stop(), 0);
  EXPECT_EQ(count(service->log(), "ros_image_sets=1 ros_image_sets_dropped=10"), 1u) << service->log();
  service.reset();
}

TEST_F(Ros2Images, ADepthSetWithIntensityIsRecognisedWithTheDepthHeader) {
  const auto& s = *scene_;
  // Intensity first, then the camera_info, the depth image last: the order within a stamp does not matter.
  node->publish(kIntensity, RosImage(s.left, "depth_optical", 1700000300, 5u));
  node->publish(kDepthInfo, RosCameraInfo(s.calib.left, "depth_optical", 1700000300, 5u));
  node->publish(kDepth, RosImage(s.depth, "depth_optical", 1700000300, 5u));
  RosCameraNode::Array out;
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000300);
  EXPECT_EQ(out.nanosec, 5u);
  EXPECT_EQ(out.frame_id, "depth_optical");
  expectObjects(out);
}

TEST_F(Ros2Images, ARightImageOfAnotherSizeGetsAnEmptyArrayAndTheServiceGoesOn) {
  cv::Mat small;
  cv::resize(scene_->right.mat, small, {320, 240});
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

  publishStereo(1700000401, 2u, scene_->right);
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000401);
  expectObjects(out);
}

TEST_F(Ros2Images, TheStereoConfigsFixedExtrinsicPlacesTheCropBox) {
  // The world frame from --stereo-config (a fixed extrinsic: the table's frame), the crop box from --config: the
  // half of the table with y < 0 holds the cereal box only, so the drill must not be found.
  const Eigen::Isometry3d T_world_camera = scene_->T_camera_world.inverse();
  const Eigen::Quaterniond q(T_world_camera.rotation());
  const Eigen::Vector3d t = T_world_camera.translation();
  char pose[256];
  std::snprintf(pose, sizeof pose, "[%.9f, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f]", t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  const std::string stereo_yaml = *dir_ / "stereo.yaml", config_yaml = *dir_ / "config.yaml";
  writeFile(stereo_yaml, std::string("stereo:\n  world:\n    source: fixed\n    T_world_camera: ") + pose + "\n");
  writeFile(config_yaml, "recognition:\n  preprocess:\n    crop_enabled: true\n    crop_min: [0.1, -0.35, 0.005]\n"
                         "    crop_max: [0.5, 0.0, 0.4]\n");
  startService({"--stereo-config", stereo_yaml, "--config", config_yaml});
  publishStereo(1700000500, 9u, scene_->right);
  RosCameraNode::Array out;
  ASSERT_TRUE(node->take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000500);
  expectObjects(out, {"cereal_box"});
  for (const auto& d : out.detections) EXPECT_NE(d.class_id, "drill") << "outside the crop box";
}

TEST_F(Ros2Images, ABadStereoConfigIsAConfigErrorNamingTheKey) {
  node.reset();
  service->stop();
  const std::string bad = *dir_ / "bad_stereo.yaml";
  writeFile(bad, "stereo:\n  matcher:\n    disparity_range: 17\n");
  ServiceOptions o;
  o.db = *dir_ / "models.db";
  o.domain = testDomain(kDomainBase);
  o.extra = {"--stereo-config", bad};
  o.log = *dir_ / "bad_stereo.log";
  service = std::make_unique<ServiceProcess>(o);
  EXPECT_EQ(service->waitExit(20s), 6) << service->log();
  EXPECT_NE(service->log().find("disparity_range"), std::string::npos) << service->log();
  service.reset();  // exited already
}

}  // namespace
}  // namespace objrec::itest
