#include "objrec/shard_merge.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace objrec {

namespace {

constexpr std::size_t kMarginFeature = 5;  // acceptanceFeatureNames(): "margin"

// K of "K/N" (0 when it is not one): shards are taken in this order, so that the result does not depend on the
// order the answers arrived in.
unsigned shardIndex(const std::string& shard) { return unsigned(std::strtoul(shard.c_str(), nullptr, 10)); }

bool inside(const Eigen::Vector3f& p, const Aabb& box) {
  constexpr float kSlack = 1e-4f;  // [m] the box and centroid travel as float
  return box.valid() && (p.array() >= box.min.array() - kSlack).all() && (p.array() <= box.max.array() + kSlack).all();
}

bool sameCluster(const ClusterResult& a, const ClusterResult& b) {
  return inside(a.cluster_centroid, b.cluster_box) || inside(b.cluster_centroid, a.cluster_box);
}

// The identity score that chose the detection's object (-inf for a detection with no candidate).
double identityOf(const ClusterResult& c) {
  return c.candidates.empty() ? -std::numeric_limits<double>::infinity() : c.candidates.front().identity_score;
}

// The recogniser's order of candidates (pipeline::rank): identity score, then the object name.
bool rankedBefore(const CandidateScore& a, const CandidateScore& b) {
  if (a.identity_score != b.identity_score) return a.identity_score > b.identity_score;
  return a.object < b.object;
}

// The margin the acceptance model was given for candidate k of a list of n (stages/decide.cpp).
double marginUsed(const CandidateScore& c, std::size_t n, const AcceptanceParams& acceptance) {
  return n == 1 ? acceptance.lone_margin : c.evidence.margin;
}

// The acceptance with the margin feature changed from `before` to `after`: the model is linear in its features
// inside the logistic, so only the margin's term moves.
double withMargin(double acceptance, double before, double after, const AcceptanceParams& params) {
  const double p = std::clamp(acceptance, 1e-300, 1.0 - 1e-16);
  const double z = std::log(p / (1.0 - p)) +
                   params.weights[kMarginFeature] * (std::clamp(after, -1.0, 1.0) - std::clamp(before, -1.0, 1.0));
  return 1.0 / (1.0 + std::exp(-std::clamp(z, -50.0, 50.0)));
}

struct Entry {
  CandidateScore candidate;
  double margin_used = 0;  // what its shard's acceptance was computed with
};

// One cluster: `group` holds the detections of the shards, the winner first.
ClusterResult mergeCluster(const std::vector<const ClusterResult*>& group, const ShardMergeParams& params, float threshold) {
  ClusterResult out = *group.front();
  std::vector<Entry> entries;
  for (const ClusterResult* d : group)
    for (const CandidateScore& c : d->candidates) entries.push_back({c, marginUsed(c, d->candidates.size(), params.acceptance)});
  if (entries.empty()) return out;  // no shard scored an object: the first shard's reason stands
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return rankedBefore(a.candidate, b.candidate); });
  // One candidate per object (an object lives on one shard; a database split twice could repeat one).
  std::vector<Entry> unique;
  for (Entry& e : entries)
    if (std::none_of(unique.begin(), unique.end(), [&](const Entry& u) { return u.candidate.object == e.candidate.object; }))
      unique.push_back(std::move(e));
  const std::size_t n = unique.size();
  const double margin = n > 1 ? unique[0].candidate.identity_score - unique[1].candidate.identity_score : 0.0;
  out.candidates.clear();
  for (std::size_t k = 0; k < n; ++k) {
    CandidateScore c = unique[k].candidate;
    c.evidence.margin = k == 0 ? margin : c.identity_score - unique[0].candidate.identity_score;
    const double used = n == 1 ? params.acceptance.lone_margin : c.evidence.margin;
    c.evidence.acceptance = withMargin(c.evidence.acceptance, unique[k].margin_used, used, params.acceptance);
    if (params.scoring.decide_by == ScoreKind::Calibrated) c.score = c.evidence.acceptance;
    out.candidates.push_back(std::move(c));
  }
  const CandidateScore& best = out.candidates.front();
  out.evidence.margin = margin;
  out.evidence.acceptance = best.evidence.acceptance;
  if (params.scoring.decide_by == ScoreKind::Calibrated) out.score = best.evidence.acceptance;
  // The shortlists together: the objects any shard sent to RANSAC.
  out.shortlist_size = 0;
  out.shortlist_objects.clear();
  for (const ClusterResult* d : group) {
    out.shortlist_size += d->shortlist_size;
    out.shortlist_objects.insert(out.shortlist_objects.end(), d->shortlist_objects.begin(), d->shortlist_objects.end());
  }
  std::sort(out.shortlist_objects.begin(), out.shortlist_objects.end());
  out.shortlist_objects.erase(std::unique(out.shortlist_objects.begin(), out.shortlist_objects.end()), out.shortlist_objects.end());
  // The decision again, as stages/decide.cpp makes it (a primitive's answer keeps its shard's decision).
  if (best.primitive.shape.empty()) {
    out.valid = out.score >= threshold;
    out.object = out.valid ? out.best_candidate : kUnknownObject;
    if (out.valid) {
      out.reason.clear();
    } else {
      char reason[160];
      std::snprintf(reason, sizeof reason, "score %.3f is below the acceptance threshold %.3f", out.score, double(threshold));
      out.reason = reason;
    }
  }
  return out;
}

}  // namespace

RecognitionOutput mergeShardOutputs(std::vector<ShardOutput> parts, const ShardMergeParams& params,
                                    std::optional<float> accept_threshold) {
  if (parts.empty()) throw Error(ErrorCode::Internal, "mergeShardOutputs: no shard answered");
  std::stable_sort(parts.begin(), parts.end(),
                   [](const ShardOutput& a, const ShardOutput& b) { return shardIndex(a.shard) < shardIndex(b.shard); });
  const float threshold = accept_threshold.value_or(params.scoring.accept_threshold);

  RecognitionOutput out = parts.front().output;
  out.clusters.clear();
  out.catalogue_version = 0;
  double slowest = -1;
  for (const ShardOutput& p : parts) {
    out.catalogue_version += p.output.catalogue_version;
    if (p.output.timings.total_ms > slowest) {
      slowest = p.output.timings.total_ms;
      out.timings = p.output.timings;
    }
  }

  // Every shard's detections, the strongest first (identity score; then shard order and cluster order).
  std::vector<const ClusterResult*> all;
  for (const ShardOutput& p : parts)
    for (const ClusterResult& c : p.output.clusters) all.push_back(&c);
  std::stable_sort(all.begin(), all.end(), [](const ClusterResult* a, const ClusterResult* b) { return identityOf(*a) > identityOf(*b); });
  std::vector<char> taken(all.size(), 0);
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (taken[i]) continue;
    std::vector<const ClusterResult*> group{all[i]};
    taken[i] = 1;
    for (std::size_t j = i + 1; j < all.size(); ++j)
      if (!taken[j] && sameCluster(*all[i], *all[j])) {
        group.push_back(all[j]);
        taken[j] = 1;
      }
    out.clusters.push_back(mergeCluster(group, params, threshold));
  }
  // Largest cluster first, as the recogniser answers (ties: the order above).
  std::stable_sort(out.clusters.begin(), out.clusters.end(),
                   [](const ClusterResult& a, const ClusterResult& b) { return a.cluster_size > b.cluster_size; });
  return out;
}

}  // namespace objrec
