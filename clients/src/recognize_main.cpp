// objrec-recognize: offline recognition of cloud files, with the same library calls the service makes
// (ModelDatabase::open read-only -> loadAllViews -> ModelLibrary::build -> Recognizer::recognize per file).
//
//   objrec-recognize --db models.db [--config FILE] [--threads N] [--crop xmin,ymin,zmin,xmax,ymax,zmax]
//                    [--world-transform tx,ty,tz,qx,qy,qz,qw] [--objects a,b] [--threshold T] [--remove-plane]
//                    [--csv OUT.csv] FILE...
//   objrec-recognize --db models.db [options] --left L.png --right R.png --calib C.yaml|calib.txt [--right-calib C2]
//   objrec-recognize --db models.db [options] --depth D.png --camera-info CI.yaml [--image I.png]
//   objrec-recognize [--db models.db [--objects a,b]] --image IMG [--camera-info CI] [--detector shape|area|colour]
//                    [--save-masks DIR] [--exclusion MASK] [--config FILE] [--set KEY=VALUE]...
//   objrec-recognize --image IMG --service [--camera-info CI] [--objects a,b] [--save-masks DIR] [--domain N]
//                    [--interface lo] [--timeout-ms T]
//   objrec-recognize [--config FILE] --print-config
//
// Image inputs (issue 4): a stereo pair with its calibration (camera_info YAML, left and right in one file or
// two, or a Middlebury calib.txt), or a depth image (16-bit in mm, float in m) with its camera_info and an
// optional intensity/colour image, instead of cloud files. Offline they become an organized cloud through
// objrec::stereo::cloudFromFiles with --stereo-config's `stereo:` section (matcher, world frame from a marker or a
// fixed extrinsic; default: the `stereo:` section of --config, else paper 003 Table I); a resolved world frame becomes the request's T_world_sensor, so
// --crop is then in the world frame. Over DDS the images go to the service as they are, and it uses its own
// stereo settings. The id in the JSON and CSV is the left (or depth) image's name without extension.
//
// Output: JSON Lines on stdout, one compact JSON document per input file, in the order given:
//   {"file": ..., "id": <file name without extension>, "latency_ms": ..., <result_json.hpp's document>}
// or, for a file that could not be recognised (missing, unreadable, not a cloud, all-NaN, too small...):
//   {"file": ..., "id": ..., "error": <message>, "code": <exit code of that error>, "kind": <error class>}
// The other files are still processed; the exit status is then the code of the first failed file's error.
// Errors of the whole run (bad option, missing or corrupt database, unknown --objects name) stop before any
// file, with their exit code (see --help).
//
// Underwater images (issue 11, seed 000): --image without --depth is one colour image for the 2-D detectors of
// objrec_underwater (enhancement, then ROI_shape, ROI_area or ROI_colour), run in this process with the
// `underwater:` section of --config (--set KEY=VALUE overrides one key, as objrec-underwater's). One JSON
// document: the image's size, the detector, the stage times and per detection its inclusive box, score, peak
// ratio, dominant directions and mask -- COCO run-length code ({"size": [h, w], "counts": [...]}, column-major,
// starting with outside pixels), or with --save-masks DIR the path of DIR/<id>.mask<i>.png (255 inside), beside
// DIR/<id>.overlay.png (masks tinted, contours, boxes, "#i score"). With --db and --camera-info, every primitive
// of the database (or those --objects names) gets the mono pose of each detection: a cylinder's from its two
// contour lines (eq. 4-5), a box's from its silhouette corners, with "valid" and the reason when not. The options
// of clouds, pairs and depth images (--crop, --csv, --threshold, ...) and of DDS are refused in this mode.
// With --service the image goes to a running objrec-service as an IMAGE request (objrec::Client::recognizeImage),
// which detects with its own `underwater:` settings (ROI_shape) and poses the primitives of its own database (or
// of --objects): the same document, plus "status", "round_trip_ms", "service_ms" and "queue_ms"; --detector,
// --set, --exclusion and --db are refused then. An error answer (INVALID_INPUT, TIMEOUT, ...) is an error
// document with "status" and the exit code of that status (2 invalid input, 7 no service or timeout).
//
// --csv writes objrec-eval's predictions format (clients/include/objrec/eval/report.hpp):
//   id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms -- one row per valid detection, else one `unknown`
//   row with empty pose columns and the best rejected cluster's fitness and score (0 for a failed file).
//
// --crop, --world-transform, --objects, --threshold and --remove-plane are per-request options (RequestOptions),
// the same fields a DDS request carries; --print-config shows the config file's values, which they override.
//
// DDS mode -- without --db the files are sent to a running objrec-service (objrec::Client):
//   objrec-recognize [--domain N] [--interface lo] [--timeout-ms T] [request options] [--csv OUT.csv] FILE...
// Same JSON lines and CSV; latency_ms is then the round trip measured here, and the document also carries
// "status" (the service's status code), "service_ms" and "queue_ms". No service within the timeout: a message and
// exit code 7 before any file; a file whose answer did not come in time, or was OVERLOADED or DEADLINE_EXCEEDED,
// is a failed file with exit code 7; INVALID_INPUT exit code 2.
#include "cli_common.hpp"

