#include "recognition_handler.hpp"

#include "image_request.hpp"
#include "wire_failure.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/dds/convert.hpp"
#include "objrec/dds/image_convert.hpp"
#include "objrec/error.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <optional>

namespace objrec::service {

using dds::WireStatus;

std::string detectionsSummary(const RecognitionOutput& out) {
  std::string s;
  for (const auto& c : out.clusters) {
    if (!c.valid || c.object == kUnknownObject) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s(%.3f)", s.empty() ? "" : ",", c.object.c_str(), c.score);
    s += buf;
  }
  return s.empty() ? "-" : s;
}

RecognitionHandler::RecognitionHandler(const ServerOptions& options, const RecognitionParams& params,
                                       const ModelStore& store, const Recognizer& recognizer,
                                       const ImageInput& image_input, ReplyWriters<dds::RecognitionResultMsg>& results,
                                       ReplyWriters<dds::ImageResultMsg>& image_results, ServiceCounters& counters,
                                       const WorkQueue<RecognitionJob>& waiting)
    : options_(options),
      params_(params),
      store_(store),
      recognizer_(recognizer),
      image_input_(image_input),
      results_(results),
      image_results_(image_results),
      counters_(counters),
      waiting_(waiting),
      work_ms_{LatencyStats(std::max<std::size_t>(1, options.admission_window)),
               LatencyStats(std::max<std::size_t>(1, options.admission_window)),
               LatencyStats(std::max<std::size_t>(1, options.admission_window)),
               LatencyStats(std::max<std::size_t>(1, options.admission_window))} {}

void RecognitionHandler::admit(const dds::RecognitionRequestMsg& req, const RequestOptions& options,
                               Clock::time_point started_at, double queue_ms, const LatencyStats* kind_ms) const {
  // Honour the deadline: a request that waited too long is not started.
  if (options.deadline && started_at >= *options.deadline)
    throw Error(ErrorCode::Timeout, "deadline of " + std::to_string(req.options.deadline_ms) +
                                        " ms passed before a worker was free (queued " + std::to_string(int(queue_ms)) + " ms)");
  // ... nor, while others wait, one with less time left than a recognition takes (ServerOptions::
  // admission_window): its worker goes to a request that can still be answered in time. The 90th percentile,
  // not the median: a request started with the median left aborts half-way about as often as it finishes.
  if (options.deadline && kind_ms && options_.admission_window > 0 && waiting_.size() > 0 && kind_ms->size() >= 4) {
    const double typical = kind_ms->quantile(0.9), left = msBetween(started_at, *options.deadline);
    const bool image = req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE;
    if (left < typical)
      throw Error(ErrorCode::Timeout, "deadline of " + std::to_string(req.options.deadline_ms) + " ms: " +
                                          std::to_string(int(left)) + " ms left" +
                                          (image ? "" : " after " + std::to_string(int(queue_ms)) + " ms queued") +
                                          ", less than recent " + (image ? "image requests" : "recognitions") +
                                          " take (p90 " + std::to_string(int(typical)) + " ms) while others wait; not started");
  }
}

void RecognitionHandler::serve(const dds::RecognitionRequestMsg& req, Clock::time_point received) {
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE) return serveImage(req, received);
  const auto started_at = Clock::now();
  const double queue_ms = msBetween(received, started_at);
  WireFailure answer;
  std::optional<RecognitionOutput> output;
  try {
    RequestOptions options = dds::fromWire(req.options, received);
    LatencyStats* kind_ms = req.input_kind < 4 ? &work_ms_[req.input_kind] : nullptr;
    admit(req, options, started_at, queue_ms, kind_ms);
    PointCloud cloud;
    if (req.input_kind == objrec_msg_dds__InputKind_Constants_POINT_CLOUD) {
      cloud = fromPointCloud2(dds::viewOf(req.cloud), params_.input);
    } else {
      // STEREO / DEPTH: images -> cloud through objrec_stereo; its world frame (marker, fixed) unless the request
      // brings one.
      ImageCloud images = image_input_.toCloud(req);
      cloud = std::move(images.cloud);
      if (images.T_world_sensor && !options.T_world_sensor) options.T_world_sensor = images.T_world_sensor;
    }
    output = recognizer_.recognize(cloud, options);
    // A result that comes too late is not sent: the deadline's answer is DEADLINE_EXCEEDED.
    if (options.deadline && Clock::now() > *options.deadline)
      throw Error(ErrorCode::Timeout, "recognition finished " +
                                          std::to_string(int(msBetween(*options.deadline, Clock::now()))) +
                                          " ms after the deadline of " + std::to_string(req.options.deadline_ms) + " ms");
    answer.status = dds::statusOf(*output);
    if (kind_ms) kind_ms->add(msBetween(started_at, Clock::now()));
  } catch (...) {
    answer = currentFailure(dds::recognitionStatusFor);
    output.reset();
  }
  // With underwater.stereo_left_detections, the left image's 2-D detections go first, to a client that listens
  // for them (objrec::Client does; clients from before IMAGE requests do not, and cost nothing).
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_STEREO && output && options_.underwater.stereo_left_detections &&
      image_results_.listening(dds::str(req.client_id)))
    stereoDetections2d(req, received, queue_ms);
  reply(req, answer.status, answer.message, output ? &*output : nullptr, received, queue_ms);
}

