// objrec-scansim: writes a held-out validation dataset (docs/dataset-format.md) of real meshes ray cast by a
// time-of-flight or structured-light sensor model, independent of objrec-datagen. A preset fills every setting;
// each option overrides one.
#include "objrec/error.hpp"
#include "objrec/scansim/dataset.hpp"
#include "objrec/scansim/sensor.hpp"

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace ss = objrec::scansim;
using objrec::Error;
using objrec::ErrorCode;

namespace {

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"objrec-scansim: ray cast real meshes with a ToF or structured-light sensor model into a held-out "
               "recognition dataset (models/, queries/, queries.csv, dataset.json, meta.csv)"};
  std::string out, preset = "heldout", meshes, objects, unknown, sensor, water, model_filter;
  std::optional<int> views, frames, queries, threads;
  std::optional<double> unknown_fraction, occluder_fraction;
  std::optional<std::uint64_t> seed;
  bool force = false, quiet = false;
  app.add_option("--out", out, "output dataset folder (created; must be empty unless --force)");
  app.add_option("--preset", preset, "heldout | heldout-structured | heldout-water1 | heldout-water2 | heldout-water3 | tiny (default heldout)");
  app.add_option("--meshes", meshes, "folder with the meshes NAME.off / NAME.stl (tests/datagen/fetch-meshes.sh DIR)");
  app.add_option("--objects", objects, "enrolled objects, comma-separated mesh names");
  app.add_option("--unknown", unknown, "objects seen only in queries, labelled 'unknown' (comma-separated; 'none' for none)");
  app.add_option("--sensor", sensor, "tof (default) | structured");
  app.add_option("--water", water, "none (default) | water1 | water2 | water3: water between camera and object in the queries");
  app.add_option("--model-filter", model_filter, "none (default) | edges: drop depth-edge (mixed) pixels from the model views' frames");
  app.add_option("--views", views, "model views per enrolled object (default 8)");
  app.add_option("--frames", frames, "noisy frames accumulated per model view (default 3)");
  app.add_option("--queries", queries, "queries, known and unknown objects together (default 448)");
  app.add_option("--unknown-fraction", unknown_fraction, "share of the queries showing unknown objects, 0..1 (default 0.143)");
  app.add_option("--occluder-fraction", occluder_fraction, "share of the queries with an occluder in front, 0..1 (default 0.3)");
  app.add_option("--seed", seed, "random seed (default 1); the same seed and options give byte-identical files");
  app.add_option("--threads", threads, "worker threads (default: all cores); the output does not depend on it");
  app.add_flag("--force", force, "replace the dataset in a non-empty --out folder");
  app.add_flag("--quiet", quiet, "no progress output");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return objrec::exitCodeFor(ErrorCode::InvalidInput);
  }
  try {
    if (out.empty()) throw Error(ErrorCode::InvalidInput, "--out DIR is required");
    ss::ScanSpec spec = ss::presetSpec(preset);
    spec.meshes_dir = meshes;
    if (!objects.empty()) spec.objects = splitList(objects);
    if (!unknown.empty()) spec.unknown = unknown == "none" ? std::vector<std::string>{} : splitList(unknown);
    if (!sensor.empty()) spec.sensor = sensor;
    if (!water.empty()) spec.water = water;
    if (!model_filter.empty()) spec.model_filter = model_filter;
    if (views) spec.views = *views;
    if (frames) spec.frames = *frames;
    if (queries) spec.queries = *queries;
    if (unknown_fraction) spec.unknown_fraction = *unknown_fraction;
    if (occluder_fraction) spec.occluder_fraction = *occluder_fraction;
    if (seed) spec.seed = *seed;
    if (threads && *threads < 1) throw Error(ErrorCode::InvalidInput, "--threads must be >= 1");
    ss::validateSpec(spec);
    std::unique_ptr<tbb::global_control> limit;
    if (threads) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::size_t(*threads));
    if (!quiet)
      std::fprintf(stderr, "objrec-scansim: preset %s, sensor %s, water %s, %zu objects (%s) + %zu unknown (%s), %d views x %d frames, "
                           "%d queries -> %s\n",
                   spec.preset.c_str(), spec.sensor.c_str(), spec.water.c_str(), spec.objects.size(), joined(spec.objects).c_str(),
                   spec.unknown.size(), joined(spec.unknown).c_str(), spec.views, spec.frames, spec.queries, out.c_str());
    std::size_t last = 0;
    const ss::ProgressFn progress = [&](std::size_t done, std::size_t total) {
      const std::size_t decile = done * 10 / total;
      if (quiet || total < 100 || decile == last) return;
      last = decile;
      std::fprintf(stderr, "  %3zu %% (%zu / %zu items)\n", decile * 10, done, total);
    };
    const ss::ScanSummary s = ss::generateScanDataset(spec, out, force, progress);
    if (!quiet)
      std::fprintf(stderr, "wrote %zu model views of %zu objects, %zu queries (%zu unknown, %zu with an occluder), %zu points in %.1f s\n",
                   s.model_views, s.model_objects, s.queries, s.unknown_queries, s.occluded_queries, s.points_written, s.seconds);
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "objrec-scansim: %s: %s\n", objrec::toString(e.code()), e.what());
    return objrec::exitCodeFor(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "objrec-scansim: internal error: %s\n", e.what());
    return objrec::exitCodeFor(ErrorCode::Internal);
  }
}