#include "objrec/client.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/config.hpp"
#include "objrec/dds/dds_config.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/error.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/pose.hpp"
#include "objrec/recognizer.hpp"
#include "objrec/result_json.hpp"
#include "objrec/stereo/pipeline.hpp"
#include "objrec/stereo/stereo_config.hpp"
#include "objrec/underwater/frame.hpp"
#include "objrec/underwater/image_recognition.hpp"
#include "objrec/underwater/underwater_config.hpp"

#include <opencv2/imgcodecs.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using objrec::Error;
using objrec::ErrorCode;
using ojson = nlohmann::ordered_json;

struct Options {
  std::string db;
  std::string config;
  bool verbose = false;
  bool print_config = false;
  std::optional<int> threads;
  std::string crop;
  std::string world_transform;
  std::string objects;
  std::optional<float> threshold;
  bool remove_plane = false;
  std::string csv;
  std::vector<std::string> files;
  objrec::stereo::ImageFiles images;  // --left/--right/--calib/--right-calib or --depth/--camera-info/--image
  std::string stereo_config;
  // DDS mode
  int domain = 0;
  std::string interface;
  std::string security;  // DDS Security identity folder
  int timeout_ms = 5000;
  bool service = false;  // --image: ask a running objrec-service (an IMAGE request) instead of detecting here
  // underwater images (--image without --depth)
  std::string detector = "shape";
  std::string save_masks;
  std::string exclusion;
  std::vector<std::string> sets;
  std::vector<std::string> explicit_options;  // options given on the command line, for the 2-D mode's refusals
};

/// --image without --depth and without a stereo pair: one underwater colour image for the 2-D detectors.
bool underwaterImage(const Options& o) { return !o.images.image.empty() && o.images.depth.empty() && !o.images.stereo(); }

// ---- request options from the command line -----------------------------------------------------------------

objrec::RequestOptions requestOptions(const Options& o) {
  objrec::RequestOptions r;
  if (!o.crop.empty()) {
    const auto v = objrec::cli::parseNumbers("--crop", o.crop, 6);
    objrec::Aabb box;
    box.min = Eigen::Vector3f(float(v[0]), float(v[1]), float(v[2]));
    box.max = Eigen::Vector3f(float(v[3]), float(v[4]), float(v[5]));
    if (!box.valid())
      throw Error(ErrorCode::InvalidInput, "--crop '" + o.crop + "': each min must be <= its max (xmin,ymin,zmin,xmax,ymax,zmax)");
    r.crop_box = box;
  }
  if (!o.world_transform.empty()) {
    try {
      r.T_world_sensor = objrec::parseTransform(o.world_transform);
    } catch (const Error& e) {
      throw Error(ErrorCode::InvalidInput, std::string("--world-transform: ") + e.what());
    }
  }
  if (!o.objects.empty()) {
    r.candidate_objects = objrec::cli::splitList(o.objects);
    if (r.candidate_objects.empty()) throw Error(ErrorCode::InvalidInput, "--objects '" + o.objects + "' names no object");
  }
  if (o.threshold) {
    if (!(*o.threshold >= 0.f && *o.threshold <= 1.f))
      throw Error(ErrorCode::InvalidInput, "--threshold must be in [0, 1], got " + std::to_string(*o.threshold));
    r.accept_threshold = *o.threshold;
  }
  if (o.remove_plane) r.remove_plane = true;
  return r;
}

// ---- image inputs ---------------------------------------------------------------------------------------------

bool hasImages(const Options& o);

// ---- underwater images: 2-D detections, masks, primitive poses ------------------------------------------------

ojson poseJson(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d t = T.translation();
  return ojson::array({t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()});
}

ojson vec3(const Eigen::Vector3d& v) { return ojson::array({v.x(), v.y(), v.z()}); }

struct NamedPrimitive {
  std::string name;
  objrec::Primitive primitive;
};

/// The primitives of --db (those --objects names, else all); NotFound for an unknown --objects name,
/// InvalidInput for a named object that is view-based.
std::vector<NamedPrimitive> loadPrimitives(const Options& o) {
  std::vector<NamedPrimitive> out;
  if (o.db.empty()) return out;
  std::error_code ec;
  if (!fs::exists(o.db, ec)) throw Error(ErrorCode::NotFound, "model database " + o.db + " does not exist");
  auto db = objrec::ModelDatabase::open(o.db, objrec::OpenMode::ReadOnly);
  if (!o.objects.empty()) {
    for (const auto& name : objrec::cli::splitList(o.objects)) {
      const auto p = db.getPrimitive(name);  // NotFound names the known objects
      if (!p)
        throw Error(ErrorCode::InvalidInput, "--objects: '" + name + "' in " + o.db +
                                                 " is view-based, not a primitive: a pose from one image needs a cylinder or a box "
                                                 "(objrec-enroll add-primitive)");
      out.push_back({name, *p});
    }
    return out;
  }
  for (const auto& info : db.listObjects())
    if (info.primitive) out.push_back({info.name, *info.primitive});
  return out;
}

