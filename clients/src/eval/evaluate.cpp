#include "objrec/eval/evaluate.hpp"

#include "objrec/eval/report.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <ostream>

namespace objrec::eval {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

std::map<std::string, ObjectGeometry> loadGeometries(const Dataset& dataset, const SymmetryParams& params,
                                                     bool use_symmetry_hints, const CloudLoader& load) {
  std::map<std::string, ObjectGeometry> out;
  for (const auto& [name, views] : dataset.models) {
    // A dataset may give the object's true surface; the model views hold what a sensor returned of it.
    const std::filesystem::path reference = std::filesystem::path(dataset.root) / "reference" / (name + ".pcd");
    std::error_code ec;
    const bool has_reference = std::filesystem::is_regular_file(reference, ec);
    ObjectGeometry g = buildObjectGeometry(
        name,
        has_reference ? (load ? load(reference.string(), InputLimits{}) : loadCloud(reference.string())).points
                      : loadModelPoints(dataset, name, load),
        params);
    if (has_reference) g.points_source = "reference/" + name + ".pcd";
    const auto& objects = dataset.hints.contains("objects") ? dataset.hints["objects"] : nlohmann::json();
    if (objects.is_object() && objects.contains(name) && objects[name].is_object() &&
        objects[name].contains("symmetry") && objects[name]["symmetry"].is_string()) {
      g.symmetry_hint = objects[name]["symmetry"].get<std::string>();
      if (auto hinted = symmetryFromName(g.symmetry_hint); hinted && use_symmetry_hints) {
        hinted->tolerance = g.detected.tolerance;
        hinted->baseline = g.detected.baseline;
        g.symmetry = *hinted;
        g.symmetry_source = "dataset.json";
      }
    }
    out.emplace(name, std::move(g));
  }
  return out;
}

QueryRecord toRecord(const RecognitionOutput& output, const QueryEntry& query) {
  QueryRecord rec;
  rec.id = query.id;
  rec.base_id = query.id;
  rec.truth = query.truth;
  for (const auto& c : output.clusters) rec.detections.push_back(toDetection(c));
  return rec;
}

EvalResult runEvaluation(const Dataset& dataset, const RecognizeFn& recognize, const EvalOptions& options,
                         const RecognizeFn& exhaustive, const DiagnoseFn& diagnose) {
  EvalResult result;
  std::ostream* log = options.progress;
  const auto t_start = Clock::now();

  // 1. Object geometry (diameter, symmetries) for the pose errors.
  result.geometry = options.geometry.empty()
                        ? loadGeometries(dataset, options.symmetry, options.use_symmetry_hints, options.load_cloud)
                        : options.geometry;
  if (log) {
    for (const auto& [name, g] : result.geometry) {
      *log << "objrec-eval: object " << name << ": " << g.input_points << " model points, diameter "
           << g.diameter << " m (" << g.points_source << "), symmetry " << g.symmetry.describe() << " ("
           << g.symmetry_source << ")";
      if (g.symmetry_source != "detected") *log << ", detected: " << g.detected.describe();
      *log << "\n";
    }
    *log << "objrec-eval: " << dataset.queries.size() << " queries x " << (1 + options.occlusion.size())
         << " level(s)" << (exhaustive ? ", with an exhaustive comparison run" : "") << "\n";
  }

  // 2. Every query, unoccluded and per occlusion range.
  const std::optional<Aabb> region = options.occlude_inside_crop_box ? dataset.crop_box : std::nullopt;
  const std::size_t total = dataset.queries.size();
  for (std::size_t qi = 0; qi < total; ++qi) {
    const QueryEntry& query = dataset.queries[qi];
    const PointCloud cloud =
        options.load_cloud ? options.load_cloud(query.cloud_path, options.limits) : loadCloud(query.cloud_path, options.limits);
    for (std::size_t li = 0; li <= options.occlusion.size(); ++li) {
      PointCloud occluded;
      const PointCloud* input = &cloud;
      QueryRecord base;
      base.id = query.id;
      base.base_id = query.id;
      base.truth = query.truth;
      if (li > 0) {
        const OcclusionRange& range = options.occlusion[li - 1];
        OcclusionResult occ = occlude(cloud, range, occlusionSeed(query.id, range, options.occlusion_seed), region);
        occluded = std::move(occ.cloud);
        input = &occluded;
        base.id += range.idSuffix();
        base.level = range.label();
        base.occlusion_share = occ.removed_share;
      }
      auto runOne = [&](const RecognizeFn& fn, std::vector<QueryRecord>& out) {
        QueryRecord rec = base;
        const auto t0 = Clock::now();
        try {
          const RecognitionOutput output = fn(*input, rec.id);
          rec.latency_ms = msSince(t0);
          for (const auto& c : output.clusters) rec.detections.push_back(toDetection(c));
          if (diagnose) rec.diagnostics = diagnose(output, query);
        } catch (const std::exception& e) {
          if (rec.latency_ms == 0) rec.latency_ms = msSince(t0);
          rec.detections.clear();
          rec.error = e.what();
        }
        out.push_back(std::move(rec));
      };
      runOne(recognize, result.records);
      if (exhaustive) runOne(exhaustive, result.exhaustive_records);
    }
    if (log && options.progress_every > 0 &&
        ((qi + 1) % static_cast<std::size_t>(options.progress_every) == 0 || qi + 1 == total)) {
      const double s = msSince(t_start) / 1000.0;
      const double left = s / static_cast<double>(qi + 1) * static_cast<double>(total - qi - 1);
      char buf[160];
      std::snprintf(buf, sizeof buf, "objrec-eval: %zu/%zu queries, %.1f s elapsed, about %.0f s left", qi + 1, total,
                    s, left);
      *log << buf << std::endl;
    }
  }

  // 3. Metrics and the report.
  const std::vector<std::string> objects = dataset.objectNames();
  result.metrics_options = options.metrics;
  result.metrics = computeMetrics(result.records, result.geometry, objects, options.occlusion, options.metrics);
  if (exhaustive)
    result.exhaustive_metrics =
        computeMetrics(result.exhaustive_records, result.geometry, objects, options.occlusion, options.metrics);

  ReportInputs in;
  in.dataset_path = dataset.root;
  in.dataset_queries = dataset.queries.size();
  in.dataset_instances = dataset.instanceCount();
  in.dataset_hints = dataset.hints;
  in.objects = objects;
  in.geometry = &result.geometry;
  in.accept_threshold = options.accept_threshold;
  in.occlusion = options.occlusion;
  in.occlusion_seed = options.occlusion_seed;
  in.metrics_options = options.metrics;
  in.settings = options.settings;
  in.metrics = &result.metrics;
  in.exhaustive = result.exhaustive_metrics ? &*result.exhaustive_metrics : nullptr;
  for (const auto& r : result.records)
    if (r.error) in.errors.emplace_back(r.id, *r.error);
  for (const auto& r : result.exhaustive_records)
    if (r.error) in.errors.emplace_back(r.id + " (exhaustive)", *r.error);
  result.report = buildReport(in);
  return result;
}

}  // namespace objrec::eval
