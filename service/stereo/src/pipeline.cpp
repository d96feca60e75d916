// The image front end: stereo pair or depth image -> organized cloud + world frame.
#include "objrec/stereo/pipeline.hpp"

#include "objrec/error.hpp"
#include "objrec/stereo/depth_image.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <chrono>

namespace objrec::stereo {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

void checkIntensity(const Image& img, const char* which) {
  if (img.empty()) throw Error(ErrorCode::InvalidInput, std::string(which) + " image is empty");
  if (img.encoding == Encoding::Depth16U || img.encoding == Encoding::Depth32F)
    throw Error(ErrorCode::InvalidInput, std::string(which) + " image has the depth encoding " + toString(img.encoding) +
                                             "; a stereo pair needs mono or colour images");
  if (img.mat.type() != cvType(img.encoding))
    throw Error(ErrorCode::InvalidInput, std::string(which) + " image data does not match its encoding " + toString(img.encoding));
}
}  // namespace

StereoPipeline::StereoPipeline(const StereoCalibration& calib, const StereoParams& params, std::optional<WorldBox> crop_box)
    : params_(params), rectifier_(calib), matcher_(params.matcher, params.post, params.matcher.algorithm == MatcherKind::Fast ? params.fast : params.accurate), crop_box_(crop_box) {
  validateStereoParams(params_);
  if (params_.roi.from_crop_box && !crop_box_)
    throw Error(ErrorCode::Config, "'stereo.roi.from_crop_box' needs a crop box (recognition.preprocess.crop_min/max)");
  if (params_.roi.from_crop_box && params_.world.source == WorldSource::None)
    throw Error(ErrorCode::Config, "'stereo.roi.from_crop_box' needs a world frame ('stereo.world.source' marker or fixed)");
}

StereoPipeline::~StereoPipeline() = default;

StereoFrame StereoPipeline::process(const Image& left, const Image& right) {
  const auto t_start = Clock::now();
  checkIntensity(left, "left");
  checkIntensity(right, "right");
  if (left.size() != right.size())
    throw Error(ErrorCode::InvalidInput, "left image is " + std::to_string(left.mat.cols) + "x" + std::to_string(left.mat.rows) +
                                             " but right image is " + std::to_string(right.mat.cols) + "x" + std::to_string(right.mat.rows));
  if ((left.encoding == Encoding::Mono8 || left.encoding == Encoding::Mono16) != (right.encoding == Encoding::Mono8 || right.encoding == Encoding::Mono16))
    throw Error(ErrorCode::InvalidInput, std::string("left image is ") + toString(left.encoding) + " but right image is " +
                                             toString(right.encoding) + ": a stereo pair must be both grey or both colour");
  StereoFrame f;
  // Step 1: rectify both images with the camera_info maps (stereo_image_proc's image_proc step). BGR colour
  // (the OpenCV order) is kept for the cloud's colours and the WLS guide.
  auto t0 = Clock::now();
  const cv::Mat l = left.encoding == Encoding::Mono8 || left.encoding == Encoding::Mono16 ? left.mat : toBgr8(left);
  const cv::Mat r = right.encoding == Encoding::Mono8 || right.encoding == Encoding::Mono16 ? right.mat : toBgr8(right);
  f.left_rectified = rectifier_.rectify(l, false);
  const cv::Mat right_rect = rectifier_.rectify(r, true);
  f.times.rectify_ms = msSince(t0);

  // Step 2: the world frame from the marker in the rectified left image (paper 003 section III), or fixed.
  t0 = Clock::now();
  f.world = resolveWorldFrame(f.left_rectified, rectifier_.leftK(), cv::Mat(), params_.world);
  f.times.world_ms = msSince(t0);

  // Step 3: the ROI: configured, or the world crop box projected into the image.
  cv::Rect roi;
  const cv::Size size = f.left_rectified.size();
  if (params_.roi.from_crop_box) {
    if (f.world.valid) roi = projectBoxToImage(crop_box_->min, crop_box_->max, f.world.T_world_camera, rectifier_.leftK(), size, params_.roi.margin);
    if (f.world.valid && roi.empty()) roi = cv::Rect(0, 0, 1, 1);  // the box is out of view: nothing to match
  } else if (params_.roi.enabled) {
    const auto& p = params_.roi;
    roi = cv::Rect(p.x, p.y, p.width > 0 ? p.width : size.width - p.x, p.height > 0 ? p.height : size.height - p.y);
    if (roi.width <= 0 || roi.height <= 0 || (roi & cv::Rect(0, 0, size.width, size.height)) != roi)
      throw Error(ErrorCode::InvalidInput, "'stereo.roi' " + std::to_string(p.x) + "," + std::to_string(p.y) + " " + std::to_string(roi.width) +
                                               "x" + std::to_string(roi.height) + " does not fit the " + std::to_string(size.width) +
                                               "x" + std::to_string(size.height) + " image");
  }

  // Step 4: dense matching and post-filtering.
  f.disparity = matcher_.compute(f.left_rectified, right_rect, roi);
  f.times.match_ms = f.disparity.match_ms;
  f.times.post_ms = f.disparity.post_ms;

  // Step 5: reprojection through Q into the left rectified camera frame.
  t0 = Clock::now();
  const std::string frame = rectifier_.calibration().left.frame_id.empty() ? "left_rectified" : rectifier_.calibration().left.frame_id;
  f.cloud = disparityToCloud(f.disparity.value, rectifier_.Q(), f.left_rectified, params_.reproject, frame);
  attachConfidence(f.cloud, f.disparity.confidence);
  f.times.reproject_ms = msSince(t0);
  f.times.total_ms = msSince(t_start);
  return f;
}

