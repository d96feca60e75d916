// Stage 1, describe (Algorithm 1, line 5): the cluster's voxel grid, normals towards the sensor and FPFH at each
// radius, its global descriptor and measured noise. The seed's centroid shift (lines 1-2) is implicit: the rigid
// fits later centre both point sets.
#include "stages.hpp"

#include <algorithm>

namespace objrec::pipeline {

bool describe(ClusterJob& job) {
  const RecognitionParams& params = job.params;
  ClusterResult& result = job.result;
  {
    const StageClock clock(result.timings.features_ms);
    // Scene points this far around the cluster may hold parts of its object: the largest model, within a bound.
    float context = 0;
    for (const auto& o : job.library.objects()) context = std::max(context, o->diameter);
    job.cluster = describeCluster(job.points, job.scene, params.features, params.ransac,
                                  std::min(context, params.features.max_context), params.scoring.noise_radius,
                                  params.shortlist.extent_trim);
  }
  const ClusterFeatures& cluster = job.cluster;
  const Eigen::Isometry3f& T_sensor_work = job.scene.T_sensor_work;
  result.cluster_size = cluster.cloud.size();
  result.cluster_centroid = T_sensor_work * cluster.centroid;
  Points3f in_sensor = cluster.cloud.points;
  transformInPlace(in_sensor, T_sensor_work);
  result.cluster_box = bounds(in_sensor);
  if (cluster.cloud.size() < 3) {
    result.reason = "cluster has too few points with normals";
    return false;
  }
  checkDeadline(job.deadline, "feature extraction");
  return true;
}

}  // namespace objrec::pipeline
