// A minimal binary PCD writer with a full VIEWPOINT (position and orientation of the sensor). objrec_core's
// saveCloud writes only the sensor origin, and model views need the camera orientation too; the files it writes
// are read back by objrec_core's loadCloud (tested).
#pragma once

#include "objrec/cloud.hpp"

#include <Eigen/Geometry>

#include <string>

namespace objrec::datagen {

/// Writes `points` (metres, in the cloud's frame) as an unorganized binary PCD v0.7 file with fields x y z
/// (float32), and VIEWPOINT = the sensor pose in the cloud's frame (T_cloud_sensor: translation, then quaternion
/// w x y z, as PCL writes it). Byte-identical output for identical input. Throws Error(Io) when the file cannot be
/// written.
void writePcdBinary(const std::string& path, const Points3f& points,
                    const Eigen::Isometry3f& T_cloud_sensor = Eigen::Isometry3f::Identity());

}  // namespace objrec::datagen
