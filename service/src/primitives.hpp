// Enrolled primitives tested against a cluster (issue 11 section 2): the cloud recogniser's counterpart of the view
// pipeline's stages, for objects known by shape and size. Internal to objrec_core.
#pragma once

#include "objrec/model.hpp"
#include "objrec/params.hpp"
#include "objrec/result.hpp"
#include "pipeline.hpp"

#include <optional>
#include <string>
#include <vector>

namespace objrec::pipeline {

/// The best enrolled primitive for one cluster, accepted or not.
struct PrimitiveAnswer {
  CandidateScore candidate;  ///< object, pose, fitness, coverage, score, evidence, primitive measures
  bool accepted = false;     ///< radius, length, fitness and score all pass (PrimitiveParams)
  std::string reason;        ///< why not accepted
  int inliers = 0;           ///< cluster points on the fitted surface
  double rmse = 0;           ///< [m] their RMS distance to it
};

/// Fits every allowed cylinder of `primitives` to the cluster `points` (indices into scene.points, whose normals
/// the fit uses) and verifies each fit against the scene (`scene_index` over scene.points); returns the one with the
/// best decision score, or nullopt when none could be fitted (too few points, no cylinder in the radius window).
/// Adds its time to `timings.primitives_ms`. Deterministic: the fit's seed is mixed with `cluster_index`.
std::optional<PrimitiveAnswer> matchPrimitives(const ClusterIndices& points, std::size_t cluster_index, const Scene& scene,
                                               const PointIndex& scene_index,
                                               const std::vector<const NamedPrimitive*>& primitives,
                                               const RecognitionParams& params, StageTimings& timings);

/// Puts the primitive's answer into the view pipeline's `result` for the same cluster. The primitive wins when it
/// is accepted and the view-based answer is not, or is but explains less of the cluster by at least
/// params.primitives.view_margin (fitness). Returns true when the primitive won. Either way it is listed among the
/// candidates, and a result with no view-based candidate takes the primitive's measures (and reason) as its best.
bool competeWithViews(ClusterResult& result, PrimitiveAnswer answer, const PrimitiveParams& params);

}  // namespace objrec::pipeline
