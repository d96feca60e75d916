// Seed 000 section 3.2: ROI_area, ROI_colour and ROI_shape (segmentation by k-means, shape validation by the
// angular histogram of the contour's straight segments, eq. 1-3).
#include "objrec/underwater/underwater.hpp"

#include "check.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <limits>
#include <cmath>
#include <numeric>

namespace objrec::underwater {

const char* toString(Selection s) {
  switch (s) {
    case Selection::Largest: return "largest";
    case Selection::Best: return "best";
    case Selection::All: return "all";
  }
  return "largest";
}

namespace {

constexpr double kPi = 3.14159265358979323846;

double foldPi(double a) {
  a = std::fmod(a, kPi);
  return a < 0 ? a + kPi : a;
}

cv::Mat ellipse(int size) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(size, size)); }

// The 99th percentile of a non-negative CV_32F image (by a 1024-bin histogram of 0..max).
float percentile99(const cv::Mat& m) {
  double lo = 0, hi = 0;
  cv::minMaxLoc(m, &lo, &hi);
  if (hi <= 0) return 1.f;
  std::vector<int> hist(1024, 0);
  for (int y = 0; y < m.rows; ++y) {
    const float* r = m.ptr<float>(y);
    for (int x = 0; x < m.cols; ++x) ++hist[std::min(1023, int(r[x] / hi * 1023.0))];
  }
  const long long target = (long long)(0.99 * double(m.total()));
  long long acc = 0;
  for (int i = 0; i < 1024; ++i) {
    acc += hist[i];
    if (acc >= target) return float(std::max(1e-6, (i + 1) / 1023.0 * hi));
  }
  return float(hi);
}

// The length^2-weighted directions of the segments in the histogram's peak bin (and its neighbours), split
// into the two perpendicular families that eq. 1 folds together; the heavier family first.
std::vector<double> dominantDirections(const std::vector<Segment>& segs, const std::vector<double>& h) {
  if (segs.empty() || h.empty()) return {};
  const int bins = int(h.size());
  const int peak = int(std::max_element(h.begin(), h.end()) - h.begin());
  const double dtheta = kPi / (2.0 * bins);
  const double phi = (peak + 0.5) * dtheta;
  double lmax = 0;
  for (const auto& s : segs) lmax = std::max(lmax, s.length);
  double w[2] = {0, 0}, r[2] = {0, 0};
  for (const auto& s : segs) {
    const double q = (s.angle - phi) / (kPi / 2);
    const long k = std::lround(q);
    const double residual = (q - double(k)) * (kPi / 2);
    if (std::abs(residual) > 1.5 * dtheta) continue;  // not in the peak
    const int g = int(((k % 2) + 2) % 2);
    const double wt = (s.length / lmax) * (s.length / lmax);
    w[g] += wt;
    r[g] += wt * residual;
  }
  std::vector<std::pair<double, double>> fam;
  for (int g = 0; g < 2; ++g)
    if (w[g] > 0) fam.push_back({w[g], foldPi(phi + g * kPi / 2 + r[g] / w[g])});
  std::sort(fam.begin(), fam.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> out;
  for (const auto& f : fam) out.push_back(f.second);
  return out;
}

}  // namespace

cv::Mat roiArea(const cv::Mat& bgr, const RoiAreaParams& p) {
  requireBgr(bgr, "roiArea");
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);  // H 0..179
  const double n = double(bgr.total());
  const int min_sat = int(std::lround(p.min_saturation * 255.0));
  cv::Mat level(bgr.size(), CV_8UC1, cv::Scalar(255));  // 255 = no reliable hue
  for (int y = 0; y < hsv.rows; ++y) {
    const cv::Vec3b* in = hsv.ptr<cv::Vec3b>(y);
    uchar* out = level.ptr<uchar>(y);
    for (int x = 0; x < hsv.cols; ++x)
      if (in[x][1] >= min_sat) out[x] = uchar(std::min(p.hue_levels - 1, in[x][0] * p.hue_levels / 180));
  }
  cv::Mat roi = cv::Mat::zeros(bgr.size(), CV_8UC1);
  for (int l = 0; l < p.hue_levels; ++l) {
    cv::Mat m = level == l;
    if (p.open_size > 0) cv::morphologyEx(m, m, cv::MORPH_OPEN, ellipse(p.open_size));
    if (cv::countNonZero(m) < p.min_pixels * n) continue;
    std::vector<cv::Point> pts, hull;
    cv::findNonZero(m, pts);
    cv::convexHull(pts, hull);
    // Seed: a level whose region covers half the image or more is the background.
    if (cv::contourArea(hull) < p.max_area * n) cv::fillConvexPoly(roi, hull, cv::Scalar(255));
  }
  return roi;
}

