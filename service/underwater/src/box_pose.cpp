// The mono pose of a box of known sides from its silhouette: issue 11 section 2's "analogous construction for a
// box from its visible edges" (seed 000 section 3.2 suggests it for box-like objects and does not give it).
//
// A box seen from outside projects to a convex polygon whose corners are projected box corners: a hexagon when
// three faces are visible (the corner where they meet lies inside, its opposite is hidden) or two (the back edge
// is hidden), a quadrilateral when one face is seen square on. The correspondence is not known, but it is one of
// few: for the hexagon, one of the 8 corners is the inner one, or one of the 12 edges the hidden one, and the six
// others follow around the silhouette in a fixed cycle (6 shifts, 2 directions: 240 candidates); for the
// quadrilateral, one of 3 face sizes in 4 shifts and 2 directions. Each is solved by PnP (EPnP, or IPPE and the
// iterative solver, then Levenberg-Marquardt) and the one that reprojects best while being seen from outside wins.
#include "objrec/underwater/underwater.hpp"

#include "edges.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <limits>

namespace objrec::underwater {

namespace {

// Corner i of a box of `sides` centred at the origin: bit 0 of i is the sign of x, bit 1 of y, bit 2 of z.
cv::Point3d corner(int i, const Eigen::Vector3d& sides) {
  return {(i & 1 ? 0.5 : -0.5) * sides.x(), (i & 2 ? 0.5 : -0.5) * sides.y(), (i & 4 ? 0.5 : -0.5) * sides.z()};
}

Eigen::Vector3d toEigen(const cv::Point3d& p) { return {p.x, p.y, p.z}; }

struct Solution {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double rms = std::numeric_limits<double>::infinity();
};

Eigen::Isometry3d toIsometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()[r] = tvec.at<double>(r);
  }
  return T;
}

double rmsOf(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image, const Eigen::Isometry3d& T,
             const Eigen::Matrix3d& K) {
  double sum = 0;
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d p = K * (T * toEigen(object[i]));
    if (!(p.z() > 0)) return std::numeric_limits<double>::infinity();
    sum += (Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()) - Eigen::Vector2d(image[i].x, image[i].y)).squaredNorm();
  }
  return std::sqrt(sum / double(object.size()));
}

// Every box corner in front of the camera and the box seen from outside: `near` nearer than `far`.
bool plausible(const Eigen::Isometry3d& T, const Eigen::Vector3d& sides, const Eigen::Vector3d& near, const Eigen::Vector3d& far) {
  for (int i = 0; i < 8; ++i)
    if (!((T * toEigen(corner(i, sides))).z() > 0)) return false;
  return (T * near).norm() < (T * far).norm();
}

}  // namespace

