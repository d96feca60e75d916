#include "objrec/view_builder.hpp"

#include "objrec/error.hpp"
#include "objrec/features.hpp"


namespace objrec {


Eigen::Vector3f viewpointOf(const PointCloud& frame) {
  const Eigen::Vector3f unknown = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  if (!frame.sensor_origin) return unknown;
  Aabb box = bounds(frame.points);
  if (!box.valid()) return unknown;
  const Eigen::Vector3f o = *frame.sensor_origin;
  const bool inside = (o.array() >= box.min.array()).all() && (o.array() <= box.max.array()).all();
  return inside ? unknown : o;
}

ModelViewData buildView(const std::vector<PointCloud>& frames, const Eigen::Vector3f& viewpoint,
                        const EnrolmentParams& enrolment, const FeatureParams& features) {
  // Accumulate the frames of one viewpoint (the seed fills stereo gaps this way).
  Points3f accumulated;
  for (const auto& f : frames)
    for (const auto& p : f.points)
      if (p.allFinite()) accumulated.push_back(p);
  if (accumulated.empty()) throw Error(ErrorCode::InvalidInput, "the view's frames hold no finite points");

  // Uniform sampling, then outlier removal on the uniform cloud.
  Points3f points = voxelFilter(accumulated, enrolment.voxel_size);
  points = removeStatisticalOutliers(points, enrolment.outlier_mean_k, enrolment.outlier_stddev,
                                     enrolment.outlier_median_ratio);
  ModelViewData view;
  view.voxel_size = enrolment.voxel_size;
  view.frames = int(frames.size());
  view.viewpoint = viewpoint;
  Points3f normals = estimateNormals(points, features.normal_radius, viewpoint);
  if (enrolment.veil_cos > 0 && viewpoint.allFinite()) {
    // Mixed pixels behind the view's edges are no surface of the object.
    OrientedPoints kept = dropMarked(points, normals, markVeilPoints(points, normals, viewpoint, enrolment.veil_cos));
    points.swap(kept.points);
    normals.swap(kept.normals);
  }
  view.cloud = dropInvalidNormals(points, normals);
  if (view.cloud.size() < std::size_t(enrolment.min_points))
    throw Error(ErrorCode::InvalidInput, "the view has only " + std::to_string(view.cloud.size()) +
                                             " points after filtering; at least " + std::to_string(enrolment.min_points) +
                                             " are needed");
  computeViewDescriptors(view, features);
  return view;
}

}  // namespace objrec
