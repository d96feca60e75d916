// A generated stereo pair of a table-top scene, as paper 003's rig sees it: catalogue objects (objrec_datagen's
// meshes) standing on a textured table with an ArUco marker, seen by an ideal rectified rig from above. Objects
// and table carry band-limited random texture (block matching needs it); everything is deterministic. The marker
// frame is the world frame: origin at the marker centre on the table, z up.
#pragma once

#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/stereo/params.hpp"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace objrec::stereo::testing {

struct PlacedObject {
  std::string shape;    ///< objrec_datagen catalogue name ("drill", "cereal_box", ...)
  double x = 0, y = 0;  ///< [m] footprint centre on the table, world frame
  double yaw = 0;       ///< [rad] about the world z axis
};

struct SceneSpec {
  std::vector<PlacedObject> objects;
  double marker_side = 0.14;       ///< [m] black square of DICT_4X4_50 id 0 at the world origin
  double camera_distance = 0.8;    ///< [m] left camera to `target`
  double elevation_deg = 50;       ///< camera above the table plane
  double azimuth_deg = 200;        ///< around the world z axis
  Eigen::Vector3d target{0.13, 0, 0.05};  ///< [m] where the camera looks, world frame
  double baseline = 0.12;          ///< [m]
  int supersample = 2;             ///< rendered at this factor, then area-averaged
};

struct StereoScene {
  Image left, right;  ///< mono8, 640x480
  Image depth;        ///< 32FC1 [m] of the left camera (a depth camera at the same place), NaN where nothing
  StereoCalibration calib;
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();  ///< left (rectified) camera
  std::vector<Eigen::Isometry3d> T_camera_object;                    ///< per placed object, its mesh frame
  MarkerParams marker;  ///< what detects the scene's marker
};

StereoScene renderStereoScene(const SceneSpec& spec);

}  // namespace objrec::stereo::testing