void RecognitionHandler::reply(const dds::RecognitionRequestMsg& req, WireStatus status, const std::string& message,
                               const RecognitionOutput* output, Clock::time_point received, double queue_ms) {
  // An IMAGE request is answered on the client's image result topic, with every status (OVERLOADED, shutdown...).
  if (req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE)
    return imageReply(req, status, message, nullptr, "", received, queue_ms);
  dds::Arena arena;
  dds::RecognitionResultMsg r{};
  r.request_id = arena.str(dds::str(req.request_id));
  r.client_id = arena.str(dds::str(req.client_id));
  r.header = dds::copyHeader(req.header, arena);
  r.status = std::uint8_t(status);
  r.message = arena.str(message);
  if (output) dds::fillResult(r, *output, arena);
  else r.catalogue_version = store_.library()->catalogueVersion();
  r.queue_ms = queue_ms;
  r.service_ms = msBetween(received, Clock::now());

  const std::string client = dds::str(req.client_id);
  const bool sent = results_.send(client, r);
  counters_.countAnswer(status, sent, r.service_ms);

  const bool ok = status == WireStatus::Ok || status == WireStatus::NoMatch;
  if (!sent) {
    spdlog::error("event=unanswerable request_id={} client_id='{}' status={}: no reply topic for this client id",
                  dds::str(req.request_id), client, dds::toString(status));
  } else if (ok) {
    spdlog::info("event=reply request_id={} client_id={} status={} detections={} clusters={} catalogue_version={} "
                 "queue_ms={:.1f} service_ms={:.1f}",
                 dds::str(req.request_id), client, dds::toString(status), detectionsSummary(*output),
                 output->clusters.size(), output->catalogue_version, queue_ms, r.service_ms);
  } else {
    spdlog::warn("event=reply request_id={} client_id={} status={} message=\"{}\" queue_ms={:.1f} service_ms={:.1f}",
                 dds::str(req.request_id), client, dds::toString(status), message, queue_ms, r.service_ms);
  }
}

// ---- 2-D detections in one colour image -------------------------------------------------------------------

underwater::ImageRecognition RecognitionHandler::recognizeImage(const dds::ImageMsg& image, const dds::CameraInfoMsg* info,
                                                                const std::vector<std::string>& candidates,
                                                                std::string& poses_note) const {
  // 1-2. The image, the camera matrix of its camera_info, the primitives to pose, all checked (image_request.hpp).
  ColourImageInput in = decodeColourImage(image, info, *store_.library(), candidates);
  poses_note = in.poses_note;
  // 3. Enhancement + ROI_shape, the mono poses (objrec_underwater, the library call objrec-recognize --image makes).
  const std::string& excl_path = options_.underwater.exclusion_mask;
  const cv::Mat excl = excl_path.empty() ? cv::Mat() : underwater::readMaskImage(excl_path, in.bgr.size(), "exclusion mask");
  return underwater::recognizeImage(in.bgr, options_.underwater, underwater::DetectorKind::Shape, excl, in.primitives, in.K);
}

