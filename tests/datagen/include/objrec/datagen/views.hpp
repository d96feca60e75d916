// Where the virtual camera goes: viewpoints around an object for model views, random object poses for isolated
// queries, and table-top scene layouts. Plus the model-view capture itself (F noisy frames accumulated in the
// object frame, as the stereo seed paper 003 builds its model database).
#pragma once

#include "objrec/datagen/mesh.hpp"
#include "objrec/datagen/noise.hpp"
#include "objrec/datagen/random.hpp"
#include "objrec/datagen/render.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace objrec::datagen {

/// Camera pose T_world_camera at `eye` looking at `target`, image "up" (-y) as close to `up` as possible.
/// Camera frame: x right, y down, z forward. Falls back to another up vector when `up` is parallel to the view.
Eigen::Isometry3f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target,
                         const Eigen::Vector3f& up = Eigen::Vector3f::UnitZ());

/// Viewpoints on a sphere around the object's centre (for model views).
struct ViewSphereParams {
  float radius_min_m = 0.5f;          ///< [m] camera distance from the object centre, drawn uniformly in [min, max]
  float radius_max_m = 0.8f;          ///< [m]
  float elevation_min_deg = -20.f;    ///< [deg] above the object's xy plane; the underside is seen less
  float elevation_max_deg = 80.f;     ///< [deg], > elevation_min_deg, <= 89
  float jitter = 0.3f;                ///< [0, 1] random offset of each Fibonacci point, as a share of the spacing
};

/// `n` well-spread camera poses T_object_camera looking at the origin: a Fibonacci lattice over the elevation
/// band (equal area per view), jittered, with a random start azimuth and a random radius per view.
std::vector<Eigen::Isometry3f> sampleViewSphere(int n, const ViewSphereParams& params, Rng& rng);

/// Capturing one model view.
struct ModelViewParams {
  CameraIntrinsics camera;
  NoiseParams noise;     ///< applied independently to each frame
  int frames = 4;        ///< frames accumulated per view, >= 1
  float voxel_m = 0.001f;  ///< [m] voxel size of the light filter of the accumulated cloud; 0 = no filter
  /// [m] points farther than this outside the object's bounding box are dropped, as the seed's enrolment crops the
  /// object before adding a view (flying pixels near the silhouette stay, far outliers go); < 0 = keep everything.
  float crop_margin_m = 0.02f;
};

/// Renders `mesh` seen from T_object_camera `frames` times with independent noise, keeps the object's points
/// (with its flying pixels, outliers, backscatter), moves them into the object frame, crops them to the object's
/// bounding box plus crop_margin_m and voxel-filters them.
Points3f captureModelView(const Mesh& mesh, const Eigen::Isometry3f& T_object_camera, const ModelViewParams& params, Rng& rng);

/// Centroid per occupied voxel of size `voxel_m` (> 0), in a deterministic order (sorted by voxel).
Points3f voxelFilter(const Points3f& points, float voxel_m);

/// Random object poses for isolated queries.
struct QueryPoseParams {
  float distance_min_m = 0.5f;      ///< [m] depth of the object centre in the camera frame
  float distance_max_m = 1.0f;      ///< [m]
  float elevation_min_deg = -20.f;  ///< [deg] elevation of the camera seen from the object (as for model views)
  float elevation_max_deg = 80.f;   ///< [deg]
  float roll_max_deg = 30.f;        ///< [deg] camera roll about its optical axis, uniform in [-max, max]
  float image_offset = 0.2f;        ///< [0, 1) object centre within this share of the half-image from the centre
};

/// A random T_camera_object: any azimuth, elevation and roll within range, centred roughly in the image.
Eigen::Isometry3f sampleQueryPose(const QueryPoseParams& params, const CameraIntrinsics& camera, Rng& rng);

/// Table-top scenes.
struct SceneParams {
  int objects_min = 2;                ///< objects per scene, 1..8
  int objects_max = 4;
  float table_x_m = 1.2f;             ///< [m] table plane size
  float table_y_m = 0.9f;
  float area_x_m = 0.32f;             ///< [m] objects' centres lie in this rectangle around the table centre
  float area_y_m = 0.24f;             ///<     (small enough that objects often occlude each other)
  float gap_m = 0.01f;                ///< [m] minimum gap between the objects' footprint circles
  float camera_distance_min_m = 0.7f; ///< [m] camera to table centre
  float camera_distance_max_m = 1.0f;
  float camera_elevation_min_deg = 20.f;  ///< [deg] camera above the table plane
  float camera_elevation_max_deg = 55.f;
  float min_visible_fraction = 0.3f;  ///< [0, 1] every object keeps at least this share of its unoccluded pixels
};

/// A flat, tessellated table plane (z = 0, centred at the origin), sx by sy metres, cells of about 5 cm.
Mesh makeTablePlane(float sx, float sy);

/// Scene layout: where the camera and the objects are, all relative to the camera.
struct SceneLayout {
  Eigen::Isometry3f T_camera_table = Eigen::Isometry3f::Identity();
  std::vector<Eigen::Isometry3f> T_camera_object;  ///< one per placed object
  std::vector<int> placed;                         ///< index into object_bounds of each placed object
};

/// Places upright objects (their z up, bottom face on the table) with random yaw and no footprint overlap, and a
/// camera looking at the table centre. `object_bounds` are the objects' bounding boxes in their own frames.
/// Objects that do not fit after many tries are left out (the layout then holds fewer poses).
SceneLayout sampleSceneLayout(const std::vector<Aabb>& object_bounds, const SceneParams& params, Rng& rng);

}  // namespace objrec::datagen
