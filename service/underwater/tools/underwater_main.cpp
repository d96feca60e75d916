// objrec-underwater: seed 000's underwater image pipeline from the command line, with the same library calls
// (enhance, roiShape / roiArea / roiColour, monoCylinderPose) that a service would make.
//
//   objrec-underwater detect --image F [--detector shape|area|colour] [--out-mask F] [--overlay F] [--json]
//                            [--camera fx,fy,cx,cy [--radius R | --db models.db --object NAME]]
//                            [--exclusion MASK] [--config F] [--set KEY=VALUE]...
//   objrec-underwater eval --dataset DIR [--detector ...] [--predictions OUT.csv] [--report OUT.json]
//                          [--per-group] [--config F] [--set KEY=VALUE]...
//   objrec-underwater print-config [--config F] [--set KEY=VALUE]...
//
// --config: a YAML file with an `underwater:` section (config/objrec.yaml); --set overrides one key of the
// section, e.g. --set shape.clusters=4 --set enhance.clahe=false. --db/--object take the cylinder's radius, or
// the box's sides (then the mono pose is the box's, monoBoxPose), from a primitive enrolled with `objrec-enroll
// add-primitive` (the database is opened read-only). Exit codes as every objrec tool (--help).
#include "cli_common.hpp"

#include "objrec/error.hpp"
#include "objrec/model_db.hpp"
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/underwater.hpp"
#include "objrec/underwater/underwater_config.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>

namespace {

using namespace objrec;
using namespace objrec::underwater;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

cv::Mat readImage(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "image '" + path + "' does not exist");
  // libjpeg decodes a truncated JPEG with grey rows and only a warning: a JPEG must end with its EOI marker.
  std::ifstream f(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (bytes.size() >= 2 && uchar(bytes[0]) == 0xFF && uchar(bytes[1]) == 0xD8) {
    const std::size_t tail = bytes.find_last_not_of('\0');
    if (tail == std::string::npos || tail < 1 || uchar(bytes[tail - 1]) != 0xFF || uchar(bytes[tail]) != 0xD9)
      throw Error(ErrorCode::InvalidInput, "image '" + path + "' is a truncated JPEG (no end-of-image marker)");
  }
  cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) throw Error(ErrorCode::InvalidInput, "image '" + path + "' cannot be decoded (empty, truncated or not an image)");
  return img;
}

// What one frame gives: detections (ROI_shape's, or one box per ROI component for area/colour) and their mask.
struct FrameOutput {
  std::vector<Detection> detections;
  cv::Mat mask;  // union, input size
  double ms_enhance = 0, ms_detect = 0;
};

// ROI_area / ROI_colour give a mask, not objects: each component above shape.min_area becomes a box.
std::vector<Detection> componentsAsDetections(const cv::Mat& roi, double min_area) {
  std::vector<Detection> out;
  cv::Mat cc, stats, centroids;
  const int n = cv::connectedComponentsWithStats(roi, cc, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area * double(roi.total())) continue;
    Detection d;
    d.mask = cc == i;
    d.box = cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
                     stats.at<int>(i, cv::CC_STAT_HEIGHT));
    d.area = area;
    d.score = 1.0;
    d.valid = true;
    out.push_back(std::move(d));
  }
  return out;
}

FrameOutput runFrame(const cv::Mat& image, const UnderwaterParams& p, const std::string& detector, const cv::Mat& exclusion) {
  FrameOutput out;
  auto t0 = Clock::now();
  const cv::Mat enhanced = enhance(image, p.enhance);  // seed 3.1
  out.ms_enhance = msSince(t0);
  t0 = Clock::now();
  if (detector == "shape") {
    out.detections = roiShape(enhanced, p.shape, exclusion).detections;
  } else {
    const cv::Mat roi = detector == "area" ? roiArea(enhanced, p.area) : roiColour(enhanced, p.colour);
    out.detections = componentsAsDetections(roi, p.shape.min_area);
  }
  out.ms_detect = msSince(t0);
  out.mask = cv::Mat::zeros(image.size(), CV_8UC1);
  for (const auto& d : out.detections) out.mask |= d.mask;
  return out;
}