void RecognitionHandler::serveImage(const dds::RecognitionRequestMsg& req, Clock::time_point received) {
  const auto started_at = Clock::now();
  const double queue_ms = msBetween(received, started_at);
  WireFailure answer;
  std::string poses_note;
  std::optional<underwater::ImageRecognition> output;
  LatencyStats& kind_ms = work_ms_[objrec_msg_dds__InputKind_Constants_IMAGE];
  try {
    const RequestOptions options = dds::fromWire(req.options, received);
    admit(req, options, started_at, queue_ms, &kind_ms);
    checkImageRequest(req);
    output = recognizeImage(req.images._buffer[0], req.camera_infos._length ? &req.camera_infos._buffer[0] : nullptr,
                            options.candidate_objects, poses_note);
    if (options.deadline && Clock::now() > *options.deadline)
      throw Error(ErrorCode::Timeout, "the detections were ready " +
                                          std::to_string(int(msBetween(*options.deadline, Clock::now()))) +
                                          " ms after the deadline of " + std::to_string(req.options.deadline_ms) + " ms");
    answer.status = output->detections.empty() ? WireStatus::NoMatch : WireStatus::Ok;
    kind_ms.add(msBetween(started_at, Clock::now()));
  } catch (...) {
    answer = currentFailure(dds::recognitionStatusFor);
    output.reset();
  }
  imageReply(req, answer.status, answer.message, output ? &*output : nullptr, poses_note, received, queue_ms);
}

void RecognitionHandler::stereoDetections2d(const dds::RecognitionRequestMsg& req, Clock::time_point received,
                                            double queue_ms) {
  // The raw left image as sent, its camera_info for the poses; a failure here is reported on the image topic
  // only (the recognition result stands).
  WireFailure answer;
  std::string poses_note;
  std::optional<underwater::ImageRecognition> output;
  try {
    const RequestOptions options = dds::fromWire(req.options, received);
    if (req.images._length < 1 || req.camera_infos._length < 1)
      throw Error(ErrorCode::InvalidInput, "a STEREO request needs images = [left, right] and camera_infos = [left, right]");
    // Only the primitives among the candidates are posed (the others are view-based objects of the 3-D search).
    std::vector<std::string> candidates;
    const auto library = store_.library();
    for (const auto& name : options.candidate_objects)
      for (const auto& p : library->primitives())
        if (p.object == name) candidates.push_back(name);
    const bool none = !options.candidate_objects.empty() && candidates.empty();
    output = recognizeImage(req.images._buffer[0], none ? nullptr : &req.camera_infos._buffer[0], candidates, poses_note);
    if (none) poses_note = "no primitive among the request's candidate objects";
    answer.status = output->detections.empty() ? WireStatus::NoMatch : WireStatus::Ok;
  } catch (...) {
    answer = currentFailure(dds::recognitionStatusFor);
    output.reset();
  }
  imageReply(req, answer.status, answer.message, output ? &*output : nullptr, poses_note, received, queue_ms, false);
}

void RecognitionHandler::imageReply(const dds::RecognitionRequestMsg& req, WireStatus status, const std::string& message,
                                    const underwater::ImageRecognition* output, const std::string& poses_note,
                                    Clock::time_point received, double queue_ms, bool count) {
  dds::Arena arena;
  dds::ImageResultMsg r{};
  r.request_id = arena.str(dds::str(req.request_id));
  r.client_id = arena.str(dds::str(req.client_id));
  r.header = dds::copyHeader(req.header, arena);
  r.input_kind = req.input_kind;
  r.status = std::uint8_t(status);
  r.message = arena.str(message);
  r.catalogue_version = store_.library()->catalogueVersion();
  r.detector = arena.str(underwater::toString(underwater::DetectorKind::Shape));
  if (output) dds::fillImageResult(r, *output, arena);
  r.poses_note = arena.str(poses_note);
  r.queue_ms = queue_ms;
  r.service_ms = msBetween(received, Clock::now());

  const std::string client = dds::str(req.client_id);
  const bool sent = image_results_.send(client, r);
  const bool ok = status == WireStatus::Ok || status == WireStatus::NoMatch;
  if (count) counters_.countAnswer(status, sent, r.service_ms);
  if (!sent)
    spdlog::error("event=unanswerable request_id={} client_id='{}' status={}: no image result topic for this client id",
                  dds::str(req.request_id), client, dds::toString(status));
  else if (ok)
    spdlog::info("event=image_reply request_id={} client_id={} kind={} status={} detections={} queue_ms={:.1f} "
                 "service_ms={:.1f}",
                 dds::str(req.request_id), client,
                 req.input_kind == objrec_msg_dds__InputKind_Constants_IMAGE ? "image" : "stereo_left",
                 dds::toString(status), output ? output->detections.size() : 0, queue_ms, r.service_ms);
  else
    spdlog::warn("event=image_reply request_id={} client_id={} status={} message=\"{}\" queue_ms={:.1f} service_ms={:.1f}",
                 dds::str(req.request_id), client, dds::toString(status), message, queue_ms, r.service_ms);
}

}  // namespace objrec::service
