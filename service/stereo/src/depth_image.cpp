// Depth image -> organized cloud (depth_image_proc's point_cloud_xyz / xyzrgb / xyzi, in one function).
#include "objrec/stereo/depth_image.hpp"

#include "objrec/error.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

namespace objrec::stereo {

PointCloud depthToCloud(const Image& depth_in, const CameraInfo& info, const Image& image_in, const DepthImageParams& params) {
  if (depth_in.empty()) throw Error(ErrorCode::InvalidInput, "depth image is empty");
  if (depth_in.encoding != Encoding::Depth16U && depth_in.encoding != Encoding::Depth32F)
    throw Error(ErrorCode::InvalidInput, std::string("depth image must be 16UC1 (mm) or 32FC1 (m), not ") + toString(depth_in.encoding));
  if (depth_in.mat.type() != cvType(depth_in.encoding))
    throw Error(ErrorCode::InvalidInput, std::string("depth image data does not match its encoding ") + toString(depth_in.encoding));
  validateCameraInfo(info, "depth camera_info");
  if (depth_in.mat.cols != int(info.width) || depth_in.mat.rows != int(info.height))
    throw Error(ErrorCode::InvalidInput, "depth image is " + std::to_string(depth_in.mat.cols) + "x" + std::to_string(depth_in.mat.rows) +
                                             " but its camera_info is for " + std::to_string(info.width) + "x" + std::to_string(info.height));
  const bool has_image = !image_in.empty();
  if (has_image && image_in.size() != depth_in.size())
    throw Error(ErrorCode::InvalidInput, "intensity/colour image is " + std::to_string(image_in.mat.cols) + "x" +
                                             std::to_string(image_in.mat.rows) + " but the depth image is " +
                                             std::to_string(depth_in.mat.cols) + "x" + std::to_string(depth_in.mat.rows));
  if (has_image && (image_in.encoding == Encoding::Depth16U || image_in.encoding == Encoding::Depth32F))
    throw Error(ErrorCode::InvalidInput, "the image given with a depth image must be intensity or colour, not depth");

  // Step 1: metres as float, invalid as NaN.
  cv::Mat1f z;
  if (depth_in.encoding == Encoding::Depth16U) depth_in.mat.convertTo(z, CV_32F, params.depth_unit_16u);
  else z = depth_in.mat.clone();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < z.rows; ++r) {
    float* p = z.ptr<float>(r);
    for (int c = 0; c < z.cols; ++c)
      if (!(std::isfinite(p[c]) && p[c] > 0 && p[c] >= params.min_depth && p[c] <= params.max_depth)) p[c] = nan;
  }
  cv::Mat img = has_image ? image_in.mat : cv::Mat();
  // Step 2 (optional): undistort to the rectified camera (nearest neighbour: never blend two surfaces' depths).
  if (params.undistort && !(info.undistorted() && cv::norm(info.Rmat() - cv::Matx33d::eye()) < 1e-12)) {
    cv::Mat m1, m2;
    cv::initUndistortRectifyMap(cv::Mat(info.Kmat()), info.Dmat(), cv::Mat(info.Rmat()), cv::Mat(info.rectifiedK()), z.size(),
                                CV_32FC1, m1, m2);
    cv::Mat1f zr;
    cv::remap(z, zr, m1, m2, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(nan));
    z = zr;
    if (has_image) {
      cv::Mat ir;
      cv::remap(img, ir, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      img = ir;
    }
  }
  // Step 3: back-project through the (rectified) intrinsics.
  const cv::Matx33d K = info.rectifiedK();
  const float fx = float(K(0, 0)), fy = float(K(1, 1)), cx = float(K(0, 2)), cy = float(K(1, 2));
  PointCloud cloud;
  cloud.width = std::uint32_t(z.cols);
  cloud.height = std::uint32_t(z.rows);
  cloud.frame_id = info.frame_id.empty() ? "camera" : info.frame_id;
  cloud.points.resize(z.total());
  const Encoding enc = has_image ? image_in.encoding : Encoding::Mono8;
  const bool colour = has_image && enc != Encoding::Mono8 && enc != Encoding::Mono16;
  if (colour) cloud.rgb.resize(z.total());
  else if (has_image) cloud.intensity.resize(z.total());
  for (int v = 0; v < z.rows; ++v) {
    const float* zp = z.ptr<float>(v);
    const std::size_t base = std::size_t(v) * std::size_t(z.cols);
    for (int u = 0; u < z.cols; ++u) {
      const float d = zp[u];
      cloud.points[base + std::size_t(u)] = std::isfinite(d) ? Eigen::Vector3f((float(u) - cx) * d / fx, (float(v) - cy) * d / fy, d)
                                                             : Eigen::Vector3f::Constant(nan);
    }
    if (!has_image) continue;
    for (int u = 0; u < z.cols; ++u) {
      const std::size_t i = base + std::size_t(u);
      switch (enc) {
        case Encoding::Mono8: cloud.intensity[i] = float(img.at<std::uint8_t>(v, u)); break;
        case Encoding::Mono16: cloud.intensity[i] = float(img.at<std::uint16_t>(v, u)); break;
        case Encoding::Rgb8: { const auto& p = img.at<cv::Vec3b>(v, u); cloud.rgb[i] = {p[0], p[1], p[2]}; break; }
        case Encoding::Bgr8: { const auto& p = img.at<cv::Vec3b>(v, u); cloud.rgb[i] = {p[2], p[1], p[0]}; break; }
        case Encoding::Rgba8: { const auto& p = img.at<cv::Vec4b>(v, u); cloud.rgb[i] = {p[0], p[1], p[2]}; break; }
        case Encoding::Bgra8: { const auto& p = img.at<cv::Vec4b>(v, u); cloud.rgb[i] = {p[2], p[1], p[0]}; break; }
        default: break;
      }
    }
  }
  return cloud;
}

}  // namespace objrec::stereo
