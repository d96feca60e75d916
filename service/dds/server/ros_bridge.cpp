#include "ros_bridge.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/dds/topics.hpp"

#include <spdlog/spdlog.h>

#include <optional>
#include <string>

namespace objrec::service {

namespace {

// ROS 2 messages an instance keeps while it listens for the others at start (ROS 2's default depth).
constexpr std::size_t kHeldRosJobs = 10;

// The topics of RosImageSet's slots.
const std::string* const kImageTopics[kImageSlots] = {&dds::topics::kRosLeftImage, &dds::topics::kRosRightImage,
                                                      &dds::topics::kRosDepthImage, &dds::topics::kRosDepthIntensity,
                                                      &dds::topics::kRosImage};
const std::string* const kInfoTopics[kInfoSlots] = {&dds::topics::kRosLeftInfo, &dds::topics::kRosRightInfo,
                                                    &dds::topics::kRosDepthInfo, &dds::topics::kRosCameraInfo};

}  // namespace

RosBridge::RosBridge(const RecognitionParams& params, const Recognizer& recognizer, const ImageInput& image_input,
                     const RecognitionHandler& images, Membership& membership, WorkQueue<RecognitionJob>& jobs,
                     ServiceCounters& counters, std::size_t pending_sets)
    : params_(params),
      recognizer_(recognizer),
      image_input_(image_input),
      images_(images),
      membership_(membership),
      jobs_(jobs),
      counters_(counters),
      stereo_sync_(pending_sets, [this](const Stamp& t, const RosImageSet& s) { onDrop(t, s); }),
      depth_sync_(pending_sets, [this](const Stamp& t, const RosImageSet& s) { onDrop(t, s); }),
      mono_sync_(pending_sets, [this](const Stamp& t, const RosImageSet& s) { onDrop(t, s); }) {}

void RosBridge::open(const dds::Participant& participant) {
  const auto xcdr1 = dds::TopicEncoding::Xcdr1Only;
  points_topic_ = dds::Topic<dds::PointCloud2Msg>(participant, dds::topics::kRosPoints, xcdr1);
  detections_topic_ = dds::Topic<dds::Detection3DArrayMsg>(participant, dds::topics::kRosDetections);
  detections_2d_topic_ = dds::Topic<dds::Detection2DArrayMsg>(participant, dds::topics::kRosDetections2d);
  dds::Qos q;
  dds::topics::rosDefaultQos(q);
  detections_writer_ = dds::Writer<dds::Detection3DArrayMsg>(participant, detections_topic_, q);
  detections_2d_writer_ = dds::Writer<dds::Detection2DArrayMsg>(participant, detections_2d_topic_, q);
  // rmw_cyclonedds writes XCDR1: the readers say so, and match no writer that announces XCDR2.
  dds::Qos rq;
  dds::topics::rosDefaultQos(rq);
  rq.xcdr1Only();
  points_reader_ = dds::Reader<dds::PointCloud2Msg>(participant, points_topic_, rq);
  for (int i = 0; i < kImageSlots; ++i) {
    image_topics_[i] = dds::Topic<dds::ImageMsg>(participant, *kImageTopics[i], xcdr1);
    image_readers_[i] = dds::Reader<dds::ImageMsg>(participant, image_topics_[i], rq);
  }
  for (int i = 0; i < kInfoSlots; ++i) {
    info_topics_[i] = dds::Topic<dds::CameraInfoMsg>(participant, *kInfoTopics[i], xcdr1);
    info_readers_[i] = dds::Reader<dds::CameraInfoMsg>(participant, info_topics_[i], rq);
  }
}

void RosBridge::attach(dds::WaitSet& waitset, dds_attach_t cloud_tag, dds_attach_t image_tag) {
  points_condition_ = dds::ReadCondition(points_reader_.get(), dds::topics::kRosPoints);
  waitset.attach(points_condition_.get(), cloud_tag, dds::topics::kRosPoints);
  for (int i = 0; i < kImageSlots; ++i) {
    image_conditions_[i] = dds::ReadCondition(image_readers_[i].get(), *kImageTopics[i]);
    waitset.attach(image_conditions_[i].get(), image_tag, *kImageTopics[i]);
  }
  for (int i = 0; i < kInfoSlots; ++i) {
    image_conditions_[kImageSlots + i] = dds::ReadCondition(info_readers_[i].get(), *kInfoTopics[i]);
    waitset.attach(image_conditions_[kImageSlots + i].get(), image_tag, *kInfoTopics[i]);
  }
}

// ---- dispatcher ------------------------------------------------------------------------------------------------

void RosBridge::onClouds() {
  for (;;) {
    RecognitionJob job;
    job.ros_cloud.emplace();
    if (!points_reader_.takeValid(*job.ros_cloud)) return;
    job.received = Clock::now();
    route(std::move(job));
  }
}

void RosBridge::onImages() {
  auto stampOf = [](const dds::HeaderMsg& h) { return Stamp{h.stamp.sec, h.stamp.nanosec}; };
  const bool intensity_matched = image_readers_[kIntensityImage].matched().current > 0;
  const bool mono_info_matched = info_readers_[kMonoInfo].matched().current > 0;
  auto complete = [&](RosImageSet& s) {
    if (s.mono) s.needs_info = mono_info_matched;
    else if (!s.stereo) s.needs_intensity = intensity_matched;
    return s.complete();
  };
  auto usable = [](const RosImageSet& s) { return s.usableWithoutIntensity(); };
  for (int i = 0; i < kImageSlots; ++i) {
    const bool stereo = i == kLeftImage || i == kRightImage, mono = i == kMonoImage;
    auto& sync = mono ? mono_sync_ : stereo ? stereo_sync_ : depth_sync_;
    for (;;) {
      dds::Sample<dds::ImageMsg> m;
      if (!image_readers_[i].takeValid(m)) break;
      const Stamp t = stampOf(m->header);
      auto fill = [&](RosImageSet& s) {
        s.stereo = stereo;
        s.mono = mono;
        s.images[i] = std::move(m);  // a repeated stamp replaces the earlier message
      };
      for (RosImageSet& set : sync.add(t, fill, complete, usable))
        queueImages(std::move(set));
    }
  }
  for (int i = 0; i < kInfoSlots; ++i) {
    const bool mono = i == kMonoInfo, stereo = i == kLeftInfo || i == kRightInfo;
    auto& sync = mono ? mono_sync_ : stereo ? stereo_sync_ : depth_sync_;
    for (;;) {
      dds::Sample<dds::CameraInfoMsg> m;
      if (!info_readers_[i].takeValid(m)) break;
      const Stamp t = stampOf(m->header);
      auto fill = [&](RosImageSet& s) {
        s.stereo = stereo;
        s.mono = mono;
        s.infos[i] = std::move(m);
      };
      for (RosImageSet& set : sync.add(t, fill, complete, usable))
        queueImages(std::move(set));
    }
  }
}

void RosBridge::onDrop(const Stamp& t, const RosImageSet& s) {
  ++counters_.ros_image_sets_dropped;
  spdlog::warn("event=ros_images_dropped kind={} stamp={}.{:09d} missing={}: incomplete set, newer sets arrived",
               s.kind(), t.sec, t.nanosec, s.missing());
}

void RosBridge::queueImages(RosImageSet set) {
  if (!set.complete() && set.mono) {
    const auto& h = set.header();
    spdlog::warn("event=ros_image_without_camera_info stamp={}.{:09d}: its {} never came, detecting without poses",
                 h.stamp.sec, h.stamp.nanosec, dds::topics::kRosCameraInfo);
  } else if (!set.complete()) {
    const auto& h = set.header();
    spdlog::warn("event=ros_depth_without_intensity stamp={}.{:09d}: its {} image never came, recognising the depth "
                 "image alone", h.stamp.sec, h.stamp.nanosec, dds::topics::kRosDepthIntensity);
  }
  RecognitionJob job;
  job.ros_images.emplace(std::move(set));
  job.received = Clock::now();
  route(std::move(job));
}

void RosBridge::route(RecognitionJob job) {
  const auto now = Clock::now();
  membership_.poll(now);  // the freshest statuses decide, not those of the last loop turn
  if (membership_.servesDefaultPath(now)) return queue(std::move(job));
  if (membership_.joining(now)) {
    if (held_.size() >= kHeldRosJobs) held_.erase(held_.begin());  // KEEP_LAST, as the ROS 2 reader
    held_.push_back(std::move(job));
    return;
  }
  spdlog::debug("event=ros_skipped: another instance serves the ROS 2 topics");
}

void RosBridge::releaseHeld(Clock::time_point now) {
  if (held_.empty() || membership_.joining(now)) return;
  std::vector<RecognitionJob> held = std::move(held_);
  held_.clear();
  // Another instance may have answered these already: only a lone instance recognises them.
  const bool mine = membership_.servesDefaultPath(now) && membership_.alone(now);
  spdlog::info("event=ros_held count={} {}", held.size(),
               mine ? "recognised now (no other instance during the join wait)" : "dropped (another instance serves the ROS 2 topics)");
  if (mine)
    for (auto& job : held) queue(std::move(job));
}

void RosBridge::queue(RecognitionJob job) {
  if (jobs_.tryPush(job)) return;
  const dds::HeaderMsg& h = job.ros_cloud ? (*job.ros_cloud)->header : job.ros_images->header();
  const char* kind = job.ros_cloud ? "cloud" : job.ros_images->kind();
  spdlog::warn("event=ros_overloaded kind={} frame_id={} stamp={}.{:09d}: queue full, answering with no detections", kind,
               dds::str(h.frame_id), h.stamp.sec, h.stamp.nanosec);
  answerEmpty(job);
}

// ---- workers ---------------------------------------------------------------------------------------------------

void RosBridge::process(const RecognitionJob& job) {
  if (job.ros_cloud) processCloud(**job.ros_cloud);
  else if (job.ros_images && job.ros_images->mono) processMono(*job.ros_images);
  else if (job.ros_images) processImages(*job.ros_images);
}

void RosBridge::answerEmpty(const RecognitionJob& job) {
  if (job.ros_cloud) publishDetections((*job.ros_cloud)->header, nullptr);
  else if (job.ros_images && job.ros_images->mono) publishMono(job.ros_images->header(), nullptr);
  else if (job.ros_images) {
    if (job.ros_images->stereo && images_.stereoLeftDetections()) publishDetections2d(job.ros_images->header(), nullptr);
    publishDetections(job.ros_images->header(), nullptr);
  }
}

void RosBridge::processCloud(const dds::PointCloud2Msg& msg) {
  ++counters_.ros_clouds;
  std::optional<RecognitionOutput> output;
  try {
    const PointCloud cloud = fromPointCloud2(dds::viewOf(msg), params_.input);
    output = recognizer_.recognize(cloud);
    spdlog::info("event=ros_detections frame_id={} stamp={}.{:09d} detections={}", dds::str(msg.header.frame_id),
                 msg.header.stamp.sec, msg.header.stamp.nanosec, detectionsSummary(*output));
  } catch (const std::exception& e) {
    // A cloud the service cannot use gets an empty Detection3DArray; the service goes on.
    spdlog::warn("event=ros_bad_cloud frame_id={} stamp={}.{:09d} message=\"{}\"", dds::str(msg.header.frame_id),
                 msg.header.stamp.sec, msg.header.stamp.nanosec, e.what());
    output.reset();
  }
  publishDetections(msg.header, output ? &*output : nullptr);
}

void RosBridge::processImages(const RosImageSet& set) {
  ++counters_.ros_image_sets;
  const char* kind = set.stereo ? "stereo" : "depth";
  const dds::HeaderMsg& header = set.header();
  std::optional<RecognitionOutput> output;
  try {
    // The set as a STEREO / DEPTH request (borrowing the samples' buffers), so that both go through ImageInput.
    dds::ImageMsg images[2];
    dds::CameraInfoMsg infos[1 + 1];
    std::uint32_t n_images = 0, n_infos = 0;
    dds::RecognitionRequestMsg req{};
    if (set.stereo) {
      req.input_kind = objrec_msg_dds__InputKind_Constants_STEREO;
      images[n_images++] = **set.images[kLeftImage];
      images[n_images++] = **set.images[kRightImage];
      infos[n_infos++] = **set.infos[kLeftInfo];
      infos[n_infos++] = **set.infos[kRightInfo];
    } else {
      req.input_kind = objrec_msg_dds__InputKind_Constants_DEPTH;
      images[n_images++] = **set.images[kDepthImage];
      if (set.images[kIntensityImage]) images[n_images++] = **set.images[kIntensityImage];
      infos[n_infos++] = **set.infos[kDepthInfo];
    }
    dds::setSequence(req.images, images, n_images);
    dds::setSequence(req.camera_infos, infos, n_infos);
    ImageCloud images_cloud = image_input_.toCloud(req);
    RequestOptions o;
    o.T_world_sensor = images_cloud.T_world_sensor;
    output = recognizer_.recognize(images_cloud.cloud, o);
    spdlog::info("event=ros_detections kind={} frame_id={} stamp={}.{:09d} images_ms={:.1f} detections={}", kind,
                 dds::str(header.frame_id), header.stamp.sec, header.stamp.nanosec, images_cloud.ms,
                 detectionsSummary(*output));
  } catch (const std::exception& e) {
    // An unusable set (encoding, sizes, calibration) gets an empty Detection3DArray; the service goes on.
    spdlog::warn("event=ros_bad_images kind={} frame_id={} stamp={}.{:09d} message=\"{}\"", kind,
                 dds::str(header.frame_id), header.stamp.sec, header.stamp.nanosec, e.what());
    output.reset();
  }
  // With underwater.stereo_left_detections, a recognised pair's raw left image gives its 2-D detections too, on
  // /objrec/detections_2d before the pair's Detection3DArray (as STEREO requests get theirs before their result).
  if (set.stereo && images_.stereoLeftDetections())
    stereoDetections2d(set, output.has_value());
  publishDetections(header, output ? &*output : nullptr);
}

void RosBridge::stereoDetections2d(const RosImageSet& set, bool recognised) {
  const dds::HeaderMsg& header = set.header();
  std::optional<underwater::ImageRecognition> output;
  if (recognised) {
    try {
      std::string note;
      output = images_.recognizeImage(**set.images[kLeftImage], &**set.infos[kLeftInfo], {}, note);
      spdlog::info("event=ros_detections_2d kind=stereo_left frame_id={} stamp={}.{:09d} detections={} ms={:.1f}",
                   dds::str(header.frame_id), header.stamp.sec, header.stamp.nanosec, output->detections.size(),
                   output->ms_enhance + output->ms_detect + output->ms_poses);
    } catch (const std::exception& e) {
      spdlog::warn("event=ros_bad_image kind=stereo_left frame_id={} stamp={}.{:09d} message=\"{}\"",
                   dds::str(header.frame_id), header.stamp.sec, header.stamp.nanosec, e.what());
      output.reset();
    }
  }
  publishDetections2d(header, output ? &*output : nullptr);
}

void RosBridge::processMono(const RosImageSet& set) {
  ++counters_.ros_image_sets;
  const dds::HeaderMsg& header = set.header();
  std::optional<underwater::ImageRecognition> output;
  try {
    std::string note;
    const dds::CameraInfoMsg* info = set.infos[kMonoInfo] ? &**set.infos[kMonoInfo] : nullptr;
    output = images_.recognizeImage(**set.images[kMonoImage], info, {}, note);
    spdlog::info("event=ros_detections_2d frame_id={} stamp={}.{:09d} detections={} ms={:.1f}", dds::str(header.frame_id),
                 header.stamp.sec, header.stamp.nanosec, output->detections.size(),
                 output->ms_enhance + output->ms_detect + output->ms_poses);
  } catch (const std::exception& e) {
    // An unusable image or camera_info gets empty arrays; the service goes on.
    spdlog::warn("event=ros_bad_image frame_id={} stamp={}.{:09d} message=\"{}\"", dds::str(header.frame_id),
                 header.stamp.sec, header.stamp.nanosec, e.what());
    output.reset();
  }
  publishMono(header, output ? &*output : nullptr);
}

void RosBridge::publishMono(const dds::HeaderMsg& header, const underwater::ImageRecognition* output) {
  // The boxes, then the mono poses of the posed ones (an empty array when none), like a cloud's detections.
  publishDetections2d(header, output);
  dds::Arena arena;
  dds::Detection3DArrayMsg d{};
  dds::fillDetections3D(d, header, output, arena);
  detections_writer_.write(d);
}

void RosBridge::publishDetections(const dds::HeaderMsg& header, const RecognitionOutput* output) {
  dds::Arena arena;
  dds::Detection3DArrayMsg d{};
  dds::fillDetections(d, header, output, arena);
  detections_writer_.write(d);
}

void RosBridge::publishDetections2d(const dds::HeaderMsg& header, const underwater::ImageRecognition* output) {
  dds::Arena arena;
  dds::Detection2DArrayMsg d{};
  dds::fillDetections2D(d, header, output, arena);
  detections_2d_writer_.write(d);
}

// ---- shutdown --------------------------------------------------------------------------------------------------

void RosBridge::waitForAcks(std::chrono::milliseconds timeout) {
  if (detections_writer_) detections_writer_.waitForAcks(timeout);
  if (detections_2d_writer_) detections_2d_writer_.waitForAcks(timeout);
}

void RosBridge::detach() {
  points_condition_ = dds::ReadCondition();
  for (auto& c : image_conditions_) c = dds::ReadCondition();
}

void RosBridge::close() {
  detections_writer_ = {};
  detections_2d_writer_ = {};
  points_reader_ = {};
  for (auto& r : image_readers_) r = {};
  for (auto& r : info_readers_) r = {};
  detections_topic_ = {};
  detections_2d_topic_ = {};
  points_topic_ = {};
  for (auto& t : image_topics_) t = {};
  for (auto& t : info_topics_) t = {};
}

}  // namespace objrec::service
