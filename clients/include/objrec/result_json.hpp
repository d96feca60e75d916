// RecognitionOutput as JSON: the one format every tool prints (objrec-recognize, objrec-eval's per-query
// records) and the service logs, so that answers compare across them.
//
// Keys come in a fixed order (nlohmann::ordered_json: the order below, not alphabetical), numbers are rounded so
// that run-to-run diffs show real changes only: poses 6 decimals (um, 1e-6 of a unit quaternion), fitness /
// coverage / score 4, times 2 (10 us), other metres 6. Non-finite numbers are written as null.
//
// Document (one per input cloud):
//   {"frame_id", "catalogue_version", "input_points", "finite_points", ["low_confidence_points" when > 0,]
//    "dropped_clusters", "merged_clusters",
//    "timings": {preprocess_ms, features_ms, shortlist_ms, ransac_ms, icp_ms, verify_ms, total_ms},
//    "clusters": [ {"valid", "reason", "object", "best_candidate", "view_id", "view_name",
//                   "pose": {"t": [x, y, z], "q": [x, y, z, w]},      // T_sensor_object, metres, w >= 0
//                   "fitness", "coverage", "score", "inliers", "rmse", "radius",
//                   "cluster_size", "cluster_centroid": [x, y, z], "cluster_box": {"min": [..], "max": [..]},
//                   "shortlist_size", "shortlist_objects": [..], "timings": {...as above},
//                   "candidates": [ {"object", "view_id", "view_name", "radius", "fitness", "coverage", "score",
//                                    "pose": {...}} ] } ]}
// `reason` is "" for a valid cluster; cluster_box is null when the cluster had no points.
#pragma once

#include "objrec/result.hpp"

#include <nlohmann/json.hpp>

namespace objrec {

/// The JSON document of one recognition answer (see the header comment for the layout).
nlohmann::ordered_json toJson(const RecognitionOutput& output);

/// One cluster's answer, as it appears in toJson(output)["clusters"].
nlohmann::ordered_json toJson(const ClusterResult& cluster);

/// The stage timings [ms], 2 decimals.
nlohmann::ordered_json toJson(const StageTimings& timings);

/// Rounds `value` to `decimals` places; -0 becomes 0. Non-finite values are returned unchanged.
double roundTo(double value, int decimals);

}  // namespace objrec
