// End to end offline: a generated stereo pair of catalogue objects on a textured table with a marker -> the
// stereo pipeline (world frame from the marker) -> objrec::Recognizer with a model database built from the same
// objects' rendered views -> the right object at the right pose.
#include "support/scene.hpp"

#include "objrec/config.hpp"
#include "objrec/error.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "objrec/stereo/stereo.hpp"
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

// Issue 14: the census matcher's per-pixel confidence reaches the cloud, one value per point (organized, so
// point i is pixel (i % width, i / width)), and filled-in pixels carry 0.
TEST(StereoScene, TheCloudCarriesTheMatchersConfidence) {
  const testing::StereoScene s = testing::renderStereoScene(twoObjects());
  for (const MatcherKind kind : {MatcherKind::Fast, MatcherKind::Accurate}) {
    SCOPED_TRACE(toString(kind));
    StereoParams p;
    p.reproject.max_depth = 2.0f;
    p.matcher.algorithm = kind;
    const StereoFrame f = StereoPipeline(s.calib, p).process(s.left, s.right);
    ASSERT_EQ(f.cloud.confidence.size(), f.cloud.points.size());
    ASSERT_EQ(f.disparity.confidence.size(), cv::Size(int(f.cloud.width), int(f.cloud.height)));
    std::size_t mismatched = 0, low = 0, high = 0;
    for (std::size_t i = 0; i < f.cloud.size(); ++i) {
      const float c = f.disparity.confidence(int(i / f.cloud.width), int(i % f.cloud.width));
      mismatched += f.cloud.confidence[i] != c;
      if (f.cloud.points[i].allFinite()) (f.cloud.confidence[i] < 0.05f ? low : high) += 1;
    }
    EXPECT_EQ(mismatched, 0u);
    EXPECT_GT(low, 1000u);  // holes filled in (left border, occlusions)
    EXPECT_GT(high, 50000u);
    // Every point that exists only because holes were filled has confidence 0.
    p.accurate.fill_holes = p.fast.fill_holes = false;
    const StereoFrame raw = StereoPipeline(s.calib, p).process(s.left, s.right);
    std::size_t filled = 0, filled_confident = 0;
    for (std::size_t i = 0; i < f.cloud.size(); ++i)
      if (f.cloud.points[i].allFinite() && !std::isfinite(raw.disparity.value(int(i / f.cloud.width), int(i % f.cloud.width)))) {
        ++filled;
        filled_confident += f.cloud.confidence[i] > 0;
      }
    EXPECT_GT(filled, 1000u);
    EXPECT_EQ(filled_confident, 0u);
  }
  // Block matching has no confidence: the cloud carries none, and the recogniser keeps every point.
  StereoParams bm;
  bm.reproject.max_depth = 2.0f;
  EXPECT_TRUE(StereoPipeline(s.calib, bm).process(s.left, s.right).cloud.confidence.empty());
  // A confidence map of another size is refused.
  PointCloud cloud = disparityToCloud(cv::Mat1f(4, 6, 10.f), cv::Matx44d::eye(), {}, ReprojectParams{});
  EXPECT_THROW(attachConfidence(cloud, cv::Mat1f(6, 4, 1.f)), Error);
  attachConfidence(cloud, cv::Mat1f(4, 6, 2.f));
  EXPECT_EQ(cloud.confidence, std::vector<float>(24, 1.f));  // clamped to [0, 1]
}

TEST(StereoScene, TheRecogniserDropsThePointsBelowMinPointConfidence) {
  const testing::SceneSpec spec = twoObjects();
  const testing::StereoScene s = testing::renderStereoScene(spec);
  StereoParams p = sceneParams(s);
  p.matcher.algorithm = MatcherKind::Fast;
  const StereoFrame f = StereoPipeline(s.calib, p).process(s.left, s.right);
  ASSERT_TRUE(f.world.valid);
  std::size_t finite = 0, below = 0;
  for (std::size_t i = 0; i < f.cloud.size(); ++i)
    if (f.cloud.points[i].allFinite()) {
      ++finite;
      below += f.cloud.confidence[i] < 0.3f;
    }
  ASSERT_GT(below, 1000u);
  Config c;
  RecognitionParams rp = c.recognition;
  RequestOptions opt;
  opt.T_world_sensor = f.world.T_world_camera;
  rp.preprocess.min_point_confidence = 0.3f;
  const RecognitionOutput out = Recognizer(rp, library()).recognize(f.cloud, opt);
  EXPECT_EQ(out.finite_points, finite);
  EXPECT_EQ(out.low_confidence_points, below);
  rp.preprocess.min_point_confidence = 0;
  EXPECT_EQ(Recognizer(rp, library()).recognize(f.cloud, opt).low_confidence_points, 0u);

  // The points dropped are the doubtful ones: a drill seen alone (confidence 1) next to a flat patch of
  // doubtful points (confidence 0.1). Without the threshold the patch is a cluster of its own; with it, it is
  // gone and the drill is still recognised.
  const Eigen::Isometry3f T = objrec::testing::cameraAt(30, 35);
  PointCloud q = objrec::testing::renderQuery("drill", T);
  q.confidence.assign(q.size(), 1.f);
  const Eigen::Vector3f patch = T.translation() + Eigen::Vector3f(0.2f, 0, 0);
  for (int a = 0; a < 30; ++a)
    for (int b = 0; b < 30; ++b) {
      q.points.push_back(patch + Eigen::Vector3f(0.002f * a, 0.002f * b, 0));
      q.confidence.push_back(0.1f);
    }
  q.width = std::uint32_t(q.points.size());
  auto nearPatch = [&](const RecognitionOutput& o) {
    for (const auto& r : o.clusters)
      if ((r.cluster_centroid - (patch + Eigen::Vector3f(0.03f, 0.03f, 0))).norm() < 0.05f) return true;
    return false;
  };
  rp.preprocess.remove_plane = false;
  const RecognitionOutput keep = Recognizer(rp, library()).recognize(q);
  EXPECT_TRUE(nearPatch(keep));
  rp.preprocess.min_point_confidence = 0.5f;
  const RecognitionOutput drop = Recognizer(rp, library()).recognize(q);
  EXPECT_EQ(drop.low_confidence_points, 900u);
  EXPECT_FALSE(nearPatch(drop));
  bool drill = false;
  for (const auto& r : drop.clusters) drill |= r.valid && r.object == "drill";
  EXPECT_TRUE(drill);

  // Every point doubtful, or a confidence array of the wrong length: a clear error, not an empty answer.
  PointCloud doubtful = q;
  std::fill(doubtful.confidence.begin(), doubtful.confidence.end(), 0.f);
  try {
    Recognizer(rp, library()).recognize(doubtful);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("min_point_confidence"), std::string::npos) << e.what();
  }
  doubtful.confidence.pop_back();
  try {
    Recognizer(rp, library()).recognize(doubtful);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_NE(std::string(e.what()).find("confidences"), std::string::npos) << e.what();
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
