// The dataset generator: renders model views and queries of procedural or real objects and writes a dataset
// folder in the format of docs/dataset-format.md (models/<object>/<view>.pcd, queries/<id>.pcd, queries.csv,
// dataset.json, plus meta.csv with the generator settings per query).
#pragma once

#include "objrec/datagen/mesh.hpp"
#include "objrec/datagen/noise.hpp"
#include "objrec/datagen/render.hpp"
#include "objrec/datagen/views.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace objrec::datagen {

/// Everything that defines a dataset. The same spec (and seed) gives byte-identical files. See presets.hpp for
/// ready-made specs.
struct DatasetSpec {
  std::string preset = "custom";     ///< recorded in dataset.json only
  /// Enrolled objects: catalogue names ("mug", "mug_v3" for a variant) or names of meshes in `meshes_dir`
  /// ("bull" for bull.off); each gets models/<name>/. Names are lower_snake_case and unique.
  std::vector<std::string> objects;
  /// Objects that are NOT enrolled: they appear only in queries, labelled `unknown`, and get no models/ folder.
  std::vector<std::string> unknown;
  std::string meshes_dir;            ///< folder of .off/.stl meshes (fetch-meshes.sh); empty = catalogue only
  float mesh_size_min_m = 0.12f;     ///< [m] a real mesh is scaled to a largest extent in [min, max], chosen
  float mesh_size_max_m = 0.25f;     ///<     per name (stable)
  float shape_variation = 0.2f;      ///< [0, 0.5] dimension jitter of "<shape>_v<k>" variants (and meshes' "_v<k>")
  int views = 6;                     ///< model views per enrolled object, 1..1000
  int frames = 4;                    ///< noisy frames accumulated per model view, 1..100
  float voxel_m = 0.001f;            ///< [m] light voxel filter of each model view; 0 = none
  int queries = 12;                  ///< isolated queries in total (enrolled and unknown objects), >= 0
  float unknown_fraction = 0.15f;    ///< [0, 1] share of isolated queries (and of scene objects) that are unknown
  int scenes = 2;                    ///< table-top scene queries, >= 0
  /// Noise level(s) of the queries, cycled over the queries: one name or several ("stereo,turbid2").
  std::vector<std::string> noise{"stereo"};
  std::string model_noise;           ///< noise level of the model views; empty = the first of `noise`
  /// Field overrides applied to every noise level used (setNoiseField names), e.g. {"outlier_fraction", 0.01}.
  std::vector<std::pair<std::string, float>> noise_overrides;
  std::uint64_t seed = 1;
  int min_query_points = 200;        ///< a pose whose query has fewer points is re-drawn (up to 20 times)
  CameraIntrinsics camera;
  ViewSphereParams view_sphere;
  QueryPoseParams query_pose;
  SceneParams scene;
};

/// Throws Error(InvalidInput) naming the first bad field (counts, ranges, names, noise levels).
void validateSpec(const DatasetSpec& spec);

/// The noise level `name` with spec.noise_overrides applied. Throws Error(InvalidInput) for a bad name or field.
NoiseParams noiseFor(const DatasetSpec& spec, const std::string& name);

/// One object ready to render.
struct ResolvedObject {
  std::string name;    ///< folder / queries.csv name
  std::string source;  ///< "catalogue" or the mesh file path
  std::string symmetry = "unknown";  ///< ShapeInfo::symmetry for catalogue shapes, "unknown" for real meshes
  Mesh mesh;
  bool enrolled = true;
};

/// Builds or loads the meshes of spec.objects and spec.unknown. Throws Error(NotFound) for a name that is neither
/// in the catalogue nor a mesh in spec.meshes_dir (the message says what was looked for).
std::vector<ResolvedObject> resolveObjects(const DatasetSpec& spec);

struct DatasetSummary {
  std::size_t model_objects = 0;
  std::size_t model_views = 0;
  std::size_t isolated_queries = 0;
  std::size_t unknown_queries = 0;  ///< isolated queries of unknown objects
  std::size_t scenes = 0;
  std::size_t query_rows = 0;       ///< rows of queries.csv
  std::size_t points_written = 0;
  double seconds = 0;
};

/// Progress report: `done` of `total` items (model views + queries) finished.
using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

/// Generates the dataset into `out_dir` (created if needed). A non-empty `out_dir` is refused with
/// Error(InvalidInput) unless `overwrite`, which first deletes the dataset entries there (models/, queries/,
/// queries.csv, meta.csv, dataset.json) and nothing else. Error(Io) when the folder cannot be created or written.
/// Work runs in parallel (TBB); output does not depend on the number of threads.
DatasetSummary generateDataset(const DatasetSpec& spec, const std::string& out_dir, bool overwrite = false,
                               const ProgressFn& progress = {});

}  // namespace objrec::datagen
