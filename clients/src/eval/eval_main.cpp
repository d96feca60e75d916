// objrec-eval: runs every query of a labelled dataset folder (docs/dataset-format.md) through the recogniser,
// with the same library calls the service makes (ModelDatabase::open read-only -> loadAllViews ->
// ModelLibrary::build -> Recognizer::recognize), and writes the seed's evaluation (paper 003 section V).
//
//   objrec-eval --db FILE --dataset DIR --predictions OUT.csv --report OUT.json [--outcomes OUT.csv]
//               [--evidence OUT.csv] [--candidates OUT.csv] [--plots DIR] [--occlude LO:HI[,LO:HI...]] [--seed N] [--config FILE] [--threads N] [--compare-exhaustive]
//               [--no-crop] [--remove-plane] [-v]
//   objrec-eval --images DIR --predictions OUT.csv --report OUT.json [--plots DIR] [--detector shape|area|colour]
//               [--sigma-sweep S1,S2,...|none] [--stereo-methods ransac,pso,de,pcl|none] [--config FILE] [--set KEY=VALUE]...
//   objrec-eval [--config FILE] --print-config
//
// --images (issue 11): an image dataset folder (docs/dataset-format.md, "Image datasets", or SUIM's layout)
// through the underwater detectors with the `underwater:` section of --config (--set overrides one key), scored
// by objrec_underwater's evaluateImageDataset, the scoring `objrec-underwater eval` prints. OUT.csv has the
// columns image,instance,x0,y0,x1,y1,score (one `none` row with empty box columns for a frame without a
// detection); OUT.json and stdout hold seed 000's Table 1 (pixels), Table 2 (objects, at the operating point, per
// video and over the sigma_th sweep), Table 3 (mono distance, when objects.csv has the cylinder pose columns and
// the folder a camera.yaml), Table 4 (stereo cylinder radius per fit method, when it also has stereo.yaml and
// .right.png pairs) and the latency percentiles per stage; DIR gets precision_recall_sigma.png and
// roc_sigma.png (Figures 8-9). Definitions in eval_images.cpp and in the report.
//
// Outputs (formats in clients/include/objrec/eval/report.hpp):
//   OUT.csv   id,object,tx,ty,tz,qx,qy,qz,qw,fitness,score,latency_ms -- one row per accepted detection, one
//             `unknown` row for a query with none; occluded variants have the id <id>@occl<LO>-<HI>.
//   OUT.json  confusion matrix, TPR/FPR, ROC, precision-recall, identity accuracy, unknown rejection, pose errors
//             (symmetry-aware RRE, RTE, ADD), latency percentiles, all per occlusion level, with definitions.
//   --outcomes  id,level,object,predicted,outcome,score,rre_deg,rte_m,add_m,add_threshold_m,pose_correct -- one
//             row per ground-truth row and level: which queries failed, and how.
//   --evidence  one row per ground-truth row and level with what was measured of its cluster's best candidate
//             (report.hpp, kEvidenceHeader): the training data of objrec-fit-acceptance.
//   --candidates  every object scored for each ground-truth row's cluster, winner first (kCandidatesHeader): where
//             a known object was lost (never scored, outscored, or won and rejected).
//   DIR       roc.png, precision_recall.png, confusion.png, confusion_<level>.png.
//
// The dataset's crop_box hint (dataset.json) is passed as the request's crop box unless --no-crop; --remove-plane
// asks for table-plane removal on every query (what table-top scenes need; an isolated box may lose a face to it,
// so it is not switched on per query from the number of ground-truth rows, which would use the answer). A query the
// recogniser fails on (an error such as a cloud that is too small after occlusion) counts as "nothing
// recognised" and is listed in the report's errors; the exit code stays 0. Errors of the whole run (bad option,
// missing dataset file, database problem) stop it with their exit code (see --help).
#include "cli_common.hpp"
#include "eval_images.hpp"

#include "objrec/config.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/error.hpp"
#include "objrec/eval/evaluate.hpp"
#include "objrec/eval/report.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/recognizer.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <string>

namespace {

namespace fs = std::filesystem;
using objrec::Error;
using objrec::ErrorCode;

struct Options {
  std::string db, dataset, predictions, report, outcomes, evidence, candidates, plots, occlude, config;
  std::optional<int> threads;
  std::uint64_t seed = 1;
  bool compare_exhaustive = false;
  bool no_crop = false;
  bool remove_plane = false;
  bool verbose = false;
  bool print_config = false;
  objrec::eval::ImageEvalCommand images;  // --images
};

std::string rate(const std::optional<double>& v) {
  if (!v) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100 * *v);
  return buf;
}

