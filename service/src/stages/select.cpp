// Stage 4, select (Algorithm 2): objects compete with their best alignments. The best few objects go on to be
// refined, each with up to `hypotheses_per_object` distinct poses: a flipped twin of the right pose often scores as
// well in RANSAC.
#include "stages.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace objrec::pipeline {

bool selectPoses(ClusterJob& job) {
  const IcpParams& icp = job.params.icp;
  const std::size_t radii = job.params.features.fpfh_radii.size();
  std::map<const ObjectModel*, std::vector<Seedling>> by_object;
  for (std::size_t task = 0; task < job.alignments.size(); ++task)
    if (job.alignments[task].valid) {
      const ModelView* view = job.candidates[task / radii];
      by_object[job.library.findObject(view->data.object)].push_back({view, job.alignments[task]});
    }
  // Higher RANSAC score first; ties by view id and radius, so the order is fixed.
  const auto stronger = [](const Seedling& a, const Seedling& b) {
    if (a.alignment.score != b.alignment.score) return a.alignment.score > b.alignment.score;
    if (a.view->data.id != b.view->data.id) return a.view->data.id < b.view->data.id;
    return a.alignment.radius < b.alignment.radius;
  };
  const float same_rotation = icp.distinct_rotation_deg * float(M_PI) / 180.f;
  std::vector<std::vector<Seedling>> objects_ranked;
  for (auto& [object, seeds] : by_object) {
    std::sort(seeds.begin(), seeds.end(), stronger);
    std::vector<Seedling> distinct;
    for (const Seedling& s : seeds) {
      bool same = false;
      for (const Seedling& d : distinct) {
        const Eigen::Isometry3f delta = s.alignment.T_object_work * d.alignment.T_object_work.inverse();
        same = same || (Eigen::AngleAxisf(delta.linear()).angle() < same_rotation &&
                        delta.translation().norm() < icp.distinct_translation);
      }
      if (!same) distinct.push_back(s);
      if (int(distinct.size()) >= std::max(1, icp.hypotheses_per_object)) break;
    }
    objects_ranked.push_back(std::move(distinct));
  }
  std::sort(objects_ranked.begin(), objects_ranked.end(),
            [&](const auto& a, const auto& b) { return stronger(a.front(), b.front()); });
  if (objects_ranked.size() > std::size_t(std::max(1, icp.refine_candidates)))
    objects_ranked.resize(std::size_t(icp.refine_candidates));
  job.seedlings.clear();
  for (const auto& seeds : objects_ranked) job.seedlings.insert(job.seedlings.end(), seeds.begin(), seeds.end());
  if (job.seedlings.empty()) {
    job.result.reason = "RANSAC found no alignment with any candidate view";
    return false;
  }
  return true;
}

}  // namespace objrec::pipeline
