// The ROS 2 path, as a ROS 2 node with rmw_cyclonedds would use it: nothing of objrec's DDS layer, only the
// Cyclone C API and the generated sensor_msgs / vision_msgs types (ROS 2 type names, @final layouts), on the
// DDS topics of /objrec/points and /objrec/detections with ROS 2's default QoS.
#include "support/ros2_points.hpp"
#include "support/service_fixture.hpp"

#include "sensor_msgs.h"

#include <dds/dds.h>

#include <gtest/gtest.h>

#include <cstring>
#include <limits>

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 164;
const Watchdog watchdog(std::chrono::seconds(150));

TEST(Ros2Wire, PointCloud2InDetection3DArrayOutWithTheHeaderCopied) {
  TempDir tmp("ros2");
  const std::string dataset = makeDatabase(smallSpec(), tmp);
  const int domain = testDomain(kDomainBase);
  ServiceProcess service(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
  RosNode node(domain);
  ASSERT_TRUE(node.waitForService(20s)) << service.log();

  std::int32_t sec = 1700000000;
  int recognised = 0;
  for (const Query& q : readQueries(dataset)) {
    SCOPED_TRACE(q.id + " (" + q.object + ")");
    const PointCloud cloud = loadCloud(q.file);
    RosCloud ros(cloud, "camera_depth_optical_frame", ++sec, 123456789u);
    node.publish(ros.msg);
    RosNode::Array out;
    ASSERT_TRUE(node.take(out, 30s)) << service.log();
    EXPECT_EQ(out.sec, sec);
    EXPECT_EQ(out.nanosec, 123456789u);
    EXPECT_EQ(out.frame_id, "camera_depth_optical_frame");
    if (q.object == kUnknownObject) {
      for (const auto& d : out.detections) EXPECT_EQ(d.class_id, "unknown") << "unknown objects are not published";
      EXPECT_TRUE(out.detections.empty());
      continue;
    }
    ASSERT_EQ(out.detections.size(), 1u);
    const auto& d = out.detections[0];
    EXPECT_EQ(d.class_id, q.object);
    EXPECT_GT(d.score, 0.5);
    EXPECT_LE(d.score, 1.0);
    EXPECT_LT((d.position - q.t_sensor_object).norm(), 0.05);
    EXPECT_NEAR(d.orientation.norm(), 1.0, 1e-9);
    EXPECT_GT(d.box_size.minCoeff(), 0.0);
    EXPECT_EQ(d.sec, sec);
    EXPECT_EQ(d.frame_id, "camera_depth_optical_frame");
    ++recognised;
  }
  EXPECT_GE(recognised, 4);
}

TEST(Ros2Wire, AnUnusableCloudGetsAnEmptyArrayAndTheServiceGoesOn) {
  TempDir tmp("ros2-bad");
  const std::string dataset = makeDatabase(smallSpec(), tmp);
  const int domain = testDomain(kDomainBase);
  ServiceProcess service(ServiceOptions{tmp / "models.db", domain, 2, 16, {}, tmp / "service.log"});
  RosNode node(domain);
  ASSERT_TRUE(node.waitForService(20s)) << service.log();
  const Query good = readQueries(dataset).front();
  const PointCloud cloud = loadCloud(good.file);

  PointCloud nan_cloud = cloud;
  for (auto& p : nan_cloud.points) p = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  RosCloud nan_msg(nan_cloud, "cam", 10, 1);
  RosCloud short_msg(cloud, "cam", 11, 2);
  short_msg.msg.data._length /= 3;  // data shorter than width x point_step
  RosCloud step_msg(cloud, "cam", 12, 3);
  step_msg.msg.point_step = 8;       // z does not fit
  RosCloud fields_msg(cloud, "cam", 13, 4);
  fields_msg.fields[2].name = const_cast<char*>("depth");  // no z field

  for (RosCloud* bad : {&nan_msg, &short_msg, &step_msg, &fields_msg}) {
    node.publish(bad->msg);
    RosNode::Array out;
    ASSERT_TRUE(node.take(out, 30s)) << service.log();
    EXPECT_EQ(out.sec, bad->msg.header.stamp.sec);
    EXPECT_EQ(out.nanosec, bad->msg.header.stamp.nanosec);
    EXPECT_EQ(out.frame_id, "cam");
    EXPECT_TRUE(out.detections.empty());
    ASSERT_TRUE(service.running());
  }
  RosCloud ok(cloud, "cam", 14, 5);
  node.publish(ok.msg);
  RosNode::Array out;
  ASSERT_TRUE(node.take(out, 30s));
  EXPECT_EQ(out.sec, 14);
  ASSERT_EQ(out.detections.size(), 1u);
  EXPECT_EQ(out.detections[0].class_id, good.object);
  EXPECT_EQ(count(service.log(), "event=ros_bad_cloud"), 4u) << service.log();
  EXPECT_EQ(service.stop(), 0);
}

}  // namespace
}  // namespace objrec::itest
