// Recognition requests -> their replies, on the worker threads: a CLOUD / STEREO / DEPTH request is recognised
// and answered on objrec/result/<client_id>; an IMAGE request gets the 2-D detections of its colour image on
// objrec/image_result/<client_id>, as does a STEREO request's raw left image (before its RecognitionResult_) when
// underwater.stereo_left_detections is on and the client reads that topic. Every request gets one answer: its
// deadline and the admission rule (ServerOptions::admission_window) first, then the work, any failure as its wire
// status (wire_failure.hpp); every answer is counted for the status topic.
//
// Thread-safe: every worker calls it at once.
#pragma once

#include "image_input.hpp"
#include "latency_stats.hpp"
#include "model_store.hpp"
#include "recognition_job.hpp"
#include "reply_router.hpp"
#include "server.hpp"
#include "service_counters.hpp"
#include "work_queue.hpp"

#include "objrec/dds/types.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/underwater/image_recognition.hpp"

#include <string>
#include <vector>

namespace objrec::service {

/// The valid known detections of `out` as "object(score),...", "-" for none (for the log).
std::string detectionsSummary(const RecognitionOutput& out);

class RecognitionHandler {
 public:
  /// Keeps references to all of these; `waiting` is the queue whose length the admission rule looks at.
  RecognitionHandler(const ServerOptions& options, const RecognitionParams& params, const ModelStore& store,
                     const Recognizer& recognizer, const ImageInput& image_input,
                     ReplyWriters<dds::RecognitionResultMsg>& results, ReplyWriters<dds::ImageResultMsg>& image_results,
                     ServiceCounters& counters, const WorkQueue<RecognitionJob>& waiting);
  RecognitionHandler(const RecognitionHandler&) = delete;
  RecognitionHandler& operator=(const RecognitionHandler&) = delete;

  /// Runs `req` (received at `received`) and answers it, whatever happens. Throws dds::DdsError only when the
  /// reply cannot be written.
  void serve(const dds::RecognitionRequestMsg& req, Clock::time_point received);

  /// Answers `req` with `status` and `message` (and `output` when there is one): on objrec/result/<client_id>, or
  /// for an IMAGE request on objrec/image_result/<client_id>. For the requests that are not run (OVERLOADED,
  /// shutting down) too. Throws dds::DdsError when the write fails.
  void reply(const dds::RecognitionRequestMsg& req, dds::WireStatus status, const std::string& message,
             const RecognitionOutput* output, Clock::time_point received, double queue_ms);

  /// The 2-D detections of one colour image (IMAGE requests, STEREO requests' left image, the ROS 2 image topic):
  /// enhancement + ROI_shape, and the mono poses of `candidates` (all the library's primitives when empty) when
  /// `info` gives the camera matrix. `poses_note` says why no pose was tried ("" when they were).
  /// Error(InvalidInput / NotFound) naming the problem: bad image or camera_info, a candidate that is unknown or
  /// view-based.
  underwater::ImageRecognition recognizeImage(const dds::ImageMsg& image, const dds::CameraInfoMsg* info,
                                              const std::vector<std::string>& candidates, std::string& poses_note) const;
  /// underwater.stereo_left_detections: stereo pairs (STEREO requests, the ROS 2 stereo topics) also give the left
  /// image's 2-D detections.
  bool stereoLeftDetections() const { return options_.underwater.stereo_left_detections; }

 private:
  void serveImage(const dds::RecognitionRequestMsg& req, Clock::time_point received);
  void stereoDetections2d(const dds::RecognitionRequestMsg& req, Clock::time_point received, double queue_ms);
  /// Throws Error(Timeout) when `req` must not be started: its deadline passed, or, while others wait, less time
  /// is left than 90 % of the recent recognitions of its kind (`kind_ms`) took.
  void admit(const dds::RecognitionRequestMsg& req, const RequestOptions& options, Clock::time_point started_at,
             double queue_ms, const LatencyStats* kind_ms) const;
  void imageReply(const dds::RecognitionRequestMsg& req, dds::WireStatus status, const std::string& message,
                  const underwater::ImageRecognition* output, const std::string& poses_note, Clock::time_point received,
                  double queue_ms, bool count = true);

  const ServerOptions& options_;
  const RecognitionParams& params_;
  const ModelStore& store_;
  const Recognizer& recognizer_;
  const ImageInput& image_input_;
  ReplyWriters<dds::RecognitionResultMsg>& results_;
  ReplyWriters<dds::ImageResultMsg>& image_results_;  // IMAGE requests; STEREO requests' 2-D detections
  ServiceCounters& counters_;
  const WorkQueue<RecognitionJob>& waiting_;
  // How long recent recognitions took once started, per input kind (POINT_CLOUD, STEREO, DEPTH, IMAGE): admission.
  LatencyStats work_ms_[4];
};

}  // namespace objrec::service
