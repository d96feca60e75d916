// objrec-scansim's dataset: real meshes scaled to household size, ray cast by a time-of-flight or structured-light
// sensor model (optionally through water), written as a dataset folder of docs/dataset-format.md that
// objrec-enroll and objrec-eval read unchanged: models/<object>/view_NN.pcd (object frame, VIEWPOINT = camera
// pose), queries/qNNNN.pcd (sensor frame), queries.csv, dataset.json, meta.csv.
#pragma once

#include "objrec/scansim/poses.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace objrec::scansim {

/// Everything a dataset depends on; the defaults are the `heldout` preset.
struct ScanSpec {
  std::string preset = "heldout";
  std::string meshes_dir;  ///< folder with NAME.off / NAME.stl (tests/datagen/fetch-meshes.sh)
  std::vector<std::string> objects{"bull", "bunny00", "armadillo", "elk", "mushroom", "femur",
                                   "knot1", "turbine", "pig", "head", "cheese", "bones"};
  std::vector<std::string> unknown{"diplodocus", "blobby", "man", "blade"};
  std::string sensor = "tof";  ///< sensorNames()
  std::string water = "none";  ///< waterNames(): queries only; model views are always taken in clear air
  int views = 8;               ///< model views per enrolled object
  int frames = 3;              ///< noisy frames accumulated per model view
  int queries = 448;
  double unknown_fraction = 0.143;
  double occluder_fraction = 0.3;
  std::uint64_t seed = 1;
  float size_min_m = 0.10f, size_max_m = 0.30f;  ///< largest extent of each mesh, drawn per name and seed
  QueryPoseParams query_pose;
  float view_distance_min_m = 0.5f, view_distance_max_m = 0.7f;
  int min_query_points = 300;  ///< a query pose with fewer points is drawn again
  int max_pose_attempts = 200;
  float occluder_size_min_m = 0.04f, occluder_size_max_m = 0.12f;
  float occluder_gap_min_m = 0.05f, occluder_gap_max_m = 0.25f;  ///< in front of the object's nearest point
  float hidden_min = 0.10f, hidden_max = 0.50f;                   ///< share of the object's pixels the occluder hides
  float model_crop_margin_m = 0.02f;  ///< model views keep the points within the object's box + this margin
  /// Model views: "none" keeps every return of the sensor model; "edges" runs each frame through dropDepthEdges
  /// first (an enrolment station's flying-pixel filter). Queries are never filtered.
  std::string model_filter = "none";
};

struct ScanSummary {
  std::size_t model_views = 0, model_objects = 0, queries = 0, unknown_queries = 0, occluded_queries = 0;
  std::size_t points_written = 0;
  double seconds = 0;
};

using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

/// Throws Error(InvalidInput) naming the first bad setting.
void validateSpec(const ScanSpec& spec);

/// The largest extent [m] a mesh named `name` is scaled to: drawn from (name, seed) in [min, max].
float meshSize(const ScanSpec& spec, const std::string& name);

/// Writes the dataset into `out_dir` (created; must be empty unless `overwrite`). Throws Error(InvalidInput) for a
/// bad spec or a non-empty folder, Error(NotFound) for a missing mesh or meshes folder, Error(Io) when the folder
/// cannot be written. The same spec gives byte-identical files whatever the number of threads.
ScanSummary generateScanDataset(const ScanSpec& spec, const std::string& out_dir, bool overwrite = false,
                                const ProgressFn& progress = {});

/// heldout, heldout-structured, heldout-water1, heldout-water2, heldout-water3, tiny.
std::vector<std::string> presetNames();
/// Error(InvalidInput) for an unknown preset name.
ScanSpec presetSpec(const std::string& name);

}  // namespace objrec::scansim