/// The options that belong to clouds, pairs, depth images or DDS, refused with --image alone; with --service
/// the DDS options are taken, and those of the local detector refused (the service uses its own settings).
void checkUnderwaterOptions(const Options& o) {
  static const std::vector<std::pair<std::string, std::string>> refused = {
      {"--crop", "a cloud's crop box"},           {"--world-transform", "a cloud's world frame"},
      {"--threshold", "the cloud recogniser's"},  {"--remove-plane", "the cloud recogniser's"},
      {"--threads", "the cloud recogniser's"},    {"--csv", "the cloud predictions' format (objrec-eval --images writes the 2-D one)"},
      {"--stereo-config", "stereo pairs'"},       {"--calib", "stereo pairs'"},
      {"--right-calib", "stereo pairs'"}};
  static const std::vector<std::string> dds_options = {"--domain", "--interface", "--security", "--timeout-ms"};
  static const std::vector<std::string> local_options = {"--detector", "--set", "--exclusion", "--db"};
  auto given = [&](const std::string& name) {
    return std::find(o.explicit_options.begin(), o.explicit_options.end(), name) != o.explicit_options.end();
  };
  if (!o.files.empty()) throw Error(ErrorCode::InvalidInput, "give cloud files or --image, not both");
  for (const auto& [name, why] : refused)
    if (given(name))
      throw Error(ErrorCode::InvalidInput, name + " does not apply to an underwater image (--image without --depth): it is " + why);
  if (o.service) {
    for (const auto& name : local_options)
      if (given(name))
        throw Error(ErrorCode::InvalidInput, name + " does not apply with --service: the service detects with its own "
                                                    "`underwater:` settings and poses the primitives of its own database");
  } else {
    for (const auto& name : dds_options)
      if (given(name))
        throw Error(ErrorCode::InvalidInput, name + " does not apply to an underwater image in this process: it is DDS's "
                                                    "(add --service to ask a running objrec-service)");
    if (!o.objects.empty() && o.db.empty())
      throw Error(ErrorCode::InvalidInput, "--objects with --image names primitives of a model database: give --db too");
  }
}

/// A client of the objrec-service that --service asks, once it is found (Error(Timeout) naming the domain if not).
std::unique_ptr<objrec::Client> connectService(const Options& o) {
  objrec::ClientOptions copts;
  copts.domain = o.domain;
  copts.network_interface = o.interface;
  copts.security_folder = objrec::dds::chooseSecurityFolder(o.security, o.config);
  copts.fleet = objrec::fleetOptionsFromConfig(o.config);
  const std::chrono::milliseconds timeout(o.timeout_ms);
  copts.discovery_timeout = timeout;
  auto client = std::make_unique<objrec::Client>(copts);
  if (!client->waitForService(timeout))
    throw Error(ErrorCode::Timeout, "no objrec-service found on domain " + std::to_string(o.domain) + " within " +
                                        std::to_string(o.timeout_ms) + " ms" +
                                        (o.interface.empty() ? "" : " (interface " + o.interface + ")") +
                                        "; start one with `objrec-service --db FILE --domain " + std::to_string(o.domain) +
                                        "`, or drop --service to detect in this process");
  return client;
}

/// The answer of one image over DDS: an IMAGE request (objrec::Client::recognizeImage).
objrec::ImageReply askService(const Options& o, objrec::Client& client, const cv::Mat& img,
                              const std::optional<objrec::stereo::CameraInfo>& camera) {
  objrec::RequestOptions request;
  if (!o.objects.empty()) request.candidate_objects = objrec::cli::splitList(o.objects);
  objrec::stereo::Image image;
  image.mat = img;
  image.encoding = objrec::stereo::Encoding::Bgr8;
  return client.recognizeImage(image, camera, request, std::chrono::milliseconds(o.timeout_ms));
}

