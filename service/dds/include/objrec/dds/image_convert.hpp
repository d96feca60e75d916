// Conversions between objrec_stereo's images / camera calibrations and the ROS 2 wire types sensor_msgs/Image and
// sensor_msgs/CameraInfo (idl/ros2), for stereo and depth requests: the service reads them, the client library
// writes them. Apart from convert.hpp so that objrec_dds itself needs no OpenCV (target objrec_dds_images).
#pragma once

#include "objrec/dds/convert.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"
#include "objrec/underwater/image_recognition.hpp"

#include <Eigen/Core>

#include <string>

namespace objrec::dds {

using ImageMsg = sensor_msgs_msg_dds__Image_;
using CameraInfoMsg = sensor_msgs_msg_dds__CameraInfo_;

/// The non-owning view of a received image (stereo::toImage validates it and names the problem).
stereo::ImageView viewOf(const ImageMsg& msg);
/// A received camera_info, frame_id from its header. Not validated here: the stereo code does it, naming the field.
stereo::CameraInfo fromWire(const CameraInfoMsg& msg);

/// Fills `out` from `image` (encoding from image.encoding). A continuous image's pixels are borrowed (keep it
/// alive until the write), any other is copied into `arena`. Error(InvalidInput) for an empty image.
void fillImage(ImageMsg& out, const stereo::Image& image, const HeaderMsg& header, Arena& arena);
/// Fills `out` from `info` (D into `arena`; header.frame_id as given).
void fillCameraInfo(CameraInfoMsg& out, const stereo::CameraInfo& info, const HeaderMsg& header, Arena& arena);

// ---- one colour image: IMAGE requests, the left image of STEREO requests, ROS 2 /objrec/image ------------------

/// An 8-bit BGR copy of a received image (mono8, mono16, rgb8, bgr8, rgba8, bgra8). Error(InvalidInput) naming
/// `what` for an empty, truncated (data shorter than height x step) or unknown-encoding image.
cv::Mat colourImageOf(const ImageMsg& msg, const std::string& what);
/// The camera matrix [px] of a received camera_info for an image of `image_size`: validated as the stereo code does
/// (naming the field), Error(InvalidInput) "camera_info WHAT is for WxH images, IMAGE_WHAT is wxh" for another size.
Eigen::Matrix3d cameraMatrixOf(const CameraInfoMsg& msg, cv::Size image_size, const std::string& what,
                               const std::string& image_what);

/// The detections, poses and times of `r` into `out`; ids, header, kind, status, message, catalogue version,
/// queue and service times are the caller's.
void fillImageResult(ImageResultMsg& out, const underwater::ImageRecognition& r, Arena& arena);
/// What a result carries. Error(InvalidInput) for an unknown detector or shape name.
underwater::ImageRecognition fromWire(const ImageResultMsg& msg);

/// vision_msgs/Detection2DArray for ROS 2: `header` copied into the array and every detection; per detection one
/// hypothesis, class_id = the first primitive whose mono pose is valid (its pose = T_camera_object) or "unknown"
/// (identity pose), score = the detection's; bbox centre = the inclusive box's centre in pixel-centre coordinates
/// ((x0 + x1) / 2, (y0 + y1) / 2), size = x1 - x0 + 1 by y1 - y0 + 1 [px], theta 0; id = the detection's index.
/// An empty array when `r` is null (an image the service could not use).
void fillDetections2D(Detection2DArrayMsg& out, const HeaderMsg& header, const underwater::ImageRecognition* r, Arena& arena);
/// vision_msgs/Detection3DArray for ROS 2 (/objrec/detections, the cloud path's layout): `header` copied into the
/// array and every detection; only the detections with a valid mono pose, each with one hypothesis: class_id and
/// pose of the first primitive whose mono pose is valid (the one fillDetections2D names), score = the detection's;
/// bbox centre = T_camera_object, size = the primitive's [m] (a cylinder 2r x 2r x 0: one image does not say
/// where along its axis it ends, T_camera_object's origin is the axis point nearest the camera; a box its sides); id = the detection's index (as in the Detection2DArray of the same image). An empty array
/// when `r` is null or nothing is posed (no camera_info, no primitive, no valid pose).
void fillDetections3D(Detection3DArrayMsg& out, const HeaderMsg& header, const underwater::ImageRecognition* r, Arena& arena);

}  // namespace objrec::dds
