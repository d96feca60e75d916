// Photometric refinement of a stereo cylinder (photometric_cylinder.hpp).
#include "objrec/underwater/photometric_cylinder.hpp"

#include "objrec/error.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>

namespace objrec::underwater {

namespace {

using Clock = std::chrono::steady_clock;
using Vec3 = Eigen::Vector3d;
constexpr int kDims = 5;  // axis angles (2), axis offset (2), radius
using Params = std::array<double, kDims>;

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

cv::Mat1f greyFloat(const cv::Mat& img) {
  cv::Mat grey;
  if (img.channels() == 3) cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  else if (img.channels() == 4) cv::cvtColor(img, grey, cv::COLOR_BGRA2GRAY);
  else grey = img;
  cv::Mat1f f;
  grey.convertTo(f, CV_32F, grey.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
  return f;
}

// Gaussian blur, minus the box mean: the texture, without the lamp's and the water's slow gradients.
cv::Mat1f bandPass(const cv::Mat1f& grey, double sigma, int box) {
  cv::Mat1f blurred, mean;
  cv::GaussianBlur(grey, blurred, cv::Size(), sigma, sigma, cv::BORDER_REFLECT);
  cv::boxFilter(blurred, mean, CV_32F, cv::Size(box, box), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  return blurred - mean;
}

// The masked pixels (a regular subsample of at most max_pixels) and their rays (z = 1).
struct Pixels {
  std::vector<int> u, v;
  std::vector<Vec3> ray;
};

Pixels maskedPixels(const cv::Mat& mask, const RectifiedRig& rig, int max_pixels) {
  std::vector<cv::Point> all;
  cv::findNonZero(mask, all);
  const std::size_t step = std::max<std::size_t>(1, (all.size() + std::size_t(max_pixels) - 1) / std::size_t(max_pixels));
  Pixels px;
  for (std::size_t i = 0; i < all.size(); i += step) {
    px.u.push_back(all[i].x);
    px.v.push_back(all[i].y);
    px.ray.emplace_back((all[i].x - rig.cx) / rig.f, (all[i].y - rig.cy) / rig.f, 1.0);
  }
  return px;
}

// Depth z of the first meeting of a ray (z = 1) and the cylinder, or NaN when it misses.
inline double rayDepth(const Vec3& r, const Cylinder& c) {
  const Vec3& a = c.direction;
  const Vec3 w = r - r.dot(a) * a;
  const Vec3 q = -(c.point - c.point.dot(a) * a);
  const double A = w.squaredNorm(), B = 2 * w.dot(q), C = q.squaredNorm() - c.radius * c.radius;
  const double disc = B * B - 4 * A * C;
  if (!(A > 1e-12) || disc < 0) return NAN;
  const double t = (-B - std::sqrt(disc)) / (2 * A);
  return t > 0 ? t : NAN;
}

// The per-pixel differences of the band-passed images where the cylinder predicts the disparity; NaN = a miss.
struct Comparer {
  const Pixels& px;
  const cv::Mat1f& left;
  const cv::Mat1f& right;
  const RectifiedRig& rig;
  double miss_cost = 3;
  const Pixels* contour = nullptr;  // the mask's boundary pixels (off the image border)
  double silhouette_weight = 0;     // of a contour pixel's cost against a masked pixel's
  double px_per_m = 0;              // f / z of the initial axis point: metres at the pipe to pixels
  double silhouette_px = 3;         // the silhouette residuals' scale [px]

  // A contour pixel's silhouette residual [px]: its ray's distance to the axis minus the radius, plus the half
  // pixel by which a boundary pixel's centre lies inside the silhouette on average.
  double silhouette(std::size_t i, const Cylinder& c) const {
    const Vec3& r = contour->ray[i];
    const Vec3 n = r.cross(c.direction);
    const double nn = n.norm();
    if (!(nn > 1e-12)) return NAN;
    return ((std::abs(c.point.dot(n)) / nn - c.radius) * px_per_m + 0.5) / silhouette_px;
  }
  double silhouetteCost(const Cylinder& c) const {
    if (!contour || contour->u.empty() || silhouette_weight <= 0) return 0;
    double sum = 0;
    for (std::size_t i = 0; i < contour->u.size(); ++i) {
      const double e = silhouette(i, c);
      sum += std::isfinite(e) ? std::log1p(e * e) : std::log1p(miss_cost * miss_cost);
    }
    return silhouette_weight * sum;
  }

  double residual(std::size_t i, const Cylinder& c) const {
    const double z = rayDepth(px.ray[i], c);
    if (!std::isfinite(z)) return NAN;
    const double xr = px.u[i] - rig.f * rig.baseline / z;
    if (!(xr >= 0) || xr > right.cols - 2) return NAN;
    const int x0 = int(xr);
    const double t = xr - x0;
    const float* row = right.ptr<float>(px.v[i]);
    return double(left(px.v[i], px.u[i])) - ((1 - t) * row[x0] + t * row[x0 + 1]);
  }

  // The residual and its derivative by the disparity, de/dd = R_x(u - d, v) (gx: the right image's x gradient).
  double residualAndSlope(std::size_t i, double d, const cv::Mat1f& gx, double* slope) const {
    const double xr = px.u[i] - d;
    if (!(xr >= 0) || xr > right.cols - 2) return NAN;
    const int x0 = int(xr);
    const double t = xr - x0;
    const float* row = right.ptr<float>(px.v[i]);
    const float* grow = gx.ptr<float>(px.v[i]);
    *slope = (1 - t) * grow[x0] + t * grow[x0 + 1];
    return double(left(px.v[i], px.u[i])) - ((1 - t) * row[x0] + t * row[x0 + 1]);
  }

  // 1.4826 median |e| over the hits: the residuals' scale at `c`.
  double scale(const Cylinder& c) const {
    std::vector<double> a;
    for (std::size_t i = 0; i < px.u.size(); ++i)
      if (const double e = residual(i, c); std::isfinite(e)) a.push_back(std::abs(e));
    if (a.empty()) return 1.0;
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    return std::max(0.5, 1.4826 * a[a.size() / 2]);
  }

  // Mean of log(1 + (e / s)^2), a miss as e = miss_cost s.
  double cost(const Cylinder& c, double s, double* hit_share = nullptr) const {
    const double miss = std::log1p(miss_cost * miss_cost);
    double sum = 0;
    std::size_t hits = 0;
    for (std::size_t i = 0; i < px.u.size(); ++i) {
      const double e = residual(i, c);
      if (std::isfinite(e)) {
        sum += std::log1p((e / s) * (e / s));
        ++hits;
      } else {
        sum += miss;
      }
    }
    if (hit_share) *hit_share = px.u.empty() ? 0 : double(hits) / double(px.u.size());
    return px.u.empty() ? 0 : (sum + silhouetteCost(c)) / double(px.u.size());
  }
};

// The cylinder at x: `base` turned by two small angles about e1, e2, its axis moved along e1, e2, radius + x[4].
struct Chart {
  Cylinder base;
  Vec3 e1, e2;
  explicit Chart(const Cylinder& c) : base(c) {
    const Vec3 d = c.direction.normalized();
    e1 = (std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(d).normalized();
    e2 = d.cross(e1).normalized();
    base.direction = d;
  }
  Cylinder at(const Params& x) const {
    Cylinder c;
    c.direction = (base.direction + x[0] * e1 + x[1] * e2).normalized();
    c.point = base.point + x[2] * e1 + x[3] * e2;
    c.radius = base.radius + x[4];
    return c;
  }
};

// Levenberg-Marquardt on the Cauchy-weighted residuals (iteratively reweighted): J_ik = R_x dd_i/dx_k, dd/dx by
// central differences of the ray-cylinder depth; a step is kept when the robust cost (misses included) falls.
Params levenbergMarquardt(const Comparer& cmp, const Chart& chart, const cv::Mat1f& gx, Params x, double s, int iterations,
                          int& evaluations) {
  const Params h{1e-4, 1e-4, 1e-5, 1e-5, 1e-5};
  const RectifiedRig& rig = cmp.rig;
  const double fb = rig.f * rig.baseline;
  double lambda = 1e-3;
  double current = cmp.cost(chart.at(x), s);
  ++evaluations;
  for (int it = 0; it < iterations; ++it) {
    const Cylinder c = chart.at(x);
    std::array<Cylinder, 2 * kDims> moved;
    for (int k = 0; k < kDims; ++k) {
      Params a = x, b = x;
      a[k] += h[k];
      b[k] -= h[k];
      moved[2 * k] = chart.at(a);
      moved[2 * k + 1] = chart.at(b);
    }
    Eigen::Matrix<double, kDims, kDims> H = Eigen::Matrix<double, kDims, kDims>::Zero();
    Eigen::Matrix<double, kDims, 1> g = Eigen::Matrix<double, kDims, 1>::Zero();
    for (std::size_t i = 0; i < cmp.px.u.size(); ++i) {
      const double z = rayDepth(cmp.px.ray[i], c);
      if (!std::isfinite(z)) continue;
      double slope = 0;
      const double e = cmp.residualAndSlope(i, fb / z, gx, &slope);
      if (!std::isfinite(e)) continue;
      Eigen::Matrix<double, kDims, 1> J;
      bool ok = true;
      for (int k = 0; k < kDims && ok; ++k) {
        const double za = rayDepth(cmp.px.ray[i], moved[2 * k]), zb = rayDepth(cmp.px.ray[i], moved[2 * k + 1]);
        ok = std::isfinite(za) && std::isfinite(zb);
        if (ok) J(k) = slope * (fb / za - fb / zb) / (2 * h[k]);  // e = L - R(u - d): de/dd = R_x
      }
      if (!ok) continue;
      const double w = 1.0 / (1.0 + (e / s) * (e / s));  // Cauchy
      H += w * J * J.transpose();
      g += w * J * e;
    }
    // The silhouette residuals [px] (scale 1 px) of the contour pixels, weighted against the photometric ones.
    if (cmp.contour && cmp.silhouette_weight > 0)
      for (std::size_t i = 0; i < cmp.contour->u.size(); ++i) {
        const double e = cmp.silhouette(i, c);
        if (!std::isfinite(e)) continue;
        Eigen::Matrix<double, kDims, 1> J;
        for (int k = 0; k < kDims; ++k) J(k) = (cmp.silhouette(i, moved[2 * k]) - cmp.silhouette(i, moved[2 * k + 1])) / (2 * h[k]);
        if (!J.allFinite()) continue;
        const double w = cmp.silhouette_weight / (1.0 + e * e);
        H += w * J * J.transpose();
        g += w * J * e;
      }
    ++evaluations;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, kDims, kDims> A = H;
      A.diagonal() *= 1 + lambda;
      const Eigen::Matrix<double, kDims, 1> step = A.ldlt().solve(-g);
      if (!step.allFinite()) break;
      Params y = x;
      for (int k = 0; k < kDims; ++k) y[k] += step(k);
      const Cylinder cy = chart.at(y);
      const double next = (cy.radius > 0) ? cmp.cost(cy, s) : 1e9;
      ++evaluations;
      if (next < current) {
        x = y;
        improved = (current - next) > 1e-7;
        current = next;
        lambda = std::max(1e-7, lambda / 3);
        if (!improved) return x;
      } else {
        lambda *= 4;
      }
    }
    if (!improved) break;
  }
  return x;
}

}  // namespace

RectifiedRig rigFromQ(const cv::Matx44d& Q) {
  RectifiedRig r;
  r.f = Q(2, 3);
  r.cx = -Q(0, 3);
  r.cy = -Q(1, 3);
  r.baseline = Q(3, 2) != 0 ? 1.0 / std::abs(Q(3, 2)) : 0.0;
  if (!(std::isfinite(r.f) && r.f > 0 && std::isfinite(r.baseline) && r.baseline > 0))
    throw Error(ErrorCode::InvalidInput, "the stereo Q matrix has no positive focal length and baseline");
  return r;
}

PhotometricRefinement refineCylinderPhotometric(const cv::Mat& left, const cv::Mat& right, const cv::Mat& mask, const RectifiedRig& rig,
                                                const Cylinder& initial, const StereoCylinderParams& p, const CylinderFitParams& fit) {
  const auto t0 = Clock::now();
  if (left.empty() || right.empty() || left.size() != right.size())
    throw Error(ErrorCode::InvalidInput, "photometric refinement: the left image is " + sizeText(left.size()) + ", the right " +
                                             sizeText(right.size()) + " (two non-empty images of one size needed)");
  if (mask.size() != left.size() || mask.type() != CV_8UC1)
    throw Error(ErrorCode::InvalidInput, "photometric refinement: the mask is " + sizeText(mask.size()) + " (8-bit, one channel needed), the images " +
                                             sizeText(left.size()));
  if (!(rig.f > 0 && rig.baseline > 0))
    throw Error(ErrorCode::InvalidInput, "photometric refinement: the rig needs a positive focal length and baseline");
  PhotometricRefinement r;
  r.cylinder = initial;
  Pixels px;
  {
    // The masked pixels the right camera sees at the initial cylinder (a pipe running out of the left image's
    // left side has no match there).
    const Pixels all = maskedPixels(mask, rig, p.refine_max_pixels);
    for (std::size_t i = 0; i < all.u.size(); ++i) {
      const double z = rayDepth(all.ray[i], initial);
      const double xr = std::isfinite(z) ? all.u[i] - rig.f * rig.baseline / z : all.u[i];
      if (!(xr >= 0 && xr <= left.cols - 2)) continue;
      px.u.push_back(all.u[i]);
      px.v.push_back(all.v[i]);
      px.ray.push_back(all.ray[i]);
    }
  }
  r.pixels = px.u.size();
  if (px.u.size() < 100) {
    r.reason = "the mask has " + std::to_string(px.u.size()) + " pixels (100 needed)";
    return r;
  }
  // The mask's boundary (off the image border): where the rays graze the cylinder.
  cv::Mat inner, boundary;
  cv::erode(mask, inner, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  boundary = (mask != 0) & (inner == 0);
  boundary(cv::Rect(0, 0, mask.cols, 1)) = 0;
  boundary(cv::Rect(0, mask.rows - 1, mask.cols, 1)) = 0;
  boundary(cv::Rect(0, 0, 1, mask.rows)) = 0;
  boundary(cv::Rect(mask.cols - 1, 0, 1, mask.rows)) = 0;
  const Pixels contour = maskedPixels(boundary, rig, std::max(1, p.refine_max_pixels / 4));
  const double px_per_m = rig.f / std::max(0.05, initial.point.z());
  const cv::Mat1f gl = greyFloat(left), gr = greyFloat(right);
  // Two starts: the fit, and the fit grown by refine_start_offset with its axis moved as far away from the camera
  // (the front surface stays). The fine pass from below can stall where the mask's edge pixels are misses; from
  // above it came back to the true radius on the tune set. The lower cost at the fine blur wins.
  std::vector<Cylinder> starts{initial};
  if (p.refine_start_offset > 0) {
    Cylinder grown = initial;
    const Vec3 d = initial.direction.normalized();
    Vec3 away = initial.point - d * d.dot(initial.point);  // from the camera centre to the axis, normal to it
    if (away.norm() > 1e-9) away.normalize();
    grown.radius += p.refine_start_offset;
    grown.point += p.refine_start_offset * away;
    starts.push_back(grown);
  }
  const cv::Mat1f fine_l = bandPass(gl, p.refine_sigma_px, p.refine_highpass_px), fine_r = bandPass(gr, p.refine_sigma_px, p.refine_highpass_px);
  const Comparer fine{px, fine_l, fine_r, rig, p.refine_miss_cost, &contour, p.refine_silhouette_weight, px_per_m, p.refine_silhouette_px};
  const double scale = fine.scale(initial);
  const cv::Mat1f coarse_l = bandPass(gl, 2 * p.refine_sigma_px, p.refine_highpass_px),
                  coarse_r = bandPass(gr, 2 * p.refine_sigma_px, p.refine_highpass_px);
  Cylinder refined = initial;
  double best_cost = INFINITY;
  for (const Cylinder& start : starts) {
    const Chart chart(start);
    Params x{};
    for (int pass = 0; pass < 2; ++pass) {  // coarse, then fine
      const cv::Mat1f& bl = pass == 0 ? coarse_l : fine_l;
      const cv::Mat1f& br = pass == 0 ? coarse_r : fine_r;
      const Comparer cmp{px, bl, br, rig, p.refine_miss_cost, &contour, p.refine_silhouette_weight, px_per_m, p.refine_silhouette_px};
      const double s = cmp.scale(chart.at(x));
      cv::Mat1f gx;
      cv::Sobel(br, gx, CV_32F, 1, 0, 1, 0.5);  // central difference
      x = levenbergMarquardt(cmp, chart, gx, x, s, p.refine_iterations, r.evaluations);
    }
    const double c = fine.cost(chart.at(x), scale);
    if (c < best_cost) best_cost = c, refined = chart.at(x);
  }
  r.cost_before = fine.cost(initial, scale);
  r.cost_after = fine.cost(refined, scale, &r.hit_share);
  r.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const double moved_axis = axisOffset(refined, initial, initial.point);
  if (!(refined.radius >= fit.radius_min && refined.radius <= fit.radius_max)) {
    r.reason = "the refined radius left the radius limits";
  } else if (std::abs(refined.radius - initial.radius) > p.refine_max_change || moved_axis > p.refine_max_change) {
    r.reason = "the refinement moved the radius by " + std::to_string(refined.radius - initial.radius) + " m and the axis by " +
               std::to_string(moved_axis) + " m (refine_max_change " + std::to_string(p.refine_max_change) + " m)";
  } else if (!(r.cost_after <= r.cost_before)) {
    r.reason = "the refinement did not lower the cost";
  } else {
    r.valid = true;
    r.cylinder = refined;
    // The reported axis point: the initial one moved onto the refined axis; the direction away from the camera.
    const Vec3 d = refined.direction.normalized();
    r.cylinder.point = refined.point + d * d.dot(initial.point - refined.point);
    if (r.cylinder.point.dot(d) < 0) r.cylinder.direction = -d;
  }
  return r;
}

}  // namespace objrec::underwater
