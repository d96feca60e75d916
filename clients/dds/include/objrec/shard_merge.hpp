// One answer from the answers of the shards of a database split by object (issue 15 section 3): what the client
// does when the instances it sees serve shards (objrec/client.hpp). No DDS here.
//
// Per cluster, the detection whose best candidate has the highest identity score wins (ties: the object name, as
// the recogniser ranks candidates); its pose, fitness and evidence are that shard's, and the candidates of every
// shard for that cluster are merged into its list, in the recogniser's order. What compares objects across the
// database is then computed again over the merged list, as the recogniser's decide stage does over one list:
// the margin (the winner's identity-score lead over the next object, or AcceptanceParams::lone_margin for a lone
// candidate), each candidate's calibrated acceptance (which depends on that margin), the decision score
// (decide_by: calibrated) and the threshold. Clusters are matched across shards by position: two detections are one
// cluster when either's centroid lies within the other's box (a shard may have merged clusters that another left
// apart: the merged one covers the parts).
//
// What stays per shard: each shard shortlists, aligns and refines its own objects (refine_candidates per shard,
// the full ICP for each shard's winner), so an object that the whole database would not have refined can appear
// among the candidates, and a runner-up scores after the full ICP rather than after screening. The winner's pose
// and identity do not depend on this unless two objects are within that difference of each other.
#pragma once

#include "objrec/params.hpp"
#include "objrec/result.hpp"

#include <optional>
#include <string>
#include <vector>

namespace objrec {

/// What the merge recomputes with: the recogniser's scoring and acceptance parameters (the config's
/// recognition.scoring and recognition.acceptance; the request's accept_threshold overrides the threshold).
struct ShardMergeParams {
  ScoringParams scoring;
  AcceptanceParams acceptance;
};

/// One shard's answer (status OK or NO_MATCH).
struct ShardOutput {
  std::string shard;  ///< "K/N"
  RecognitionOutput output;
};

/// The answer the whole database gives, from the shards' answers (in any order; at least one). The first shard's
/// (by K) scene figures (input points, noise) are kept; stage timings are the slowest shard's; catalogue_version is
/// the sum of the shards' versions (it changes when any shard changes).
RecognitionOutput mergeShardOutputs(std::vector<ShardOutput> parts, const ShardMergeParams& params,
                                    std::optional<float> accept_threshold = std::nullopt);

}  // namespace objrec