cv::Mat roiColour(const cv::Mat& bgr, const RoiColourParams& p) {
  requireBgr(bgr, "roiColour");
  cv::Mat f, hsv;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(f, hsv, cv::COLOR_BGR2HSV);  // float: H in degrees 0..360, S and V 0..1
  cv::Mat out(bgr.size(), CV_8UC1);
  const float t2 = p.threshold * p.threshold;
  for (int y = 0; y < hsv.rows; ++y) {
    const cv::Vec3f* in = hsv.ptr<cv::Vec3f>(y);
    uchar* o = out.ptr<uchar>(y);
    for (int x = 0; x < hsv.cols; ++x) {
      float dh = std::abs(in[x][0] - p.hue);
      dh = std::min(dh, 360.f - dh) / 180.f;  // hue is circular: 0..1 = up to half a turn
      const float ds = in[x][1] - p.saturation, dv = in[x][2] - p.value;
      const float d2 = p.hue_weight * dh * dh + p.sat_weight * ds * ds + p.value_weight * dv * dv;
      o[x] = d2 < t2 ? 255 : 0;
    }
  }
  return out;
}

cv::Mat shapeFeatures(const cv::Mat& bgr, const RoiShapeParams& p) {
  requireBgr(bgr, "shapeFeatures");
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  std::vector<cv::Mat> ch;
  cv::split(hsv, ch);
  cv::Mat gx, gy, g;
  cv::Sobel(ch[2], gx, CV_32F, 1, 0, 3);
  cv::Sobel(ch[2], gy, CV_32F, 0, 1, 3);
  cv::magnitude(gx, gy, g);
  // Scaled by its 99th percentile, not its maximum, so that one specular speck does not flatten the rest.
  g = cv::min(g / percentile99(g), 1.0);
  std::vector<cv::Mat> f(4);
  ch[0].convertTo(f[0], CV_32F, p.weight_hue / 180.0);
  ch[1].convertTo(f[1], CV_32F, p.weight_saturation / 255.0);
  ch[2].convertTo(f[2], CV_32F, p.weight_value / 255.0);
  f[3] = g * p.weight_gradient;
  cv::Mat out;
  cv::merge(f, out);
  return out;
}

cv::Mat kmeansDeterministic(const cv::Mat& samples, int k, int iterations, cv::Mat* centres_out) {
  if (samples.empty() || samples.type() != CV_32FC1)
    throw Error(ErrorCode::InvalidInput, "kmeansDeterministic: needs a non-empty CV_32F sample matrix");
  if (k < 1 || k > samples.rows) throw Error(ErrorCode::InvalidInput, "kmeansDeterministic: k must be 1 .. the number of samples");
  const cv::Mat s = samples.isContinuous() ? samples : samples.clone();
  const int n = s.rows, d = s.cols;
  const float* x = s.ptr<float>(0);
  // Start: rank by feature sum (ties by index), cut into k equal-count groups.
  std::vector<float> sum(n);
  for (int i = 0; i < n; ++i) sum[i] = std::accumulate(x + i * d, x + (i + 1) * d, 0.f);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sum[a] < sum[b]; });
  cv::Mat labels(n, 1, CV_32S);
  int* lab = labels.ptr<int>(0);
  for (int r = 0; r < n; ++r) lab[order[r]] = int((long long)r * k / n);
  std::vector<double> c(std::size_t(k) * d);
  std::vector<int> count(k);
  auto updateCentres = [&] {
    std::fill(c.begin(), c.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
    for (int i = 0; i < n; ++i) {
      ++count[lab[i]];
      for (int j = 0; j < d; ++j) c[std::size_t(lab[i]) * d + j] += x[i * d + j];
    }
    for (int q = 0; q < k; ++q)
      for (int j = 0; j < d; ++j) c[std::size_t(q) * d + j] /= std::max(1, count[q]);
  };
  auto dist2 = [&](int i, int q) {
    double e = 0;
    for (int j = 0; j < d; ++j) {
      const double t = x[i * d + j] - c[std::size_t(q) * d + j];
      e += t * t;
    }
    return e;
  };
  updateCentres();
  for (int it = 0; it < iterations; ++it) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      double bd = dist2(i, 0);
      for (int q = 1; q < k; ++q) {
        const double e = dist2(i, q);
        if (e < bd) bd = e, best = q;
      }
      changed |= best != lab[i];
      lab[i] = best;
    }
    updateCentres();
    for (int q = 0; q < k; ++q) {
      if (count[q] > 0) continue;
      // An emptied cluster restarts at the sample farthest from its centre (first such index).
      int far = 0;
      double fd = -1;
      for (int i = 0; i < n; ++i)
        if (count[lab[i]] > 1) {
          const double e = dist2(i, lab[i]);
          if (e > fd) fd = e, far = i;
        }
      lab[far] = q;
      changed = true;
      updateCentres();
    }
    if (!changed) break;
  }
  if (centres_out) {
    *centres_out = cv::Mat(k, d, CV_32F);
    for (int q = 0; q < k; ++q)
      for (int j = 0; j < d; ++j) centres_out->at<float>(q, j) = float(c[std::size_t(q) * d + j]);
  }
  return labels;
}

