// objrec-eval --images (eval_images.hpp).
//
// Definitions (the report repeats them): Table 1 counts pixels of the union of a frame's detection masks against
// its ground-truth mask (255 target, 0 background; 128 = another annotated object, counted apart and in neither
// TP nor FP). Table 2 counts objects: a detection is a TP when its box has IoU >= 0.5 with a target's box (each
// target matched once), else an FP; an unmatched target is an FN; a frame without target and without detection
// is a TN. precision = TP / (TP + FP), recall = TP / (TP + FN), accuracy = (TP + TN) / (TP + TN + FP + FN),
// FP rate = FP / (FP + TN), F = 2 P R / (P + R). The curves sweep ROI_shape's sigma_th (eq. 3) with every other
// setting fixed. Table 3: for every target with a cylinder pose in objects.csv, the mono distance (eq. 5) from
// the detection matched to it, against the distance from the camera centre to the true axis. Table 4: for every
// target with a cylinder pose and a right image, the stereo cylinder (stereo_cylinder.hpp: matching inside the
// mask's box, the eroded mask's cloud, each fit method, the photometric refinement) from the mask of the detection
// matched to it (the pipeline) and from the true mask (the stereo alone), against the true radius and axis.
#include "eval_images.hpp"

#include "cli_common.hpp"

#include "objrec/error.hpp"
#include "objrec/eval/plots.hpp"
#include "objrec/underwater/image_eval.hpp"
#include "objrec/underwater/stereo_cylinder.hpp"
#include "objrec/stereo/stereo.hpp"
#include "objrec/underwater/underwater_config.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>

namespace objrec::eval {

namespace {

namespace fs = std::filesystem;
namespace uw = objrec::underwater;
using ojson = nlohmann::ordered_json;

const std::vector<double> kDefaultSweep = {0.0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0, 1.01};

double r4(double v) { return std::round(v * 1e4) / 1e4; }

std::vector<double> parseSweep(const std::string& text) {
  if (text.empty()) return kDefaultSweep;
  if (text == "none") return {};
  std::vector<double> out;
  for (const auto& item : cli::splitList(text)) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !(v >= 0 && v <= 2))
      throw Error(ErrorCode::InvalidInput, "--sigma-sweep: '" + item + "' is not a sigma_th in [0, 2]");
    out.push_back(v);
  }
  if (out.empty()) throw Error(ErrorCode::InvalidInput, "--sigma-sweep '" + text + "' holds no value");
  return out;
}

ojson table2Row(const uw::ScoreSummary& s, std::optional<double> sigma) {
  ojson j;
  j["frames"] = s.frames;
  j["sigma_th"] = sigma ? ojson(*sigma) : ojson(nullptr);
  j["tp"] = s.tp;
  j["tn"] = s.tn;
  j["fp"] = s.fp;
  j["fn"] = s.fn;
  j["precision"] = r4(s.precision());
  j["recall"] = r4(s.recall());
  j["accuracy"] = r4(s.accuracy());
  j["fp_rate"] = r4(s.fpRate());
  j["f"] = r4(s.f());
  j["target_frames"] = s.target_frames;
  j["mean_box_iou_target_frames"] = r4(s.meanIoU());
  return j;
}

void printTable2Row(const std::string& name, const uw::ScoreSummary& s, std::optional<double> sigma) {
  char sg[16] = "-";
  if (sigma) std::snprintf(sg, sizeof sg, "%.3f", *sigma);
  std::printf("%-14s %6d %8s %5d %5d %5d %5d %9.3f %7.3f %8.3f %8.3f %7.3f\n", name.c_str(), s.frames, sg, s.tp, s.tn, s.fp, s.fn,
              s.precision(), s.recall(), s.accuracy(), s.fpRate(), s.f());
}

struct DistanceStats {
  std::vector<double> est, truth, err, abs_err, rel_err;
  int detected = 0;
  ojson json;
};

