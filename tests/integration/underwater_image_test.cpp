// Underwater images over DDS and ROS 2 (issue 11 section 3): the real objrec-service (private domain on loopback)
// with a database holding one primitive, a real TrashCan frame from ../shared/data/underwater:
//  - an IMAGE request through objrec::Client::recognizeImage gives exactly the detections, masks and mono poses
//    of the library call that objrec-recognize --image makes in its own process;
//  - objrec-recognize --image --service prints the same document as the offline --image path;
//  - an empty, truncated or depth-encoded image, or a camera_info of another size, is INVALID_INPUT naming the
//    problem, and the next good request is answered;
//  - a ROS 2 node publishing sensor_msgs Image + CameraInfo on /objrec/image, /objrec/camera_info gets a
//    vision_msgs Detection2DArray on /objrec/detections_2d with its header, class_id, score and boxes, and the
//    mono poses of the pipe as a Detection3DArray on /objrec/detections (empty when the camera_info is unusable);
//  - with underwater.stereo_left_detections, a STEREO request gets its left image's 2-D detections with its result,
//    and a pair on the ROS 2 stereo topics its left image's Detection2DArray (none without the switch).
#include "support/ros2_detections.hpp"
#include "support/service_fixture.hpp"

#include "objrec/dds/dds.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/dds/settings.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/underwater/image_recognition.hpp"

#include "sensor_msgs.h"
#include "vision_msgs.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstddef>
#include <fstream>

#ifndef OBJREC_SHARED_DATA
#error "OBJREC_SHARED_DATA must name ../shared/data"
#endif

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 216;  // 216..227: after RecordReplay (212..214); 228..232 are the Shards tests
const std::string kPipeFrame =
    std::string(OBJREC_SHARED_DATA) + "/underwater/trashcan/vid_000210/vid_000210_frame0000058.jpg";
constexpr double kPipeRadius = 0.05;

void writeCameraInfo(const std::string& path, int w, int h, double f) {
  std::ofstream o(path);
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  o << "image_width: " << w << "\nimage_height: " << h << "\ncamera_name: rov\n"
    << "camera_matrix: {rows: 3, cols: 3, data: [" << f << ", 0, " << cx << ", 0, " << f << ", " << cy << ", 0, 0, 1]}\n"
    << "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
    << "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
    << "projection_matrix: {rows: 3, cols: 4, data: [" << f << ", 0, " << cx << ", 0, 0, " << f << ", " << cy
    << ", 0, 0, 0, 1, 0]}\n";
}

stereo::Image bgr(const cv::Mat& m) {
  stereo::Image i;
  i.mat = m;
  i.encoding = stereo::Encoding::Bgr8;
  return i;
}

Eigen::Matrix3d matrixOf(const stereo::CameraInfo& c) {
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) K(r, k) = c.K[std::size_t(r * 3 + k)];
  return K;
}

/// Field by field: what the service sent is what the library gives in this process.
void expectSame(const underwater::ImageRecognition& a, const underwater::ImageRecognition& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.detector, b.detector);
  ASSERT_EQ(a.detections.size(), b.detections.size());
  for (std::size_t i = 0; i < a.detections.size(); ++i) {
    const auto &x = a.detections[i], &y = b.detections[i];
    EXPECT_EQ(x.box, y.box) << i;
    EXPECT_EQ(x.score, y.score) << i;
    EXPECT_EQ(x.peak_ratio, y.peak_ratio) << i;
    EXPECT_EQ(x.area_px, y.area_px) << i;
    EXPECT_EQ(x.segments, y.segments) << i;
    EXPECT_EQ(x.dominant_directions_deg, y.dominant_directions_deg) << i;
    EXPECT_EQ(x.mask_rle, y.mask_rle) << i;
    ASSERT_EQ(x.poses.size(), y.poses.size()) << i;
    for (std::size_t j = 0; j < x.poses.size(); ++j) {
      EXPECT_EQ(x.poses[j].object, y.poses[j].object);
      EXPECT_EQ(x.poses[j].valid, y.poses[j].valid);
      EXPECT_EQ(x.poses[j].reason, y.poses[j].reason);
      EXPECT_EQ(x.poses[j].distance_m, y.poses[j].distance_m);
      EXPECT_EQ(x.poses[j].radius_m, y.poses[j].radius_m);
      EXPECT_TRUE(x.poses[j].T_camera_object.isApprox(y.poses[j].T_camera_object, 1e-12));
    }
  }
}

