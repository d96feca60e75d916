// One cluster's recognition as a sequence of stages (paper 003, Algorithms 1 and 2, with a shortlist in front and
// hypothesis verification behind). Each stage reads what the previous ones left in a ClusterJob and adds its own
// part; a stage that ends the cluster early (too few points, no candidate, no alignment) says why in
// job.result.reason and returns false.
//
//   describe  -> shortlist -> align   -> selectPoses      -> refine          -> resolveAmbiguity -> decide
//   features     candidate    RANSAC     distinct poses of    screening ICP,     near-symmetric      threshold,
//   (FPFH,       views        per view   the best objects     verification,      twins, arcs of      candidates,
//   global)                   and radius                      full ICP of best   equal turns         evidence
//
// Verification itself (fitness, coverage, evidence) is pipeline::verify (verification.cpp), called by refine
// and resolveAmbiguity through pipeline::refineAndScore.
#pragma once

#include "../pipeline.hpp"
#include "objrec/model.hpp"
#include "objrec/params.hpp"
#include "objrec/result.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace objrec::pipeline {

/// splitmix64: independent, reproducible random streams per (cluster, view, radius).
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// Runs fn(i) for i in [0, n) on up to `threads` threads; each i writes only its own output slot, so the result
/// does not depend on the thread count.
template <class Fn>
void parallelFor(std::size_t n, int threads, Fn&& fn) {
  if (threads <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute([&] { tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) { fn(i); }); });
}

/// A RANSAC alignment of one candidate view, waiting to be refined.
struct Seedling {
  const ModelView* view = nullptr;
  Alignment alignment;
};

/// One refined and verified hypothesis: a scored pose of one view's object.
struct Hypothesis : ScoredPose {
  const ObjectModel* object = nullptr;
  const ModelView* view = nullptr;
};

/// Objects compete by the identity score of their best pose, and each object's poses by the decision score (see
/// ScoringParams::unobserved_weight). Afterwards front() is the winner and each object's hypotheses are together,
/// best pose first. Ties are broken by fitness, names and ids, so the winner never depends on evaluation order.
void rank(std::vector<Hypothesis>& hypotheses);

/// Everything one cluster's stages share: the request's inputs, then each stage's output in order.
struct ClusterJob {
  ClusterJob(const ClusterIndices& points, std::size_t cluster_index, const Scene& scene, const PointIndex& scene_index,
             const ModelLibrary& library, const RecognitionParams& params,
             const std::vector<const ObjectModel*>& allowed, const Deadline& deadline)
      : points(points), cluster_index(cluster_index), scene(scene), scene_index(scene_index), library(library),
        params(params), allowed(allowed), deadline(deadline) {}

  // Inputs.
  const ClusterIndices& points;  ///< the cluster's indices into scene.points
  std::size_t cluster_index;     ///< seeds its random streams
  const Scene& scene;
  const PointIndex& scene_index;  ///< all scene points (work frame): coverage credits parts in other clusters
  const ModelLibrary& library;
  const RecognitionParams& params;
  const std::vector<const ObjectModel*>& allowed;  ///< objects the request allows (empty: all)
  const Deadline& deadline;

  // Stage outputs.
  ClusterFeatures cluster;                   ///< describe
  std::vector<const ModelView*> candidates;  ///< shortlist, in increasing descriptor distance
  std::vector<Alignment> alignments;         ///< align: candidates x FPFH radii, radius fastest
  std::vector<Seedling> seedlings;           ///< select: distinct poses of the best objects, best object first
  std::unique_ptr<DepthBuffer> scene_depth;  ///< refine: the scene's z-buffer around the cluster
  std::vector<Hypothesis> hypotheses;        ///< refine, resolveAmbiguity: ranked, front() the winner

  ClusterResult result;  ///< the answer; result.timings accumulates every stage's time
};

bool describe(ClusterJob& job);          ///< cluster features; false when too few points have normals
bool shortlist(ClusterJob& job);         ///< candidate views; false when none is compatible
void align(ClusterJob& job);             ///< RANSAC for every candidate view and radius
bool selectPoses(ClusterJob& job);       ///< the poses worth refining; false when RANSAC found none
void refine(ClusterJob& job);            ///< screening ICP and verification of all, full ICP of the winner
void resolveAmbiguity(ClusterJob& job);  ///< the winner's near-symmetric twins and arcs of equal turns
void decide(ClusterJob& job);            ///< candidates, evidence, acceptance and the threshold

}  // namespace objrec::pipeline
