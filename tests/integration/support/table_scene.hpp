// The table-top stereo scene of the stereo and ROS 2 image tests and of objrec-bench-stereo-dds: a drill and a
// cereal box on the table (tests/unit/stereo's generated scene), and a database enrolled from generated views of
// the two, so that every user recognises the same objects against the same models.
#pragma once

#include "support/scene.hpp"  // tests/unit/stereo (objrec_stereo_testing): the generated table-top stereo scene
#include "support/service_fixture.hpp"

#include <string>

namespace objrec::itest {

/// The scene rendered, and its objects enrolled into `dir`/models.db (12 views x 4 frames of each).
struct TableScene {
  explicit TableScene(const std::string& tag) : dir(tag) {
    datagen::DatasetSpec dataset = smallSpec({"drill", "cereal_box"}, 0);
    dataset.views = 12;
    dataset.frames = 4;
    makeDatabase(dataset, dir);
    spec.objects = {{"drill", 0.24, 0.12, 0.6}, {"cereal_box", 0.26, -0.13, -0.3}};
    scene = stereo::testing::renderStereoScene(spec);
  }

  /// The world frame and crop box of the table (a fixed extrinsic, as a robot sends it): the box holds both objects.
  RequestOptions worldFrameAndCropBox() const {
    RequestOptions o;
    o.T_world_sensor = scene.T_camera_world.inverse();
    Aabb box;
    box.min = Eigen::Vector3f(0.1f, -0.35f, 0.005f);
    box.max = Eigen::Vector3f(0.5f, 0.35f, 0.4f);
    o.crop_box = box;
    return o;
  }

  TempDir dir;
  stereo::testing::SceneSpec spec;
  stereo::testing::StereoScene scene;
};

}  // namespace objrec::itest
