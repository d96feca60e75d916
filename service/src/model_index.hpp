// Search structures behind ModelLibrary (internal to the core).
#pragma once

#include "objrec/model.hpp"
#include "objrec/search.hpp"

#include <memory>
#include <vector>

namespace objrec {

namespace pipeline {
class DepthBuffer;
}

/// What one view's sensor saw, for telling surface the model never saw from surface it saw was not there.
struct ViewSight {
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  ///< sensor origin, object frame
  std::shared_ptr<const pipeline::DepthBuffer> depth;   ///< the view's points as that sensor saw them
};

struct ViewIndex {
  std::unique_ptr<PointIndex> points;                 ///< view points, object frame
  std::vector<std::unique_ptr<FeatureIndex>> fpfh;    ///< per configured radius, in FeatureParams order
  std::vector<const FpfhSet*> fpfh_sets;              ///< the matching descriptor sets of the view
};

struct ObjectIndex {
  std::unique_ptr<PointIndex> fused;  ///< fused model points, object frame
  ProximityGrid near;                 ///< "a fused model point within RANSAC's inlier distance, same facing"
  std::vector<std::uint32_t> samples; ///< evenly spread fused points that score RANSAC's model side
  std::vector<ViewSight> sights;      ///< one per view with a known viewpoint (Evidence::seen_fitness)
};

struct ModelLibrary::GlobalIndex {
  std::unique_ptr<FeatureIndex> descriptors;  ///< one row per view, in views() order
  std::unique_ptr<FeatureIndex> keypoints;    ///< every view's FPFH rows of the first radius, views() order
  std::vector<std::uint32_t> keypoint_object; ///< per keypoints row: index of its object in objects()
};

}  // namespace objrec
