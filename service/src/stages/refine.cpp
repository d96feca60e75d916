// Stage 5, refine (Algorithm 1, line 12): every selected pose is screened by a short ICP against its object's fused
// model and verified in both directions; the objects are ranked, and the winner gets the full ICP and is verified
// again.
#include "stages.hpp"

#include <algorithm>
#include <map>

namespace objrec::pipeline {

// Higher score first; ties by fitness, then names and ids, so the winner never depends on evaluation order.
static bool better(const Hypothesis& a, const Hypothesis& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.verification.fitness != b.verification.fitness) return a.verification.fitness > b.verification.fitness;
  if (a.object->name != b.object->name) return a.object->name < b.object->name;
  return a.view->data.id < b.view->data.id;
}

void rank(std::vector<Hypothesis>& hypotheses) {
  std::sort(hypotheses.begin(), hypotheses.end(), better);
  std::map<const ObjectModel*, double> identity;  // of each object's best pose (the first one seen)
  for (const Hypothesis& h : hypotheses) identity.emplace(h.object, h.identity_score);
  std::stable_sort(hypotheses.begin(), hypotheses.end(), [&](const Hypothesis& a, const Hypothesis& b) {
    const double ia = identity.at(a.object), ib = identity.at(b.object);
    if (ia != ib) return ia > ib;
    return a.object->name < b.object->name;
  });
}

void refine(ClusterJob& job) {
  const RecognitionParams& params = job.params;
  job.scene_depth = std::make_unique<DepthBuffer>(sceneDepthFor(job.scene, job.cluster, params.scoring, params.features.voxel_size));
  std::vector<Hypothesis>& hypotheses = job.hypotheses;
  hypotheses.assign(job.seedlings.size(), Hypothesis{});
  std::vector<StageTimings> per_task(job.seedlings.size());  // each task times itself; summed below
  parallelFor(job.seedlings.size(), params.threads, [&](std::size_t h) {
    checkDeadline(job.deadline, "ICP refinement");
    Hypothesis& hyp = hypotheses[h];
    hyp.view = job.seedlings[h].view;
    hyp.object = job.library.findObject(hyp.view->data.object);
    static_cast<ScoredPose&>(hyp) =
        refineAndScore(job.cluster, job.scene_index, *job.scene_depth, *hyp.object, job.seedlings[h].alignment, params,
                       params.icp.screening_points, params.icp.screening_iterations, per_task[h]);
  });
  for (const StageTimings& t : per_task) job.result.timings += t;
  rank(hypotheses);
  Hypothesis& best = hypotheses.front();
  static_cast<ScoredPose&>(best) =
      refineAndScore(job.cluster, job.scene_index, *job.scene_depth, *best.object, best.alignment, params,
                     params.icp.max_points, params.icp.max_iterations, job.result.timings);
  rank(hypotheses);
}

}  // namespace objrec::pipeline
