// Disparity -> organized cloud through Q (cv::reprojectImageTo3D semantics, invalid -> NaN).
#include "objrec/stereo/stereo.hpp"

#include "objrec/error.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace objrec::stereo {

PointCloud disparityToCloud(const cv::Mat1f& disparity, const cv::Matx44d& Q, const cv::Mat& colour,
                            const ReprojectParams& params, const std::string& frame_id) {
  if (disparity.empty()) throw Error(ErrorCode::InvalidInput, "disparityToCloud: the disparity map is empty");
  const bool use_colour = params.colour && !colour.empty();
  if (use_colour && colour.size() != disparity.size())
    throw Error(ErrorCode::InvalidInput, "disparityToCloud: colour image is " + std::to_string(colour.cols) + "x" +
                                             std::to_string(colour.rows) + ", disparity " + std::to_string(disparity.cols) + "x" +
                                             std::to_string(disparity.rows));
  cv::Mat bgr;
  if (use_colour) {
    bgr = colour;
    if (bgr.depth() == CV_16U) bgr.convertTo(bgr, CV_8U, 1.0 / 256);
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    else if (bgr.channels() == 4) cv::cvtColor(bgr, bgr, cv::COLOR_BGRA2BGR);
    if (bgr.type() != CV_8UC3) throw Error(ErrorCode::InvalidInput, "disparityToCloud: colour image must be 8/16-bit grey or BGR");
  }
  PointCloud cloud;
  cloud.width = std::uint32_t(disparity.cols);
  cloud.height = std::uint32_t(disparity.rows);
  cloud.frame_id = frame_id;
  cloud.points.resize(disparity.total());
  if (use_colour) cloud.rgb.resize(disparity.total());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Row-constant parts of Q [u v d 1]^T, evaluated in double like reprojectImageTo3D.
  const double zmin = params.min_depth, zmax = params.max_depth;
  cv::parallel_for_(cv::Range(0, disparity.rows), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const float* d = disparity.ptr<float>(v);
      const cv::Vec3b* c = use_colour ? bgr.ptr<cv::Vec3b>(v) : nullptr;
      const std::size_t base = std::size_t(v) * std::size_t(disparity.cols);
      const double bx = Q(0, 1) * v + Q(0, 3), by = Q(1, 1) * v + Q(1, 3), bz = Q(2, 1) * v + Q(2, 3), bw = Q(3, 1) * v + Q(3, 3);
      for (int u = 0; u < disparity.cols; ++u) {
        Eigen::Vector3f& p = cloud.points[base + std::size_t(u)];
        if (use_colour) cloud.rgb[base + std::size_t(u)] = {c[u][2], c[u][1], c[u][0]};
        const double dd = d[u];
        if (!std::isfinite(dd)) { p.setConstant(nan); continue; }
        const double W = Q(3, 0) * u + Q(3, 2) * dd + bw;
        if (!(W > 0)) { p.setConstant(nan); continue; }
        const double X = (Q(0, 0) * u + Q(0, 2) * dd + bx) / W, Y = (Q(1, 0) * u + Q(1, 2) * dd + by) / W,
                     Z = (Q(2, 0) * u + Q(2, 2) * dd + bz) / W;
        if (!(Z >= zmin && Z <= zmax)) { p.setConstant(nan); continue; }
        p = Eigen::Vector3f(float(X), float(Y), float(Z));
      }
    }
  });
  return cloud;
}

void attachConfidence(PointCloud& cloud, const cv::Mat1f& confidence) {
  if (confidence.empty()) {
    cloud.confidence.clear();
    return;
  }
  if (std::size_t(confidence.cols) != cloud.width || std::size_t(confidence.rows) != cloud.height)
    throw Error(ErrorCode::InvalidInput, "attachConfidence: confidence map is " + std::to_string(confidence.cols) + "x" +
                                             std::to_string(confidence.rows) + ", cloud " + std::to_string(cloud.width) + "x" +
                                             std::to_string(cloud.height));
  cloud.confidence.resize(cloud.points.size());
  for (int v = 0; v < confidence.rows; ++v) {
    const float* c = confidence.ptr<float>(v);
    float* out = cloud.confidence.data() + std::size_t(v) * cloud.width;
    for (int u = 0; u < confidence.cols; ++u) out[u] = std::isfinite(c[u]) ? std::clamp(c[u], 0.f, 1.f) : 0.f;
  }
}

}  // namespace objrec::stereo
