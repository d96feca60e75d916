#include "support/scene.hpp"

#include "support/synthetic.hpp"

#include "objrec/datagen/render.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/views.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace objrec::stereo::testing {

namespace dg = objrec::datagen;

namespace {

// Grey value of a surface point: random texture on the table (with the marker), a 3-plane mix on objects so that
// every face, whatever its orientation, is textured.
float albedo(int item, const Eigen::Vector3f& p, const PlaneTexture& marker) {
  if (item == 0) {
    const double col = (p.x() - marker.x_min) / marker.metres_per_px - 0.5, row = (marker.y_max - p.y()) / marker.metres_per_px - 0.5;
    if (col >= 0 && row >= 0 && col < marker.image.cols - 1 && row < marker.image.rows - 1)
      return float(marker.image.at<std::uint8_t>(int(std::lround(row)), int(std::lround(col))));
    return randomTexture(p.x(), p.y(), 0.006, 7);
  }
  const auto seed = std::uint32_t(100 + item);
  return (randomTexture(p.x(), p.y(), 0.008, seed) + randomTexture(p.y(), p.z(), 0.008, seed + 10) + randomTexture(p.z(), p.x(), 0.008, seed + 20)) / 3.f;
}

cv::Mat renderView(const dg::CameraIntrinsics& cam, const std::vector<dg::RenderItem>& items, const PlaneTexture& marker, int ss) {
  dg::CameraIntrinsics big = cam;
  big.width *= ss;
  big.height *= ss;
  big.fx *= float(ss);
  big.fy *= float(ss);
  big.cx = (cam.cx + 0.5f) * float(ss) - 0.5f;
  big.cy = (cam.cy + 0.5f) * float(ss) - 0.5f;
  dg::RenderOptions opt;
  opt.intensity = false;
  const dg::RenderResult r = dg::render(big, items, opt);
  cv::Mat1f img(big.height, big.width, 60.f);  // background beyond the table
  for (int v = 0; v < big.height; ++v)
    for (int u = 0; u < big.width; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(big.width) + std::size_t(u);
      if (!r.hit(i)) continue;
      const Eigen::Vector3f ray = big.ray(float(u), float(v)).normalized();
      const float shade = 0.45f + 0.55f * std::abs(r.normal_camera[i].dot(ray));
      img(v, u) = albedo(r.object[i], r.point_object[i], marker) * shade;
    }
  cv::Mat1f small;
  cv::resize(img, small, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  cv::Mat out;
  small.convertTo(out, CV_8U);
  return out;
}

}  // namespace

StereoScene renderStereoScene(const SceneSpec& spec) {
  StereoScene s;
  Camera cam;  // 640x480, f = 600 px
  s.calib = rectifiedRig(cam, spec.baseline);
  s.marker.dictionary = "DICT_4X4_50";
  s.marker.marker_id = 0;
  s.marker.side_length = spec.marker_side;
  const PlaneTexture marker = markerTexture(s.marker.dictionary, s.marker.marker_id, spec.marker_side, false);

  // The left camera on a sphere around the target; lookAt gives T_world_camera (x right, y down, z forward).
  const double el = spec.elevation_deg * M_PI / 180, az = spec.azimuth_deg * M_PI / 180;
  const Eigen::Vector3d eye = spec.target + spec.camera_distance * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  s.T_camera_world = dg::lookAt(eye.cast<float>(), spec.target.cast<float>()).cast<double>().inverse();
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  T_right_left.translation() = Eigen::Vector3d(-spec.baseline, 0, 0);

  // Table (item 0), then the objects standing on it.
  std::vector<dg::Mesh> meshes;
  meshes.reserve(spec.objects.size() + 1);
  meshes.push_back(dg::makeTablePlane(1.2f, 0.9f));
  std::vector<Eigen::Isometry3d> T_world_object;
  for (const auto& o : spec.objects) {
    meshes.push_back(dg::makeShape(o.shape));
    const Aabb b = dg::meshBounds(meshes.back());
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(o.x, o.y, -double(b.min.z()));
    T.linear() = Eigen::AngleAxisd(o.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_world_object.push_back(T);
    s.T_camera_object.push_back(s.T_camera_world * T);
  }
  dg::CameraIntrinsics ci;
  ci.fx = float(cam.K(0, 0));
  ci.fy = float(cam.K(1, 1));
  ci.cx = float(cam.K(0, 2));
  ci.cy = float(cam.K(1, 2));
  for (int side = 0; side < 2; ++side) {
    const Eigen::Isometry3d T_cam_world = side == 0 ? s.T_camera_world : T_right_left * s.T_camera_world;
    std::vector<dg::RenderItem> items;
    items.push_back({&meshes[0], T_cam_world.cast<float>(), 0});
    for (std::size_t k = 0; k < spec.objects.size(); ++k) items.push_back({&meshes[k + 1], (T_cam_world * T_world_object[k]).cast<float>(), int(k + 1)});
    (side == 0 ? s.left : s.right) = Image{renderView(ci, items, marker, spec.supersample), Encoding::Mono8};
    if (side == 0) {
      dg::RenderOptions opt;
      opt.intensity = false;
      opt.object_points = false;
      const dg::RenderResult r = dg::render(ci, items, opt);
      cv::Mat1f z(ci.height, ci.width);
      std::copy(r.depth.begin(), r.depth.end(), z.begin());
      s.depth = Image{z, Encoding::Depth32F};
    }
  }
  return s;
}

}  // namespace objrec::stereo::testing