/// What the tool can tell about each answer beyond the detections: sizes and stage times, whether the true
/// object was among the shortlisted views of any cluster (`shortlist_hit`, the shortlist's recall) and among the
/// refined candidates.
objrec::eval::QueryDiagnostics diagnose(const objrec::RecognitionOutput& out, const objrec::eval::QueryEntry& q) {
  objrec::eval::QueryDiagnostics d;
  int views = 0;
  std::set<std::string> candidates, shortlisted;
  for (const auto& c : out.clusters) {
    views = std::max(views, c.shortlist_size);
    shortlisted.insert(c.shortlist_objects.begin(), c.shortlist_objects.end());
    if (!c.best_candidate.empty()) candidates.insert(c.best_candidate);
    for (const auto& h : c.candidates) candidates.insert(h.object);
  }
  d.shortlist_size = views;
  d.values["clusters"] = static_cast<double>(out.clusters.size());
  d.values["depth_noise_m"] = out.depth_noise_m;
  d.values["smoothed"] = out.smoothed ? 1.0 : 0.0;
  d.values["merged_clusters"] = static_cast<double>(out.merged_clusters);
  d.values["dropped_clusters"] = static_cast<double>(out.dropped_clusters);
  d.values["shortlist_views"] = views;
  d.values["preprocess_ms"] = out.timings.preprocess_ms;
  d.values["features_ms"] = out.timings.features_ms;
  d.values["shortlist_ms"] = out.timings.shortlist_ms;
  d.values["ransac_ms"] = out.timings.ransac_ms;
  d.values["icp_ms"] = out.timings.icp_ms;
  d.values["verify_ms"] = out.timings.verify_ms;
  bool enrolled = false, all_found = true, all_shortlisted = true;
  for (const auto& row : q.truth)
    if (row.object != objrec::kUnknownObject) {
      enrolled = true;
      all_found = all_found && candidates.count(row.object);
      all_shortlisted = all_shortlisted && shortlisted.count(row.object);
    }
  if (enrolled) {
    d.values["true_object_in_candidates"] = all_found ? 1.0 : 0.0;
    // Only meaningful with the shortlist on: without it every view is a candidate.
    if (!out.clusters.empty()) d.shortlist_hit = all_shortlisted;
  }
  return d;
}

