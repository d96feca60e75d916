#include "objrec/eval/records.hpp"

#include "objrec/pose.hpp"

#include <algorithm>
#include <tuple>

namespace objrec::eval {

std::string Detection::candidateLabel() const {
  if (!best_candidate.empty()) return best_candidate;
  return object == kUnknownObject ? std::string() : object;
}

Detection toDetection(const ClusterResult& cluster) {
  Detection d;
  d.object = cluster.object.empty() ? kUnknownObject : cluster.object;
  d.best_candidate = cluster.best_candidate;
  d.valid = cluster.valid;
  d.T_sensor_object = cluster.T_sensor_object;
  d.cluster_centroid = cluster.cluster_centroid.cast<double>();
  d.fitness = cluster.fitness;
  d.coverage = cluster.coverage;
  d.score = cluster.score;
  d.combined_score = cluster.combined_score;
  d.identity_score = cluster.identity_score;
  d.cluster_size = cluster.cluster_size;
  d.evidence = cluster.evidence;
  d.reason = cluster.reason;
  d.candidates = cluster.candidates;
  return d;
}

const char* toString(Outcome outcome) {
  switch (outcome) {
    case Outcome::Correct: return "correct";
    case Outcome::WrongIdentity: return "wrong_identity";
    case Outcome::FalseReject: return "false_reject";
    case Outcome::TrueReject: return "true_reject";
    case Outcome::FalseAccept: return "false_accept";
  }
  return "?";
}

QueryMatch matchQuery(const QueryRecord& record, const std::map<std::string, ObjectGeometry>& geometry,
                      double add_threshold_share, double gate_m) {
  const std::size_t rows = record.truth.size();
  const std::size_t dets = record.detections.size();
  std::vector<int> row_to_det(rows, -1);
  std::vector<int> det_to_row(dets, -1);

  auto position = [&](const Detection& d) {
    return d.accepted() ? Eigen::Vector3d(d.T_sensor_object.translation()) : d.cluster_centroid;
  };
  auto distance = [&](std::size_t r, std::size_t d) {
    const auto& row = record.truth[r];
    return row.pose ? (position(record.detections[d]) - row.pose->t).norm() : 0.0;
  };
  // One greedy pass over the admissible (row, detection) pairs, closest first.
  auto pass = [&](auto admissible) {
    std::vector<std::tuple<double, double, std::size_t, std::size_t>> pairs;  // distance, -score, det, row
    for (std::size_t r = 0; r < rows; ++r) {
      if (row_to_det[r] >= 0) continue;
      for (std::size_t d = 0; d < dets; ++d)
        if (det_to_row[d] < 0 && admissible(r, d))
          pairs.emplace_back(distance(r, d), -record.detections[d].score, d, r);
    }
    std::sort(pairs.begin(), pairs.end());
    for (const auto& [dist, neg_score, d, r] : pairs) {
      if (row_to_det[r] >= 0 || det_to_row[d] >= 0) continue;
      row_to_det[r] = static_cast<int>(d);
      det_to_row[d] = static_cast<int>(r);
    }
  };
  // In a scene, a detection farther than the gate from a row is not about that row.
  auto withinGate = [&](std::size_t r, std::size_t d) {
    if (rows == 1) return true;
    double gate = gate_m;
    auto g = geometry.find(record.truth[r].object);
    if (g != geometry.end()) gate = std::max(gate, g->second.diameter);
    return distance(r, d) <= gate;
  };
  // 1. accepted, same object; 2. anything left.
  pass([&](std::size_t r, std::size_t d) {
    return record.detections[d].accepted() && record.detections[d].object == record.truth[r].object &&
           withinGate(r, d);
  });
  pass(withinGate);

  QueryMatch match;
  for (std::size_t r = 0; r < rows; ++r) {
    const auto& row = record.truth[r];
    InstanceResult inst;
    inst.row = r;
    inst.true_object = row.object;
    inst.enrolled = row.object != kUnknownObject;
    inst.detection = row_to_det[r];
    if (inst.detection >= 0) {
      const Detection& d = record.detections[static_cast<std::size_t>(inst.detection)];
      if (d.accepted()) inst.predicted = d.object;
      if (d.hasCandidate()) {
        inst.candidate = d.candidateLabel();
        inst.candidate_score = d.score;
      }
    }
    const bool accepted = inst.predicted != kUnknownObject;
    if (inst.enrolled)
      inst.outcome = !accepted ? Outcome::FalseReject
                               : (inst.predicted == row.object ? Outcome::Correct : Outcome::WrongIdentity);
    else
      inst.outcome = accepted ? Outcome::FalseAccept : Outcome::TrueReject;
    if (inst.outcome == Outcome::Correct && row.pose) {
      auto g = geometry.find(row.object);
      if (g != geometry.end())
        inst.pose = poseError(g->second, record.detections[static_cast<std::size_t>(inst.detection)].T_sensor_object,
                              toIsometry(*row.pose), add_threshold_share);
    }
    match.instances.push_back(std::move(inst));
  }
  for (std::size_t d = 0; d < dets; ++d)
    if (det_to_row[d] < 0) match.extra_detections.push_back(static_cast<int>(d));
  return match;
}

}  // namespace objrec::eval
