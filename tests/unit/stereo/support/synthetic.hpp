// Synthetic images with known geometry for the stereo tests and benchmarks: textured planes (chessboards,
// ArUco markers, random texture) seen through known pinhole cameras with lens distortion, and stereo pairs of a
// known rig. Everything is deterministic.
#pragma once

#include "objrec/stereo/camera_info.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>

namespace objrec::stereo::testing {

/// A pinhole camera with plumb_bob distortion.
struct Camera {
  cv::Matx33d K = cv::Matx33d(600, 0, 320, 0, 600, 240, 0, 0, 1);
  std::vector<double> D;  ///< k1 k2 p1 p2 k3, empty = none
  cv::Size size{640, 480};
};

/// A texture lying in the plane z = 0 of its frame: texture pixel (col, row) covers the plane point
/// x = x_min + (col + 0.5) * metres_per_px, y = y_max - (row + 0.5) * metres_per_px (y up, as printed when seen
/// from +z). Outside the texture the plane shows `outside` (a function of (x, y), e.g. random texture) or, when
/// that is empty, nothing (background).
struct PlaneTexture {
  cv::Mat image;  ///< 8-bit grey
  double metres_per_px = 0.001;
  double x_min = 0, y_max = 0;
  std::function<float(double, double)> outside;  ///< grey 0..255 at plane (x, y); empty = not part of the plane
};

/// Renders the plane at pose T_camera_plane into the camera (supersampled `ss` x ss, then area-averaged), grey
/// 8-bit. Pixels whose ray misses the plane (or hits it outside the texture without `outside`) get `background`.
/// The plane is two-sided: seen from behind (its z axis pointing away from the camera) the texture is mirrored.
cv::Mat renderPlane(const Camera& cam, const Eigen::Isometry3d& T_camera_plane, const PlaneTexture& tex, int ss = 2,
                    std::uint8_t background = 90);

/// A chessboard of `inner` inner corners (so inner + 1 squares each way), `px_per_square` pixels per square,
/// with a white margin of one square. Its texture frame puts inner corner (c, r) at plane point
/// (c * square, -r * square) -- i.e. the board's object points with y flipped, a rotation of the plane.
PlaneTexture chessboardTexture(cv::Size inner, double square_m, int px_per_square = 32);

/// An ArUco marker (cv::aruco::drawMarker, white border of one module) centred at the plane origin, side
/// `side_m` for the black square, on a random-textured plane (`textured_surround`) or alone.
PlaneTexture markerTexture(const std::string& dictionary, int id, double side_m, bool textured_surround);

/// Deterministic band-limited random texture in [20, 235] at plane (x, y) with features about `cell_m` wide.
float randomTexture(double x, double y, double cell_m, std::uint32_t seed = 1);

/// camera_info pair of an ideal rectified rig (D = 0, R = I) with baseline `baseline_m`, for `cam`'s K.
StereoCalibration rectifiedRig(const Camera& cam, double baseline_m);

/// Pose from a rotation vector [rad] and a translation [m].
Eigen::Isometry3d pose(const Eigen::Vector3d& rvec, const Eigen::Vector3d& t);

}  // namespace objrec::stereo::testing