DistanceStats distanceStats(const std::vector<const uw::MonoDistance*>& list) {
  DistanceStats s;
  for (const auto* m : list) {
    s.detected += m->detected ? 1 : 0;
    if (!m->valid) continue;
    s.est.push_back(m->distance);
    s.truth.push_back(m->true_distance);
    s.err.push_back(m->distance - m->true_distance);
    s.abs_err.push_back(std::abs(m->distance - m->true_distance));
    s.rel_err.push_back(std::abs(m->distance - m->true_distance) / m->true_distance);
  }
  s.json = {{"targets", list.size()},
            {"detected", s.detected},
            {"valid", s.est.size()},
            {"distance_mean_m", r4(uw::meanOf(s.est))},
            {"distance_std_m", r4(uw::stdOf(s.est))},
            {"true_distance_mean_m", r4(uw::meanOf(s.truth))},
            {"error_mean_m", r4(uw::meanOf(s.err))},
            {"error_std_m", r4(uw::stdOf(s.err))},
            {"abs_error_median_m", r4(uw::quantileOf(s.abs_err, 0.5))},
            {"relative_error_median", r4(uw::quantileOf(s.rel_err, 0.5))}};
  return s;
}

// ---- Table 4 ----------------------------------------------------------------------------------------------

std::vector<uw::StereoFitMethod> parseStereoMethods(const std::string& text) {
  if (text.empty()) return uw::allStereoFitMethods();
  if (text == "none") return {};
  std::vector<uw::StereoFitMethod> out;
  for (const auto& item : cli::splitList(text)) {
    try {
      out.push_back(uw::parseStereoFitMethod(item));
    } catch (const Error&) {
      throw Error(ErrorCode::InvalidInput, "--stereo-methods: '" + item + "' is not ransac, pso, de or pcl (or none)");
    }
  }
  if (out.empty()) throw Error(ErrorCode::InvalidInput, "--stereo-methods '" + text + "' holds no method");
  return out;
}

// One stereo fit of one target.
struct StereoRecord {
  std::string image;
  int target = 0;
  std::string mask;  // "detection" | "true"
  uw::StereoFitMethod method = uw::StereoFitMethod::Ransac;
  double true_radius = 0;
  bool valid = false;
  std::string reason;
  double radius = 0, radius_before = 0, axis_deg = 0, ms_fit = 0, ms_refine = 0;
  bool refined = false;
};

ojson stereoStats(const std::vector<const StereoRecord*>& list) {
  std::vector<double> r, err, abs_err, abs_before, axis, ms_fit, ms_refine;
  int refined = 0;
  for (const auto* x : list) {
    if (!x->valid) continue;
    r.push_back(x->radius * 1e3);
    err.push_back((x->radius - x->true_radius) * 1e3);
    abs_err.push_back(std::abs(x->radius - x->true_radius) * 1e3);
    abs_before.push_back(std::abs(x->radius_before - x->true_radius) * 1e3);
    axis.push_back(x->axis_deg);
    ms_fit.push_back(x->ms_fit);
    if (x->refined) ms_refine.push_back(x->ms_refine), ++refined;
  }
  return {{"fits", list.size()},
          {"valid", r.size()},
          {"refined", refined},
          {"radius_mean_mm", r4(uw::meanOf(r))},
          {"radius_std_mm", r4(uw::stdOf(r))},
          {"radius_max_mm", r4(uw::quantileOf(r, 1.0))},
          {"error_mean_mm", r4(uw::meanOf(err))},
          {"error_std_mm", r4(uw::stdOf(err))},
          {"abs_error_median_mm", r4(uw::quantileOf(abs_err, 0.5))},
          {"abs_error_max_mm", r4(uw::quantileOf(abs_err, 1.0))},
          {"abs_error_median_before_refinement_mm", r4(uw::quantileOf(abs_before, 0.5))},
          {"axis_error_median_deg", r4(uw::quantileOf(axis, 0.5))},
          {"fit_ms_median", r4(uw::quantileOf(ms_fit, 0.5))},
          {"refine_ms_median", r4(uw::quantileOf(ms_refine, 0.5))}};
}

ojson latency(const std::vector<double>& v) {
  return {{"mean", r4(uw::meanOf(v))},         {"p50", r4(uw::quantileOf(v, 0.5))}, {"p90", r4(uw::quantileOf(v, 0.9))},
          {"p95", r4(uw::quantileOf(v, 0.95))}, {"max", r4(uw::quantileOf(v, 1.0))}};
}

}  // namespace

