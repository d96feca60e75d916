// A rendered cylinder or box of known pose through a known camera, shared by the mono-pose and CLI tests: the
// silhouette of a finite cylinder or of a box in orange on a blue-green background (no water, noise or blur).
#pragma once

#include "objrec/underwater/underwater.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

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

struct Box {
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();  // centre, axes along the sides
  Eigen::Vector3d sides{0.4, 0.3, 0.2};
};

// A box whose centre is `distance` along the ray of pixel (u, v), turned by `rotation` (camera axes).
inline Box makeBox(double distance, double u, double v, const Eigen::Matrix3d& rotation) {
  Box b;
  b.T_camera_object.linear() = rotation;
  b.T_camera_object.translation() = distance * (camera().inverse() * Eigen::Vector3d(u, v, 1)).normalized();
  return b;
}

// The box's 8 corners in the camera frame (bit 0: x sign, bit 1: y, bit 2: z).
inline std::vector<Eigen::Vector3d> boxCorners(const Eigen::Isometry3d& T, const Eigen::Vector3d& sides) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < 8; ++i)
    out.push_back(T * Eigen::Vector3d((i & 1 ? 0.5 : -0.5) * sides.x(), (i & 2 ? 0.5 : -0.5) * sides.y(),
                                      (i & 4 ? 0.5 : -0.5) * sides.z()));
  return out;
}

// The silhouette: the convex hull of the projected corners, in order (exact, double precision).
inline std::vector<cv::Point2d> boxSilhouette(const Box& b) {
  std::vector<cv::Point2f> projected;
  for (const auto& c : boxCorners(b.T_camera_object, b.sides)) {
    const Eigen::Vector3d p = camera() * c;
    projected.emplace_back(float(p.x() / p.z()), float(p.y() / p.z()));
  }
  std::vector<int> hull;
  cv::convexHull(projected, hull);
  std::vector<cv::Point2d> out;
  for (int i : hull) {
    const Eigen::Vector3d p = camera() * boxCorners(b.T_camera_object, b.sides)[std::size_t(i)];
    out.emplace_back(p.x() / p.z(), p.y() / p.z());
  }
  return out;
}

// Renders the box's silhouette in orange on the blue-green background: a pixel is inside when its centre is
// (as the cylinder's).
inline cv::Mat render(const Box& b) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(120, 95, 35));
  std::vector<cv::Point2f> poly;
  for (const auto& q : boxSilhouette(b)) poly.emplace_back(float(q.x), float(q.y));
  const cv::Rect box = cv::boundingRect(poly) & cv::Rect(0, 0, img.cols, img.rows);
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x)
      if (cv::pointPolygonTest(poly, cv::Point2f(float(x), float(y)), false) > 0) img.at<cv::Vec3b>(y, x) = cv::Vec3b(40, 120, 220);
  return img;
}

// How far the estimated box's corners are from the true ones, as a set (a box's pose is defined up to its
// symmetries): the largest distance from a true corner to the nearest estimated one [m].
inline double cornerSetError(const Eigen::Isometry3d& truth, const Eigen::Isometry3d& estimate, const Eigen::Vector3d& sides) {
  const auto a = boxCorners(truth, sides), b = boxCorners(estimate, sides);
  double worst = 0;
  for (const auto& p : a) {
    double nearest = 1e9;
    for (const auto& q : b) nearest = std::min(nearest, (p - q).norm());
    worst = std::max(worst, nearest);
  }
  return worst;
}

}  // namespace objrec::underwater::test