int run(const Options& o, const objrec::Config& config) {
  // Everything about the command line is checked before the (possibly slow) library build.
  for (const auto& [value, name] : {std::pair{o.db, "--db"}, {o.dataset, "--dataset"}, {o.predictions, "--predictions"},
                                    {o.report, "--report"}})
    if (value.empty()) throw Error(ErrorCode::InvalidInput, std::string(name) + " is required (see --help)");
  std::vector<objrec::eval::OcclusionRange> occlusion;
  if (!o.occlude.empty()) occlusion = objrec::eval::parseOcclusionRanges(o.occlude);
  std::error_code ec;
  if (!fs::exists(o.db, ec)) throw Error(ErrorCode::NotFound, "model database " + o.db + " does not exist");
  const objrec::eval::Dataset dataset = objrec::eval::loadDataset(o.dataset);
  spdlog::info("dataset {}: {} queries, {} ground-truth rows, {} model objects", o.dataset, dataset.queries.size(),
               dataset.instanceCount(), dataset.models.size());

  // The catalogue, as the service loads it.
  const auto t_load = std::chrono::steady_clock::now();
  const auto library = objrec::loadModelLibrary(o.db, config.recognition);
  const std::uint64_t version = library->catalogueVersion();
  spdlog::info("model database {}: {} objects, {} views (catalogue version {}), loaded in {:.1f} s", o.db,
               library->objects().size(), library->views().size(), version,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count());
  if (library->views().empty() && library->primitives().empty())
    spdlog::warn("the model database holds no views and no primitives: every query will be unknown");
  for (const auto& name : dataset.objectNames())
    if (!library->findObject(name))
      spdlog::warn("object '{}' of the dataset is not enrolled in {}: its queries cannot be recognised", name, o.db);

  objrec::RequestOptions request;
  if (dataset.crop_box && !o.no_crop) request.crop_box = dataset.crop_box;
  if (o.remove_plane) request.remove_plane = true;
  const objrec::Recognizer recognizer(config.recognition, library);
  std::optional<objrec::Recognizer> exhaustive;
  if (o.compare_exhaustive) {
    objrec::RecognitionParams params = config.recognition;
    params.shortlist.enabled = false;
    exhaustive.emplace(params, library);
  }

  objrec::eval::EvalOptions options;
  options.occlusion = occlusion;
  options.occlusion_seed = o.seed;
  options.accept_threshold = config.recognition.scoring.accept_threshold;
  options.limits = config.recognition.input;
  options.load_cloud = [](const std::string& path, const objrec::InputLimits& limits) {
    return objrec::loadCloudChecked(path, limits);
  };
  options.progress = &std::cerr;
  options.settings["db"] = o.db;
  options.settings["catalogue_version"] = version;
  options.settings["enrolled_objects"] = library->objects().size();
  options.settings["enrolled_views"] = library->views().size();
  options.settings["config"] = o.config.empty() ? "defaults" : o.config;
  options.settings["threads"] = config.recognition.threads;
  options.settings["shortlist_enabled"] = config.recognition.shortlist.enabled;
  options.settings["score"] = objrec::toString(config.recognition.scoring.decide_by);
  auto mm = [](float v) { return std::round(double(v) * 1e6) / 1e6; };
  options.settings["crop_box"] = request.crop_box
                                     ? nlohmann::ordered_json({mm(request.crop_box->min.x()), mm(request.crop_box->min.y()),
                                                               mm(request.crop_box->min.z()), mm(request.crop_box->max.x()),
                                                               mm(request.crop_box->max.y()), mm(request.crop_box->max.z())})
                                     : nlohmann::ordered_json(nullptr);
  options.settings["remove_plane"] = request.remove_plane.value_or(config.recognition.preprocess.remove_plane);
  options.settings["compare_exhaustive"] = o.compare_exhaustive;

  const objrec::eval::RecognizeFn recognize = [&](const objrec::PointCloud& cloud, const std::string&) {
    return recognizer.recognize(cloud, request);
  };
  objrec::eval::RecognizeFn recognize_exhaustive;
  if (exhaustive)
    recognize_exhaustive = [&](const objrec::PointCloud& cloud, const std::string&) {
      return exhaustive->recognize(cloud, request);
    };
  const objrec::eval::EvalResult result =
      objrec::eval::runEvaluation(dataset, recognize, options, recognize_exhaustive, diagnose);

  objrec::eval::OutputPaths paths;
  paths.predictions_csv = o.predictions;
  paths.report_json = o.report;
  paths.outcomes_csv = o.outcomes;
  paths.evidence_csv = o.evidence;
  paths.candidates_csv = o.candidates;
  paths.plots_dir = o.plots;
  const auto written = objrec::eval::writeOutputs(result, paths, options.accept_threshold);

  // A short summary on stderr; the numbers that matter are in the report.
  for (const auto& m : result.metrics.levels)
    spdlog::info("level {}: TPR {}, FPR {}, precision {}, identity accuracy {}, unknown rejection {}, pose correct {} "
                 "of the recognised, latency p50 {:.1f} ms / p95 {:.1f} ms",
                 m.level, rate(m.tpr), rate(m.fpr), rate(m.precision), rate(m.identity_accuracy),
                 rate(m.unknown_rejection_rate), rate(m.pose_share_correct), m.latency_ms.median, m.latency_ms.p95);
  if (result.exhaustive_metrics)
    for (std::size_t i = 0; i < result.metrics.levels.size() && i < result.exhaustive_metrics->levels.size(); ++i)
      spdlog::info("level {}: identity accuracy {} with the shortlist, {} exhaustive", result.metrics.levels[i].level,
                   rate(result.metrics.levels[i].identity_accuracy),
                   rate(result.exhaustive_metrics->levels[i].identity_accuracy));
  std::size_t errors = 0;
  for (const auto& r : result.records) errors += r.error ? 1 : 0;
  if (errors > 0)
    spdlog::warn("{} of {} recogniser calls failed (counted as nothing recognised; see the report's errors)", errors,
                 result.records.size());
  for (const auto& f : written) spdlog::info("wrote {}", f);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  objrec::cli::setupLogging("objrec-eval");
  CLI::App app{"objrec-eval: run a labelled dataset folder through the recogniser and write the evaluation "
               "(confusion matrix, TP/FP rates, ROC, precision-recall, pose errors, latency, per occlusion level)"};
  app.footer("Dataset layout: docs/dataset-format.md. Occluded variants are named <id>@occl<LO>-<HI> in the CSV. " +
             objrec::cli::exitCodeHelp());
  Options o;
  app.add_option("--db", o.db, "model database file (opened read-only; never created)");
  app.add_option("--dataset", o.dataset, "dataset folder: models/, queries/, queries.csv, optional dataset.json");
  app.add_option("--predictions", o.predictions, "predictions CSV to write");
  app.add_option("--report", o.report, "report JSON to write");
  app.add_option("--outcomes", o.outcomes,
                 "per-instance outcomes CSV to write (outcome, score and pose error of every ground-truth row)");
  app.add_option("--evidence", o.evidence,
                 "evidence CSV to write: per ground-truth row, what was measured of its cluster's best candidate "
                 "(fitness, coverage, scores, the sensor's evidence) and whether it is the right object; "
                 "objrec-fit-acceptance fits the acceptance model to such files");
  app.add_option("--candidates", o.candidates,
                 "candidates CSV to write: every object scored for each ground-truth row's cluster, winner first, "
                 "with its scores and, for the true object, whether its pose is right");
  app.add_option("--plots", o.plots, "folder for roc.png, precision_recall.png, confusion*.png (created)");
  app.add_option("--occlude", o.occlude,
                 "also run occluded copies of every query, removed share in LO:HI, comma-separated ranges "
                 "(e.g. 0.1:0.2,0.2:0.3,0.3:0.4)");
  app.add_option("--seed", o.seed, "occlusion seed; with the query id and the range it fixes every occlusion");
  app.add_option("--config", o.config, "YAML config (see --print-config); default: the documented defaults");
  app.add_option("--threads", o.threads, "worker threads per request (recognition.threads); 0 = all cores");
  app.add_flag("--compare-exhaustive", o.compare_exhaustive,
               "run every query a second time with the shortlist disabled and report what the shortlist costs");
  app.add_flag("--no-crop", o.no_crop, "do not pass dataset.json's crop_box to the recogniser");
  app.add_flag("--remove-plane", o.remove_plane,
               "remove the dominant plane (a table) before clustering, on every query (for table-top scenes)");
  app.add_flag("-v,--verbose", o.verbose, "debug logging on stderr");
  app.add_flag("--print-config", o.print_config, "print the effective config, every key documented, and exit");
  app.add_option("--images", o.images.images,
                 "image dataset folder (docs/dataset-format.md, \"Image datasets\"): score the underwater 2-D detectors instead "
                 "of a cloud dataset (no --db)");
  app.add_option("--detector", o.images.detector, "--images: shape (ROI_shape) | area (ROI_area) | colour (ROI_colour)")
      ->check(CLI::IsMember({"shape", "area", "colour"}));
  app.add_option("--sigma-sweep", o.images.sigma_sweep,
                 "--images: sigma_th values of the PR/ROC sweep, comma-separated, or none (default 0 to 1.01 in 16 steps)");
  app.add_option("--stereo-methods", o.images.stereo_methods,
                 "--images: the stereo cylinder fits of Table 4, comma-separated ransac,pso,de,pcl, or none (default all four; "
                 "needs stereo.yaml, .right.png pairs and cylinder poses in objects.csv)");
  app.add_option("--set", o.images.sets, "--images: override one key of the `underwater:` section, KEY=VALUE; repeatable");

  return objrec::cli::run(app, argc, argv, [&]() -> int {
    objrec::cli::setVerbose(o.verbose);
    objrec::Config config = objrec::cli::loadConfigOrDefaults(o.config);
    if (o.threads) {
      if (*o.threads < 0) throw Error(ErrorCode::InvalidInput, "--threads must be >= 0 (0 = all cores)");
      config.recognition.threads = *o.threads;
    }
    objrec::validateConfig(config);
    if (o.print_config) {
      std::cout << objrec::configToYaml(config, true);
      return 0;
    }
    if (!o.images.images.empty()) {
      for (const char* name : {"--db", "--dataset", "--outcomes", "--evidence", "--candidates", "--occlude", "--seed", "--threads",
                               "--compare-exhaustive", "--no-crop", "--remove-plane"})
        if (app.get_option(name)->count() > 0)
          throw Error(ErrorCode::InvalidInput, std::string(name) + " belongs to cloud datasets (--dataset), not to --images");
      o.images.predictions = o.predictions;
      o.images.report = o.report;
      o.images.plots = o.plots;
      o.images.config = o.config;
      return objrec::eval::runImageEvaluation(o.images);
    }
    for (const char* name : {"--detector", "--sigma-sweep", "--stereo-methods", "--set"})
      if (app.get_option(name)->count() > 0)
        throw Error(ErrorCode::InvalidInput, std::string(name) + " applies to image datasets (--images) only");
    return run(o, config);
  });
}