int runImageEvaluation(const ImageEvalCommand& c) {
  for (const auto& [value, name] : {std::pair{c.images, "--images"}, {c.predictions, "--predictions"}, {c.report, "--report"}})
    if (value.empty()) throw Error(ErrorCode::InvalidInput, std::string(name) + " is required with --images (see --help)");
  const uw::DetectorKind detector = uw::parseDetector(c.detector);
  const std::vector<double> sweep = parseSweep(c.sigma_sweep);
  if (detector != uw::DetectorKind::Shape && !c.sigma_sweep.empty() && c.sigma_sweep != "none")
    throw Error(ErrorCode::InvalidInput, "--sigma-sweep sweeps ROI_shape's threshold: it needs --detector shape");
  const uw::UnderwaterParams params =
      c.config.empty() ? uw::parseUnderwaterParams("", "command line", c.sets) : uw::loadUnderwaterParams(c.config, c.sets);
  const std::vector<uw::ImageFrame> frames = uw::readImageDataset(c.images);
  bool cylinder_columns = false;
  for (const auto& f : frames)
    for (const auto& t : f.cylinders) cylinder_columns = cylinder_columns || t.has_value();
  uw::ImageEvalOptions eo;
  eo.detector = detector;
  if (detector == uw::DetectorKind::Shape) eo.sigma_sweep = sweep;
  const std::optional<uw::DatasetCamera> camera = uw::readDatasetCamera(c.images);
  if (cylinder_columns) eo.camera = camera;

  // Table 4: the stereo cylinder of each target with a pose, from the frame's detection (no second detection run).
  const std::vector<uw::StereoFitMethod> stereo_methods = parseStereoMethods(c.stereo_methods);
  const bool has_stereo = fs::exists(fs::path(c.images) / "stereo.yaml");
  std::optional<stereo::Rectifier> rect;
  std::unique_ptr<uw::StereoCylinderEstimator> estimator;
  std::vector<StereoRecord> stereo_records;
  int stereo_targets = 0, stereo_detected = 0;
  if (cylinder_columns && has_stereo && !stereo_methods.empty()) {
    rect.emplace(stereo::loadStereoCalibration((fs::path(c.images) / "stereo.yaml").string()));
    estimator = std::make_unique<uw::StereoCylinderEstimator>(params.stereo_cylinder, params.cylinder_fit);
    eo.on_frame = [&](const uw::ImageFrame& f, const cv::Mat& img, const cv::Mat& truth, const uw::FrameOutput& out) {
      const std::string right_path = f.image_path.substr(0, f.image_path.rfind('.')) + ".right.png";
      for (std::size_t t = 0; t < f.targets.size() && t < f.cylinders.size(); ++t) {
        if (!f.cylinders[t] || !fs::exists(right_path)) continue;
        const uw::CylinderTruth& ct = *f.cylinders[t];
        ++stereo_targets;
        const cv::Mat right = uw::readColourImage(right_path);
        const uw::Detection* match = nullptr;
        double best = eo.min_iou;
        for (const auto& d : out.detections)
          if (const double iou = uw::boxIoU(d.box, f.targets[t]); iou >= best) best = iou, match = &d;
        if (match) ++stereo_detected;
        const cv::Mat target = truth == 255;
        std::vector<std::pair<std::string, cv::Mat>> masks;
        if (match) masks.emplace_back("detection", match->mask);
        if (cv::countNonZero(target) > 0) masks.emplace_back("true", target);
        for (const auto& [name, mask] : masks) {
          uw::StereoCylinderCloud cloud;
          try {
            cloud = estimator->cloud(img, right, mask, rect->Q());
          } catch (const Error& e) {
            for (const auto m : stereo_methods) {
              StereoRecord rec;
              rec.image = f.id;
              rec.target = int(t);
              rec.mask = name;
              rec.method = m;
              rec.true_radius = ct.radius;
              rec.reason = e.what();
              stereo_records.push_back(rec);
            }
            continue;
          }
          for (const auto m : stereo_methods) {
            StereoRecord rec;
            rec.image = f.id;
            rec.target = int(t);
            rec.mask = name;
            rec.method = m;
            rec.true_radius = ct.radius;
            try {
              const uw::StereoCylinderResult res = estimator->fit(cloud, img, right, mask, rect->Q(), m);
              rec.valid = res.valid;
              rec.reason = res.reason;
              rec.radius = res.cylinder.radius;
              rec.radius_before = res.fit.cylinder.radius;
              rec.axis_deg = uw::axisAngle(res.cylinder.direction, ct.direction) * 180.0 / M_PI;
              rec.ms_fit = res.fit.ms_fit;
              rec.refined = res.refinement.valid;
              rec.ms_refine = res.refinement.ms;
            } catch (const Error& e) {
              rec.reason = e.what();
            }
            stereo_records.push_back(rec);
          }
        }
      }
    };
  }
  const uw::ImageEvalResult r = uw::evaluateImageDataset(frames, params, eo);
  uw::writeImagePredictions(c.predictions, r);

  const uw::ScoreSummary& s = r.total;
  const std::optional<double> op_sigma =
      detector == uw::DetectorKind::Shape ? std::optional<double>(params.shape.sigma_th) : std::nullopt;
  ojson rep;
  rep["kind"] = "images";
  rep["dataset"] = c.images;
  rep["detector"] = uw::toString(detector);
  rep["config"] = c.config.empty() ? "defaults" : c.config;
  rep["overrides"] = c.sets;
  rep["underwater"] = uw::underwaterParamsToYaml(params, false);
  rep["definitions"] = {
      {"table1", "pixels of the union of a frame's detection masks against mask == 255 (target) and mask == 0 (background); "
                 "mask == 128 (another annotated object) is pixel_other, in neither tp nor fp"},
      {"table2", "objects: tp = a detection with box IoU >= 0.5 with a target (each target once), fp = any other detection, "
                 "fn = an unmatched target, tn = a frame without target and without detection; accuracy = (tp+tn)/(tp+tn+fp+fn), "
                 "fp_rate = fp/(fp+tn)"},
      {"curves", "table2 at each sigma_th of the sweep (ROI_shape's eq. 3 threshold), every other setting fixed"},
      {"table3", "per target with a cylinder pose in objects.csv: eq. 5's distance from the detection matched to it (radius from "
                 "objects.csv) against the distance from the camera centre to the true axis"},
      {"table4", "per target with a cylinder pose and a right image: the stereo cylinder (underwater.stereo_cylinder: matching in the "
                 "mask's box, the eroded mask's cloud, the fit method, the photometric refinement) from the mask of the detection matched "
                 "to it (detection_mask) and from the true mask (true_mask); radius mean / std / max of the valid fits, error = radius - "
                 "true radius, axis error = angle to the true axis"}};
  rep["table1_pixels"] = {{"tp", s.px_tp},
                          {"tn", s.px_tn},
                          {"fp", s.px_fp},
                          {"fn", s.px_fn},
                          {"other", s.px_other},
                          {"recall", r4(s.pixelRecall())},
                          {"precision", r4(s.pixelPrecision())}};
  rep["table2"]["operating_point"] = table2Row(s, op_sigma);
  rep["table2"]["precision_target_frames_only"] = r4(s.precisionTargetsOnly());
  rep["table2"]["f_target_frames_only"] = r4(s.fTargetsOnly());
  rep["table2"]["sweep"] = ojson::array();
  for (std::size_t i = 0; i < r.sigma.size(); ++i) rep["table2"]["sweep"].push_back(table2Row(r.sweep[i], r.sigma[i]));
  for (const auto& [g, gs] : r.groups) rep["groups"][g.empty() ? "(top)" : g] = table2Row(gs, op_sigma);

  std::printf("%s: %zu frames, detector %s%s\n", c.images.c_str(), r.frames.size(), uw::toString(detector),
              op_sigma ? (", sigma_th " + std::to_string(*op_sigma).substr(0, 5)).c_str() : "");
  std::printf("Table 1 (pixels of the ROI): TP %lld TN %lld FP %lld FN %lld (other objects %lld)  recall %.3f precision %.3f\n", s.px_tp,
              s.px_tn, s.px_fp, s.px_fn, s.px_other, s.pixelRecall(), s.pixelPrecision());
  std::printf("Table 2 (objects, box IoU >= 0.5)\n%-14s %6s %8s %5s %5s %5s %5s %9s %7s %8s %8s %7s\n", "", "frames", "sigma_th", "TP",
              "TN", "FP", "FN", "precision", "recall", "accuracy", "FP rate", "F");
  printTable2Row("operating", s, op_sigma);
  for (const auto& [g, gs] : r.groups)
    if (r.groups.size() > 1) printTable2Row("  " + (g.empty() ? std::string("(top)") : g), gs, op_sigma);
  for (std::size_t i = 0; i < r.sigma.size(); ++i) printTable2Row(i == 0 ? "sweep" : "", r.sweep[i], r.sigma[i]);

  // Table 3.
  ojson t3;
  if (!cylinder_columns) {
    t3["available"] = false;
    t3["reason"] = "objects.csv has no cylinder pose columns (cpx,cpy,cpz,cdx,cdy,cdz,radius)";
  } else if (!camera) {
    t3["available"] = false;
    t3["reason"] = "the dataset has no camera.yaml (or stereo.yaml)";
  } else {
    ojson per = ojson::array();
    std::map<std::string, std::vector<const uw::MonoDistance*>> by_group;
    std::vector<const uw::MonoDistance*> all;
    for (const auto& m : r.distances) {
      all.push_back(&m);
      const auto slash = m.image.find('/');
      by_group[slash == std::string::npos ? std::string("(top)") : m.image.substr(0, slash)].push_back(&m);
      ojson pj = {{"image", m.image}, {"target", m.target}, {"true_distance_m", r4(m.true_distance)}, {"detected", m.detected},
                  {"valid", m.valid}};
      if (m.valid) pj["distance_m"] = r4(m.distance);
      else pj["reason"] = m.reason;
      per.push_back(pj);
    }
    const DistanceStats st = distanceStats(all);
    t3 = st.json;
    t3["available"] = true;
    t3["camera"] = camera->path;
    if (by_group.size() > 1)
      for (const auto& [g, list] : by_group) t3["groups"][g] = distanceStats(list).json;  // the seed's Table 3 is per sequence
    t3["targets_list"] = per;
    const int detected = st.detected;
    const std::vector<double>&est = st.est, &truth = st.truth, &err = st.err, &abs_err = st.abs_err, &rel_err = st.rel_err;
    std::printf("Table 3 (mono distance, eq. 5): %zu cylinder targets, %d detected, %zu distances: mean %.3f m std %.3f m (true mean "
                "%.3f m); error mean %.3f m std %.3f m, |error| median %.3f m (%.1f %% of the distance)\n",
                r.distances.size(), detected, est.size(), uw::meanOf(est), uw::stdOf(est), uw::meanOf(truth), uw::meanOf(err),
                uw::stdOf(err), uw::quantileOf(abs_err, 0.5), 100 * uw::quantileOf(rel_err, 0.5));
  }
  if (!t3["available"].get<bool>()) std::printf("Table 3 (mono distance): not available: %s\n", t3["reason"].get<std::string>().c_str());
  rep["table3_mono_distance"] = t3;

  // Table 4.
  ojson t4;
  if (stereo_methods.empty()) {
    t4["available"] = false;
    t4["reason"] = "--stereo-methods none";
  } else if (!cylinder_columns) {
    t4["available"] = false;
    t4["reason"] = "objects.csv has no cylinder pose columns (cpx,cpy,cpz,cdx,cdy,cdz,radius)";
  } else if (!has_stereo) {
    t4["available"] = false;
    t4["reason"] = "the dataset has no stereo.yaml";
  } else if (stereo_targets == 0) {
    t4["available"] = false;
    t4["reason"] = "no cylinder target has a right image (<frame>.right.png)";
  } else {
    t4["available"] = true;
    t4["targets"] = stereo_targets;
    t4["detected"] = stereo_detected;
    ojson per = ojson::array();
    std::printf("Table 4 (stereo cylinder radius, seed 3.4): %d cylinder targets with a pair, %d detected; per mask and method: fits, "
                "valid, radius mean / std / max [mm], error mean / std [mm], |error| median / max [mm] (before refinement), axis error "
                "median [deg], fit ms median\n",
                stereo_targets, stereo_detected);
    for (const char* mask : {"detection", "true"}) {
      for (const auto m : stereo_methods) {
        std::vector<const StereoRecord*> list;
        for (const auto& x : stereo_records)
          if (x.mask == mask && x.method == m) list.push_back(&x);
        const ojson st = stereoStats(list);
        t4[std::string(mask) + "_mask"][uw::toString(m)] = st;
        std::printf("  %-9s %-6s %4zu %4zu  %6.2f %6.2f %6.2f  %+7.2f %6.2f  %6.2f %7.2f (%6.2f)  %6.2f  %7.1f\n", mask, uw::toString(m),
                    list.size(), st["valid"].get<std::size_t>(), st["radius_mean_mm"].get<double>(), st["radius_std_mm"].get<double>(),
                    st["radius_max_mm"].get<double>(), st["error_mean_mm"].get<double>(), st["error_std_mm"].get<double>(),
                    st["abs_error_median_mm"].get<double>(), st["abs_error_max_mm"].get<double>(),
                    st["abs_error_median_before_refinement_mm"].get<double>(), st["axis_error_median_deg"].get<double>(),
                    st["fit_ms_median"].get<double>());
      }
    }
    for (const auto& x : stereo_records) {
      ojson pj = {{"image", x.image}, {"target", x.target}, {"mask", x.mask}, {"method", uw::toString(x.method)},
                  {"true_radius_m", r4(x.true_radius)}, {"valid", x.valid}};
      if (x.valid) {
        pj["radius_m"] = std::round(x.radius * 1e5) / 1e5;
        pj["radius_before_refinement_m"] = std::round(x.radius_before * 1e5) / 1e5;
        pj["axis_error_deg"] = r4(x.axis_deg);
        pj["refined"] = x.refined;
      } else {
        pj["reason"] = x.reason;
      }
      per.push_back(pj);
    }
    t4["fits_list"] = per;
  }
  if (!t4["available"].get<bool>()) std::printf("Table 4 (stereo cylinder radius): not available: %s\n", t4["reason"].get<std::string>().c_str());
  rep["table4_stereo_radius"] = t4;

  std::vector<double> t_enh, t_det, t_all;
  ojson per_frame = ojson::array();
  for (const auto& f : r.frames) {
    t_enh.push_back(f.ms_enhance);
    t_det.push_back(f.ms_detect);
    t_all.push_back(f.ms_enhance + f.ms_detect);
    per_frame.push_back({{"image", f.id}, {"targets", f.targets}, {"detections", f.detections.size()}, {"tp", f.score.tp},
                         {"fp", f.score.fp}, {"fn", f.score.fn}, {"tn", f.score.tn}, {"best_box_iou", r4(f.score.best_iou)},
                         {"ms_enhance", r4(f.ms_enhance)}, {"ms_detect", r4(f.ms_detect)}});
  }
  rep["latency_ms"] = {{"enhance", latency(t_enh)}, {"detect", latency(t_det)}, {"total", latency(t_all)}};
  std::printf("latency [ms] (one thread)  mean   p50   p90   p95   max\n");
  for (const auto& [name, v] : {std::pair{"enhance", &t_enh}, {"detect", &t_det}, {"total", &t_all}})
    std::printf("  %-22s %6.1f %5.1f %5.1f %5.1f %5.1f\n", name, uw::meanOf(*v), uw::quantileOf(*v, 0.5), uw::quantileOf(*v, 0.9),
                uw::quantileOf(*v, 0.95), uw::quantileOf(*v, 1.0));

  if (!c.plots.empty()) {
    std::error_code ec;
    fs::create_directories(c.plots, ec);
    if (!fs::is_directory(c.plots, ec)) throw Error(ErrorCode::Io, "cannot create plot folder '" + c.plots + "'");
    SweepCurve pr, roc;
    pr.name = roc.name = std::string("ROI_") + uw::toString(detector) + " over sigma_th";
    for (std::size_t i = 0; i < r.sigma.size(); ++i) {
      char label[16];
      std::snprintf(label, sizeof label, "%g", r.sigma[i]);
      pr.points.push_back({r.sweep[i].recall(), r.sweep[i].precision()});
      roc.points.push_back({r.sweep[i].fpRate(), r.sweep[i].recall()});
      // A point where the previous one is gets no label of its own (the thresholds change nothing there).
      const bool same_pr = i > 0 && pr.points[i] == pr.points[i - 1], same_roc = i > 0 && roc.points[i] == roc.points[i - 1];
      pr.labels.push_back(same_pr ? "" : label);
      roc.labels.push_back(same_roc ? "" : label);
    }
    pr.operating = std::pair{s.recall(), s.precision()};
    roc.operating = std::pair{s.fpRate(), s.recall()};
    const std::string op = op_sigma ? "operating point (sigma_th " + std::to_string(*op_sigma).substr(0, 5) + ")" : "operating point";
    const std::string pr_path = (fs::path(c.plots) / "precision_recall_sigma.png").string();
    const std::string roc_path = (fs::path(c.plots) / "roc_sigma.png").string();
    drawSweep(pr_path, "Precision-recall over sigma_th", "objects, box IoU >= 0.5; labels: sigma_th", "recall", "precision", {pr}, op, 1);
    drawSweep(roc_path, "ROC over sigma_th", "TPR = recall, FPR = FP / (FP + TN); labels: sigma_th", "false positive rate",
              "true positive rate (recall)", {roc}, op, 0);
    rep["plots"] = {pr_path, roc_path};
  }
  rep["frames"] = per_frame;
  std::ofstream o(c.report);
  if (!o) throw Error(ErrorCode::Io, "cannot write '" + c.report + "'");
  o << rep.dump(2) << "\n";
  o.flush();
  if (!o) throw Error(ErrorCode::Io, "writing '" + c.report + "' failed");
  return 0;
}

}  // namespace objrec::eval