std::vector<Segment> contourSegments(const std::vector<cv::Point>& contour, double tolerance, cv::Size size, int margin) {
  std::vector<Segment> out;
  if (contour.size() < 2) return out;
  std::vector<cv::Point> poly;
  cv::approxPolyDP(contour, poly, tolerance, true);
  // A segment along the frame's edge has both ends near the same side (a segment from one side to another,
  // like a pipe crossing the image, is the object's).
  auto onBorder = [&](const cv::Point& a, const cv::Point& b) {
    const int r = size.width - 1 - margin, t = size.height - 1 - margin;
    return (a.x <= margin && b.x <= margin) || (a.y <= margin && b.y <= margin) || (a.x >= r && b.x >= r) || (a.y >= t && b.y >= t);
  };
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const cv::Point a = poly[i], b = poly[(i + 1) % poly.size()];
    if (poly.size() == 2 && i == 1) break;  // a 2-point polygon is one segment
    if (onBorder(a, b)) continue;  // the frame's edge, not the object's
    Segment s;
    s.a = a;
    s.b = b;
    s.length = std::hypot(double(b.x - a.x), double(b.y - a.y));
    if (s.length <= 0) continue;
    s.angle = foldPi(std::atan2(double(b.y - a.y), double(b.x - a.x)));
    out.push_back(s);
  }
  return out;
}

std::vector<double> angularHistogram(const std::vector<Segment>& segments, int bins) {
  std::vector<double> h(std::size_t(std::max(1, bins)), 0.0);
  double lmax = 0;
  for (const auto& s : segments) lmax = std::max(lmax, s.length);
  if (lmax <= 0) return h;
  const double dtheta = kPi / (2.0 * bins);
  for (const auto& s : segments) {
    // Eq. 1: parallel and perpendicular segments share a bin (mod pi/2); the angle here is already >= 0.
    const int bin = std::min(bins - 1, int(std::floor(std::fmod(s.angle + kPi, kPi / 2) / dtheta)));
    const double l = s.length / lmax;
    h[std::size_t(bin)] += l * l;  // eq. 2: short pieces of an over-segmented contour weigh little
  }
  return h;
}

double peakRatio(const std::vector<double>& h) {
  if (h.empty()) return 1.0;
  const double mx = *std::max_element(h.begin(), h.end());
  if (mx <= 0) return 1.0;
  return std::accumulate(h.begin(), h.end(), 0.0) / double(h.size()) / mx;
}

namespace {

// Steps 1-4 of ROI_shape: every candidate region, tested. `result.detections` gets the regions that passed
// every test (before the overlap suppression and the selection rule), `result.rejected` the others.
RoiShapeResult roiShapeCandidates(const cv::Mat& bgr, const RoiShapeParams& p, const cv::Mat& exclusion) {
  requireBgr(bgr, "roiShape");
  if (!exclusion.empty() && (exclusion.type() != CV_8UC1 || exclusion.size() != bgr.size()))
    throw Error(ErrorCode::InvalidInput, "roiShape: the exclusion mask must be 8-bit single-channel and " +
                                             std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) + " like the image");
  RoiShapeResult result;

  // 1. Optional downscale (seed: a low-pass filter that also saves time).
  cv::Mat small = bgr;
  double scale = 1.0;
  if (p.working_width > 0 && bgr.cols > p.working_width) {
    scale = double(p.working_width) / bgr.cols;
    cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  }
  const cv::Size ws = small.size();
  const double n = double(small.total());

  // 2. Per-pixel features f_i = [h_i, s_i, v_i, g_i] and k-means (seed: k = 3), deterministic.
  const cv::Mat feat = shapeFeatures(small, p);
  const cv::Mat samples = feat.reshape(1, int(small.total()));
  result.labels = kmeansDeterministic(samples, p.clusters, p.kmeans_iterations).reshape(1, ws.height);

