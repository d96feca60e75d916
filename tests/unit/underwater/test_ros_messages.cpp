// The ROS 2 messages of one image's answer (objrec/dds/image_convert.hpp): the Detection2DArray of every detection
// and the Detection3DArray of the posed ones, as objrec-service publishes them on /objrec/detections_2d and
// /objrec/detections. A hand-made answer with a detection without poses, a cylinder whose first pose is not valid
// and a box, so that each rule of the conversion can fail on its own.
#include "objrec/dds/image_convert.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <string>

namespace objrec {
namespace {

underwater::MonoPose pose(const std::string& object, PrimitiveShape shape, bool valid, const Eigen::Vector3d& t) {
  underwater::MonoPose p;
  p.object = object;
  p.shape = shape;
  p.radius_m = 0.05;
  p.sides_m = {0.3, 0.2, 0.1};
  p.valid = valid;
  p.has_pose = true;
  p.reason = valid ? "" : "lines too close";
  p.T_camera_object = Eigen::Translation3d(t) * Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized());
  return p;
}

underwater::ImageRecognition answer() {
  underwater::ImageRecognition r;
  r.width = 64;
  r.height = 48;
  underwater::ImageDetection unposed;
  unposed.box = {2, 3, 10, 5};
  unposed.score = 0.2;
  underwater::ImageDetection pipe;
  pipe.box = {20, 4, 6, 30};
  pipe.score = 0.7;
  pipe.poses = {pose("thin_pipe", PrimitiveShape::Cylinder, false, {0, 0, 9}),
                pose("pipe", PrimitiveShape::Cylinder, true, {0.1, -0.2, 1.5})};
  underwater::ImageDetection crate;
  crate.box = {40, 10, 12, 12};
  crate.score = 0.5;
  crate.poses = {pose("crate", PrimitiveShape::Box, true, {-0.3, 0.1, 2.0})};
  r.detections = {unposed, pipe, crate};
  return r;
}

dds::HeaderMsg header(dds::Arena& arena) {
  dds::HeaderMsg h{};
  h.stamp.sec = 1700000600;
  h.stamp.nanosec = 9u;
  h.frame_id = arena.str("rov_camera");
  return h;
}

TEST(RosMessages, TheDetection3DArrayCarriesThePosedDetectionsOnly) {
  dds::Arena arena;
  const underwater::ImageRecognition r = answer();
  dds::Detection3DArrayMsg m{};
  dds::fillDetections3D(m, header(arena), &r, arena);
  EXPECT_EQ(m.header.stamp.sec, 1700000600);
  EXPECT_EQ(m.header.stamp.nanosec, 9u);
  EXPECT_STREQ(m.header.frame_id, "rov_camera");
  ASSERT_EQ(m.detections._length, 2u);  // the unposed detection is left out
  const struct { const char* id; const char* object; double score; const underwater::MonoPose* p; Eigen::Vector3d size; } want[] = {
      {"1", "pipe", 0.7, &r.detections[1].poses[1], {0.1, 0.1, 0.0}},  // the first valid pose, not the first pose
      {"2", "crate", 0.5, &r.detections[2].poses[0], {0.3, 0.2, 0.1}}};
  for (std::uint32_t i = 0; i < 2; ++i) {
    const auto& d = m.detections._buffer[i];
    SCOPED_TRACE(want[i].object);
    EXPECT_STREQ(d.id, want[i].id);  // the index in the Detection2DArray of the same image
    EXPECT_EQ(d.header.stamp.nanosec, 9u);
    EXPECT_STREQ(d.header.frame_id, "rov_camera");
    ASSERT_EQ(d.results._length, 1u);
    EXPECT_STREQ(d.results._buffer[0].hypothesis.class_id, want[i].object);
    EXPECT_EQ(d.results._buffer[0].hypothesis.score, want[i].score);
    const Eigen::Isometry3d T = dds::toIsometry(d.results._buffer[0].pose.pose, "pose");
    EXPECT_TRUE(T.isApprox(want[i].p->T_camera_object, 1e-12));
    EXPECT_TRUE(dds::toIsometry(d.bbox.center, "bbox").isApprox(want[i].p->T_camera_object, 1e-12));
    EXPECT_NEAR(d.bbox.size.x, want[i].size.x(), 1e-15);
    EXPECT_NEAR(d.bbox.size.y, want[i].size.y(), 1e-15);
    EXPECT_NEAR(d.bbox.size.z, want[i].size.z(), 1e-15);
    for (double c : d.results._buffer[0].pose.covariance) EXPECT_EQ(c, 0.0);
  }
}

TEST(RosMessages, NoAnswerOrNoPoseGivesAnEmptyArrayWithTheHeader) {
  dds::Arena arena;
  dds::Detection3DArrayMsg m{};
  dds::fillDetections3D(m, header(arena), nullptr, arena);  // an image the service could not use
  EXPECT_EQ(m.detections._length, 0u);
  EXPECT_EQ(m.header.stamp.sec, 1700000600);
  EXPECT_STREQ(m.header.frame_id, "rov_camera");
  underwater::ImageRecognition r = answer();
  for (auto& d : r.detections) d.poses.clear();  // no camera_info: detected, not posed
  dds::fillDetections3D(m, header(arena), &r, arena);
  EXPECT_EQ(m.detections._length, 0u);
  EXPECT_STREQ(m.header.frame_id, "rov_camera");
}

TEST(RosMessages, TheTwoArraysNameTheSameObjectForTheSameDetection) {
  dds::Arena arena;
  const underwater::ImageRecognition r = answer();
  dds::Detection2DArrayMsg boxes{};
  dds::Detection3DArrayMsg poses{};
  dds::fillDetections2D(boxes, header(arena), &r, arena);
  dds::fillDetections3D(poses, header(arena), &r, arena);
  ASSERT_EQ(boxes.detections._length, 3u);
  EXPECT_STREQ(boxes.detections._buffer[0].results._buffer[0].hypothesis.class_id, "unknown");
  for (std::uint32_t i = 0; i < poses.detections._length; ++i) {
    const auto& d = poses.detections._buffer[i];
    const auto& b = boxes.detections._buffer[std::stoul(d.id)];
    EXPECT_STREQ(b.id, d.id);
    EXPECT_STREQ(b.results._buffer[0].hypothesis.class_id, d.results._buffer[0].hypothesis.class_id);
    EXPECT_EQ(b.results._buffer[0].hypothesis.score, d.results._buffer[0].hypothesis.score);
  }
}

}  // namespace
}  // namespace objrec