std::optional<std::vector<cv::Point2d>> boxSilhouetteCorners(const Detection& d, const cv::Mat& image, int search) {
  if (d.contour.size() < 4) return std::nullopt;
  std::vector<cv::Point> hull, poly;
  cv::convexHull(d.contour, hull);
  const double perimeter = cv::arcLength(hull, true);
  using Side = std::pair<cv::Point2d, cv::Point2d>;
  std::vector<Side> sides;
  {
    // First the long straight runs of the hull: Douglas-Peucker at 1 px, pieces under 6 % of the perimeter
    // dropped (the region's corners are cut and rounded by the morphology), neighbours within 4 degrees merged.
    std::vector<cv::Point> fine_poly;
    cv::approxPolyDP(hull, fine_poly, 1.0, true);
    std::vector<Side> runs;
    for (std::size_t i = 0; i < fine_poly.size(); ++i) {
      const cv::Point2d a = fine_poly[i], b = fine_poly[(i + 1) % fine_poly.size()];
      if (std::hypot(b.x - a.x, b.y - a.y) >= 0.06 * perimeter) runs.emplace_back(a, b);
    }
    auto angle = [](const Side& r) { return std::atan2(r.second.y - r.first.y, r.second.x - r.first.x); };
    for (const auto& r : runs) {
      if (!sides.empty()) {
        double turn = std::abs(angle(r) - angle(sides.back()));
        turn = std::min(turn, 2 * 3.14159265358979323846 - turn);
        if (turn < 4.0 * 3.14159265358979323846 / 180.0) {
          sides.back().second = r.second;
          continue;
        }
      }
      sides.push_back(r);
    }
    if (sides.size() > 1) {  // the last run may continue the first
      double turn = std::abs(angle(sides.front()) - angle(sides.back()));
      turn = std::min(turn, 2 * 3.14159265358979323846 - turn);
      if (turn < 4.0 * 3.14159265358979323846 / 180.0) {
        sides.front().first = sides.back().first;
        sides.pop_back();
      }
    }
    if (sides.size() != 4 && sides.size() != 6) sides.clear();
  }
  // Otherwise Douglas-Peucker with a growing tolerance, up to the first fit with at most 6 vertices. 6 or 5 are
  // ambiguous: a hexagon (5: a two-face view whose shared-edge corner turns little), or a quadrilateral with
  // rounded corners left. Both are built -- 6 from the fit (or by dropping the least-turning vertices of the last
  // fit with more), 4 by going on -- and the hexagon is kept only when it follows the hull better by more than a
  // pixel.
  std::vector<cv::Point> fine;
  for (double eps = 0.5; eps < 0.1 * perimeter; eps *= 1.15) {
    cv::approxPolyDP(hull, poly, eps, true);
    if (poly.size() <= 6) break;
    fine = poly;
  }
  if ((poly.size() == 5 && fine.size() > 6) || poly.size() == 6) {
    std::vector<cv::Point> six = poly.size() == 6 ? poly : fine, four;
    while (six.size() > 6) {
      std::size_t weakest = 0;
      double smallest = 1e9;
      for (std::size_t i = 0; i < six.size(); ++i) {
        const cv::Point2d a = six[(i + six.size() - 1) % six.size()], b = six[i], c = six[(i + 1) % six.size()];
        const cv::Point2d u = b - a, v = c - b;
        const double turn = std::abs(std::atan2(u.x * v.y - u.y * v.x, u.dot(v)));
        if (turn < smallest) smallest = turn, weakest = i;
      }
      six.erase(six.begin() + long(weakest));
    }
    for (double eps = 0.5; eps < 0.1 * perimeter && four.size() != 4; eps *= 1.15) {
      cv::approxPolyDP(hull, four, eps, true);
      if (four.size() < 4) break;
    }
    // The largest distance from a hull point to the polygon's outline.
    auto deviation = [&](const std::vector<cv::Point>& p) {
      double worst = 0;
      for (const auto& q : hull) worst = std::max(worst, std::abs(cv::pointPolygonTest(p, cv::Point2f(q), true)));
      return worst;
    };
    poly = (four.size() == 4 && deviation(four) <= deviation(six) + 1.0) ? four : six;
  }
  if (sides.empty() && (poly.size() == 4 || poly.size() == 6))
    for (std::size_t i = 0; i < poly.size(); ++i) sides.emplace_back(poly[i], poly[(i + 1) % poly.size()]);
  const std::size_t n = sides.size();
  if (n != 4 && n != 6) return std::nullopt;
  cv::Mat mag;
  if (!image.empty() && search > 0) mag = gradientMagnitude(image);
  // Sub-pixel corners: a robust line through the contour points along each side (away from its ends, where
  // the region's corners are rounded), intersected with its neighbours.
  std::vector<Eigen::Vector3d> lines(n);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2d a = sides[i].first, b = sides[i].second;
    const cv::Point2d ab = b - a;
    const double len = std::hypot(ab.x, ab.y);
    if (len < 4) return std::nullopt;
    const cv::Point2d u = ab / len, nrm(-u.y, u.x);
    std::vector<cv::Point2f> pts;
    for (const auto& q : d.contour) {
      const cv::Point2d r = cv::Point2d(q) - a;
      const double along = r.dot(u), off = r.dot(nrm);
      if (along > 0.15 * len && along < 0.85 * len && std::abs(off) < 3.0) pts.emplace_back(float(q.x), float(q.y));
    }
    Eigen::Vector3d l;
    if (pts.size() >= 4) {
      cv::Vec4f f;
      cv::fitLine(pts, f, cv::DIST_HUBER, 0, 0.01, 0.01);
      if (!mag.empty()) {
        // The region's contour lies a pixel or two inside the object (as for the cylinder's contour lines):
        // each sample moves to the strongest edge within `search` px along the side's normal (sub-pixel).
        const cv::Point2f fn(-f[1], f[0]);
        std::vector<cv::Point2f> moved;
        for (const auto& q : pts) {
          int best = 0;
          float bv = -1;
          for (int o = -search; o <= search; ++o) {
            const float v = sampleBilinear(mag, q + fn * float(o));
            if (v > bv) bv = v, best = o;
          }
          if (best == -search || best == search || bv <= 0) continue;
          const float lo = sampleBilinear(mag, q + fn * float(best - 1)), hi = sampleBilinear(mag, q + fn * float(best + 1));
          const float den = lo - 2 * bv + hi;
          moved.push_back(q + fn * (float(best) + (den < 0 ? 0.5f * (lo - hi) / den : 0.f)));
        }
        if (moved.size() >= pts.size() / 2 && moved.size() >= 4) cv::fitLine(moved, f, cv::DIST_HUBER, 0, 0.01, 0.01);
      }
      l = Eigen::Vector3d(-f[1], f[0], f[1] * f[2] - f[0] * f[3]);
    } else {
      l = Eigen::Vector3d(a.x, a.y, 1).cross(Eigen::Vector3d(b.x, b.y, 1));
    }
    lines[i] = l;
  }
  std::vector<cv::Point2d> corners(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = lines[(i + n - 1) % n].cross(lines[i]);  // side i-1 ends where side i starts
    if (std::abs(p.z()) < 1e-12) return std::nullopt;
    corners[i] = cv::Point2d(p.x() / p.z(), p.y() / p.z());
  }
  return corners;
}