nlohmann::json boxJson(const cv::Rect& b) {
  return {{"x0", b.x}, {"y0", b.y}, {"x1", b.x + b.width - 1}, {"y1", b.y + b.height - 1}};
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

nlohmann::json summaryJson(const ScoreSummary& s) {
  return {{"frames", s.frames},
          {"target_frames", s.target_frames},
          {"tp", s.tp},
          {"fp", s.fp},
          {"fn", s.fn},
          {"tn", s.tn},
          {"precision", s.precision()},
          {"recall", s.recall()},
          {"f", s.f()},
          {"precision_target_frames_only", s.precisionTargetsOnly()},
          {"f_target_frames_only", s.fTargetsOnly()},
          {"pixel_tp", s.px_tp},
          {"pixel_fp", s.px_fp},
          {"pixel_fn", s.px_fn},
          {"pixel_on_other_objects", s.px_other},
          {"pixel_precision", s.pixelPrecision()},
          {"pixel_recall", s.pixelRecall()},
          {"mean_box_iou_target_frames", s.meanIoU()}};
}

void printSummary(const std::string& name, const ScoreSummary& s) {
  std::printf("%-12s frames %3d (targets %3d)  TP %3d FP %3d FN %3d TN %3d  P %.2f R %.2f F %.2f | targets only: P %.2f F %.2f | "
              "pixel P %.2f R %.2f | mean IoU %.2f\n",
              name.c_str(), s.frames, s.target_frames, s.tp, s.fp, s.fn, s.tn, s.precision(), s.recall(), s.f(),
              s.precisionTargetsOnly(), s.fTargetsOnly(), s.pixelPrecision(), s.pixelRecall(), s.meanIoU());
}

UnderwaterParams loadParams(const std::string& config, const std::vector<std::string>& sets) {
  return config.empty() ? parseUnderwaterParams("", "command line", sets) : loadUnderwaterParams(config, sets);
}

cv::Mat readExclusion(const std::string& path, cv::Size size) {
  if (path.empty()) return cv::Mat();
  if (!std::filesystem::exists(path)) throw Error(ErrorCode::NotFound, "exclusion mask '" + path + "' does not exist");
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw Error(ErrorCode::InvalidInput, "exclusion mask '" + path + "' cannot be decoded");
  if (m.size() != size)
    throw Error(ErrorCode::InvalidInput, "exclusion mask '" + path + "' is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                             ", the image " + std::to_string(size.width) + "x" + std::to_string(size.height));
  return m > 127;
}

// The primitive `object` enrolled in `db`. NotFound for an unknown object, InvalidInput for a view-based one
// (the mono pose needs a known shape).
Primitive loadPrimitive(const std::string& db_path, const std::string& object) {
  auto db = ModelDatabase::open(db_path, OpenMode::ReadOnly);
  const std::optional<Primitive> p = db.getPrimitive(object);  // NotFound names the known objects
  if (!p)
    throw Error(ErrorCode::InvalidInput, "object '" + object + "' in " + db_path +
                                             " is view-based, not a primitive: the mono pose needs a cylinder or a box "
                                             "(objrec-enroll add-primitive --object NAME --cylinder R | --box A,B,C)");
  return *p;
}

nlohmann::json poseJson(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d t = T.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

}  // namespace

int main(int argc, char** argv) {
  cli::setupLogging("objrec-underwater");
  CLI::App app{"objrec-underwater: underwater image enhancement, ROI detection and mono cylinder pose (seed 000)"};
  app.require_subcommand(1);
  std::string config, detector = "shape", image, out_mask, overlay, camera, exclusion, dataset, predictions, report;
  std::vector<std::string> sets;
  std::string db_path, object;
  double radius = 0;
  bool json = false, per_group = false, verbose = false;
  auto common = [&](CLI::App* c) {
    c->add_option("--config", config, "YAML with an `underwater:` section (config/objrec.yaml)");
    c->add_option("--set", sets, "override one key of the section, KEY=VALUE (e.g. shape.clusters=4); repeatable");
    c->add_flag("-v,--verbose", verbose, "debug logging");
  };
  CLI::App* det = app.add_subcommand("detect", "detect the man-made object in one image");
  common(det);
  det->add_option("--image", image, "input colour image")->required();
  det->add_option("--detector", detector, "shape (ROI_shape) | area (ROI_area) | colour (ROI_colour)")
      ->check(CLI::IsMember({"shape", "area", "colour"}));
  det->add_option("--out-mask", out_mask, "write the detections' mask (PNG, 255 = detected)");
  det->add_option("--overlay", overlay, "write the image with contours and boxes drawn on it");
  det->add_option("--exclusion", exclusion, "mask image (255 = excluded, e.g. the vehicle's arm); default: the config's");
  det->add_option("--camera", camera, "fx,fy,cx,cy [px]: the mono pose of the detected cylinder (radius from --radius, --db/--object or the config) or box (--db/--object)");
  auto* radius_opt =
      det->add_option("--radius", radius, "cylinder radius [m] for the mono pose (default: the config's cylinder.radius)");
  auto* db_opt = det->add_option("--db", db_path, "model database (objrec-enroll): with --object, the cylinder's radius");
  auto* object_opt = det->add_option("--object", object, "a primitive of --db: a cylinder's radius, or a box's sides, for the mono pose");
  db_opt->excludes(radius_opt);
  object_opt->excludes(radius_opt);
  det->add_flag("--json", json, "print the detections as JSON");
  CLI::App* ev = app.add_subcommand("eval", "score the detector on a labelled image dataset (seed Tables 1-2)");
  common(ev);
  ev->add_option("--dataset", dataset, "dataset folder (objects.csv + masks, or SUIM images with .RO/.WR masks)")->required();
  ev->add_option("--detector", detector, "shape | area | colour")->check(CLI::IsMember({"shape", "area", "colour"}));
  ev->add_option("--predictions", predictions, "CSV: image,instance,x0,y0,x1,y1,score (one row `none` per empty frame)");
  ev->add_option("--report", report, "JSON report: totals, per group, per frame, timings");
  ev->add_flag("--per-group", per_group, "also print the figures of each group (TrashCan video)");
  CLI::App* pc = app.add_subcommand("print-config", "print the underwater section (with --config and --set applied)");
  common(pc);
  app.footer(cli::exitCodeHelp());

  return cli::run(app, argc, argv, [&]() -> int {
    cli::setVerbose(verbose);
    UnderwaterParams params = loadParams(config, sets);
    if (pc->parsed()) {
      std::cout << underwaterParamsToYaml(params, true);
      return 0;
    }
    if (det->parsed()) {
      if (db_path.empty() != object.empty())
        throw Error(ErrorCode::InvalidInput, "--db and --object go together (the cylinder primitive OBJECT of database DB)");
      if (!object.empty() && camera.empty())
        throw Error(ErrorCode::InvalidInput, "--object needs --camera fx,fy,cx,cy: the mono pose needs the camera matrix");
      if (radius_opt->count() > 0 && !(radius > 0 && std::isfinite(radius)))
        throw Error(ErrorCode::InvalidInput, "--radius must be a positive number of metres, not " + std::to_string(radius));
      // Read the database before the image work: a wrong name fails at once.
      const std::optional<Primitive> primitive = object.empty() ? std::nullopt : std::optional(loadPrimitive(db_path, object));
      const bool box = primitive && primitive->shape == PrimitiveShape::Box;
      const cv::Mat img = readImage(image);
      const cv::Mat excl = readExclusion(exclusion.empty() ? params.exclusion_mask : exclusion, img.size());
      FrameOutput out;
      try {
        out = runFrame(img, params, detector, excl);
      } catch (const cv::Exception& e) {
        throw Error(ErrorCode::InvalidInput, std::string("OpenCV refused the input: ") + e.what());
      }
      if (!out_mask.empty() && !cv::imwrite(out_mask, out.mask)) throw Error(ErrorCode::Io, "cannot write '" + out_mask + "'");
      if (!overlay.empty()) {
        cv::Mat o = img.clone();
        for (const auto& d : out.detections) {
          cv::rectangle(o, d.box, cv::Scalar(0, 255, 255), 1);
          if (!d.contour.empty()) cv::polylines(o, std::vector<std::vector<cv::Point>>{d.contour}, true, cv::Scalar(0, 0, 255), 2);
        }
        if (!cv::imwrite(overlay, o)) throw Error(ErrorCode::Io, "cannot write '" + overlay + "'");
      }
      nlohmann::json j;
      j["image"] = image;
      j["width"] = img.cols;
      j["height"] = img.rows;
      j["detector"] = detector;
      j["ms_enhance"] = out.ms_enhance;
      j["ms_detect"] = out.ms_detect;
      j["detections"] = nlohmann::json::array();
      Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
      if (!camera.empty()) {
        const auto c = cli::parseNumbers("--camera", camera, 4);
        K << c[0], 0, c[2], 0, c[1], c[3], 0, 0, 1;
      }
      MonoCylinderParams cyl = params.cylinder;
      if (radius > 0) cyl.radius = radius;
      if (primitive && !box) cyl.radius = primitive->radius;
      if (!object.empty()) j["object"] = object;
      for (const auto& d : out.detections) {
        nlohmann::json dj = {{"box", boxJson(d.box)}, {"score", d.score}, {"peak_ratio", d.peak_ratio}, {"area_px", d.area},
                             {"cluster", d.cluster}, {"segments", d.segments.size()}};
        dj["dominant_directions_deg"] = nlohmann::json::array();
        for (double a : d.dominant_directions) dj["dominant_directions_deg"].push_back(a * 180.0 / M_PI);
        if (!camera.empty() && box) {
          const auto corners = boxSilhouetteCorners(d, img);
          BoxPose pose;
          if (corners) pose = monoBoxPose(*corners, K, primitive->sides);
          else pose.reason = "the silhouette does not simplify to 4 or 6 corners";
          nlohmann::json bj = {{"valid", pose.valid},
                               {"reason", pose.reason},
                               {"sides_m", {primitive->sides.x(), primitive->sides.y(), primitive->sides.z()}}};
          if (corners) {
            bj["corners_px"] = nlohmann::json::array();
            for (const auto& c : *corners) bj["corners_px"].push_back({c.x, c.y});
          }
          if (pose.valid || pose.rms_px > 0) {  // also the pose found when it reprojects too far off
            bj["distance_m"] = pose.distance;
            bj["rms_px"] = pose.rms_px;
            bj["T_camera_object"] = poseJson(pose.T_camera_object);
          }
          dj["box_pose"] = bj;  // "box" is the 2-D bounding box
        } else if (!camera.empty()) {
          const auto lines = cylinderContourLines(d, img);
          CylinderPose pose;
          if (lines) pose = monoCylinderPose(lines->first, lines->second, K, cyl);
          else pose.reason = "no two contour lines along the dominant direction";
          nlohmann::json pj = {{"valid", pose.valid}, {"reason", pose.reason}, {"radius_m", cyl.radius}};
          if (pose.valid) {
            pj["distance_m"] = pose.distance;
            pj["axis_direction"] = {pose.axis_direction.x(), pose.axis_direction.y(), pose.axis_direction.z()};
            pj["axis_point_m"] = {pose.axis_point.x(), pose.axis_point.y(), pose.axis_point.z()};
            pj["T_camera_object"] = poseJson(pose.T_camera_object);
          }
          dj["cylinder"] = pj;
        }
        j["detections"].push_back(dj);
      }
      if (json) {
        std::cout << j.dump(2) << "\n";
      } else {
        for (const auto& dj : j["detections"])
          std::cout << "box " << dj["box"]["x0"] << "," << dj["box"]["y0"] << "," << dj["box"]["x1"] << "," << dj["box"]["y1"]
                    << " score " << dj["score"] << "\n";
        if (out.detections.empty()) std::cout << "no detection\n";
      }
      return 0;
    }

    // eval
    const std::vector<ImageFrame> frames = readImageDataset(dataset);
    std::ofstream csv;
    if (!predictions.empty()) {
      csv.open(predictions);
      if (!csv) throw Error(ErrorCode::Io, "cannot write '" + predictions + "'");
      csv << "image,instance,x0,y0,x1,y1,score\n";
    }
    ScoreSummary total;
    std::map<std::string, ScoreSummary> groups;
    std::vector<double> t_enh, t_det, t_all;
    nlohmann::json per_frame = nlohmann::json::array();
    for (const auto& f : frames) {
      const cv::Mat img = readImage(f.image_path);
      const cv::Mat truth = loadTargetMask(f, img.size());
      const cv::Mat excl = readExclusion(params.exclusion_mask, img.size());
      const FrameOutput out = runFrame(img, params, detector, excl);
      std::vector<ScoredBox> boxes;
      for (const auto& d : out.detections) boxes.push_back({d.box, d.score});
      const FrameScore s = scoreFrame(f.targets, boxes, truth, out.mask);
      total.add(s);
      groups[f.group].add(s);
      t_enh.push_back(out.ms_enhance);
      t_det.push_back(out.ms_detect);
      t_all.push_back(out.ms_enhance + out.ms_detect);
      if (csv.is_open()) {
        if (out.detections.empty()) csv << f.id << ",none,,,,,\n";
        for (std::size_t i = 0; i < out.detections.size(); ++i) {
          const auto& b = out.detections[i].box;
          csv << f.id << "," << i << "," << b.x << "," << b.y << "," << b.x + b.width - 1 << "," << b.y + b.height - 1 << ","
              << out.detections[i].score << "\n";
        }
      }
      per_frame.push_back({{"image", f.id}, {"targets", f.targets.size()}, {"detections", boxes.size()}, {"tp", s.tp}, {"fp", s.fp},
                           {"fn", s.fn}, {"best_box_iou", s.best_iou}, {"ms", out.ms_enhance + out.ms_detect}});
      spdlog::debug("{}: {} detection(s), TP {} FP {} FN {}, IoU {:.2f}", f.id, boxes.size(), s.tp, s.fp, s.fn, s.best_iou);
    }
    if (per_group)
      for (const auto& [g, s] : groups) printSummary(g.empty() ? "(top)" : g, s);
    printSummary("all", total);
    std::printf("time per frame [ms]: enhance mean %.1f, detect mean %.1f, total mean %.1f p50 %.1f p95 %.1f\n",
                std::accumulate(t_enh.begin(), t_enh.end(), 0.0) / t_enh.size(), std::accumulate(t_det.begin(), t_det.end(), 0.0) / t_det.size(),
                std::accumulate(t_all.begin(), t_all.end(), 0.0) / t_all.size(), percentile(t_all, 0.5), percentile(t_all, 0.95));
    if (!report.empty()) {
      nlohmann::json r;
      r["dataset"] = dataset;
      r["detector"] = detector;
      r["config"] = underwaterParamsToYaml(params, false);
      r["total"] = summaryJson(total);
      for (const auto& [g, s] : groups) r["groups"][g.empty() ? "(top)" : g] = summaryJson(s);
      r["ms_per_frame"] = {{"enhance_mean", std::accumulate(t_enh.begin(), t_enh.end(), 0.0) / t_enh.size()},
                           {"detect_mean", std::accumulate(t_det.begin(), t_det.end(), 0.0) / t_det.size()},
                           {"total_p50", percentile(t_all, 0.5)},
                           {"total_p95", percentile(t_all, 0.95)}};
      r["frames"] = per_frame;
      std::ofstream o(report);
      if (!o) throw Error(ErrorCode::Io, "cannot write '" + report + "'");
      o << r.dump(2) << "\n";
    }
    return 0;
  });
}
