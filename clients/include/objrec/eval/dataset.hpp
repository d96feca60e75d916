// Reading a labelled recognition dataset folder (docs/dataset-format.md):
//
//   DIR/models/<object>/<view>.pcd|.ply   model views, object frame, metres
//   DIR/queries/<id>.pcd|.ply             query clouds, sensor frame, metres
//   DIR/queries.csv                       id,object,tx,ty,tz,qx,qy,qz,qw[,extra columns...]
//   DIR/dataset.json                      optional hints, e.g. {"crop_box": [xmin,ymin,zmin,xmax,ymax,zmax]}
//
// The reader checks the whole folder up front (every query file exists, every object is a model folder or
// "unknown") so that a long evaluation never stops half-way on a typo in the ground truth.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/pose.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace objrec::eval {

/// One row of queries.csv: one object instance in one query.
struct GroundTruthRow {
  std::string object;          ///< a folder name under models/, or kUnknownObject ("unknown")
  std::optional<PoseTQ> pose;  ///< T_sensor_object; absent when the seven pose columns are empty
  int line = 0;                ///< 1-based line in queries.csv (for messages)
};

/// One query: a cloud file plus its ground-truth rows (several for a scene).
struct QueryEntry {
  std::string id;
  std::string cloud_path;              ///< DIR/queries/<id>.pcd or .ply
  std::vector<GroundTruthRow> truth;   ///< in file order
};

/// One model view file.
struct ModelViewFile {
  std::string object;
  std::string view;   ///< file name without extension
  std::string path;
};

struct Dataset {
  std::string root;
  std::vector<QueryEntry> queries;   ///< in order of first appearance of the id in queries.csv
  /// object -> its view files sorted by view name; objects sorted by name.
  std::map<std::string, std::vector<ModelViewFile>> models;
  nlohmann::json hints = nlohmann::json::object();  ///< dataset.json as read ({} when absent); all keys kept
  std::optional<Aabb> crop_box;      ///< hints["crop_box"] when present (frame of the query clouds)

  /// Names of the enrolled objects of the dataset (the model folders), sorted.
  std::vector<std::string> objectNames() const;
  /// Number of ground-truth rows over all queries.
  std::size_t instanceCount() const;
};

struct DatasetOptions {
  /// Require models/ and that every object named in queries.csv is a model folder (or "unknown").
  /// Off: a dataset of queries only, evaluated against objects enrolled from elsewhere (pose metrics then need
  /// model geometry from the caller).
  bool require_models = true;
};

/// Reads and checks a dataset folder.
/// Throws Error(NotFound) when the folder, queries.csv, queries/ or a query file is missing (naming the id, the
/// csv line and the paths tried), and Error(InvalidInput) for a malformed queries.csv (file:line and the
/// problem: wrong header or column order, too few fields, a non-numeric or partial pose, a zero or non-unit
/// quaternion, an id that is not a file name, an object that is neither a model folder nor "unknown", a query
/// with both a .pcd and a .ply file) or a malformed dataset.json.
Dataset loadDataset(const std::string& dir, const DatasetOptions& options = {});

/// Parses queries.csv content (exposed for tests); `source` names the file in error messages.
/// Returns the entries without cloud paths.
std::vector<QueryEntry> parseQueriesCsv(const std::string& text, const std::string& source);

/// Splits one CSV line into fields (RFC 4180 quoting: "a,b" and "" inside quotes). Trailing CR is dropped.
std::vector<std::string> splitCsvLine(const std::string& line);

/// Loads every view of `object` and returns the union of their finite points (object frame), with `load`
/// (default objrec::loadCloud). Throws Error(NotFound) for an object without model views.
Points3f loadModelPoints(const Dataset& dataset, const std::string& object,
                         const std::function<PointCloud(const std::string&, const InputLimits&)>& load = {});

}  // namespace objrec::eval
