// What the workers run: a request from objrec/request, a cloud from the ROS 2 points topic, or a complete set of
// messages from the ROS 2 image topics (a stereo pair, a depth image, a mono image; synchronised by stamp).
#pragma once

#include "objrec/dds/dds.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/dds/topics.hpp"
#include "objrec/dds/types.hpp"

#include <chrono>
#include <optional>
#include <string>

namespace objrec::dds {
// The ROS 2 image topics' types (only the service reads them as topics; requests carry them as members).
OBJREC_DDS_TYPE_SUPPORT(sensor_msgs_msg_dds__Image_)
OBJREC_DDS_TYPE_SUPPORT(sensor_msgs_msg_dds__CameraInfo_)
}  // namespace objrec::dds

namespace objrec::service {

// The ROS 2 image topics, in the order of RosImageSet's slots (ros_bridge.cpp names their topics).
enum ImageSlot { kLeftImage, kRightImage, kDepthImage, kIntensityImage, kMonoImage, kImageSlots };
enum InfoSlot { kLeftInfo, kRightInfo, kDepthInfo, kMonoInfo, kInfoSlots };

/// The messages of one stamp from the ROS 2 image topics: a stereo set (left, right and their camera_infos), a
/// depth set (depth, its camera_info and, while an intensity publisher is matched, the intensity image) or a mono
/// set (/objrec/image and, while a camera_info publisher is matched, its camera_info: the 2-D detectors).
struct RosImageSet {
  bool stereo = true;
  bool mono = false;             // /objrec/image (stereo is false then)
  bool needs_intensity = false;  // depth: decided when the set completes
  bool needs_info = false;       // mono: decided when the set completes
  std::optional<dds::Sample<dds::ImageMsg>> images[kImageSlots];
  std::optional<dds::Sample<dds::CameraInfoMsg>> infos[kInfoSlots];

  const char* kind() const { return mono ? "image" : stereo ? "stereo" : "depth"; }
  bool complete() const {
    if (mono) return images[kMonoImage] && (!needs_info || infos[kMonoInfo]);
    if (stereo) return images[kLeftImage] && images[kRightImage] && infos[kLeftInfo] && infos[kRightInfo];
    return images[kDepthImage] && infos[kDepthInfo] && (!needs_intensity || images[kIntensityImage]);
  }
  std::string missing() const {
    std::string m;
    auto add = [&](bool have, const std::string& topic) {
      if (!have) m += (m.empty() ? "" : ",") + topic;
    };
    if (mono) {
      add(bool(images[kMonoImage]), dds::topics::kRosImage);
      if (needs_info) add(bool(infos[kMonoInfo]), dds::topics::kRosCameraInfo);
    } else if (stereo) {
      add(bool(images[kLeftImage]), dds::topics::kRosLeftImage);
      add(bool(infos[kLeftInfo]), dds::topics::kRosLeftInfo);
      add(bool(images[kRightImage]), dds::topics::kRosRightImage);
      add(bool(infos[kRightInfo]), dds::topics::kRosRightInfo);
    } else {
      add(bool(images[kDepthImage]), dds::topics::kRosDepthImage);
      add(bool(infos[kDepthInfo]), dds::topics::kRosDepthInfo);
      if (needs_intensity) add(bool(images[kIntensityImage]), dds::topics::kRosDepthIntensity);
    }
    return m;
  }
  /// A depth set pushed out without its intensity image (a driver that advertises intensity but does not send
  /// it): recognised from the depth image alone rather than dropped; likewise an image without its camera_info.
  bool usableWithoutIntensity() const {
    if (mono) return bool(images[kMonoImage]);
    return !stereo && images[kDepthImage] && infos[kDepthInfo];
  }
  /// The header of the output: the left, the depth or the mono image's.
  const dds::HeaderMsg& header() const { return (*images[mono ? kMonoImage : stereo ? kLeftImage : kDepthImage])->header; }
};

/// A recognition to run: exactly one of the three is set.
struct RecognitionJob {
  std::optional<dds::Sample<dds::RecognitionRequestMsg>> request;
  std::optional<dds::Sample<dds::PointCloud2Msg>> ros_cloud;
  std::optional<RosImageSet> ros_images;
  std::chrono::steady_clock::time_point received;
};

}  // namespace objrec::service
