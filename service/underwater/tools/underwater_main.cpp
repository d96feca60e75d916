// objrec-underwater: seed 000's underwater image pipeline from the command line, with the same library calls
// (enhance, roiShape / roiArea / roiColour, monoCylinderPose) that a service would make.
//
//   objrec-underwater detect --image F [--detector shape|area|colour] [--out-mask F] [--overlay F] [--json]
//                            [--camera fx,fy,cx,cy [--radius R | --db models.db --object NAME]]
//                            [--exclusion MASK] [--config F] [--set KEY=VALUE]...
//   objrec-underwater eval --dataset DIR [--detector ...] [--predictions OUT.csv] [--report OUT.json]
//                          [--per-group] [--config F] [--set KEY=VALUE]...
//   objrec-underwater fit-cylinder --cloud F.pcd [--method ransac|pso|de|pcl|all] [--radius R | --db DB --object NAME]
//                                  [--mask M.png] [--max-z Z] [--remove-plane] [--json] [--config F] [--set KEY=VALUE]...
//   objrec-underwater bench-cylinder [--clouds N] [--first-seed S] [--points P] [--method ...] [--known-radius] [--json]
//   objrec-underwater bench-generated --dataset DIR [--dataset DIR2 ...] [--matcher bm|sgbm|accurate] [--window N]
//                                     [--method ransac|pso|de|pcl] [--json] [--config F] [--set KEY=VALUE]...
//   objrec-underwater print-config [--config F] [--set KEY=VALUE]...
//
// --config: a YAML file with an `underwater:` section (config/objrec.yaml); --set overrides one key of the
// section, e.g. --set shape.clusters=4 --set enhance.clahe=false. --db/--object take the cylinder's radius, or
// the box's sides (then the mono pose is the box's, monoBoxPose), from a primitive enrolled with `objrec-enroll
// add-primitive` (the database is opened read-only). Exit codes as every objrec tool (--help).
#include "cli_common.hpp"

#include "objrec/cloud_io.hpp"
#include "objrec/error.hpp"
#include "objrec/features.hpp"
#include "objrec/model_db.hpp"
#include "objrec/underwater/cylinder_fit.hpp"
#include "objrec/underwater/dataset.hpp"
#include "objrec/underwater/frame.hpp"
#include "objrec/underwater/image_eval.hpp"
#include "objrec/underwater/pcl_cylinder.hpp"
#include "objrec/underwater/stereo_cylinder.hpp"
#include "objrec/underwater/underwater.hpp"
#include "objrec/underwater/underwater_config.hpp"
#include "objrec/stereo/camera_info.hpp"
#include "objrec/stereo/stereo.hpp"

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