int runUnderwaterImage(const Options& o) {
  namespace uw = objrec::underwater;
  checkUnderwaterOptions(o);
  if (o.service && o.timeout_ms < 1) throw Error(ErrorCode::InvalidInput, "--timeout-ms must be >= 1");
  const uw::DetectorKind detector = uw::parseDetector(o.detector);
  const uw::UnderwaterParams params = o.service || o.config.empty() ? uw::parseUnderwaterParams("", "command line", o.sets)
                                                                    : uw::loadUnderwaterParams(o.config, o.sets);
  const std::vector<NamedPrimitive> primitives = loadPrimitives(o);  // a wrong name fails before the image work
  const std::string id = fs::path(o.images.image).stem().string();
  ojson doc;
  doc["file"] = o.images.image;
  doc["id"] = id;
  doc["mode"] = "image";
  std::string status;  // over DDS: the service's status
  try {
    // Over DDS the service is found first: the latency below is one request's, not discovery's.
    std::unique_ptr<objrec::Client> client = o.service ? connectService(o) : nullptr;
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat img = uw::readColourImage(o.images.image);
    std::optional<objrec::stereo::CameraInfo> camera;
    if (!o.images.camera_info.empty()) {
      camera = objrec::stereo::loadCameraInfo(o.images.camera_info);
      objrec::stereo::validateCameraInfo(*camera, o.images.camera_info);
      uw::checkCameraSize(int(camera->width), int(camera->height), img.size(), o.images.camera_info, o.images.image);
    }
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    if (camera) {
      const cv::Matx33d k = camera->Kmat();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) K(r, c) = k(r, c);
    }
    // The detections, masks and poses: in this process, or from the service (the same library call there).
    uw::ImageRecognition r;
    std::string poses_note;
    std::vector<uw::Detection> overlay;
    std::optional<objrec::ImageReply> reply;
    if (o.service) {
      reply = askService(o, *client, img, camera);
      status = objrec::toString(reply->status);
      if (!reply->ok()) throw Error(objrec::errorCodeOf(reply->status), status + ": " + reply->message);
      r = std::move(reply->output);
      poses_note = reply->poses_note;
      if (!o.save_masks.empty()) overlay = uw::toDetections(r);
    } else {
      const std::string excl_path = o.exclusion.empty() ? params.exclusion_mask : o.exclusion;
      const cv::Mat excl = excl_path.empty() ? cv::Mat() : uw::readMaskImage(excl_path, img.size(), "exclusion mask");
      std::vector<objrec::NamedPrimitive> named;
      for (const auto& np : primitives) named.push_back({np.name, np.primitive});
      uw::FrameOutput frame;
      r = uw::recognizeImage(img, params, detector, excl, named, camera ? std::optional<Eigen::Matrix3d>(K) : std::nullopt, &frame);
      overlay = std::move(frame.detections);
      if (primitives.empty() || !camera)
        poses_note = o.db.empty() ? "no --db: no primitive poses"
                     : primitives.empty() ? "the model database holds no primitive (objrec-enroll add-primitive)"
                                          : "no --camera-info: a pose from one image needs the camera matrix";
    }
    const auto t1 = std::chrono::steady_clock::now();
    if (!o.save_masks.empty()) {
      std::error_code ec;
      fs::create_directories(o.save_masks, ec);
      if (!fs::is_directory(o.save_masks)) throw Error(ErrorCode::Io, "--save-masks: cannot create the folder '" + o.save_masks + "'");
    }
    doc["width"] = r.width;
    doc["height"] = r.height;
    doc["detector"] = uw::toString(r.detector);
    if (camera) {
      doc["camera"] = {{"camera_info", o.images.camera_info}, {"fx", K(0, 0)}, {"fy", K(1, 1)}, {"cx", K(0, 2)}, {"cy", K(1, 2)}};
      if (!camera->undistorted()) doc["camera"]["note"] = "distortion not removed: the mono poses use K on the raw image";
    }
    if (!poses_note.empty()) doc["poses_note"] = poses_note;
    doc["detections"] = ojson::array();
    for (std::size_t i = 0; i < r.detections.size(); ++i) {
      const uw::ImageDetection& d = r.detections[i];
      ojson dj;
      dj["index"] = i;
      dj["box"] = {{"x0", d.box.x}, {"y0", d.box.y}, {"x1", d.box.x + d.box.width - 1}, {"y1", d.box.y + d.box.height - 1}};
      dj["score"] = d.score;
      dj["peak_ratio"] = d.peak_ratio;
      dj["area_px"] = d.area_px;
      dj["segments"] = d.segments;
      dj["dominant_directions_deg"] = d.dominant_directions_deg;
      if (!o.save_masks.empty()) {
        const std::string path = (fs::path(o.save_masks) / (id + ".mask" + std::to_string(i) + ".png")).string();
        if (!cv::imwrite(path, uw::rleToMask(d.mask_rle, cv::Size(r.width, r.height))))
          throw Error(ErrorCode::Io, "cannot write '" + path + "'");
        dj["mask"] = {{"png", path}};
      } else {
        dj["mask"] = {{"rle", {{"size", {r.height, r.width}}, {"counts", d.mask_rle}}}};
      }
      dj["poses"] = ojson::array();
      for (const uw::MonoPose& p : d.poses) {
        ojson pj;
        pj["object"] = p.object;
        pj["shape"] = objrec::toString(p.shape);
        if (p.shape == objrec::PrimitiveShape::Cylinder) {
          pj["radius_m"] = p.radius_m;
          pj["valid"] = p.valid;
          pj["reason"] = p.reason;
          if (p.has_pose) {
            pj["distance_m"] = p.distance_m;
            pj["axis_direction"] = vec3(p.axis_direction);
            pj["axis_point_m"] = vec3(p.axis_point_m);
            pj["T_camera_object"] = poseJson(p.T_camera_object);
          }
        } else {
          pj["sides_m"] = vec3(p.sides_m);
          pj["valid"] = p.valid;
          pj["reason"] = p.reason;
          if (p.has_pose) {
            pj["distance_m"] = p.distance_m;
            pj["rms_px"] = p.rms_px;
            pj["T_camera_object"] = poseJson(p.T_camera_object);
          }
        }
        dj["poses"].push_back(pj);
      }
      doc["detections"].push_back(dj);
    }
    if (!o.save_masks.empty()) {
      const std::string path = (fs::path(o.save_masks) / (id + ".overlay.png")).string();
      if (!cv::imwrite(path, uw::drawDetections(img, overlay))) throw Error(ErrorCode::Io, "cannot write '" + path + "'");
      doc["overlay"] = path;
    }
    const auto t2 = std::chrono::steady_clock::now();
    // Latency: from reading the image to the document, in this process or over DDS alike.
    doc["latency_ms"] = objrec::roundTo(std::chrono::duration<double, std::milli>(t2 - t0).count(), 2);
    doc["times_ms"] = {{"enhance", objrec::roundTo(r.ms_enhance, 2)},
                       {"detect", objrec::roundTo(r.ms_detect, 2)},
                       {"poses_and_output", objrec::roundTo(r.ms_poses + std::chrono::duration<double, std::milli>(t2 - t1).count(), 2)}};
    if (reply) {
      doc["status"] = status;
      doc["round_trip_ms"] = objrec::roundTo(reply->round_trip_ms, 2);
      doc["service_ms"] = objrec::roundTo(reply->service_ms, 2);
      doc["queue_ms"] = objrec::roundTo(reply->queue_ms, 2);
    }
  } catch (const Error& e) {
    spdlog::error("{}: {}", o.images.image, e.what());
    ojson err;
    err["file"] = o.images.image;
    err["id"] = id;
    if (!status.empty()) err["status"] = status;
    err["error"] = e.what();
    err["code"] = objrec::exitCodeFor(e.code());
    err["kind"] = objrec::toString(e.code());
    std::cout << err.dump() << std::endl;
    return objrec::exitCodeFor(e.code());
  }
  std::cout << doc.dump() << std::endl;
  return 0;
}