class UnderwaterImages : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kPipeFrame)) GTEST_SKIP() << "no " << kPipeFrame << " (recorded data is optional)";
    domain = testDomain(kDomainBase);
    {
      auto db = ModelDatabase::open(dir / "models.db", OpenMode::ReadWrite, true);
      db.addPrimitive("pipe", Primitive::cylinder(kPipeRadius));
    }
    image = cv::imread(kPipeFrame, cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty());
    camera_yaml = dir / "camera.yaml";
    writeCameraInfo(camera_yaml, image.cols, image.rows, 400.0);
    camera = stereo::loadCameraInfo(camera_yaml);
    camera.frame_id = "rov_camera";
    startService({});
  }
  void startService(std::vector<std::string> extra) {
    client.reset();
    if (service) {
      EXPECT_EQ(service->stop(), 0) << service->log();
    }
    ServiceOptions o;
    o.db = dir / "models.db";
    o.domain = domain;
    o.extra = std::move(extra);
    o.log = dir / "service.log";
    service = std::make_unique<ServiceProcess>(o);
    client = std::make_unique<Client>(clientOptions(domain));
    ASSERT_TRUE(client->waitForService(20s)) << service->log();
  }
  void TearDown() override {
    client.reset();
    expectCleanStop(service);
  }

  /// The offline answer: the library call objrec-recognize --image makes, with the defaults.
  underwater::ImageRecognition offline(bool with_camera = true) const {
    return underwater::recognizeImage(image, underwater::UnderwaterParams{}, underwater::DetectorKind::Shape, cv::Mat(),
                                      {NamedPrimitive{"pipe", Primitive::cylinder(kPipeRadius)}},
                                      with_camera ? std::optional<Eigen::Matrix3d>(matrixOf(camera)) : std::nullopt);
  }

  Watchdog watchdog{std::chrono::minutes(3)};
  TempDir dir{"underwater_image"};
  int domain = 0;
  cv::Mat image;
  std::string camera_yaml;
  stereo::CameraInfo camera;
  std::unique_ptr<ServiceProcess> service;
  std::unique_ptr<Client> client;
};

TEST_F(UnderwaterImages, AnImageRequestGivesTheOfflineDetectionsMasksAndPoses) {
  const underwater::ImageRecognition expected = offline();
  ASSERT_GE(expected.detections.size(), 1u);  // the pipe of this frame is found (objrec-eval's TP)
  ASSERT_EQ(expected.detections[0].poses.size(), 1u);
  const ImageReply r = client->recognizeImage(bgr(image), camera, {}, 20s);
  ASSERT_EQ(r.status, ReplyStatus::Ok) << r.message << "\n" << service->log();
  EXPECT_TRUE(r.message.empty());
  EXPECT_TRUE(r.poses_note.empty()) << r.poses_note;
  expectSame(r.output, expected);
  EXPECT_GT(r.output.ms_enhance + r.output.ms_detect, 0.0);
  EXPECT_GE(r.round_trip_ms, r.service_ms);
  // Without a camera_info: the same detections, no poses, and the service says why.
  const ImageReply n = client->recognizeImage(bgr(image), std::nullopt, {}, 20s);
  ASSERT_EQ(n.status, ReplyStatus::Ok) << n.message;
  expectSame(n.output, offline(false));
  EXPECT_NE(n.poses_note.find("no camera_info"), std::string::npos) << n.poses_note;
  // A candidate that is not enrolled is refused by name.
  RequestOptions only;
  only.candidate_objects = {"crate"};
  const ImageReply u = client->recognizeImage(bgr(image), camera, only, 20s);
  EXPECT_EQ(u.status, ReplyStatus::InvalidInput);
  EXPECT_NE(u.message.find("unknown object 'crate'"), std::string::npos) << u.message;
}

