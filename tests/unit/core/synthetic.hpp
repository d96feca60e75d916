// Rendered test objects for the core's tests: model views built the way enrolment builds them, and queries in
// the camera frame with their true pose. All deterministic.
#pragma once

#include "objrec/datagen/noise.hpp"
#include "objrec/datagen/shapes.hpp"
#include "objrec/datagen/views.hpp"
#include "objrec/model.hpp"
#include "objrec/params.hpp"
#include "objrec/view_builder.hpp"

#include <string>
#include <vector>

namespace objrec::testing {

/// `views` model views of a catalogue shape, from a view sphere (as objrec-datagen's model views).
inline std::vector<ModelViewData> renderViews(const std::string& shape, int views, const RecognitionParams& rp,
                                              const EnrolmentParams& ep, std::int64_t first_id, std::uint64_t seed = 7) {
  namespace dg = objrec::datagen;
  const dg::Mesh mesh = dg::makeShape(shape);
  dg::Rng rng(seed);
  const auto poses = dg::sampleViewSphere(views, dg::ViewSphereParams{}, rng);
  dg::ModelViewParams mp;
  mp.noise = dg::noiseLevel("stereo");
  mp.frames = 2;
  std::vector<ModelViewData> out;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    PointCloud frame;
    frame.points = dg::captureModelView(mesh, poses[i], mp, rng);
    ModelViewData v = buildView({frame}, poses[i].translation(), ep, rp.features);
    v.object = shape;
    v.name = "view_" + std::to_string(i);
    v.id = first_id + std::int64_t(i);
    out.push_back(std::move(v));
  }
  return out;
}

/// One noisy frame of `shape` at T_camera_object, in the camera frame (metres), as an isolated query.
inline PointCloud renderQuery(const std::string& shape, const Eigen::Isometry3f& T_camera_object,
                              const std::string& noise = "stereo", std::uint64_t seed = 11) {
  namespace dg = objrec::datagen;
  dg::Rng rng(seed);
  dg::ModelViewParams mp;
  mp.noise = dg::noiseLevel(noise);
  mp.frames = 1;
  mp.voxel_m = 0;
  mp.crop_margin_m = -1;
  // captureModelView returns object-frame points; move them back into the camera frame.
  PointCloud q;
  q.points = dg::captureModelView(dg::makeShape(shape), T_camera_object.inverse(), mp, rng);
  transformInPlace(q.points, T_camera_object);
  q.width = std::uint32_t(q.points.size());
  return q;
}

/// A camera 0.7 m from the object looking at it from (azimuth, elevation) degrees, returned as T_camera_object.
inline Eigen::Isometry3f cameraAt(float azimuth_deg, float elevation_deg, float distance = 0.7f) {
  const float az = azimuth_deg * float(M_PI) / 180.f, el = elevation_deg * float(M_PI) / 180.f;
  const Eigen::Vector3f eye(distance * std::cos(el) * std::cos(az), distance * std::cos(el) * std::sin(az), distance * std::sin(el));
  return objrec::datagen::lookAt(eye, Eigen::Vector3f::Zero()).inverse();
}

}  // namespace objrec::testing