bool hasImages(const Options& o) {
  const auto& f = o.images;
  return !(f.left.empty() && f.right.empty() && f.calib.empty() && f.right_calib.empty() && f.depth.empty() &&
           f.camera_info.empty() && f.image.empty());
}

/// The id of the image request: the left (or depth) image's name without extension.
std::string imageId(const Options& o) {
  return fs::path(o.images.stereo() ? o.images.left : o.images.depth).stem().string();
}

/// The stereo settings: --stereo-config's `stereo:` section, else --config's, else the defaults (Table I).
objrec::stereo::StereoParams stereoParams(const Options& o) {
  if (!o.stereo_config.empty()) return objrec::stereo::loadStereoParams(o.stereo_config);
  if (!o.config.empty()) return objrec::stereo::loadStereoParams(o.config);
  return {};
}

/// Image options are one request in place of cloud files; the stereo settings come from --stereo-config.
void checkInputs(const Options& o) {
  if (hasImages(o) && !o.files.empty())
    throw Error(ErrorCode::InvalidInput, "give cloud files or image options (--left/--right or --depth), not both");
  if (!hasImages(o) && !o.stereo_config.empty())
    throw Error(ErrorCode::InvalidInput, "--stereo-config applies to image inputs (--left/--right or --depth) only");
  if (!hasImages(o) && o.files.empty())
    throw Error(ErrorCode::InvalidInput,
                "no input: give cloud files, or --left L --right R --calib C, or --depth D --camera-info CI");
}

// ---- predictions CSV (objrec-eval's format) ------------------------------------------------------------------

std::string fixed(double v, int decimals) {
  const double r = objrec::roundTo(v, decimals);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, r);
  return buf;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

