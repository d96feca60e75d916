// Conversions between objrec_stereo's images / camera calibrations and the ROS 2 wire types sensor_msgs/Image and
// sensor_msgs/CameraInfo (idl/ros2), for stereo and depth requests: the service reads them, the client library
// writes them. Apart from convert.hpp so that objrec_dds itself needs no OpenCV (target objrec_dds_images).
#pragma once

#include "objrec/dds/convert.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/image.hpp"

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

}  // namespace objrec::dds
