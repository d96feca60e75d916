#include "image_input.hpp"

#include "objrec/dds/image_convert.hpp"
#include "objrec/error.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "objrec/stereo/stereo_config.hpp"

#include <chrono>
#include <climits>
#include <cstring>
#include <memory>
#include <string>
#include <tuple>

namespace objrec::service {

namespace {

// Everything that determines a pipeline: the two calibrations, byte for byte, and the owner.
std::string pipelineKey(const void* owner, const stereo::CameraInfo& l, const stereo::CameraInfo& r) {
  std::string k(reinterpret_cast<const char*>(&owner), sizeof owner);
  for (const stereo::CameraInfo* c : {&l, &r}) {
    k.append(reinterpret_cast<const char*>(c->K.data()), sizeof(double) * c->K.size());
    k.append(reinterpret_cast<const char*>(c->R.data()), sizeof(double) * c->R.size());
    k.append(reinterpret_cast<const char*>(c->P.data()), sizeof(double) * c->P.size());
    k.append(reinterpret_cast<const char*>(c->D.data()), sizeof(double) * c->D.size());
    k += c->distortion_model + "|" + c->frame_id + "|" + std::to_string(c->width) + "x" + std::to_string(c->height) + "|";
  }
  return k;
}

}  // namespace

ImageInput::ImageInput(stereo::StereoParams params, std::optional<stereo::WorldBox> crop_box)
    : params_(std::move(params)), crop_box_(crop_box) {
  stereo::validateStereoParams(params_);
  // The pipeline would refuse every pair; say so at start-up instead.
  if (params_.roi.from_crop_box && !crop_box_)
    throw Error(ErrorCode::Config, "'stereo.roi.from_crop_box' needs a crop box (recognition.preprocess.crop_enabled)");
  if (params_.roi.from_crop_box && params_.world.source == stereo::WorldSource::None)
    throw Error(ErrorCode::Config, "'stereo.roi.from_crop_box' needs a world frame ('stereo.world.source' marker or fixed)");
}

ImageCloud ImageInput::toCloud(const dds::RecognitionRequestMsg& req) const {
  try {
    return toCloudImpl(req);
  } catch (const Error& e) {
    // A bad calibration in a request is the caller's input, not the service's configuration.
    if (e.code() == ErrorCode::Config) throw Error(ErrorCode::InvalidInput, e.what());
    throw;
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::InvalidInput, std::string("OpenCV refused the request's images: ") + e.what());
  }
}

ImageCloud ImageInput::toCloudImpl(const dds::RecognitionRequestMsg& req) const {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n_images = req.images._buffer ? req.images._length : 0;
  const std::size_t n_infos = req.camera_infos._buffer ? req.camera_infos._length : 0;
  ImageCloud out;
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_STEREO) {
    if (n_images != 2 || n_infos != 2)
      throw Error(ErrorCode::InvalidInput, "a STEREO request needs images = [left, right] and camera_infos = [left, right]; got " +
                                               std::to_string(n_images) + " images and " + std::to_string(n_infos) + " camera_infos");
    const stereo::Image left = stereo::toImage(dds::viewOf(req.images._buffer[0]), "left image");
    const stereo::Image right = stereo::toImage(dds::viewOf(req.images._buffer[1]), "right image");
    stereo::StereoCalibration calib;
    calib.left = dds::fromWire(req.camera_infos._buffer[0]);
    calib.right = dds::fromWire(req.camera_infos._buffer[1]);
    calib.source = "the request's camera_infos";
    // The pipeline computes rectification maps at the calibration's size when it is built, so a camera_info that
    // lies about the size (a tiny image, a 100000 x 100000 camera) would allocate gigabytes before the images are
    // compared with it: compare first.
    for (const auto& [im, info, side] : {std::tuple{&left, &calib.left, "left"}, std::tuple{&right, &calib.right, "right"}})
      if (im->mat.cols != int(info->width) || im->mat.rows != int(info->height) || info->width > INT32_MAX || info->height > INT32_MAX)
        throw Error(ErrorCode::InvalidInput, std::string(side) + " image is " + std::to_string(im->mat.cols) + "x" +
                                                 std::to_string(im->mat.rows) + " but its camera_info is for " +
                                                 std::to_string(info->width) + "x" + std::to_string(info->height));
    // One pipeline per thread for the last rig seen (the rectification maps are the expensive part).
    thread_local std::string key;
    thread_local std::unique_ptr<stereo::StereoPipeline> pipeline;
    const std::string k = pipelineKey(this, calib.left, calib.right);
    if (!pipeline || k != key) {
      pipeline.reset();
      pipeline = std::make_unique<stereo::StereoPipeline>(calib, params_, crop_box_);
      key = k;
    }
    stereo::StereoFrame f = pipeline->process(left, right);
    out.cloud = std::move(f.cloud);
    if (f.world.valid) out.T_world_sensor = f.world.T_world_camera;
  } else if (req.input_kind == objrec_msg_dds__InputKind_Constants_DEPTH) {
    if (n_images < 1 || n_images > 2 || n_infos < 1 || n_infos > 2)
      throw Error(ErrorCode::InvalidInput, "a DEPTH request needs images = [depth (, intensity or colour)] and camera_infos = [depth (, colour)]; got " +
                                               std::to_string(n_images) + " images and " + std::to_string(n_infos) + " camera_infos");
    const stereo::Image depth = stereo::toImage(dds::viewOf(req.images._buffer[0]), "depth image");
    const stereo::Image image = n_images == 2 ? stereo::toImage(dds::viewOf(req.images._buffer[1]), "intensity/colour image") : stereo::Image{};
    stereo::DepthFrame f = stereo::processDepth(depth, image, dds::fromWire(req.camera_infos._buffer[0]), params_);
    out.cloud = std::move(f.cloud);
    if (f.world.valid) out.T_world_sensor = f.world.T_world_camera;
  } else {
    throw Error(ErrorCode::InvalidInput, "input_kind " + std::to_string(req.input_kind) + " is not an image input (STEREO = 1, DEPTH = 2)");
  }
  out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace objrec::service