class PredictionsCsv {
 public:
  explicit PredictionsCsv(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp") {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw Error(ErrorCode::Io, "cannot write the CSV file '" + tmp_ + "'");
    out_ << "id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms\n";
  }
  ~PredictionsCsv() {
    if (!committed_) {
      out_.close();
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }

  void add(const std::string& id, const objrec::RecognitionOutput* output, double latency_ms) {
    const std::string latency = fixed(latency_ms, 3);
    bool any = false;
    const objrec::ClusterResult* best = nullptr;
    if (output)
      for (const auto& c : output->clusters) {
        if (!best || c.score > best->score) best = &c;
        if (!c.valid || c.object == objrec::kUnknownObject) continue;
        any = true;
        const objrec::PoseTQ p = objrec::toPoseTQ(c.T_sensor_object);
        out_ << csvField(id) << "," << csvField(c.object) << "," << fixed(p.t.x(), 6) << "," << fixed(p.t.y(), 6) << ","
             << fixed(p.t.z(), 6) << "," << fixed(p.q.x(), 7) << "," << fixed(p.q.y(), 7) << "," << fixed(p.q.z(), 7)
             << "," << fixed(p.q.w(), 7) << "," << fixed(c.fitness, 4) << "," << fixed(c.score, 4) << "," << latency << "\n";
      }
    if (!any)
      out_ << csvField(id) << "," << objrec::kUnknownObject << ",,,,,,,," << fixed(best ? best->fitness : 0.0, 4) << ","
           << fixed(best ? best->score : 0.0, 4) << "," << latency << "\n";
  }

  void commit() {
    out_.flush();
    if (!out_) throw Error(ErrorCode::Io, "writing '" + tmp_ + "' failed");
    out_.close();
    std::error_code ec;
    fs::rename(tmp_, path_, ec);
    if (ec) throw Error(ErrorCode::Io, "cannot move '" + tmp_ + "' to '" + path_ + "': " + ec.message());
    committed_ = true;
  }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

// ---- the offline path: database file -> library -> recogniser -> one answer per file ----------------------

// Offline and over DDS alike: one JSON document per input (the image set, or each file), each input's error
// reported in its document, and the exit code of the first failure. `recognise(file, doc)` ("" for the image
// set) adds its own keys to `doc` and returns the output and the latency it counts.
template <class Recognise>
int recogniseEach(const Options& o, std::optional<PredictionsCsv>& csv, Recognise&& recognise) {
  std::optional<ErrorCode> first_failure;
  const std::vector<std::string> inputs = hasImages(o) ? std::vector<std::string>{""} : o.files;
  for (const std::string& file : inputs) {
    const bool images = file.empty();
    const std::string id = images ? imageId(o) : fs::path(file).stem().string();
    ojson doc;
    doc["file"] = images ? (o.images.stereo() ? o.images.left : o.images.depth) : file;
    doc["id"] = id;
    try {
      const auto [out, latency] = recognise(file, doc);
      const ojson result = objrec::toJson(out);
      for (auto it = result.begin(); it != result.end(); ++it) doc[it.key()] = it.value();
      if (csv) csv->add(id, &out, latency);
    } catch (const Error& e) {
      spdlog::error("{}: {}", file, e.what());
      doc["error"] = e.what();
      doc["code"] = objrec::exitCodeFor(e.code());
      doc["kind"] = objrec::toString(e.code());
      if (!first_failure) first_failure = e.code();
      if (csv) csv->add(id, nullptr, 0.0);
    }
    std::cout << doc.dump() << std::endl;  // one line per file, flushed: a consumer sees each as it comes
  }
  if (csv) csv->commit();
  return first_failure ? objrec::exitCodeFor(*first_failure) : 0;
}

int runOffline(const Options& o, const objrec::Config& config) {
  // Everything about the command line is checked before the (possibly slow) library build.
  const objrec::RequestOptions request = requestOptions(o);
  checkInputs(o);
  const objrec::stereo::StereoParams stereo_params = stereoParams(o);
  if (o.db.empty()) throw Error(ErrorCode::InvalidInput, "--db FILE (the model database) is required");
  std::error_code ec;
  if (!fs::exists(o.db, ec)) throw Error(ErrorCode::NotFound, "model database " + o.db + " does not exist");
  std::optional<PredictionsCsv> csv;
  if (!o.csv.empty()) csv.emplace(o.csv);

  // The catalogue, as the service loads it.
  const auto t_load = std::chrono::steady_clock::now();
  const auto library = objrec::loadModelLibrary(o.db, config.recognition);
  spdlog::debug("loaded {} objects, {} views (catalogue version {}) in {:.0f} ms", library->objects().size(),
                library->views().size(), library->catalogueVersion(),
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_load).count());
  if (library->views().empty() && library->primitives().empty())
    spdlog::warn("model database {} holds no views and no primitives: every cluster will be unknown", o.db);
  if (library->missingDescriptors() > 0)
    spdlog::warn("{} view(s) lack descriptors for the configured FPFH radii and were described at load; run "
                 "`objrec-enroll --db {} reindex` to store them",
                 library->missingDescriptors(), o.db);
  for (const auto& name : request.candidate_objects)
    if (!library->findObject(name)) {
      std::string known;
      for (const auto& obj : library->objects()) known += (known.empty() ? "" : ", ") + obj->name;
      throw Error(ErrorCode::NotFound,
                  "--objects: unknown object '" + name + "'; enrolled objects: " + (known.empty() ? "(none)" : known));
    }
  const objrec::Recognizer recognizer(config.recognition, library);

  return recogniseEach(o, csv, [&](const std::string& file, ojson& doc) {
    const bool images = file.empty();
    objrec::PointCloud cloud;
    objrec::RequestOptions this_request = request;
    const auto t0 = std::chrono::steady_clock::now();
    if (images) {
      std::optional<objrec::stereo::WorldBox> roi_box;
      if (request.crop_box) roi_box = objrec::stereo::WorldBox{request.crop_box->min, request.crop_box->max};
      objrec::stereo::ImageCloud ic = objrec::stereo::cloudFromFiles(o.images, stereo_params, roi_box);
      if (ic.world.valid && !this_request.T_world_sensor) this_request.T_world_sensor = ic.world.T_world_camera;
      doc["world_frame"] = ic.world.valid ? "resolved" : (ic.world.reason.empty() ? "none" : ic.world.reason);
      doc["images_ms"] = objrec::roundTo(ic.times.total_ms, 2);
      cloud = std::move(ic.cloud);
    } else {
      cloud = objrec::loadCloudChecked(file, config.recognition.input);
    }
    const auto t1 = std::chrono::steady_clock::now();
    objrec::RecognitionOutput out = recognizer.recognize(cloud, this_request);
    const auto t2 = std::chrono::steady_clock::now();
    // Latency counts what the robot waits for: the images' processing too, not the reading of a cloud file.
    const double latency = std::chrono::duration<double, std::milli>(t2 - (images ? t0 : t1)).count();
    doc["latency_ms"] = objrec::roundTo(latency, 2);
    return std::make_pair(std::move(out), latency);
  });
}

// ---- the DDS path: the same files and options, answered by a running objrec-service -------------------------

int runService(const Options& o, const objrec::Config& config) {
  const objrec::RequestOptions request = requestOptions(o);
  checkInputs(o);
  if (!o.stereo_config.empty())
    throw Error(ErrorCode::InvalidInput, "--stereo-config applies offline (--db); a service uses its own stereo settings");
  if (o.timeout_ms < 1) throw Error(ErrorCode::InvalidInput, "--timeout-ms must be >= 1");
  if (o.threads) throw Error(ErrorCode::InvalidInput, "--threads applies to offline recognition (--db) only");
  const std::chrono::milliseconds timeout(o.timeout_ms);
  std::optional<PredictionsCsv> csv;
  if (!o.csv.empty()) csv.emplace(o.csv);

  objrec::ClientOptions copts;
  copts.domain = o.domain;
  copts.network_interface = o.interface;
  copts.security_folder = objrec::dds::chooseSecurityFolder(o.security, o.config);
  copts.fleet = objrec::fleetOptionsFromConfig(o.config);
  copts.shard_merge.scoring = config.recognition.scoring;  // a sharded database's answers are merged with these
  copts.shard_merge.acceptance = config.recognition.acceptance;
  copts.discovery_timeout = timeout;
  objrec::Client client(copts);
  if (!client.waitForService(timeout))
    throw Error(ErrorCode::Timeout, "no objrec-service found on domain " + std::to_string(o.domain) + " within " +
                                        std::to_string(o.timeout_ms) + " ms" +
                                        (o.interface.empty() ? "" : " (interface " + o.interface + ")") +
                                        "; start one with `objrec-service --db FILE --domain " + std::to_string(o.domain) +
                                        "`, or pass --db FILE to recognise offline");

  return recogniseEach(o, csv, [&](const std::string& file, ojson& doc) {
    const bool images = file.empty();
    objrec::RecognitionReply r;
    if (images && o.images.stereo()) {
      if (o.images.left.empty() || o.images.right.empty() || o.images.calib.empty())
        throw Error(ErrorCode::InvalidInput, "a stereo pair needs --left, --right and --calib");
      const objrec::stereo::StereoCalibration calib =
          objrec::stereo::loadCalibrationFiles(o.images.calib, o.images.right_calib);
      r = client.recognizeStereo(objrec::stereo::readImage(o.images.left), objrec::stereo::readImage(o.images.right),
                                 calib.left, calib.right, request, timeout);
    } else if (images) {
      if (o.images.depth.empty() || o.images.camera_info.empty())
        throw Error(ErrorCode::InvalidInput, "a depth image needs --depth and --camera-info");
      r = client.recognizeDepth(objrec::stereo::readImage(o.images.depth, true),
                                objrec::stereo::loadCameraInfo(o.images.camera_info),
                                o.images.image.empty() ? objrec::stereo::Image{} : objrec::stereo::readImage(o.images.image),
                                request, timeout);
    } else {
      const objrec::PointCloud cloud = objrec::loadCloudChecked(file, config.recognition.input);
      r = client.recognize(cloud, request, timeout);
    }
    if (!r.ok()) {
      doc["status"] = objrec::toString(r.status);
      throw Error(objrec::errorCodeOf(r.status), std::string(objrec::toString(r.status)) + ": " + r.message);
    }
    doc["latency_ms"] = objrec::roundTo(r.round_trip_ms, 2);
    doc["status"] = objrec::toString(r.status);
    doc["service_ms"] = objrec::roundTo(r.service_ms, 2);
    doc["queue_ms"] = objrec::roundTo(r.queue_ms, 2);
    return std::make_pair(std::move(r.output), r.round_trip_ms);
  });
}

}  // namespace

