#include "objrec/view_builder.hpp"

#include "objrec/error.hpp"
#include "objrec/features.hpp"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_types.h>

namespace objrec {

namespace {

Points3f removeOutliers(const Points3f& points, int mean_k, float stddev) {
  if (mean_k <= 0 || points.size() <= std::size_t(mean_k)) return points;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*pc)[i].getVector3fMap() = points[i];
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(pc);
  sor.setMeanK(mean_k);
  sor.setStddevMulThresh(stddev);
  pcl::Indices kept;
  sor.filter(kept);
  Points3f out;
  out.reserve(kept.size());
  for (auto i : kept) out.push_back(points[std::size_t(i)]);
  return out;
}

}  // namespace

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
  points = removeOutliers(points, enrolment.outlier_mean_k, enrolment.outlier_stddev);
  ModelViewData view;
  view.voxel_size = enrolment.voxel_size;
  view.frames = int(frames.size());
  view.viewpoint = viewpoint;
  view.cloud = dropInvalidNormals(points, estimateNormals(points, features.normal_radius, viewpoint));
  if (view.cloud.size() < std::size_t(enrolment.min_points))
    throw Error(ErrorCode::InvalidInput, "the view has only " + std::to_string(view.cloud.size()) +
                                             " points after filtering; at least " + std::to_string(enrolment.min_points) +
                                             " are needed");
  computeViewDescriptors(view, features);
  return view;
}

}  // namespace objrec
