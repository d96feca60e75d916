// Stage 6, resolve ambiguity: poses that fit the view almost as well as the winner's, from the object's own
// near-symmetries. RANSAC may have found the wrong one of two poses that fit equally (a mug with its handle hidden,
// a spanner end for end).
#include "stages.hpp"

#include <algorithm>

namespace objrec::pipeline {

void resolveAmbiguity(ClusterJob& job) {
  const RecognitionParams& params = job.params;
  if (!params.alternatives.enabled) return;
  std::vector<Hypothesis>& hypotheses = job.hypotheses;
  checkDeadline(job.deadline, "near-symmetric twins");
  Hypothesis& best = hypotheses.front();
  if (auto twin = bestTwin(job.cluster, job.scene_index, *job.scene_depth, *best.object, best, params, job.result.timings))
    static_cast<ScoredPose&>(best) = *twin;
  // A mug whose handle is hidden fits a whole arc of turns about its body's axis equally: answer the middle.
  checkDeadline(job.deadline, "turns about a near-revolution axis");
  if (auto middle = middleOfEqualTurns(job.cluster, job.scene_index, *job.scene_depth, *best.object, best, params,
                                       job.result.timings)) {
    static_cast<ScoredPose&>(best) = *middle;
    // The middle may score a little below the object's other poses, which were only screened: it stays the object's
    // answer, so they go.
    const ObjectModel* object = best.object;
    hypotheses.erase(std::remove_if(hypotheses.begin() + 1, hypotheses.end(),
                                    [&](const Hypothesis& h) { return h.object == object; }),
                     hypotheses.end());
  }
  rank(hypotheses);
}

}  // namespace objrec::pipeline
