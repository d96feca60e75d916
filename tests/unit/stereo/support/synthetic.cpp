#include "synthetic.hpp"

#include "objrec/stereo/world_frame.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace objrec::stereo::testing {

namespace {
std::uint32_t hash(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  std::uint64_t h = std::uint64_t(x) * 0x9E3779B97F4A7C15ull ^ (std::uint64_t(y) + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full ^ seed;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 29;
  return std::uint32_t(h);
}
float smooth(double t) { return float(t * t * (3 - 2 * t)); }
float valueNoise(double x, double y, std::uint32_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = std::int64_t(fx), iy = std::int64_t(fy);
  const float tx = smooth(x - fx), ty = smooth(y - fy);
  auto v = [&](std::int64_t a, std::int64_t b) { return float(hash(a, b, seed) & 0xFFFF) / 65535.f; };
  const float a = v(ix, iy) + (v(ix + 1, iy) - v(ix, iy)) * tx;
  const float b = v(ix, iy + 1) + (v(ix + 1, iy + 1) - v(ix, iy + 1)) * tx;
  return a + (b - a) * ty;
}
}  // namespace

float randomTexture(double x, double y, double cell_m, std::uint32_t seed) {
  // Three octaves of value noise: strong texture at cell_m, detail at cell_m / 2 and / 4.
  const double u = x / cell_m, v = y / cell_m;
  const float n = 0.55f * valueNoise(u, v, seed) + 0.3f * valueNoise(2 * u + 17.3, 2 * v - 5.1, seed + 1) +
                  0.15f * valueNoise(4 * u - 3.7, 4 * v + 11.9, seed + 2);
  const float c = std::clamp((n - 0.5f) * 2.2f + 0.5f, 0.f, 1.f);
  return 20.f + 215.f * c;
}

cv::Mat renderPlane(const Camera& cam, const Eigen::Isometry3d& T_camera_plane, const PlaneTexture& tex, int ss, std::uint8_t background) {
  const int W = cam.size.width * ss, H = cam.size.height * ss;
  // Rays of the supersampled pixel centres: undistort the pixel positions of the real camera.
  std::vector<cv::Point2f> px;
  px.reserve(std::size_t(W) * std::size_t(H));
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) px.emplace_back(float((u + 0.5) / ss - 0.5), float((v + 0.5) / ss - 0.5));
  std::vector<cv::Point2f> norm;
  if (cam.D.empty()) {
    norm.resize(px.size());
    for (std::size_t i = 0; i < px.size(); ++i)
      norm[i] = cv::Point2f(float((px[i].x - cam.K(0, 2)) / cam.K(0, 0)), float((px[i].y - cam.K(1, 2)) / cam.K(1, 1)));
  } else {
    cv::undistortPoints(px, norm, cv::Mat(cam.K), cv::Mat(cam.D), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  }
  const Eigen::Isometry3d T_plane_camera = T_camera_plane.inverse();
  const Eigen::Vector3d o = T_plane_camera.translation();
  cv::Mat1f big(H, W);
  cv::Mat1f texf;
  tex.image.convertTo(texf, CV_32F);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v)
      for (int u = 0; u < W; ++u) {
        const cv::Point2f& n = norm[std::size_t(v) * std::size_t(W) + std::size_t(u)];
        const Eigen::Vector3d d = T_plane_camera.linear() * Eigen::Vector3d(n.x, n.y, 1.0);
        float value = background;
        if (std::abs(d.z()) > 1e-12) {
          const double t = -o.z() / d.z();
          if (t > 0) {
            const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
            const double col = (x - tex.x_min) / tex.metres_per_px - 0.5, row = (tex.y_max - y) / tex.metres_per_px - 0.5;
            if (col >= 0 && row >= 0 && col <= texf.cols - 1 && row <= texf.rows - 1) {
              const int c0 = std::min(int(col), texf.cols - 2), r0 = std::min(int(row), texf.rows - 2);
              const float a = float(col - c0), b = float(row - r0);
              value = (1 - b) * ((1 - a) * texf(r0, c0) + a * texf(r0, c0 + 1)) + b * ((1 - a) * texf(r0 + 1, c0) + a * texf(r0 + 1, c0 + 1));
            } else if (tex.outside) {
              value = tex.outside(x, y);
            }
          }
        }
        big(v, u) = value;
      }
  });
  cv::Mat1f small;
  cv::resize(big, small, cam.size, 0, 0, cv::INTER_AREA);
  cv::Mat out;
  small.convertTo(out, CV_8U);
  return out;
}

PlaneTexture chessboardTexture(cv::Size inner, double square_m, int px) {
  const int cols = inner.width + 1, rows = inner.height + 1;
  cv::Mat img((rows + 2) * px, (cols + 2) * px, CV_8U, cv::Scalar(255));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if ((r + c) % 2 == 0) img(cv::Rect((c + 1) * px, (r + 1) * px, px, px)).setTo(0);
  PlaneTexture t;
  t.image = img;
  t.metres_per_px = square_m / px;
  // Inner corner (0, 0) is at texture pixel corner (2 px, 2 px) -> plane origin.
  t.x_min = -2.0 * square_m;
  t.y_max = 2.0 * square_m;
  return t;
}

PlaneTexture markerTexture(const std::string& dictionary, int id, double side_m, bool textured_surround) {
  const auto dict = cv::aruco::getPredefinedDictionary(arucoDictionaryId(dictionary));
  const int modules = dict->markerSize + 2;  // bits + black border
  const int px_per_module = 24;
  cv::Mat marker;
  cv::aruco::drawMarker(dict, id, modules * px_per_module, marker, 1);
  // White quiet zone of one module around the black square.
  cv::Mat img((modules + 2) * px_per_module, (modules + 2) * px_per_module, CV_8U, cv::Scalar(255));
  marker.copyTo(img(cv::Rect(px_per_module, px_per_module, marker.cols, marker.rows)));
  PlaneTexture t;
  t.image = img;
  t.metres_per_px = side_m / (modules * px_per_module);
  const double half = side_m / 2 + side_m / modules;
  t.x_min = -half;
  t.y_max = half;
  if (textured_surround) t.outside = [](double x, double y) { return randomTexture(x, y, 0.006, 7); };
  return t;
}

StereoCalibration rectifiedRig(const Camera& cam, double baseline_m) {
  StereoCalibration c;
  auto fill = [&](CameraInfo& info, const char* name, double tx) {
    info.camera_name = name;
    info.frame_id = name;
    info.width = std::uint32_t(cam.size.width);
    info.height = std::uint32_t(cam.size.height);
    for (int i = 0; i < 9; ++i) info.K[std::size_t(i)] = cam.K(i / 3, i % 3);
    info.P = {cam.K(0, 0), 0, cam.K(0, 2), tx, 0, cam.K(1, 1), cam.K(1, 2), 0, 0, 0, 1, 0};
  };
  fill(c.left, "left", 0);
  fill(c.right, "right", -cam.K(0, 0) * baseline_m);
  c.source = "synthetic rig";
  return c;
}

Eigen::Isometry3d pose(const Eigen::Vector3d& rvec, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (rvec.norm() > 0) T.linear() = Eigen::AngleAxisd(rvec.norm(), rvec.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace objrec::stereo::testing