FrameOutput runFrame(const cv::Mat& image, const UnderwaterParams& p, const std::string& detector, const cv::Mat& exclusion) {
  return detectFrame(image, p, parseDetector(detector), exclusion);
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
  return path.empty() ? cv::Mat() : readMaskImage(path, size, "exclusion mask");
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


// ---- Stereo cylinder fits (seed 3.4) ------------------------------------------------------------------------

std::vector<std::string> fitMethods(const std::string& method) {
  if (method == "all") return {"ransac", "pso", "de", "pcl"};
  return {method};
}

CylinderFit runFit(const std::string& method, const Cloud3f& points, const Cloud3f& normals, const CylinderFitConfig& cfg,
                   std::optional<double> known) {
  if (method == "pcl") return fitCylinderPcl(points, normals, cfg, known);
  const CylinderMethod m = method == "ransac" ? CylinderMethod::Ransac : method == "pso" ? CylinderMethod::Pso : CylinderMethod::De;
  return fitCylinder(points, normals, m, cfg, known);
}

nlohmann::json fitJson(const std::string& method, const CylinderFit& f) {
  const auto& c = f.cylinder;
  nlohmann::json j = {{"method", method},
                      {"valid", f.valid},
                      {"reason", f.reason},
                      {"radius_m", c.radius},
                      {"axis_point_m", {c.point.x(), c.point.y(), c.point.z()}},
                      {"axis_direction", {c.direction.x(), c.direction.y(), c.direction.z()}},
                      {"points", f.points},
                      {"dropped", f.dropped},
                      {"inliers", f.inliers},
                      {"inlier_share", f.inlier_share},
                      {"rms_m", f.rms},
                      {"iterations", f.iterations},
                      {"evaluations", f.evaluations},
                      {"ms_fit", f.ms_fit}};
  if (f.known_radius) {
    j["known_radius_m"] = *f.known_radius;
    j["radius_ok"] = f.radius_ok;
  }
  return j;
}

void printFit(const std::string& method, const CylinderFit& f) {
  const auto& c = f.cylinder;
  std::printf("%-6s %s r %.2f mm  axis (%.4f %.4f %.4f) dir (%.4f %.4f %.4f)  inliers %zu/%zu (%.1f %%) rms %.2f mm  iterations %d "
              "evaluations %lld  %.2f ms%s%s\n",
              method.c_str(), f.valid ? "ok " : "BAD", c.radius * 1e3, c.point.x(), c.point.y(), c.point.z(), c.direction.x(),
              c.direction.y(), c.direction.z(), f.inliers, f.points, 100 * f.inlier_share, f.rms * 1e3, f.iterations, f.evaluations,
              f.ms_fit, f.reason.empty() ? "" : "  ", f.reason.c_str());
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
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
  CLI::App* fc = app.add_subcommand("fit-cylinder", "fit a cylinder to a (masked) stereo cloud: RANSAC, PSO, DE, PCL (seed 3.4)");
  common(fc);
  std::string cloud_path, mask_path, method = "all";
  double max_z = 0;
  bool remove_plane = false;
  fc->add_option("--cloud", cloud_path, "point cloud (.pcd / .ply), camera frame [m]")->required();
  fc->add_option("--method", method, "ransac | pso | de | pcl (PCL's SACMODEL_CYLINDER, the reference) | all")
      ->check(CLI::IsMember({"ransac", "pso", "de", "pcl", "all"}));
  auto* fc_radius = fc->add_option("--radius", radius, "known radius [m]: search within cylinder_fit.radius_tolerance of it, and check");
  auto* fc_db = fc->add_option("--db", db_path, "model database: with --object, the known radius of an enrolled cylinder");
  auto* fc_obj = fc->add_option("--object", object, "a cylinder primitive of --db");
  fc_db->excludes(fc_radius);
  fc_obj->excludes(fc_radius);
  fc->add_option("--mask", mask_path, "detection mask (PNG, 255 = inside) of an organized cloud's size: fit only its points");
  fc->add_option("--max-z", max_z, "keep points with 0 < z <= this [m] (PCL's tutorial: 1.5); 0 = all");
  fc->add_flag("--remove-plane", remove_plane, "remove the dominant plane first (PCL's tutorial: a table under the object)");
  fc->add_flag("--json", json, "print the fits as JSON");
  CLI::App* bc = app.add_subcommand("bench-cylinder", "the cylinder fits on generated stereo clouds of pipes with known truth");
  common(bc);
  int clouds = 20, first_seed = 1000, bench_points = 20000;
  double outlier_share = 0.1, disparity_sigma = 0.2;
  bool known_radius = false;
  bc->add_option("--clouds", clouds, "number of generated clouds")->check(CLI::Range(1, 100000));
  bc->add_option("--first-seed", first_seed, "seed of the first cloud (settings were chosen on seeds 1-20; report on 1000 on)");
  bc->add_option("--points", bench_points, "surface points per cloud")->check(CLI::Range(10, 10000000));
  bc->add_option("--outliers", outlier_share, "outliers as a share of the surface points")->check(CLI::Range(0.0, 10.0));
  bc->add_option("--disparity-sigma", disparity_sigma, "[px] disparity noise of the simulated rig (f 800 px, baseline 0.12 m)")
      ->check(CLI::Range(0.0, 100.0));
  bc->add_option("--method", method, "ransac | pso | de | pcl | all")->check(CLI::IsMember({"ransac", "pso", "de", "pcl", "all"}));
  bc->add_flag("--known-radius", known_radius, "give every fit the true radius (an enrolled primitive's)");
  bc->add_flag("--json", json, "print the figures as JSON");
  CLI::App* bg = app.add_subcommand("bench-generated",
                                     "per generated set (objrec-datagen --preset underwater): detection F, mono distance and stereo "
                                     "cylinder errors against the true pose");
  common(bg);
  std::vector<std::string> bench_sets;
  std::string stereo_matcher;
  bg->add_option("--dataset", bench_sets, "a generated set (objects.csv with cylinder columns, camera.yaml, stereo.yaml); repeatable")
      ->required();
  bg->add_option("--matcher", stereo_matcher, "the stereo matcher of service/stereo: bm | sgbm | accurate (default: stereo_cylinder.matcher)")
      ->check(CLI::IsMember({"bm", "sgbm", "accurate"}));
  int stereo_window = 0;
  bg->add_option("--window", stereo_window, "bm / sgbm matching window [px], odd (default: stereo_cylinder.window)")->check(CLI::Range(1, 255));
  std::string bench_method = "ransac";
  bg->add_option("--method", bench_method, "the stereo fit: ransac | pso | de | pcl (default ransac)")
      ->check(CLI::IsMember({"ransac", "pso", "de", "pcl"}));
  bg->add_flag("--json", json, "print the figures as JSON");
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
      const cv::Mat img = readColourImage(image);
      const cv::Mat excl = readExclusion(exclusion.empty() ? params.exclusion_mask : exclusion, img.size());
      const FrameOutput out = runFrame(img, params, detector, excl);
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
          std::optional<std::vector<cv::Point2d>> corners;
          const BoxPose pose = boxPoseOf(d, img, K, primitive->sides, &corners);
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
          const CylinderPose pose = cylinderPoseOf(d, img, K, cyl);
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

    if (fc->parsed()) {
      if (db_path.empty() != object.empty())
        throw Error(ErrorCode::InvalidInput, "--db and --object go together (the cylinder primitive OBJECT of database DB)");
      if (fc_radius->count() > 0 && !(radius > 0 && std::isfinite(radius)))
        throw Error(ErrorCode::InvalidInput, "--radius must be a positive number of metres, not " + std::to_string(radius));
      std::optional<double> known;
      if (radius > 0) known = radius;
      if (!object.empty()) {
        const Primitive prim = loadPrimitive(db_path, object);
        if (prim.shape != PrimitiveShape::Cylinder)
          throw Error(ErrorCode::InvalidInput, "object '" + object + "' is a box, not a cylinder: fit-cylinder needs a cylinder's radius");
        known = prim.radius;
      }
      const PointCloud cloud = loadCloud(cloud_path);
      cv::Mat mask;
      if (!mask_path.empty()) {
        if (!std::filesystem::exists(mask_path)) throw Error(ErrorCode::NotFound, "mask '" + mask_path + "' does not exist");
        mask = cv::imread(mask_path, cv::IMREAD_GRAYSCALE);
        if (mask.empty()) throw Error(ErrorCode::InvalidInput, "mask '" + mask_path + "' cannot be decoded");
        if (!cloud.organized() || mask.cols != int(cloud.width) || mask.rows != int(cloud.height))
          throw Error(ErrorCode::InvalidInput, "mask '" + mask_path + "' is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                                                   ", the cloud " + std::to_string(cloud.width) + "x" + std::to_string(cloud.height) +
                                                   (cloud.organized() ? "" : " (not organized: a mask needs one point per pixel)"));
      }
      // The cloud restricted to the mask and to 0 < z <= max-z, finite points only.
      Cloud3f pts;
      for (std::size_t i = 0; i < cloud.points.size(); ++i) {
        const auto& p = cloud.points[i];
        if (!p.allFinite()) continue;
        if (max_z > 0 && !(p.z() > 0 && p.z() <= max_z)) continue;
        if (!mask.empty() && mask.at<uchar>(int(i / cloud.width), int(i % cloud.width)) < 128) continue;
        pts.push_back(p);
      }
      if (pts.size() < std::size_t(params.cylinder_fit.common.min_points))
        throw Error(ErrorCode::InvalidInput, "cloud '" + cloud_path + "': " + std::to_string(pts.size()) + " of its " +
                                                 std::to_string(cloud.points.size()) + " points are finite" +
                                                 (mask.empty() && max_z <= 0 ? "" : " and inside the mask / max-z") +
                                                 "; a cylinder fit needs at least " +
                                                 std::to_string(params.cylinder_fit.common.min_points));
      // Normals once, shared by every method (PCA over normal_radius, towards the camera centre).
      auto t0 = Clock::now();
      Cloud3f normals = estimateNormals(pts, float(params.cylinder_fit.common.normal_radius), Eigen::Vector3f::Zero());
      const double ms_normals = msSince(t0);
      nlohmann::json j;
      j["cloud"] = cloud_path;
      j["points"] = pts.size();
      j["ms_normals"] = ms_normals;
      if (remove_plane) {
        Eigen::Vector4d plane = Eigen::Vector4d::Zero();
        const auto keep = removeDominantPlane(pts, normals, 0.03, 0.1, 100, &plane);  // the tutorial's settings
        Cloud3f p2, n2;
        for (auto i : keep) {
          p2.push_back(pts[i]);
          n2.push_back(normals[i]);
        }
        j["plane"] = {plane(0), plane(1), plane(2), plane(3)};
        j["points_off_plane"] = p2.size();
        pts.swap(p2);
        normals.swap(n2);
      }
      if (!json) {
        std::printf("%s: %zu points%s, normals %.1f ms\n", cloud_path.c_str(), pts.size(), remove_plane ? " off the plane" : "", ms_normals);
      }
      j["fits"] = nlohmann::json::array();
      for (const auto& m : fitMethods(method)) {
        const CylinderFit f = runFit(m, pts, normals, params.cylinder_fit, known);
        j["fits"].push_back(fitJson(m, f));
        if (!json) printFit(m, f);
      }
      if (json) std::cout << j.dump(2) << "\n";
      return 0;
    }
    if (bc->parsed()) {
      SyntheticCylinderParams sp;
      sp.points = bench_points;
      sp.outlier_share = outlier_share;
      sp.disparity_sigma_px = disparity_sigma;
      const auto methods = fitMethods(method);
      struct Acc {
        std::vector<double> radius_mm, angle_deg, offset_mm, share, ms;
        int valid = 0;
      };
      std::map<std::string, Acc> acc;
      std::vector<double> ms_normals;
      for (int k = 0; k < clouds; ++k) {
        const SyntheticCylinderCloud sc = makeSyntheticCylinder(sp, unsigned(first_seed + k));
        auto t0 = Clock::now();
        const Cloud3f normals = estimateNormals(sc.points, float(params.cylinder_fit.common.normal_radius), Eigen::Vector3f::Zero());
        ms_normals.push_back(msSince(t0));
        for (const auto& m : methods) {
          const CylinderFit f = runFit(m, sc.points, normals, params.cylinder_fit,
                                       known_radius ? std::optional<double>(sc.truth.radius) : std::nullopt);
          Acc& a = acc[m];
          a.radius_mm.push_back(std::abs(f.cylinder.radius - sc.truth.radius) * 1e3);
          a.angle_deg.push_back(axisAngle(f.cylinder.direction, sc.truth.direction) * 180 / M_PI);
          a.offset_mm.push_back(axisOffset(f.cylinder, sc.truth, sc.truth.point) * 1e3);
          a.share.push_back(f.inlier_share);
          a.ms.push_back(f.ms_fit);
          a.valid += f.valid;
          spdlog::debug("cloud {} {}: r {:.1f} mm (true {:.1f}), axis {:.2f} deg, {:.1f} ms", first_seed + k, m, f.cylinder.radius * 1e3,
                        sc.truth.radius * 1e3, a.angle_deg.back(), f.ms_fit);
        }
      }
      nlohmann::json j;
      j["clouds"] = clouds;
      j["first_seed"] = first_seed;
      j["points"] = bench_points;
      j["outliers"] = outlier_share;
      j["disparity_sigma_px"] = disparity_sigma;
      j["known_radius"] = known_radius;
      j["ms_normals_median"] = median(ms_normals);
      if (!json)
        std::printf("%d clouds from seed %d: %d surface points + %.0f %% outliers, disparity sigma %.2f px%s; normals %.1f ms median\n"
                    "method  radius err mm (med/p90)  axis err deg (med/p90)  axis offset mm (med)  inlier share (med)  ms (med/p90)  valid\n",
                    clouds, first_seed, bench_points, 100 * outlier_share, disparity_sigma, known_radius ? ", known radius" : "",
                    median(ms_normals));
      for (const auto& m : methods) {
        const Acc& a = acc[m];
        j["methods"][m] = {{"radius_error_mm_median", median(a.radius_mm)}, {"radius_error_mm_p90", percentile(a.radius_mm, 0.9)},
                           {"axis_error_deg_median", median(a.angle_deg)},  {"axis_error_deg_p90", percentile(a.angle_deg, 0.9)},
                           {"axis_offset_mm_median", median(a.offset_mm)},  {"inlier_share_median", median(a.share)},
                           {"ms_median", median(a.ms)},                      {"ms_p90", percentile(a.ms, 0.9)},
                           {"valid", a.valid}};
        if (!json)
          std::printf("%-7s %8.2f / %-8.2f %14.2f / %-8.2f %14.2f %18.3f %12.2f / %-7.2f %3d/%d\n", m.c_str(), median(a.radius_mm),
                      percentile(a.radius_mm, 0.9), median(a.angle_deg), percentile(a.angle_deg, 0.9), median(a.offset_mm),
                      median(a.share), median(a.ms), percentile(a.ms, 0.9), a.valid, clouds);
      }
      if (json) std::cout << j.dump(2) << "\n";
      return 0;
    }

    if (bg->parsed()) {
      StereoCylinderParams sc_params = params.stereo_cylinder;
      if (!stereo_matcher.empty())
        sc_params.matcher = stereo_matcher == "bm"     ? StereoCylinderMatcher::BlockMatching
                            : stereo_matcher == "sgbm" ? StereoCylinderMatcher::SemiGlobal
                                                       : StereoCylinderMatcher::Accurate;
      if (stereo_window > 0) sc_params.window = stereo_window;
      if (stereo_matcher.empty()) stereo_matcher = sc_params.matcher == StereoCylinderMatcher::BlockMatching ? "bm"
                                                   : sc_params.matcher == StereoCylinderMatcher::SemiGlobal  ? "sgbm"
                                                                                                             : "accurate";
      nlohmann::json all = nlohmann::json::array();
      if (!json)
        std::printf("set              frames  P     R     F     | pipes  mono det: ok  dist err %% med/p90 | mono true contour: ok  err %% med/p90 | "
                    "stereo (%s, true mask): ok  radius err mm med/p90  axis err deg med/p90 | stereo (detection mask): ok radius mm axis deg\n",
                    stereo_matcher.c_str());
      for (const auto& set : bench_sets) {
        const std::vector<ImageFrame> frames = readImageDataset(set);
        const std::filesystem::path dir(set);
        const stereo::CameraInfo info = stereo::loadCameraInfo((dir / "camera.yaml").string());
        Eigen::Matrix3d K;
        K << info.K[0], info.K[1], info.K[2], info.K[3], info.K[4], info.K[5], info.K[6], info.K[7], info.K[8];
        const bool has_stereo = std::filesystem::exists(dir / "stereo.yaml");
        std::optional<stereo::Rectifier> rect;
        std::optional<StereoCylinderEstimator> estimator;
        const StereoFitMethod fit_method = parseStereoFitMethod(bench_method);
        if (has_stereo) {
          rect.emplace(stereo::loadStereoCalibration((dir / "stereo.yaml").string()));
          estimator.emplace(sc_params, params.cylinder_fit);
        }
        ScoreSummary total;
        std::vector<double> mono_det, mono_true, st_r, st_a, sd_r, sd_a, cloud_mm, disparity_err, disparity_err_inner, disparity_err_bg;
        std::vector<double> raw_r, raw_a, ms_refine, ms_fit_all;
        int refined_ok = 0;
        int pipes = 0;
        for (const auto& f : frames) {
          const cv::Mat img = readColourImage(f.image_path);
          const cv::Mat truth = loadTargetMask(f, img.size());
          const FrameOutput out = detectFrame(img, params, DetectorKind::Shape);
          std::vector<ScoredBox> boxes;
          for (const auto& d : out.detections) boxes.push_back({d.box, d.score});
          total.add(scoreFrame(f.targets, boxes, truth, out.mask));
          for (std::size_t t = 0; t < f.targets.size() && t < f.cylinders.size(); ++t) {
            if (!f.cylinders[t]) continue;
            ++pipes;
            const CylinderTruth& ct = *f.cylinders[t];
            const Eigen::Vector3d nearest = ct.point - ct.direction * ct.point.dot(ct.direction);
            const double d_true = nearest.norm();
            MonoCylinderParams cyl = params.cylinder;
            cyl.radius = ct.radius;
            auto mono = [&](const Detection& d) -> std::optional<double> {
              const auto lines = cylinderContourLines(d, img);
              if (!lines) return std::nullopt;
              const CylinderPose pose = monoCylinderPose(lines->first, lines->second, K, cyl);
              if (!pose.valid) return std::nullopt;
              return 100.0 * std::abs(pose.distance - d_true) / d_true;
            };
            const Detection* match = nullptr;
            double best = 0.5;
            for (const auto& d : out.detections)
              if (boxIoU(d.box, f.targets[t]) >= best) best = boxIoU(d.box, f.targets[t]), match = &d;
            if (match)
              if (const auto e = mono(*match)) mono_det.push_back(*e);
            if (const auto e = mono(regionFromMask(truth == 255, params.shape))) mono_true.push_back(*e);
            if (!has_stereo || f.image_path.empty()) continue;
            const std::string right_path = f.image_path.substr(0, f.image_path.rfind('.')) + ".right.png";
            if (!std::filesystem::exists(right_path)) continue;
            const cv::Mat right = readColourImage(right_path);
            cv::Rect roi = f.targets[t];
            if (match) roi |= match->box;
            const int margin = sc_params.roi_margin;
            roi = cv::Rect(roi.x - margin, roi.y - margin, roi.width + 2 * margin, roi.height + 2 * margin) & cv::Rect(0, 0, img.cols, img.rows);
            const cv::Mat target = truth == 255;
            // One matching of the union of both boxes serves the true mask's and the detection's clouds.
            const StereoCylinderCloud sc_true = estimator->cloud(img, right, target, rect->Q(), roi);
            const cv::Mat1f& disp_value = sc_true.disparity;
            // With the generator's true depth (--depth): the matcher's disparity error on the target.
            const std::string depth_path = f.image_path.substr(0, f.image_path.rfind('.')) + ".depth.tiff";
            if (std::filesystem::exists(depth_path)) {
              const cv::Mat z = cv::imread(depth_path, cv::IMREAD_UNCHANGED);
              const double fb = rect->Q()(2, 3) / rect->Q()(3, 2);  // f b
              // On the target, on the target 6 px inside its edge, and on the background of the matched ROI.
              cv::Mat inner;
              cv::erode(truth == 255, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(13, 13)));
              std::vector<double> err, err_inner, err_bg;
              if (z.type() == CV_32FC1 && z.size() == img.size())
                for (int v = roi.y; v < roi.y + roi.height; ++v)
                  for (int u = roi.x; u < roi.x + roi.width; ++u) {
                    if (!(z.at<float>(v, u) > 0) || !std::isfinite(disp_value(v, u))) continue;
                    const double e = disp_value(v, u) - fb / z.at<float>(v, u);
                    if (truth.at<uchar>(v, u) == 255) err.push_back(e);
                    if (inner.at<uchar>(v, u)) err_inner.push_back(e);
                    if (truth.at<uchar>(v, u) == 0) err_bg.push_back(e);
                  }
              // The true cylinder's depth along each masked pixel's ray against the rendered depth (the model check).
              if (z.type() == CV_32FC1 && z.size() == img.size()) {
                std::vector<double> dz;
                const Eigen::Vector3d a = ct.direction.normalized(), q = -(ct.point - ct.point.dot(a) * a);
                for (int v = roi.y; v < roi.y + roi.height; ++v)
                  for (int u = roi.x; u < roi.x + roi.width; ++u) {
                    if (truth.at<uchar>(v, u) != 255 || !(z.at<float>(v, u) > 0)) continue;
                    const Eigen::Vector3d r((u - K(0, 2)) / K(0, 0), (v - K(1, 2)) / K(1, 1), 1.0);
                    const Eigen::Vector3d w = r - r.dot(a) * a;
                    const double A = w.squaredNorm(), B = 2 * w.dot(q), C = q.squaredNorm() - ct.radius * ct.radius, D = B * B - 4 * A * C;
                    if (D < 0) continue;
                    dz.push_back(((-B - std::sqrt(D)) / (2 * A) - z.at<float>(v, u)) * 1e3);
                  }
                spdlog::debug("{}: true cylinder depth - rendered depth on the mask: median {:.2f} mm, p10 {:.2f}, p90 {:.2f} ({} px)", f.id,
                              median(dz), percentile(dz, 0.1), percentile(dz, 0.9), dz.size());
              }
              if (!err.empty()) disparity_err.push_back(median(err));
              if (!err_inner.empty()) disparity_err_inner.push_back(median(err_inner));
              if (!err_bg.empty()) disparity_err_bg.push_back(median(err_bg));
            }
            Cylinder truth_cyl;
            truth_cyl.point = ct.point;
            truth_cyl.direction = ct.direction;
            truth_cyl.radius = ct.radius;
            // The masked cloud (the mask eroded by stereo_cylinder.erode_px) -> the fit -> the photometric refinement.
            auto fitIn = [&](const StereoCylinderCloud& sc, const cv::Mat& m, std::vector<double>& r_err, std::vector<double>& a_err,
                             bool first) {
              if (first && !sc.points.empty()) {
                std::vector<double> res;
                for (const auto& q : sc.points) res.push_back(euclideanDistance(truth_cyl, q.cast<double>()) * 1e3);
                spdlog::debug("{}: {} masked stereo points, |d_E| to the true cylinder median {:.1f} mm, p90 {:.1f} mm", f.id,
                              sc.points.size(), median(res), percentile(res, 0.9));
                cloud_mm.push_back(median(res));
              }
              StereoCylinderResult res;
              try {
                res = estimator->fit(sc, img, right, m, rect->Q(), fit_method);
              } catch (const Error& e) {  // e.g. too few points with a normal: this pipe's fit failed
                spdlog::debug("{}: no fit: {}", f.id, e.what());
                return;
              }
              if (!res.valid) return;
              if (first) {
                raw_r.push_back(std::abs(res.fit.cylinder.radius - ct.radius) * 1e3);
                raw_a.push_back(axisAngle(res.fit.cylinder.direction, ct.direction) * 180 / M_PI);
                ms_fit_all.push_back(res.fit.ms_fit);
                if (res.refinement.valid) ++refined_ok, ms_refine.push_back(res.refinement.ms);
                spdlog::debug("{}: fit r {:.1f} mm -> refined {:.1f} mm (true {:.1f}), refinement {} {} cost {:.3f} -> {:.3f}", f.id,
                              res.fit.cylinder.radius * 1e3, res.cylinder.radius * 1e3, ct.radius * 1e3, res.refinement.valid ? "ok" : "no",
                              res.refinement.reason, res.refinement.cost_before, res.refinement.cost_after);
              }
              r_err.push_back(std::abs(res.cylinder.radius - ct.radius) * 1e3);
              a_err.push_back(axisAngle(res.cylinder.direction, ct.direction) * 180 / M_PI);
            };
            fitIn(sc_true, target, st_r, st_a, true);
            if (match) {
              const cv::Mat dm = match->mask & target;
              if (cv::countNonZero(dm) > 0) fitIn(estimator->maskedCloud(sc_true, dm, rect->Q()), dm, sd_r, sd_a, false);
            }
            spdlog::debug("{}: d_true {:.3f} m", f.id, d_true);
          }
        }
        const std::string name = dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
        nlohmann::json j = {{"dataset", set},
                            {"detection", summaryJson(total)},
                            {"pipes", pipes},
                            {"mono_detected", {{"ok", mono_det.size()}, {"distance_error_pct_median", median(mono_det)}, {"p90", percentile(mono_det, 0.9)}}},
                            {"mono_true_contour", {{"ok", mono_true.size()}, {"distance_error_pct_median", median(mono_true)}, {"p90", percentile(mono_true, 0.9)}}},
                            {"stereo_true_mask", {{"matcher", stereo_matcher}, {"ok", st_r.size()}, {"radius_error_mm_median", median(st_r)},
                                                  {"radius_error_mm_p90", percentile(st_r, 0.9)}, {"axis_error_deg_median", median(st_a)},
                                                  {"axis_error_deg_p90", percentile(st_a, 0.9)}}},
                            {"stereo_detection_mask", {{"ok", sd_r.size()}, {"radius_error_mm_median", median(sd_r)}, {"axis_error_deg_median", median(sd_a)}}},
                            {"stereo_true_mask_before_refinement", {{"method", bench_method}, {"ok", raw_r.size()}, {"radius_error_mm_median", median(raw_r)},
                                                                    {"radius_error_mm_p90", percentile(raw_r, 0.9)}, {"axis_error_deg_median", median(raw_a)},
                                                                    {"axis_error_deg_p90", percentile(raw_a, 0.9)}}},
                            {"refinement", {{"enabled", sc_params.refine}, {"accepted", refined_ok}, {"ms_median", median(ms_refine)},
                                            {"fit_ms_median", median(ms_fit_all)}}}};
        all.push_back(j);
        if (!json)
          std::printf("%-16s %4d  %.2f  %.2f  %.2f  | %4d   %3zu  %6.2f / %-6.2f | %3zu  %6.2f / %-6.2f | %3zu  %6.2f / %-6.2f  %6.2f / %-6.2f | %3zu %6.2f %6.2f\n",
                      name.c_str(), total.frames, total.precision(), total.recall(), total.f(), pipes, mono_det.size(), median(mono_det),
                      percentile(mono_det, 0.9), mono_true.size(), median(mono_true), percentile(mono_true, 0.9), st_r.size(), median(st_r),
                      percentile(st_r, 0.9), median(st_a), percentile(st_a, 0.9), sd_r.size(), median(sd_r), median(sd_a));
        if (!disparity_err.empty() && !json)
          std::printf("%-16s disparity error on the targets (true depth given): median of the per-pipe medians %+.3f px, "
                      "p10 %+.3f, p90 %+.3f; 6 px inside the edge %+.3f; background of the ROI %+.3f\n",
                      "", median(disparity_err), percentile(disparity_err, 0.1), percentile(disparity_err, 0.9),
                      median(disparity_err_inner), median(disparity_err_bg));
        if (!raw_r.empty() && !json)
          std::printf("%-16s stereo (%s, true mask) before the photometric refinement: radius err mm med/p90 %.2f / %.2f, axis err deg "
                      "med/p90 %.2f / %.2f; refinement accepted on %d of %zu fits (%s), %.0f ms median (fit %.1f ms)\n",
                      "", bench_method.c_str(), median(raw_r), percentile(raw_r, 0.9), median(raw_a), percentile(raw_a, 0.9), refined_ok,
                      raw_r.size(), sc_params.refine ? "on" : "off", median(ms_refine), median(ms_fit_all));
        if (!cloud_mm.empty() && !json)
          std::printf("%-16s masked stereo points to the true surface: median of the per-pipe median |d_E| %.1f mm\n", "", median(cloud_mm));
      }
      if (json) std::cout << all.dump(2) << "\n";
      return 0;
    }

    // eval: the library's scoring (image_eval.hpp), as objrec-eval --images runs it.
    const std::vector<ImageFrame> frames = readImageDataset(dataset);
    ImageEvalOptions eo;
    eo.detector = parseDetector(detector);
    const ImageEvalResult er = evaluateImageDataset(frames, params, eo);
    if (!predictions.empty()) writeImagePredictions(predictions, er);
    const ScoreSummary& total = er.total;
    const std::map<std::string, ScoreSummary>& groups = er.groups;
    std::vector<double> t_enh, t_det, t_all;
    nlohmann::json per_frame = nlohmann::json::array();
    for (const auto& f : er.frames) {
      const FrameScore& s = f.score;
      t_enh.push_back(f.ms_enhance);
      t_det.push_back(f.ms_detect);
      t_all.push_back(f.ms_enhance + f.ms_detect);
      per_frame.push_back({{"image", f.id}, {"targets", f.targets}, {"detections", f.detections.size()}, {"tp", s.tp}, {"fp", s.fp},
                           {"fn", s.fn}, {"best_box_iou", s.best_iou}, {"ms", f.ms_enhance + f.ms_detect}});
      spdlog::debug("{}: {} detection(s), TP {} FP {} FN {}, IoU {:.2f}", f.id, f.detections.size(), s.tp, s.fp, s.fn, s.best_iou);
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
