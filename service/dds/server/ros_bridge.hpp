// The ROS 2 side of the service (rmw_cyclonedds_cpp nodes, no bridge process): rt/objrec/points and the image
// topics in -- the stereo, depth and mono image sets synchronised by stamp (exact_time_sync.hpp) --, and
// rt/objrec/detections (Detection3DArray, one per cloud or set; a mono image's mono poses) and
// rt/objrec/detections_2d (Detection2DArray, one per mono image, and per stereo pair with
// underwater.stereo_left_detections) out. ROS 2 QoS defaults; the readers take XCDR1 only, as rmw_cyclonedds writes.
//
// The topics have no addressing: every instance reads them (so that a takeover needs no new match), and only the
// one that serves the unaddressed path recognises what arrives (membership.hpp), so that each message is answered
// once. While an instance listens for the others at start (fleet.join_wait_ms) it holds the last messages, and
// recognises them afterwards if it is alone. A message that cannot be used, or finds the queue full, gets an
// empty detection array.
//
// Threads: open(), attach(), the on*() takes, releaseHeld(), dropHeld() on the dispatcher thread; process() on
// the workers; answerEmpty() on either (and at shutdown).
#pragma once

#include "exact_time_sync.hpp"
#include "image_input.hpp"
#include "latency_stats.hpp"
#include "membership.hpp"
#include "recognition_handler.hpp"
#include "recognition_job.hpp"
#include "service_counters.hpp"
#include "work_queue.hpp"

#include "objrec/dds/dds.hpp"
#include "objrec/dds/types.hpp"
#include "objrec/recognizer.hpp"

#include <chrono>
#include <cstddef>
#include <vector>

namespace objrec::service {

class RosBridge {
 public:
  /// Keeps references to all of these. `jobs`: where the messages this instance recognises go;
  /// `pending_sets`: image sets waiting for their last message, per kind, at most (ServerOptions::ros_pending_sets).
  RosBridge(const RecognitionParams& params, const Recognizer& recognizer, const ImageInput& image_input,
            const RecognitionHandler& images, Membership& membership, WorkQueue<RecognitionJob>& jobs,
            ServiceCounters& counters, std::size_t pending_sets);
  RosBridge(const RosBridge&) = delete;
  RosBridge& operator=(const RosBridge&) = delete;

  /// Creates the topics, the detection writers and the readers. Throws dds::DdsError.
  void open(const dds::Participant& participant);
  /// Attaches the points reader's condition with `cloud_tag`, every image and camera_info reader's with `image_tag`.
  void attach(dds::WaitSet& waitset, dds_attach_t cloud_tag, dds_attach_t image_tag);

  /// Takes the clouds that arrived, and routes each (recognised here, held, or skipped).
  void onClouds();
  /// Takes the images and camera_infos that arrived, and routes each set that completes (or is usable without
  /// its optional part once newer sets push it out).
  void onImages();
  /// Once the join wait is over: the held messages are recognised if this instance is alone, dropped otherwise.
  void releaseHeld(Clock::time_point now);
  /// Forgets the held messages (at shutdown: this instance had not started to serve the ROS 2 topics).
  void dropHeld() { held_.clear(); }

  /// Recognises a ROS 2 job (`job.ros_cloud` or `job.ros_images`) and publishes its detections.
  void process(const RecognitionJob& job);
  /// Publishes the empty detection array of a ROS 2 job that will not be recognised.
  void answerEmpty(const RecognitionJob& job);

  /// Waits until the detections written so far are acknowledged (or `timeout` passes, per writer).
  void waitForAcks(std::chrono::milliseconds timeout);
  /// Shutdown: deletes the read conditions (nothing more is dispatched).
  void detach();
  /// Shutdown: deletes the writers, the readers and the topics.
  void close();

 private:
  void route(RecognitionJob job);
  void queue(RecognitionJob job);
  void queueImages(RosImageSet set);
  void onDrop(const Stamp& t, const RosImageSet& s);
  void processCloud(const dds::PointCloud2Msg& cloud);
  void processImages(const RosImageSet& set);
  void processMono(const RosImageSet& set);
  void publishDetections(const dds::HeaderMsg& header, const RecognitionOutput* output);
  void publishDetections2d(const dds::HeaderMsg& header, const underwater::ImageRecognition* output);
  /// A mono image's answer: its Detection2DArray and the Detection3DArray of its posed detections.
  void publishMono(const dds::HeaderMsg& header, const underwater::ImageRecognition* output);
  /// underwater.stereo_left_detections: the Detection2DArray of a stereo set's left image (empty when the pair
  /// was not `recognised`).
  void stereoDetections2d(const RosImageSet& set, bool recognised);

  const RecognitionParams& params_;
  const Recognizer& recognizer_;
  const ImageInput& image_input_;
  const RecognitionHandler& images_;  // the 2-D detections of /objrec/image
  Membership& membership_;
  WorkQueue<RecognitionJob>& jobs_;
  ServiceCounters& counters_;

  dds::Topic<dds::PointCloud2Msg> points_topic_;
  dds::Topic<dds::Detection3DArrayMsg> detections_topic_;
  dds::Topic<dds::Detection2DArrayMsg> detections_2d_topic_;
  dds::Topic<dds::ImageMsg> image_topics_[kImageSlots];
  dds::Topic<dds::CameraInfoMsg> info_topics_[kInfoSlots];
  dds::Reader<dds::PointCloud2Msg> points_reader_;
  dds::Reader<dds::ImageMsg> image_readers_[kImageSlots];
  dds::Reader<dds::CameraInfoMsg> info_readers_[kInfoSlots];
  dds::Writer<dds::Detection3DArrayMsg> detections_writer_;
  dds::Writer<dds::Detection2DArrayMsg> detections_2d_writer_;
  dds::ReadCondition points_condition_;
  dds::ReadCondition image_conditions_[kImageSlots + kInfoSlots];

  // The image sets waiting for their last message (dispatcher thread only).
  ExactTimeSync<RosImageSet> stereo_sync_, depth_sync_, mono_sync_;
  // Clouds and image sets that came during fleet.join_wait_ms: recognised once it ends if no other instance showed
  // up (a lone instance answers its first messages late rather than not at all), dropped otherwise.
  std::vector<RecognitionJob> held_;
};

}  // namespace objrec::service
