// Stage 8, decide: one candidate per object (its best pose) with its evidence and calibrated acceptance, and the
// winner reported as recognised if its score clears the threshold, else the cluster is unknown. (Stage 7, verify,
// is pipeline::verify in verification.cpp, run by refine and resolveAmbiguity for every pose they score.)
#include "stages.hpp"

#include "objrec/acceptance.hpp"

#include <cstdio>
#include <set>

namespace objrec::pipeline {

void decide(ClusterJob& job) {
  const RecognitionParams& params = job.params;
  const Eigen::Isometry3f& T_sensor_work = job.scene.T_sensor_work;
  ClusterResult& result = job.result;
  std::set<const ObjectModel*> listed;
  for (const Hypothesis& h : job.hypotheses) {
    if (!listed.insert(h.object).second) continue;  // one candidate per object: its best pose
    CandidateScore c;
    c.object = h.object->name;
    c.view_id = h.view->data.id;
    c.view_name = h.view->data.name;
    c.radius = h.alignment.radius;
    c.fitness = h.verification.fitness;
    c.coverage = h.verification.coverage;
    c.score = h.score;
    c.identity_score = h.identity_score;
    c.evidence = h.verification.evidence;
    c.T_sensor_object = (T_sensor_work * h.alignment.T_object_work.inverse()).cast<double>();
    result.candidates.push_back(c);
  }
  const Hypothesis& best = job.hypotheses.front();
  result.best_candidate = best.object->name;
  result.view_id = best.view->data.id;
  result.view_name = best.view->data.name;
  result.T_sensor_object = result.candidates.front().T_sensor_object;
  result.fitness = best.verification.fitness;
  result.coverage = best.verification.coverage;
  result.score = best.score;
  result.identity_score = best.identity_score;
  ScoringParams combined = params.scoring;
  combined.decide_by = ScoreKind::Combined;
  result.combined_score = decisionScore(best.verification, combined);
  result.evidence = best.verification.evidence;
  // The winner's lead over the next object, by the score that chose it; 0 when no other object was scored (a
  // one-object database, or a shortlist of one): then nothing was measured about its identity.
  result.evidence.margin = result.candidates.size() > 1 ? best.identity_score - result.candidates[1].identity_score : 0.0;
  // Every candidate's lead over the best other object (negative but for the winner), and its calibrated acceptance.
  for (std::size_t k = 0; k < result.candidates.size(); ++k) {
    CandidateScore& c = result.candidates[k];
    c.evidence.margin = k == 0 ? result.evidence.margin : c.identity_score - best.identity_score;
    Evidence for_model = c.evidence;
    if (result.candidates.size() == 1) for_model.margin = params.acceptance.lone_margin;
    c.evidence.acceptance = acceptanceProbability(params.acceptance, acceptanceFeatures(for_model, job.cluster.cloud.size(), c.fitness));
    if (params.scoring.decide_by == ScoreKind::Calibrated) c.score = c.evidence.acceptance;
  }
  result.evidence.acceptance = result.candidates.front().evidence.acceptance;
  if (params.scoring.decide_by == ScoreKind::Calibrated) result.score = result.evidence.acceptance;
  result.inliers = best.verification.inliers;
  result.rmse = best.verification.rmse;
  result.radius = best.alignment.radius;
  if (result.score >= params.scoring.accept_threshold) {
    result.valid = true;
    result.object = best.object->name;
  } else {
    char reason[160];
    std::snprintf(reason, sizeof reason, "score %.3f is below the acceptance threshold %.3f", result.score,
                  params.scoring.accept_threshold);
    result.reason = reason;
  }
}

}  // namespace objrec::pipeline
