// End to end offline: a generated stereo pair of catalogue objects on a textured table with a marker -> the
// stereo pipeline (world frame from the marker) -> objrec::Recognizer with a model database built from the same
// objects' rendered views -> the right object at the right pose.
#include "support/scene.hpp"

#include "objrec/config.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "synthetic.hpp"  // tests/unit/core: model views rendered as enrolment builds them

#include <gtest/gtest.h>

namespace objrec::stereo {
namespace {

const std::vector<std::string> kShapes{"drill", "cereal_box", "hammer", "mug"};

const std::shared_ptr<const ModelLibrary>& library() {
  static const std::shared_ptr<const ModelLibrary> lib = [] {
    Config c;
    std::vector<ModelViewData> views;
    for (const auto& shape : kShapes) {
      auto v = objrec::testing::renderViews(shape, 8, c.recognition, c.enrolment, std::int64_t(views.size()) + 1);
      views.insert(views.end(), v.begin(), v.end());
    }
    return ModelLibrary::build(views, c.recognition, 1);
  }();
  return lib;
}

testing::SceneSpec twoObjects() {
  testing::SceneSpec spec;
  // Behind the marker as the camera sees it, so that neither hides it.
  spec.objects = {{"drill", 0.24, 0.12, 0.6}, {"cereal_box", 0.26, -0.13, -0.3}};
  return spec;
}

StereoParams sceneParams(const testing::StereoScene& s) {
  StereoParams p;
  p.world.source = WorldSource::Marker;
  p.world.marker = s.marker;
  p.reproject.max_depth = 2.0f;
  return p;
}

TEST(StereoScene, MarkerGivesTheWorldFrame) {
  const testing::StereoScene s = testing::renderStereoScene(twoObjects());
  StereoPipeline pipe(s.calib, sceneParams(s));
  const StereoFrame f = pipe.process(s.left, s.right);
  ASSERT_TRUE(f.world.valid) << f.world.reason;
  const Eigen::Isometry3d truth = s.T_camera_world.inverse();
  EXPECT_LT((f.world.T_world_camera.translation() - truth.translation()).norm(), 0.005);
  EXPECT_LT(rotationErrorDeg(f.world.T_world_camera.rotation(), truth.rotation()), 1.0);
  // The table, seen through the cloud and the marker's frame, lies at z = 0.
  std::vector<double> z;
  for (const auto& q : f.cloud.points)
    if (q.allFinite()) {
      const Eigen::Vector3d w = f.world.T_world_camera * q.cast<double>();
      if (w.x() < 0.1 && std::abs(w.z()) < 0.05) z.push_back(w.z());  // the table in front of the objects
    }
  ASSERT_GT(z.size(), 2000u);
  std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(z.size() / 2), z.end());
  EXPECT_LT(std::abs(z[z.size() / 2]), 0.003);
}

TEST(StereoScene, RecognisesTheObjectsOnTheTableAtTheirPoses) {
  const testing::SceneSpec spec = twoObjects();
  const testing::StereoScene s = testing::renderStereoScene(spec);
  StereoPipeline pipe(s.calib, sceneParams(s));
  const StereoFrame f = pipe.process(s.left, s.right);
  ASSERT_TRUE(f.world.valid) << f.world.reason;

  Config c;
  const Recognizer rec(c.recognition, library());
  RequestOptions opt;
  opt.T_world_sensor = f.world.T_world_camera;
  Aabb box;  // above the table, around the objects, the marker left out (paper 003's bounded table region)
  box.min = Eigen::Vector3f(0.1f, -0.35f, 0.005f);
  box.max = Eigen::Vector3f(0.5f, 0.35f, 0.4f);
  opt.crop_box = box;
  const RecognitionOutput out = rec.recognize(f.cloud, opt);
  for (std::size_t k = 0; k < spec.objects.size(); ++k) {
    const std::string& shape = spec.objects[k].shape;
    SCOPED_TRACE(shape);
    const ClusterResult* hit = nullptr;
    for (const auto& r : out.clusters)
      if (r.valid && r.object == shape) hit = &r;
    std::string seen;
    for (const auto& r : out.clusters)
      seen += r.object + "/" + r.best_candidate + " (" + std::to_string(r.cluster_size) + " pts, score " + std::to_string(r.score) + ", " + r.reason + "); ";
    ASSERT_NE(hit, nullptr) << seen;
    const Eigen::Isometry3d& truth = s.T_camera_object[k];
    EXPECT_LT(translationError(hit->T_sensor_object.translation(), truth.translation()), 0.015);
    EXPECT_GT(hit->fitness, 0.8);
    if (shape == "drill") {
      EXPECT_LT(rotationErrorDeg(hit->T_sensor_object.rotation(), truth.rotation()), 5.0);
    }
  }
  std::size_t valid = 0;
  for (const auto& r : out.clusters) valid += r.valid;
  EXPECT_EQ(valid, spec.objects.size());
}

TEST(StereoScene, WithoutAWorldFramePlaneRemovalAloneFindsThem) {
  // No marker, no crop box: the camera-frame cloud with the table removed as a plane (the recogniser's default).
  const testing::SceneSpec spec = twoObjects();
  const testing::StereoScene s = testing::renderStereoScene(spec);
  StereoParams p;
  p.reproject.max_depth = 2.0f;
  StereoPipeline pipe(s.calib, p);
  const StereoFrame f = pipe.process(s.left, s.right);
  Config c;
  const Recognizer rec(c.recognition, library());
  const RecognitionOutput out = rec.recognize(f.cloud);
  std::string seen;
  for (const auto& r : out.clusters)
    seen += r.object + "/" + r.best_candidate + " (" + std::to_string(r.cluster_size) + " pts, score " + std::to_string(r.score) + "); ";
  for (std::size_t k = 0; k < spec.objects.size(); ++k) {
    const ClusterResult* hit = nullptr;
    for (const auto& r : out.clusters)
      if (r.valid && r.object == spec.objects[k].shape) hit = &r;
    ASSERT_NE(hit, nullptr) << spec.objects[k].shape << ": " << seen;
    EXPECT_LT(translationError(hit->T_sensor_object.translation(), s.T_camera_object[k].translation()), 0.015) << spec.objects[k].shape;
  }
}

TEST(StereoScene, DepthImageWithIntensityGivesTheWorldFrameAndTheObjects) {
  // The same scene from a depth camera at the left camera's place (RGB-D / range-gated input): the marker is
  // found in the intensity image, the objects in the cloud.
  const testing::SceneSpec spec = twoObjects();
  const testing::StereoScene s = testing::renderStereoScene(spec);
  const DepthFrame f = processDepth(s.depth, s.left, s.calib.left, sceneParams(s));
  ASSERT_TRUE(f.world.valid) << f.world.reason;
  EXPECT_LT((f.world.T_world_camera.translation() - s.T_camera_world.inverse().translation()).norm(), 0.005);
  ASSERT_TRUE(f.cloud.hasIntensity());
  Config c;
  const Recognizer rec(c.recognition, library());
  RequestOptions opt;
  opt.T_world_sensor = f.world.T_world_camera;
  Aabb box;
  box.min = Eigen::Vector3f(0.1f, -0.35f, 0.005f);
  box.max = Eigen::Vector3f(0.5f, 0.35f, 0.4f);
  opt.crop_box = box;
  const RecognitionOutput out = rec.recognize(f.cloud, opt);
  for (std::size_t k = 0; k < spec.objects.size(); ++k) {
    const ClusterResult* hit = nullptr;
    for (const auto& r : out.clusters)
      if (r.valid && r.object == spec.objects[k].shape) hit = &r;
    ASSERT_NE(hit, nullptr) << spec.objects[k].shape;
    EXPECT_LT(translationError(hit->T_sensor_object.translation(), s.T_camera_object[k].translation()), 0.015) << spec.objects[k].shape;
  }
}

TEST(StereoScene, WithoutTheMarkerTheRequiredWorldFrameIsAClearError) {
  testing::SceneSpec spec = twoObjects();
  const testing::StereoScene s = testing::renderStereoScene(spec);
  StereoParams p = sceneParams(s);
  p.world.marker.marker_id = 7;  // not in the scene
  StereoPipeline pipe(s.calib, p);
  try {
    pipe.process(s.left, s.right);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("marker 7"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace objrec::stereo