BoxPose monoBoxPose(const std::vector<cv::Point2d>& corners, const Eigen::Matrix3d& K, const Eigen::Vector3d& sides,
                    double max_rms_px) {
  BoxPose out;
  out.corners = int(corners.size());
  if (!(sides.minCoeff() > 0) || !sides.allFinite()) {
    out.reason = "the box sides must be positive";
    return out;
  }
  if (corners.size() != 4 && corners.size() != 6) {
    out.reason = "the silhouette has " + std::to_string(corners.size()) + " corners (a box gives 4 or 6)";
    return out;
  }
  cv::Mat Kcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Kcv.at<double>(r, c) = K(r, c);
  const int n = int(corners.size());
  Solution best;
  auto tryCandidate = [&](const std::vector<cv::Point3d>& object, const Eigen::Vector3d& near, const Eigen::Vector3d& far,
                          int flags) {
    std::vector<cv::Mat> rvecs, tvecs;
    try {
      cv::solvePnPGeneric(object, corners, Kcv, cv::noArray(), rvecs, tvecs, false, cv::SolvePnPMethod(flags));
    } catch (const cv::Exception&) {
      return;
    }
    for (std::size_t k = 0; k < rvecs.size(); ++k) {
      cv::Mat rvec = rvecs[k], tvec = tvecs[k];
      try {
        cv::solvePnPRefineLM(object, corners, Kcv, cv::noArray(), rvec, tvec);
      } catch (const cv::Exception&) {
      }
      if (!cv::checkRange(rvec) || !cv::checkRange(tvec)) continue;
      const Eigen::Isometry3d T = toIsometry(rvec, tvec);
      if (!plausible(T, sides, near, far)) continue;
      const double rms = rmsOf(object, corners, T, K);
      if (rms < best.rms) best = {T, rms};
    }
  };
  std::vector<cv::Point3d> object(static_cast<std::size_t>(n));
  if (n == 6) {
    for (int v = 0; v < 8; ++v) {
      // The six corners around the silhouette when v is the near corner: one edge after another.
      const std::array<int, 6> cycle = {v ^ 1, v ^ 3, v ^ 2, v ^ 6, v ^ 4, v ^ 5};
      for (int shift = 0; shift < 6; ++shift)
        for (int dir : {1, -1}) {
          for (int j = 0; j < 6; ++j) object[std::size_t(j)] = corner(cycle[std::size_t(((shift + dir * j) % 6 + 6) % 6)], sides);
          tryCandidate(object, toEigen(corner(v, sides)), toEigen(corner(v ^ 7, sides)), cv::SOLVEPNP_EPNP);
        }
    }
    // Two faces visible: the hidden corners are the edge (h, h ^ b) at the back, and the shared edge of the two
    // visible faces, opposite it, carries two of the six silhouette corners.
    for (int h = 0; h < 8; ++h)
      for (int b : {1, 2, 4}) {
        if (h & b) continue;  // each edge once
        const int c = b == 1 ? 2 : 1, d = b == 4 ? 2 : 4;
        const std::array<int, 6> cycle = {h ^ b ^ c, h ^ b ^ c ^ d, h ^ b ^ d, h ^ d, h ^ c ^ d, h ^ c};
        const Eigen::Vector3d near = 0.5 * (toEigen(corner(h ^ c ^ d, sides)) + toEigen(corner(h ^ c ^ d ^ b, sides)));
        const Eigen::Vector3d far = 0.5 * (toEigen(corner(h, sides)) + toEigen(corner(h ^ b, sides)));
        for (int shift = 0; shift < 6; ++shift)
          for (int dir : {1, -1}) {
            for (int j = 0; j < 6; ++j) object[std::size_t(j)] = corner(cycle[std::size_t(((shift + dir * j) % 6 + 6) % 6)], sides);
            tryCandidate(object, near, far, cv::SOLVEPNP_EPNP);
          }
      }
  } else {
    // One face square on: the face of axes (p, q) at the near end of axis r; its centre nearer than the box's.
    for (int r = 0; r < 3; ++r) {
      const int p = (r + 1) % 3, q = (r + 2) % 3;
      const std::array<int, 4> bits = {0, 1 << p, (1 << p) | (1 << q), 1 << q};  // around the face
      for (int shift = 0; shift < 4; ++shift)
        for (int dir : {1, -1}) {
          for (int j = 0; j < 4; ++j) object[std::size_t(j)] = corner(bits[std::size_t(((shift + dir * j) % 4 + 4) % 4)], sides);
          Eigen::Vector3d face_centre = Eigen::Vector3d::Zero();
          face_centre[r] = -0.5 * sides[r];
          // IPPE gives both planar solutions but returns NaN for some corner orders (OpenCV 4.6): the iterative
          // solver (homography start) covers those.
          tryCandidate(object, face_centre, Eigen::Vector3d::Zero(), cv::SOLVEPNP_IPPE);
          tryCandidate(object, face_centre, Eigen::Vector3d::Zero(), cv::SOLVEPNP_ITERATIVE);
        }
    }
  }
  if (!std::isfinite(best.rms)) {
    out.reason = "no box pose fits the silhouette seen from outside";
    return out;
  }
  out.T_camera_object = best.T;
  out.distance = best.T.translation().norm();
  out.rms_px = best.rms;
  if (best.rms > max_rms_px) {
    out.reason = "the best box pose reprojects the corners " + std::to_string(best.rms) + " px off (limit " +
                 std::to_string(max_rms_px) + ")";
    return out;
  }
  out.valid = true;
  return out;
}

}  // namespace objrec::underwater