TEST_F(UnderwaterImages, RecognizeServicePrintsTheOfflineDocument) {
  const std::string base = std::string(OBJREC_RECOGNIZE_EXE) + " --image " + q(kPipeFrame) + " --camera-info " + q(camera_yaml);
  const ProcessResult a = runProcess(base + " --db " + q(dir / "models.db"), dir.path());
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const ProcessResult b = runProcess(base + " --service --domain " + std::to_string(domain) + " --interface lo --timeout-ms 20000", dir.path());
  ASSERT_EQ(b.exit_code, 0) << b.err << "\n" << service->log();
  auto ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  EXPECT_EQ(jb["status"], "OK");
  EXPECT_GT(jb["round_trip_ms"].get<double>(), 0.0);
  for (const char* k : {"latency_ms", "times_ms", "status", "round_trip_ms", "service_ms", "queue_ms"}) {
    ja.erase(std::string(k));
    jb.erase(std::string(k));
  }
  ASSERT_GE(ja["detections"].size(), 1u);
  EXPECT_EQ(ja["detections"][0]["poses"].size(), 1u);
  EXPECT_EQ(ja, jb);
  // --save-masks over DDS writes the masks from the run-length code, and the overlay.
  const ProcessResult m = runProcess(base + " --service --domain " + std::to_string(domain) +
                                     " --interface lo --save-masks " + q(dir / "masks"), dir.path());
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const auto jm = nlohmann::json::parse(m.out);
  const cv::Mat mask = cv::imread(jm["detections"][0]["mask"]["png"].get<std::string>(), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(cv::countNonZero(mask), ja["detections"][0]["area_px"].get<double>());
  EXPECT_TRUE(fs::exists(jm["overlay"].get<std::string>()));
  // The local detector's options have no meaning over DDS.
  const ProcessResult x = runProcess(base + " --service --domain " + std::to_string(domain) + " --interface lo --set shape.clusters=3", dir.path());
  EXPECT_EQ(x.exit_code, 2);
  EXPECT_NE(x.err.find("--set does not apply with --service"), std::string::npos) << x.err;
}

TEST_F(UnderwaterImages, BadImagesAreInvalidInputAndTheServiceGoesOn) {
  // A camera_info of another size, and a depth image: refused by the service, naming the problem.
  stereo::CameraInfo other = camera;
  other.width = 640;
  other.height = 480;
  const ImageReply s = client->recognizeImage(bgr(image), other, {}, 20s);
  EXPECT_EQ(s.status, ReplyStatus::InvalidInput) << s.message;
  EXPECT_NE(s.message.find("is for 640x480 images, images[0] is " + std::to_string(image.cols) + "x" +
                           std::to_string(image.rows)),
            std::string::npos)
      << s.message;
  stereo::Image depth;
  depth.mat = cv::Mat(image.rows, image.cols, CV_16UC1, cv::Scalar(1000));
  depth.encoding = stereo::Encoding::Depth16U;
  const ImageReply d = client->recognizeImage(depth, std::nullopt, {}, 20s);
  EXPECT_EQ(d.status, ReplyStatus::InvalidInput);
  EXPECT_NE(d.message.find("is a depth image"), std::string::npos) << d.message;

  // A truncated image and an empty one, as a raw participant can send them (objrec::Client refuses to).
  dds::DdsSettings settings;
  settings.domain_id = domain;
  settings.network_interface = "lo";
  dds::Participant p(dds::Domain::acquire(settings));
  const std::string id = "raw_image_client";
  dds::Topic<dds::RecognitionRequestMsg> req_topic(p, dds::topics::kRequest);
  dds::Topic<dds::ImageResultMsg> res_topic(p, dds::topics::imageResultTopic(id));
  dds::Qos wq, rq;
  dds::topics::requestWriterQos(wq);
  dds::topics::replyReaderQos(rq);
  dds::Reader<dds::ImageResultMsg> reader(p, res_topic, rq);
  dds::Writer<dds::RecognitionRequestMsg> writer(p, req_topic, wq);
  const auto end = std::chrono::steady_clock::now() + 20s;
  while ((writer.matched().current == 0 || reader.matched().current == 0) && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(20ms);
  ASSERT_GT(reader.matched().current, 0u) << service->log();
  auto ask = [&](const std::string& rid, std::uint32_t w, std::uint32_t h, std::size_t bytes) {
    std::vector<std::uint8_t> data(bytes, 128);
    dds::Arena arena;
    dds::RecognitionRequestMsg m{};
    m.request_id = arena.str(rid);
    m.client_id = arena.str(id);
    m.header = dds::makeHeader("raw", arena);
    m.input_kind = objrec_msg_dds__InputKind_Constants_IMAGE;
    m.options.accept_threshold = -1;
    auto* img = arena.array<dds::ImageMsg>(1);
    img[0].header = m.header;
    img[0].width = w;
    img[0].height = h;
    img[0].encoding = arena.str("bgr8");
    img[0].step = w * 3;
    dds::setSequence(img[0].data, data.data(), data.size());
    dds::setSequence(m.images, img, 1);
    writer.write(m);
    dds::Sample<dds::ImageResultMsg> r;
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < until) {
      if (reader.takeValid(r) && dds::str(r->request_id) == rid)
        return std::make_pair(int(r->status), dds::str(r->message));
      std::this_thread::sleep_for(10ms);
    }
    return std::make_pair(-1, std::string("no answer"));
  };
  const auto truncated = ask("t1", 160, 120, 160 * 3 * 60);  // half the rows
  EXPECT_EQ(truncated.first, objrec_msg_dds__Status_Constants_INVALID_INPUT) << truncated.second;
  EXPECT_NE(truncated.second.find("image"), std::string::npos) << truncated.second;
  const auto empty = ask("t2", 0, 0, 0);
  EXPECT_EQ(empty.first, objrec_msg_dds__Status_Constants_INVALID_INPUT) << empty.second;

  // The service is still there, and answers the next good request in full.
  EXPECT_TRUE(service->running());
  const ImageReply g = client->recognizeImage(bgr(image), camera, {}, 20s);
  ASSERT_EQ(g.status, ReplyStatus::Ok) << g.message;
  expectSame(g.output, offline());
}

TEST_F(UnderwaterImages, StereoRequestsGetTheLeftImagesDetectionsWhenConfigured) {
  // A rectified pair: the frame, and the frame shifted by 16 px (a plane 2.5 m away at f = 400 px, B = 0.1 m).
  cv::Mat right(image.size(), image.type(), cv::Scalar::all(0));
  image(cv::Rect(16, 0, image.cols - 16, image.rows)).copyTo(right(cv::Rect(0, 0, image.cols - 16, image.rows)));
  stereo::CameraInfo left_info = camera, right_info = camera;
  left_info.frame_id = "left";
  right_info.frame_id = "right";
  right_info.P[3] = -400.0 * 0.1;
  // Off by default: the result has no 2-D part.
  RecognitionReply off = client->recognizeStereo(bgr(image), bgr(right), left_info, right_info, {}, 30s);
  ASSERT_TRUE(off.ok()) << toString(off.status) << ": " << off.message << "\n" << service->log();
  EXPECT_FALSE(off.left_detections_2d.has_value());
  // On: the raw left image's detections and poses, as offline, with the result.
  const std::string cfg = dir / "stereo_left.yaml";
  std::ofstream(cfg) << "underwater:\n  stereo_left_detections: true\n";
  startService({"--config", cfg});
  RecognitionReply on = client->recognizeStereo(bgr(image), bgr(right), left_info, right_info, {}, 30s);
  ASSERT_TRUE(on.ok()) << toString(on.status) << ": " << on.message << "\n" << service->log();
  ASSERT_TRUE(on.left_detections_2d.has_value()) << service->log();
  EXPECT_EQ(on.left_detections_2d->status, ReplyStatus::Ok) << on.left_detections_2d->message;
  expectSame(on.left_detections_2d->output, offline());
  // The old clients' path is untouched: the same pair as before, the same clusters.
  EXPECT_EQ(on.output.clusters.size(), off.output.clusters.size());
}

/// A ROS 2 camera node: /objrec/image and /objrec/camera_info writers (or, `stereo`, the left and right
/// image_raw and camera_info writers), a /objrec/detections_2d reader and (Ros2Participant) a /objrec/detections one.
class RosImageNode : public Ros2Participant {
 public:
  explicit RosImageNode(int domain, bool stereo = false) : Ros2Participant(domain) {
    image_ = writer(sensor_msgs_msg_dds__Image__desc, stereo ? "rt/objrec/left/image_raw" : "rt/objrec/image");
    info_ = writer(sensor_msgs_msg_dds__CameraInfo__desc, stereo ? "rt/objrec/left/camera_info" : "rt/objrec/camera_info");
    if (stereo) {
      right_image_ = writer(sensor_msgs_msg_dds__Image__desc, "rt/objrec/right/image_raw");
      right_info_ = writer(sensor_msgs_msg_dds__CameraInfo__desc, "rt/objrec/right/camera_info");
    }
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
    const dds_entity_t t = CHECK_DDS(dds_create_topic(participant(), &vision_msgs_msg_dds__Detection2DArray__desc,
                                                      "rt/objrec/detections_2d", nullptr, nullptr));
    reader2d_ = CHECK_DDS(dds_create_reader(participant(), t, qos, nullptr));
    dds_delete_qos(qos);
  }
  bool waitForService(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      dds_publication_matched_status_t a, b;
      dds_subscription_matched_status_t c;
      CHECK_DDS(dds_get_publication_matched_status(image_, &a));
      CHECK_DDS(dds_get_publication_matched_status(info_, &b));
      CHECK_DDS(dds_get_subscription_matched_status(reader2d_, &c));
      bool right = true;
      for (dds_entity_t w : {right_image_, right_info_}) {
        dds_publication_matched_status_t r{};
        if (w) CHECK_DDS(dds_get_publication_matched_status(w, &r));
        right = right && (!w || r.current_count > 0);
      }
      if (a.current_count > 0 && b.current_count > 0 && c.current_count > 0 && right && readerMatched()) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  dds_entity_t image() const { return image_; }
  dds_entity_t info() const { return info_; }
  dds_entity_t rightImage() const { return right_image_; }
  dds_entity_t rightInfo() const { return right_info_; }

  struct Box {
    std::string class_id, id, frame_id;
    double score = 0, cx = 0, cy = 0, theta = 0, w = 0, h = 0;
    std::int32_t sec = 0;
    std::uint32_t nanosec = 0;
  };
  struct Array2d {
    std::int32_t sec = 0;
    std::uint32_t nanosec = 0;
    std::string frame_id;
    std::vector<Box> boxes;
  };
  bool take2d(Array2d& out, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      void* buf[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t n = CHECK_DDS(dds_take(reader2d_, buf, &info, 1, 1));
      if (n > 0) {
        bool got = false;
        if (info.valid_data) {
          const auto* m = static_cast<const vision_msgs_msg_dds__Detection2DArray_*>(buf[0]);
          out = Array2d{m->header.stamp.sec, m->header.stamp.nanosec, m->header.frame_id ? m->header.frame_id : "", {}};
          for (std::uint32_t i = 0; i < m->detections._length; ++i) {
            const auto& d = m->detections._buffer[i];
            Box b;
            if (d.results._length > 0) {
              b.class_id = d.results._buffer[0].hypothesis.class_id ? d.results._buffer[0].hypothesis.class_id : "";
              b.score = d.results._buffer[0].hypothesis.score;
            }
            b.id = d.id ? d.id : "";
            b.cx = d.bbox.center.position.x;
            b.cy = d.bbox.center.position.y;
            b.theta = d.bbox.center.theta;
            b.w = d.bbox.size_x;
            b.h = d.bbox.size_y;
            b.sec = d.header.stamp.sec;
            b.nanosec = d.header.stamp.nanosec;
            b.frame_id = d.header.frame_id ? d.header.frame_id : "";
            out.boxes.push_back(b);
          }
          got = true;
        }
        dds_return_loan(reader2d_, buf, n);
        if (got) return true;
        continue;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  dds_entity_t image_ = 0, info_ = 0, right_image_ = 0, right_info_ = 0, reader2d_ = 0;
};

/// A sensor_msgs Image and CameraInfo of `m` and `c` with one header, as a camera driver publishes them (the
/// messages borrow `m`'s pixels and this object's strings).
struct RosFrame {
  RosFrame(const cv::Mat& m, const stereo::CameraInfo& c, std::int32_t sec, std::uint32_t nanosec, std::string frame_id)
      : frame(std::move(frame_id)) {
    im.header.stamp.sec = sec;
    im.header.stamp.nanosec = nanosec;
    im.header.frame_id = frame.data();
    im.height = std::uint32_t(m.rows);
    im.width = std::uint32_t(m.cols);
    im.encoding = enc.data();
    im.step = std::uint32_t(m.step[0]);
    im.data._buffer = m.data;
    im.data._length = im.data._maximum = std::uint32_t(m.step[0] * m.rows);
    ci.header = im.header;
    ci.height = c.height;
    ci.width = c.width;
    ci.distortion_model = model.data();
    ci.d._buffer = dist.data();
    ci.d._length = ci.d._maximum = 5;
    std::copy(c.K.begin(), c.K.end(), ci.k);
    std::copy(c.R.begin(), c.R.end(), ci.r);
    std::copy(c.P.begin(), c.P.end(), ci.p);
  }
  RosFrame(const RosFrame&) = delete;
  RosFrame& operator=(const RosFrame&) = delete;
  std::string frame, enc = "bgr8", model = "plumb_bob";
  std::vector<double> dist = std::vector<double>(5, 0.0);
  sensor_msgs_msg_dds__Image_ im{};
  sensor_msgs_msg_dds__CameraInfo_ ci{};
};

TEST_F(UnderwaterImages, Ros2ImageTopicGivesADetection2DArrayWithTheHeader) {
  // The ROS 2 types as rmw_cyclonedds names them; BoundingBox2D is vision_msgs 4.x's 5 doubles (Pose2D of Point2D).
  EXPECT_STREQ(vision_msgs_msg_dds__Detection2DArray__desc.m_typename, "vision_msgs::msg::dds_::Detection2DArray_");
  EXPECT_EQ(sizeof(vision_msgs_msg_dds__BoundingBox2D_), 5 * sizeof(double));
  EXPECT_EQ(offsetof(vision_msgs_msg_dds__BoundingBox2D_, center.theta), 2 * sizeof(double));
  EXPECT_EQ(offsetof(vision_msgs_msg_dds__BoundingBox2D_, size_y), 4 * sizeof(double));

  client.reset();  // the ROS 2 node creates the domain with its own configuration, as a ROS 2 process would
  RosImageNode node(domain);
  ASSERT_TRUE(node.waitForService(20s)) << service->log();
  const underwater::ImageRecognition expected = offline();
  ASSERT_GE(expected.detections.size(), 1u);
  // The image and its camera_info with one stamp, as a camera driver publishes them.
  std::string frame = "rov_camera", enc = "bgr8", model = "plumb_bob";
  std::vector<double> dist(5, 0.0);
  sensor_msgs_msg_dds__Image_ im{};
  im.header.stamp.sec = 1700000300;
  im.header.stamp.nanosec = 77u;
  im.header.frame_id = frame.data();
  im.height = std::uint32_t(image.rows);
  im.width = std::uint32_t(image.cols);
  im.encoding = enc.data();
  im.step = std::uint32_t(image.step[0]);
  im.data._buffer = image.data;
  im.data._length = im.data._maximum = std::uint32_t(image.step[0] * image.rows);
  sensor_msgs_msg_dds__CameraInfo_ ci{};
  ci.header = im.header;
  ci.height = camera.height;
  ci.width = camera.width;
  ci.distortion_model = model.data();
  ci.d._buffer = dist.data();
  ci.d._length = ci.d._maximum = 5;
  std::copy(camera.K.begin(), camera.K.end(), ci.k);
  std::copy(camera.R.begin(), camera.R.end(), ci.r);
  std::copy(camera.P.begin(), camera.P.end(), ci.p);
  CHECK_DDS(dds_write(node.info(), &ci));
  CHECK_DDS(dds_write(node.image(), &im));
  RosImageNode::Array2d out;
  ASSERT_TRUE(node.take2d(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000300);
  EXPECT_EQ(out.nanosec, 77u);
  EXPECT_EQ(out.frame_id, "rov_camera");
  ASSERT_EQ(out.boxes.size(), expected.detections.size());
  for (std::size_t i = 0; i < out.boxes.size(); ++i) {
    const auto& b = out.boxes[i];
    const auto& e = expected.detections[i];
    EXPECT_EQ(b.sec, out.sec);
    EXPECT_EQ(b.frame_id, "rov_camera");
    EXPECT_EQ(b.id, std::to_string(i));
    EXPECT_EQ(b.score, e.score);
    EXPECT_EQ(b.class_id, !e.poses.empty() && e.poses[0].valid ? "pipe" : "unknown");
    EXPECT_DOUBLE_EQ(b.cx, e.box.x + 0.5 * (e.box.width - 1));
    EXPECT_DOUBLE_EQ(b.cy, e.box.y + 0.5 * (e.box.height - 1));
    EXPECT_EQ(b.w, e.box.width);
    EXPECT_EQ(b.h, e.box.height);
    EXPECT_EQ(b.theta, 0.0);
  }
  // A camera_info of another size with the next image: an empty array with that header; the service goes on.
  ci.width = 640;
  ci.height = 480;
  ci.header.stamp.nanosec = im.header.stamp.nanosec = 78u;
  CHECK_DDS(dds_write(node.info(), &ci));
  CHECK_DDS(dds_write(node.image(), &im));
  ASSERT_TRUE(node.take2d(out, 30s)) << service->log();
  EXPECT_EQ(out.nanosec, 78u);
  EXPECT_TRUE(out.boxes.empty());
  EXPECT_NE(service->log().find("is for 640x480 images"), std::string::npos);
}

TEST_F(UnderwaterImages, Ros2ImageTopicGivesThePipesMonoPoseAsADetection3DArray) {
  const underwater::ImageRecognition expected = offline();
  // The frame's pipe is posed (eq. 4-5 with the enrolled radius): the 3-D answer has something to carry.
  std::vector<std::size_t> posed;
  for (std::size_t i = 0; i < expected.detections.size(); ++i)
    if (!expected.detections[i].poses.empty() && expected.detections[i].poses[0].valid) posed.push_back(i);
  ASSERT_GE(posed.size(), 1u);
  client.reset();
  RosImageNode node(domain);
  ASSERT_TRUE(node.waitForService(20s)) << service->log();
  RosFrame f(image, camera, 1700000400, 5u, "rov_camera");
  CHECK_DDS(dds_write(node.info(), &f.ci));
  CHECK_DDS(dds_write(node.image(), &f.im));
  RosImageNode::Array2d boxes;
  ASSERT_TRUE(node.take2d(boxes, 30s)) << service->log();
  EXPECT_EQ(boxes.boxes.size(), expected.detections.size());
  // On /objrec/detections: the header copied, one detection per posed one, the pose offline's T_camera_object.
  Ros2Participant::Array out;
  ASSERT_TRUE(node.take(out, 30s)) << service->log();
  EXPECT_EQ(out.sec, 1700000400);
  EXPECT_EQ(out.nanosec, 5u);
  EXPECT_EQ(out.frame_id, "rov_camera");
  ASSERT_EQ(out.detections.size(), posed.size());
  for (std::size_t k = 0; k < posed.size(); ++k) {
    const auto& d = out.detections[k];
    const auto& e = expected.detections[posed[k]];
    const Eigen::Isometry3d& T = e.poses[0].T_camera_object;
    EXPECT_EQ(d.class_id, "pipe");
    EXPECT_EQ(d.score, e.score);
    EXPECT_EQ(d.sec, out.sec);
    EXPECT_EQ(d.frame_id, "rov_camera");
    EXPECT_LT((d.position - T.translation()).norm(), 1e-9) << d.position.transpose() << " vs " << T.translation().transpose();
    EXPECT_NEAR(d.position.norm(), (T.translation()).norm(), 1e-9);
    // The orientation: object z along the pipe's axis, as the mono pose says (a quaternion's sign is free).
    const Eigen::Quaterniond q = d.orientation.normalized();
    EXPECT_NEAR(std::abs(q.dot(Eigen::Quaterniond(T.rotation()))), 1.0, 1e-9);
    EXPECT_LT(((q * Eigen::Vector3d::UnitZ()).cross(e.poses[0].axis_direction)).norm(), 1e-6);
    // The box: the pipe's diameter across, no extent along the axis (one image does not show its ends).
    EXPECT_NEAR(d.box_size.x(), 2 * kPipeRadius, 1e-12);
    EXPECT_NEAR(d.box_size.y(), 2 * kPipeRadius, 1e-12);
    EXPECT_EQ(d.box_size.z(), 0.0);
  }
  // A camera_info of another size: an empty Detection3DArray with the image's header; the service goes on.
  f.ci.width = 640;
  f.ci.height = 480;
  f.ci.header.stamp.nanosec = f.im.header.stamp.nanosec = 6u;
  CHECK_DDS(dds_write(node.info(), &f.ci));
  CHECK_DDS(dds_write(node.image(), &f.im));
  ASSERT_TRUE(node.take(out, 30s)) << service->log();
  EXPECT_EQ(out.nanosec, 6u);
  EXPECT_EQ(out.frame_id, "rov_camera");
  EXPECT_TRUE(out.detections.empty());
  EXPECT_TRUE(service->running());
}

TEST_F(UnderwaterImages, Ros2StereoTopicsGiveTheLeftDetections2dOnlyWhenConfigured) {
  // The rectified pair of StereoRequestsGetTheLeftImagesDetectionsWhenConfigured, on the ROS 2 stereo topics.
  cv::Mat right(image.size(), image.type(), cv::Scalar::all(0));
  image(cv::Rect(16, 0, image.cols - 16, image.rows)).copyTo(right(cv::Rect(0, 0, image.cols - 16, image.rows)));
  stereo::CameraInfo right_info = camera;
  right_info.P[3] = -400.0 * 0.1;
  auto sendPair = [&](RosImageNode& node, std::uint32_t nanosec) {
    RosFrame l(image, camera, 1700000500, nanosec, "left"), r(right, right_info, 1700000500, nanosec, "right");
    CHECK_DDS(dds_write(node.info(), &l.ci));
    CHECK_DDS(dds_write(node.rightInfo(), &r.ci));
    CHECK_DDS(dds_write(node.rightImage(), &r.im));
    CHECK_DDS(dds_write(node.image(), &l.im));
  };
  {
    // Off (the default): the pair's Detection3DArray, and nothing on /objrec/detections_2d.
    client.reset();
    RosImageNode node(domain, true);
    ASSERT_TRUE(node.waitForService(20s)) << service->log();
    sendPair(node, 1u);
    Ros2Participant::Array out;
    ASSERT_TRUE(node.take(out, 60s)) << service->log();
    EXPECT_EQ(out.nanosec, 1u);
    EXPECT_EQ(out.frame_id, "left");
    RosImageNode::Array2d none;
    EXPECT_FALSE(node.take2d(none, 2s)) << "a Detection2DArray without underwater.stereo_left_detections";
  }
  // On: the raw left image's detections, as offline, with the left image's header, then the Detection3DArray.
  const std::string cfg = dir / "stereo_left.yaml";
  std::ofstream(cfg) << "underwater:\n  stereo_left_detections: true\n";
  startService({"--config", cfg});
  client.reset();
  RosImageNode node(domain, true);
  ASSERT_TRUE(node.waitForService(20s)) << service->log();
  sendPair(node, 2u);
  RosImageNode::Array2d boxes;
  ASSERT_TRUE(node.take2d(boxes, 60s)) << service->log();
  EXPECT_EQ(boxes.sec, 1700000500);
  EXPECT_EQ(boxes.nanosec, 2u);
  EXPECT_EQ(boxes.frame_id, "left");
  const underwater::ImageRecognition expected = offline();
  ASSERT_GE(expected.detections.size(), 1u);
  ASSERT_EQ(boxes.boxes.size(), expected.detections.size());
  for (std::size_t i = 0; i < boxes.boxes.size(); ++i) {
    const auto& b = boxes.boxes[i];
    const auto& e = expected.detections[i];
    EXPECT_EQ(b.frame_id, "left");
    EXPECT_EQ(b.score, e.score);
    EXPECT_EQ(b.class_id, !e.poses.empty() && e.poses[0].valid ? "pipe" : "unknown");
    EXPECT_DOUBLE_EQ(b.cx, e.box.x + 0.5 * (e.box.width - 1));
    EXPECT_DOUBLE_EQ(b.cy, e.box.y + 0.5 * (e.box.height - 1));
    EXPECT_EQ(b.w, e.box.width);
    EXPECT_EQ(b.h, e.box.height);
  }
  Ros2Participant::Array out;
  ASSERT_TRUE(node.take(out, 60s)) << service->log();
  EXPECT_EQ(out.nanosec, 2u);
  EXPECT_EQ(out.frame_id, "left");
}

}  // namespace
}  // namespace objrec::itest
