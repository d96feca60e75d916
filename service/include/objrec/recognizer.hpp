// The recognition pipeline: one library call used by the service, the offline tools and the tests, so that
// what is measured offline is what the robot gets.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/model.hpp"
#include "objrec/params.hpp"
#include "objrec/result.hpp"

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

/// Per-request overrides of the configured parameters.
struct RequestOptions {
  std::optional<Eigen::Isometry3d> T_world_sensor;   ///< enables the world transform
  std::optional<Aabb> crop_box;                      ///< in the world frame when a transform is given
  std::vector<std::string> candidate_objects;        ///< restrict the search to these objects (empty = all)
  std::optional<float> accept_threshold;             ///< overrides scoring.accept_threshold
  std::optional<bool> remove_plane;                  ///< overrides preprocess.remove_plane
  /// Stop and throw Error(Timeout) once this time has passed (checked between stages and candidates).
  std::optional<std::chrono::steady_clock::time_point> deadline;
};

class Recognizer {
 public:
  /// `library` may be swapped later with setLibrary(); a recognition in flight keeps the snapshot it started with.
  Recognizer(RecognitionParams params, std::shared_ptr<const ModelLibrary> library);

  /// Runs the whole pipeline on `cloud` (sensor frame, metres).
  /// Throws Error(InvalidInput) for an empty, all-NaN, too small or absurd cloud, Error(NotFound) for an unknown
  /// candidate object name, Error(Timeout) when the deadline passes.
  RecognitionOutput recognize(const PointCloud& cloud, const RequestOptions& options = {}) const;

  void setLibrary(std::shared_ptr<const ModelLibrary> library);
  std::shared_ptr<const ModelLibrary> library() const;
  const RecognitionParams& params() const { return params_; }

 private:
  RecognitionParams params_;
  std::shared_ptr<const ModelLibrary> library_;  // accessed with std::atomic_load / atomic_store
};

}  // namespace objrec