DepthFrame processDepth(const Image& depth, const Image& image, const CameraInfo& info, const StereoParams& params) {
  const auto t_start = Clock::now();
  validateStereoParams(params);
  DepthFrame f;
  f.cloud = depthToCloud(depth, info, image, params.depth);
  f.times.reproject_ms = msSince(t_start);
  const auto t0 = Clock::now();
  if (params.world.source == WorldSource::Marker && image.empty())
    throw Error(ErrorCode::InvalidInput, "world frame from a marker needs the intensity or colour image next to the depth image");
  cv::Mat K(info.Kmat()), D = info.Dmat();
  cv::Mat img;
  if (!image.empty()) img = image.encoding == Encoding::Mono8 ? image.mat : (image.encoding == Encoding::Mono16 ? toGray8(image) : toBgr8(image));
  if (params.depth.undistort) {  // the cloud is in the rectified camera: look for the marker there too
    f.world = resolveWorldFrame(img, info.Kmat(), D, params.world);
    if (f.world.valid && params.world.source == WorldSource::Marker) {
      // The marker pose came out in the raw camera frame; the rectified frame is R * raw.
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(r, c) = info.R[std::size_t(r * 3 + c)];
      Eigen::Isometry3d T_rect_raw = Eigen::Isometry3d::Identity();
      T_rect_raw.linear() = R;
      f.world.T_world_camera = f.world.T_world_camera * T_rect_raw.inverse();
    }
  } else {
    f.world = resolveWorldFrame(img, info.rectifiedK(), cv::Mat(), params.world);
  }
  f.times.world_ms = msSince(t0);
  f.times.total_ms = msSince(t_start);
  return f;
}

StereoCalibration loadCalibrationFiles(const std::string& calib, const std::string& right_calib) {
  if (right_calib.empty()) return loadStereoCalibration(calib);
  return loadStereoCalibration(calib, right_calib);
}

StereoFrame processStereoFiles(const std::string& left_path, const std::string& right_path, const StereoCalibration& calib,
                               const StereoParams& params, std::optional<WorldBox> crop_box) {
  const Image left = readImage(left_path), right = readImage(right_path);
  if (left.encoding == Encoding::Depth32F || right.encoding == Encoding::Depth32F)
    throw Error(ErrorCode::InvalidInput, "'" + (left.encoding == Encoding::Depth32F ? left_path : right_path) + "' is a float image, not a camera image");
  StereoPipeline pipeline(calib, params, crop_box);
  try {
    return pipeline.process(left, right);
  } catch (const Error& e) {
    throw Error(e.code(), std::string(e.what()) + " (" + left_path + ", " + right_path + ")");
  }
}

DepthFrame processDepthFiles(const std::string& depth_path, const std::string& image_path, const std::string& camera_info_path,
                             const StereoParams& params) {
  const Image depth = readImage(depth_path, true);
  if (depth.encoding != Encoding::Depth16U && depth.encoding != Encoding::Depth32F)
    throw Error(ErrorCode::InvalidInput, "depth image '" + depth_path + "' is " + toString(depth.encoding) +
                                             "; it must be 16-bit grey (mm) or 32-bit float (m)");
  const Image image = image_path.empty() ? Image{} : readImage(image_path);
  const CameraInfo info = loadCameraInfo(camera_info_path);
  return processDepth(depth, image, info, params);
}

ImageCloud cloudFromFiles(const ImageFiles& in, const StereoParams& params, std::optional<WorldBox> crop_box) {
  const bool depth = !in.depth.empty() || !in.camera_info.empty() || !in.image.empty();
  if (in.stereo() && depth)
    throw Error(ErrorCode::InvalidInput, "give either a stereo pair (--left, --right, --calib) or a depth image (--depth, --camera-info), not both");
  ImageCloud out;
  if (in.stereo()) {
    if (in.left.empty() || in.right.empty()) throw Error(ErrorCode::InvalidInput, "a stereo pair needs both --left and --right");
    if (in.calib.empty()) throw Error(ErrorCode::InvalidInput, "a stereo pair needs --calib (calib.txt or camera_info YAML)");
    StereoFrame f = processStereoFiles(in.left, in.right, loadCalibrationFiles(in.calib, in.right_calib), params, crop_box);
    out.cloud = std::move(f.cloud);
    out.world = f.world;
    out.times = f.times;
    out.stereo = true;
    return out;
  }
  if (in.depth.empty()) throw Error(ErrorCode::InvalidInput, "no image input: give --left/--right/--calib or --depth/--camera-info");
  if (in.camera_info.empty()) throw Error(ErrorCode::InvalidInput, "a depth image needs --camera-info (camera_info YAML)");
  DepthFrame f = processDepthFiles(in.depth, in.image, in.camera_info, params);
  out.cloud = std::move(f.cloud);
  out.world = f.world;
  out.times = f.times;
  return out;
}

}  // namespace objrec::stereo
