// Seed 000 section 3.2, "Mono Camera Pose Estimation": a cylinder of known radius from the two lines of its
// contour and the camera matrix (eq. 4-5).
#include "objrec/underwater/underwater.hpp"

#include "edges.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace objrec::underwater {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

CylinderPose monoCylinderPose(const Line2& l1, const Line2& l2, const Eigen::Matrix3d& K, const MonoCylinderParams& p) {
  CylinderPose out;
  if (!(p.radius > 0)) {
    out.reason = "the cylinder radius must be positive";
    return out;
  }
  // Eq. 4: the line l_i back-projects to the plane through the camera centre with normal n_i = K^T l_i.
  Eigen::Vector3d n1 = K.transpose() * l1, n2 = K.transpose() * l2;
  if (!(n1.norm() > 0) || !(n2.norm() > 0) || !n1.allFinite() || !n2.allFinite()) {
    out.reason = "a contour line is degenerate";
    return out;
  }
  n1.normalize();
  n2.normalize();
  if (n1.dot(n2) < 0) n2 = -n2;  // the same side of both planes, so that n1 - n2 points at the axis
  const double angle = std::acos(std::min(1.0, n1.dot(n2)));
  if (angle < p.min_angle_deg * kPi / 180.0) {
    out.reason = "the two contour lines are (nearly) the same plane: no distance";
    return out;
  }
  // The axis lies in both tangent planes' bisector: its direction is n1 x n2 ...
  out.axis_direction = n1.cross(n2).normalized();
  // ... eq. 5: each tangent plane is asin(r / d) away from the plane through the axis.
  out.distance = p.radius / std::sin(0.5 * angle);
  // The nearest axis point lies along n1 - n2 (the seed's c_d x n_0, n_0 ~ n1 + n2), in front of the camera.
  Eigen::Vector3d u = (n1 - n2).normalized();
  if (u.z() < 0) u = -u;
  out.axis_point = out.distance * u;
  Eigen::Matrix3d R;
  R.col(2) = out.axis_direction;
  R.col(0) = u;
  R.col(1) = out.axis_direction.cross(u);
  out.T_camera_object = Eigen::Isometry3d::Identity();
  out.T_camera_object.linear() = R;
  out.T_camera_object.translation() = out.axis_point;
  out.valid = true;
  return out;
}

namespace {

Line2 fit(const std::vector<cv::Point2f>& pts, cv::Vec4f* raw = nullptr) {
  cv::Vec4f f;
  cv::fitLine(pts, f, cv::DIST_HUBER, 0, 0.01, 0.01);  // robust to a bent end of the contour
  if (raw) *raw = f;
  const double a = -f[1], b = f[0];
  return Line2(a, b, -(a * f[2] + b * f[3]));
}

}  // namespace

std::optional<std::pair<Line2, Line2>> cylinderContourLines(const Detection& d, const cv::Mat& image, int search) {
  if (d.dominant_directions.empty() || d.segments.empty() || d.contour.empty()) return std::nullopt;
  const double theta = d.dominant_directions.front();
  const cv::Point2d nrm(-std::sin(theta), std::cos(theta));  // normal to the axis in the image
  cv::Point2d centre(0, 0);
  for (const auto& q : d.contour) centre += cv::Point2d(q);
  centre *= 1.0 / double(d.contour.size());
  // The segments along the axis, split by the side of the region's centre they lie on, sampled every pixel
  // so that a long segment weighs more than a short one in the fit.
  std::vector<cv::Point2f> side[2];
  for (const auto& s : d.segments) {
    double diff = std::abs(std::fmod(s.angle - theta + 2 * kPi, kPi));
    diff = std::min(diff, kPi - diff);
    if (diff > 10.0 * kPi / 180.0) continue;
    const cv::Point2d mid = (cv::Point2d(s.a) + cv::Point2d(s.b)) * 0.5;
    const int k = (mid - centre).dot(nrm) < 0 ? 0 : 1;
    const int steps = std::max(1, int(s.length));
    for (int i = 0; i <= steps; ++i) side[k].push_back(s.a + (s.b - s.a) * (float(i) / float(steps)));
  }
  if (side[0].size() < 2 || side[1].size() < 2) return std::nullopt;

  cv::Mat mag;
  if (!image.empty() && search > 0) mag = gradientMagnitude(image);
  Line2 lines[2];
  for (int k = 0; k < 2; ++k) {
    cv::Vec4f f;
    lines[k] = fit(side[k], &f);
    if (mag.empty()) continue;
    // The region's contour runs a pixel or two inside the object (the contour pixels are inside pixels, and
    // k-means gives the edge pixels to the gradient cluster): move each sample to the strongest image edge
    // along the line's normal, with a parabola through the peak, and fit again.
    const cv::Point2f n(-f[1], f[0]);
    std::vector<cv::Point2f> moved;
    for (const auto& q : side[k]) {
      int best = 0;
      float bv = -1;
      for (int o = -search; o <= search; ++o) {
        const float v = sampleBilinear(mag, q + n * float(o));
        if (v > bv) bv = v, best = o;
      }
      if (best == -search || best == search || bv <= 0) continue;  // no peak inside the window
      const float l = sampleBilinear(mag, q + n * float(best - 1)), r = sampleBilinear(mag, q + n * float(best + 1));
      const float den = l - 2 * bv + r;
      const float off = den < 0 ? 0.5f * (l - r) / den : 0.f;
      moved.push_back(q + n * (float(best) + off));
    }
    if (moved.size() >= side[k].size() / 2 && moved.size() >= 2) lines[k] = fit(moved);
  }
  return std::make_pair(lines[0], lines[1]);
}

}  // namespace objrec::underwater