  cv::Mat white_small;  // pixels bright in every channel: the colour of burnt-in text
  if (p.reject_text) {
    std::vector<cv::Mat> ch;
    cv::split(small, ch);
    white_small = cv::min(cv::min(ch[0], ch[1]), ch[2]) >= p.text_value * 255.0;
  }
  cv::Mat excl_small;
  if (!exclusion.empty()) cv::resize(exclusion, excl_small, ws, 0, 0, cv::INTER_NEAREST);
  const double to_full = 1.0 / scale;
  auto up = [&](cv::Point2f q) { return cv::Point2f(float((q.x + 0.5) * to_full - 0.5), float((q.y + 0.5) * to_full - 0.5)); };

  std::vector<Detection> valid;
  for (int c = 0; c < p.clusters; ++c) {
    // 3. Dilation then erosion against over-segmentation, then connected components of the cluster.
    cv::Mat m = result.labels == c;
    if (p.close_size > 0) cv::morphologyEx(m, m, cv::MORPH_CLOSE, ellipse(p.close_size));
    cv::Mat cc, stats, centroids;
    const int ncc = cv::connectedComponentsWithStats(m, cc, stats, centroids, 8, CV_32S);
    for (int i = 1; i < ncc; ++i) {
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area < p.min_area * n || area > p.max_area * n) continue;  // specks and background
      const cv::Rect bb(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                        stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
      const cv::Mat comp = cc == i;
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(comp(bb).clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, bb.tl());
      if (contours.empty()) continue;
      const auto& contour = *std::max_element(contours.begin(), contours.end(),
                                              [](const auto& a, const auto& b) { return a.size() < b.size(); });
      Detection d;
      d.cluster = c;
      d.area = area * to_full * to_full;

      // 4. Contour -> straight segments, eq. 1-2 histogram, eq. 3 peak test.
      const std::vector<Segment> segs = contourSegments(contour, p.segment_tolerance, ws, p.border_margin);
      d.histogram = angularHistogram(segs, p.histogram_bins);
      d.peak_ratio = peakRatio(d.histogram);
      d.score = 1.0 - d.peak_ratio;
      d.dominant_directions = dominantDirections(segs, d.histogram);
      for (const auto& s : segs) {
        Segment f = s;
        f.a = up(s.a);
        f.b = up(s.b);
        f.length = s.length * to_full;
        d.segments.push_back(f);
      }
      for (const auto& q : contour) {
        const cv::Point2f f = up(q);
        d.contour.push_back(cv::Point(int(std::lround(f.x)), int(std::lround(f.y))));
      }
      d.box = cv::Rect(cv::Point(int(std::floor(bb.x * to_full)), int(std::floor(bb.y * to_full))),
                       cv::Point(int(std::ceil((bb.x + bb.width) * to_full)), int(std::ceil((bb.y + bb.height) * to_full)))) &
              cv::Rect(0, 0, bgr.cols, bgr.rows);

      const int counted = int(std::count_if(segs.begin(), segs.end(), [&](const Segment& s) { return s.length >= p.min_segment_length; }));
      const bool touches = bb.x <= p.border_margin || bb.y <= p.border_margin || bb.x + bb.width >= ws.width - p.border_margin ||
                           bb.y + bb.height >= ws.height - p.border_margin;
      if (counted < p.min_segments) {
        d.reason = "too few segments (" + std::to_string(counted) + ")";
      } else if (!(d.peak_ratio < p.sigma_th)) {
        d.reason = "peak test (eq. 3)";
      } else if (p.reject_border && touches) {
        d.reason = "touches the image border";
      } else if (p.reject_overlay) {
        // A burnt-in text box or letterbox bar: an axis-aligned region that fills its bounding box.
        const cv::RotatedRect r = cv::minAreaRect(contour);
        const double a = std::fmod(std::abs(double(r.angle)), 90.0);
        const bool aligned = std::min(a, 90.0 - a) <= p.overlay_angle;
        if (aligned && area >= p.overlay_fill * double(bb.area())) d.reason = "axis-aligned filled box (overlay)";
      }
      if (d.reason.empty() && p.reject_text) {
        // Burnt-in text and logos are white strokes: the region (grown by 2 px to reach the strokes it rings)
        // is mostly pixels bright in all three channels, which the blue-green water never is.
        cv::Mat grown;
        cv::dilate(comp(bb), grown, ellipse(5));
        const double white = cv::countNonZero(grown & white_small(bb)) / double(std::max(1, cv::countNonZero(grown)));
        if (white >= p.text_share) d.reason = "white strokes (text overlay)";
      }
      if (d.reason.empty() && !excl_small.empty()) {
        const double inside = cv::countNonZero(excl_small & comp) / double(area);
        if (inside >= p.exclusion_overlap) d.reason = "inside the exclusion mask";
      }
      if (!d.reason.empty()) {
        result.rejected.push_back(std::move(d));
        continue;
      }
      d.valid = true;
      // The full-size mask: the component upsampled (linear, then halved) so its edge is not blocky.
      cv::Mat full;
      cv::resize(comp, full, bgr.size(), 0, 0, cv::INTER_LINEAR);
      d.mask = full >= 128;
      d.area = cv::countNonZero(d.mask);
      if (d.area > 0) d.box = cv::boundingRect(d.mask);
      valid.push_back(std::move(d));
    }
  }