int main(int argc, char** argv) {
  objrec::cli::setupLogging("objrec-recognize");
  CLI::App app{"objrec-recognize: recognise the objects in cloud files (.pcd/.ply) against a model database (--db) or a running objrec-service (no --db)"};
  app.footer("Prints one JSON document per file on stdout (JSON Lines). " + objrec::cli::exitCodeHelp() +
             " With some files failed, the exit code is that of the first failure.");
  Options o;
  app.add_option("--db", o.db, "model database file (opened read-only; never created)");
  app.add_option("--config", o.config, "YAML config (see --print-config); default: the documented defaults");
  app.add_flag("-v,--verbose", o.verbose, "debug logging on stderr");
  app.add_flag("--print-config", o.print_config, "print the effective config, every key documented, and exit");
  app.add_option("--threads", o.threads, "worker threads per request (recognition.threads); 0 = all cores");
  app.add_option("--crop", o.crop, "crop box xmin,ymin,zmin,xmax,ymax,zmax [m] (world frame with --world-transform)");
  app.add_option("--world-transform", o.world_transform, "T_world_sensor as tx,ty,tz,qx,qy,qz,qw (or 16 numbers, row-major)");
  app.add_option("--objects", o.objects, "restrict the search to these objects, comma-separated");
  app.add_option("--threshold", o.threshold, "acceptance threshold in [0, 1] (scoring.accept_threshold)");
  app.add_flag("--remove-plane", o.remove_plane, "remove the dominant plane (a table) before clustering");
  app.add_option("--csv", o.csv, "also write predictions as CSV (objrec-eval's columns)");
  app.add_option("files", o.files, "cloud files (.pcd/.ply), sensor frame, metres");
  app.add_option("--left", o.images.left, "stereo: left image (PNG/TIFF/...), instead of cloud files");
  app.add_option("--right", o.images.right, "stereo: right image");
  app.add_option("--calib", o.images.calib, "stereo: camera_info YAML (both cameras, or the left with --right-calib) or Middlebury calib.txt");
  app.add_option("--right-calib", o.images.right_calib, "stereo: the right camera's camera_info YAML");
  app.add_option("--depth", o.images.depth, "depth image: 16-bit in mm or float in m, instead of cloud files");
  app.add_option("--camera-info", o.images.camera_info,
                 "depth image: its camera_info YAML; with --image alone: the camera of the mono primitive poses");
  app.add_option("--image", o.images.image,
                 "depth image: registered intensity or colour image (for a marker world frame); without --depth: one "
                 "underwater colour image for the 2-D detectors");
  app.add_option("--detector", o.detector, "--image alone: shape (ROI_shape) | area (ROI_area) | colour (ROI_colour)")
      ->check(CLI::IsMember({"shape", "area", "colour"}));
  app.add_option("--save-masks", o.save_masks, "--image alone: write each mask and an overlay image into this folder (created)");
  app.add_option("--exclusion", o.exclusion, "--image alone: mask image (255 = excluded, e.g. the vehicle's arm); default: underwater.exclusion_mask");
  app.add_option("--set", o.sets, "--image alone: override one key of the `underwater:` section, KEY=VALUE (e.g. shape.clusters=4); repeatable");
  app.add_flag("--service", o.service, "--image alone: ask a running objrec-service (an IMAGE request over DDS; "
               "--domain, --interface, --timeout-ms, --security apply) instead of detecting in this process");
  app.add_option("--stereo-config", o.stereo_config, "offline image inputs: YAML with a `stereo:` section (docs/stereo.md); default: --config's");
  app.add_option("--domain", o.domain, "without --db: DDS domain of the objrec-service to ask")->capture_default_str();
  app.add_option("--interface", o.interface, "without --db: network interface for DDS ('lo' = loopback only)");
  app.add_option("--security", o.security, "without --db: " "DDS Security identity folder (scripts/make-security.sh DIR: DIR/recognizer); default: --config's dds.security");
  app.add_option("--timeout-ms", o.timeout_ms, "without --db: how long to wait for the service, and for each answer")
      ->capture_default_str();

  return objrec::cli::run(app, argc, argv, [&]() -> int {
    objrec::cli::setVerbose(o.verbose);
    for (const CLI::Option* opt : app.get_options())
      if (opt->count() > 0) o.explicit_options.push_back(opt->get_name());
    const bool image_mode = underwaterImage(o) && !o.print_config;
    if (!image_mode)
      for (const char* name : {"--detector", "--save-masks", "--exclusion", "--set", "--service"})
        if (app.get_option(name)->count() > 0)
          throw Error(ErrorCode::InvalidInput, std::string(name) + " applies to an underwater image (--image without --depth) only");
    objrec::Config config = objrec::cli::loadConfigOrDefaults(o.config);
    if (o.threads) {
      if (*o.threads < 0) throw Error(ErrorCode::InvalidInput, "--threads must be >= 0 (0 = all cores)");
      config.recognition.threads = *o.threads;
    }
    objrec::validateConfig(config);
    if (o.print_config) {
      std::cout << objrec::configToYaml(config, true) << objrec::stereo::stereoParamsToYaml(stereoParams(o), true);
      return 0;
    }
    if (image_mode) return runUnderwaterImage(o);
    if (!o.config.empty()) stereoParams(o);  // a typo in the config's stereo section is an error on every run
    return o.db.empty() ? runService(o, config) : runOffline(o, config);
  });
}
