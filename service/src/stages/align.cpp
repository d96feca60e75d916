// Stage 3, align (Algorithm 1, lines 4-11): a RANSAC initial alignment for each candidate view and FPFH radius.
// The seed keeps the radius with the best one-sided fitness per view; here every alignment competes in the next
// stage on its two-sided score, which picks poses better.
#include "stages.hpp"

namespace objrec::pipeline {

void align(ClusterJob& job) {
  const RecognitionParams& params = job.params;
  const StageClock clock(job.result.timings.ransac_ms);
  const std::size_t radii = params.features.fpfh_radii.size();
  job.alignments.assign(job.candidates.size() * radii, Alignment{});
  parallelFor(job.alignments.size(), params.threads, [&](std::size_t task) {
    checkDeadline(job.deadline, "RANSAC alignment");
    const ModelView& view = *job.candidates[task / radii];
    const std::size_t r = task % radii;
    // A stream per (cluster, view, radius): the same answer whatever the thread count.
    const std::uint64_t seed =
        mix(params.ransac.seed ^ mix(job.cluster_index * 1000003ull + std::uint64_t(view.data.id)) ^ mix(r));
    job.alignments[task] = ransacAlign(job.cluster, r, view, *job.library.findObject(view.data.object), params.ransac,
                                       params.scoring.inlier_distance, seed);
  });
  checkDeadline(job.deadline, "RANSAC alignment");
}

}  // namespace objrec::pipeline