  result.detections = std::move(valid);
  return result;
}

}  // namespace

std::vector<Detection> selectRegions(std::vector<Detection> valid, const RoiShapeParams& p, std::vector<Detection>* rejected) {
  // 5. One region per object: the gradient cluster outlines the same object as a ring, so of two validated
  // regions whose boxes overlap by more than suppress_overlap only the larger stays.
  std::stable_sort(valid.begin(), valid.end(), [](const Detection& a, const Detection& b) { return a.area > b.area; });
  std::vector<Detection> kept;
  for (auto& d : valid) {
    const bool dup = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
      const double inter = double((k.box & d.box).area());
      return inter / double(k.box.area() + d.box.area() - inter) > p.suppress_overlap;
    });
    if (dup) {
      d.valid = false;
      d.reason = "overlaps a larger region";
      if (rejected) rejected->push_back(std::move(d));
    } else {
      kept.push_back(std::move(d));
    }
  }
  valid = std::move(kept);

  // 6. Selection rule.
  std::vector<Detection> out;
  if (p.select == Selection::All || valid.size() <= 1) {
    out = std::move(valid);
  } else {
    auto key = [&](const Detection& d) { return p.select == Selection::Largest ? d.area : d.score; };
    auto best = std::max_element(valid.begin(), valid.end(), [&](const Detection& a, const Detection& b) { return key(a) < key(b); });
    out.push_back(std::move(*best));
  }
  return out;
}

RoiShapeResult roiShape(const cv::Mat& bgr, const RoiShapeParams& p, const cv::Mat& exclusion) {
  RoiShapeResult result = roiShapeCandidates(bgr, p, exclusion);
  result.detections = selectRegions(std::move(result.detections), p, &result.rejected);
  return result;
}

std::vector<std::vector<Detection>> roiShapeSweep(const cv::Mat& bgr, const RoiShapeParams& p, const std::vector<double>& sigma_th,
                                                  const cv::Mat& exclusion) {
  // The peak test is the only test that depends on sigma_th, and a region failing it is not tested further: with
  // the test switched off every region that passes the others is kept once, with its peak ratio, and each
  // threshold keeps those below it before the suppression and the selection, as roiShape would.
  RoiShapeParams open = p;
  open.sigma_th = std::numeric_limits<double>::infinity();
  const RoiShapeResult all = roiShapeCandidates(bgr, open, exclusion);
  std::vector<std::vector<Detection>> out;
  out.reserve(sigma_th.size());
  for (double s : sigma_th) {
    std::vector<Detection> passed;
    for (const auto& d : all.detections)
      if (d.peak_ratio < s) passed.push_back(d);
    out.push_back(selectRegions(std::move(passed), p));
  }
  return out;
}

Detection regionFromMask(const cv::Mat& mask, const RoiShapeParams& p) {
  if (mask.empty() || mask.type() != CV_8UC1) throw Error(ErrorCode::InvalidInput, "regionFromMask: the mask must be a non-empty 8-bit single-channel image");
  Detection d;
  d.mask = mask != 0;
  d.area = cv::countNonZero(d.mask);
  if (d.area == 0) {
    d.reason = "empty mask";
    return d;
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(d.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  d.contour = *std::max_element(contours.begin(), contours.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
  const double scale = p.working_width > 0 && mask.cols > p.working_width ? double(mask.cols) / p.working_width : 1.0;
  d.segments = contourSegments(d.contour, p.segment_tolerance * scale, mask.size(), int(std::lround(p.border_margin * scale)));
  d.histogram = angularHistogram(d.segments, p.histogram_bins);
  d.peak_ratio = peakRatio(d.histogram);
  d.score = 1.0 - d.peak_ratio;
  d.dominant_directions = dominantDirections(d.segments, d.histogram);
  d.box = cv::boundingRect(d.mask);
  d.valid = true;
  return d;
}

}  // namespace objrec::underwater
