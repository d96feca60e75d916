// Stage 2, shortlist: the views whose global descriptor is near the cluster's and whose size is compatible with it,
// instead of every view of the database.
#include "stages.hpp"

#include <algorithm>

namespace objrec::pipeline {

bool shortlist(ClusterJob& job) {
  ClusterResult& result = job.result;
  {
    const StageClock clock(result.timings.shortlist_ms);
    job.candidates = shortlistViews(job.cluster, job.library, job.params.shortlist, job.allowed);
  }
  result.shortlist_size = int(job.candidates.size());
  for (const ModelView* v : job.candidates) result.shortlist_objects.push_back(v->data.object);
  std::sort(result.shortlist_objects.begin(), result.shortlist_objects.end());
  result.shortlist_objects.erase(std::unique(result.shortlist_objects.begin(), result.shortlist_objects.end()),
                                 result.shortlist_objects.end());
  if (job.candidates.empty()) {
    result.reason = "no enrolled view is compatible with this cluster (size or descriptor)";
    return false;
  }
  return true;
}

}  // namespace objrec::pipeline
