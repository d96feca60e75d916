// Depth images (RGB-D cameras, range-gated cameras such as paper 002's) -> organized cloud.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/stereo/params.hpp"

namespace objrec::stereo {

/// Back-projects a depth image through the camera's intrinsics (P's 3x3 part, or K when P is zero): pixel
/// (u, v) with depth z becomes ((u - cx) z / fx, (v - cy) z / fy, z) in metres, in the camera frame
/// `info.frame_id` (or "camera" when empty). 16UC1 counts are scaled by depth_unit_16u (mm by default),
/// 32FC1 is metres. 0, NaN, inf and depths outside [min_depth, max_depth] give NaN points.
/// `image` (optional, empty Mat = none) is the registered intensity (mono8/mono16 -> PointCloud::intensity,
/// raw counts) or colour (rgb8/bgr8/rgba8/bgra8 -> PointCloud::rgb) of the same size.
/// With params.undistort the depth (and image) are first undistorted with K, D, R, P (nearest neighbour).
/// Error(InvalidInput) naming the problem: not a depth encoding, image of another size, depth size different
/// from the camera_info's; Error(Config) for a bad camera_info.
PointCloud depthToCloud(const Image& depth, const CameraInfo& info, const Image& image, const DepthImageParams& params);

}  // namespace objrec::stereo
