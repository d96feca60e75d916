// A rendered cylinder of known pose through a known camera, shared by the mono-pose and CLI tests: the
// silhouette of a finite cylinder in orange on a blue-green background (no water, noise or blur).
#pragma once

#include "objrec/underwater/underwater.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace objrec::underwater::test {

constexpr double kPi = 3.14159265358979323846;

struct Cylinder {
  Eigen::Vector3d point;      // nearest axis point to the camera centre [m]
  Eigen::Vector3d direction;  // unit
  double radius = 0.05, length = 1.2;
};

inline Eigen::Matrix3d camera() {
  Eigen::Matrix3d K;
  K << 800, 0, 320, 0, 800, 240, 0, 0, 1;
  return K;
}

// A cylinder whose nearest axis point is `distance` along the ray of pixel (u, v), its axis at `tilt` in the
// plane normal to that ray.
inline Cylinder makeCylinder(double distance, double u, double v, double tilt) {
  const Eigen::Vector3d ray = (camera().inverse() * Eigen::Vector3d(u, v, 1)).normalized();
  const Eigen::Vector3d a = ray.cross(Eigen::Vector3d::UnitY()).normalized(), b = ray.cross(a).normalized();
  Cylinder c;
  c.point = distance * ray;
  c.direction = (std::cos(tilt) * a + std::sin(tilt) * b).normalized();
  return c;
}

// Renders the cylinder (finite, with its caps seen as the ends of the silhouette) in orange on a blue-green
// background: a pixel is inside when its ray passes within the radius of the axis segment.
inline cv::Mat render(const Cylinder& c, cv::Mat* truth) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(120, 95, 35));
  *truth = cv::Mat::zeros(img.size(), CV_8UC1);
  const Eigen::Matrix3d Kinv = camera().inverse();
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const Eigen::Vector3d r = (Kinv * Eigen::Vector3d(x, y, 1)).normalized();
      // Closest points of the ray o + s r (o = 0) and the axis p + t d.
      const Eigen::Vector3d& p = c.point;
      const Eigen::Vector3d& d = c.direction;
      const double rd = r.dot(d), den = 1 - rd * rd;
      if (den < 1e-12) continue;
      const double s = (r.dot(p) - rd * d.dot(p)) / den, t = (rd * r.dot(p) - d.dot(p)) / den;
      if (s <= 0 || std::abs(t) > c.length / 2) continue;
      if ((s * r - (p + t * d)).norm() <= c.radius) {
        img.at<cv::Vec3b>(y, x) = cv::Vec3b(40, 120, 220);
        truth->at<uchar>(y, x) = 255;
      }
    }
  return img;
}

inline double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180.0 / kPi;
}

}  // namespace objrec::underwater::test
