// Point-cloud features shared by enrolment (model views) and recognition (clusters), so both sides of a match
// are computed by the same code with the same parameters.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/model.hpp"
#include "objrec/params.hpp"

#include <cstdint>
#include <vector>

namespace objrec {

/// Voxel-grid filter: one point per occupied voxel of side `voxel` [m], the mean of the voxel's points.
/// Normals, when given, are averaged and renormalised. Non-finite points are dropped. The output is ordered by
/// voxel key, so the same input gives the same output regardless of the input order within a voxel.
OrientedPoints voxelFilter(const Points3f& points, const Points3f& normals, float voxel);
Points3f voxelFilter(const Points3f& points, float voxel);

/// Unit normals by PCA over the neighbours within `radius` [m], oriented towards `viewpoint`; when `viewpoint`
/// has NaN coordinates they are oriented away from the centroid. Points with fewer than 3 neighbours get NaN.
Points3f estimateNormals(const Points3f& points, float radius, const Eigen::Vector3f& viewpoint);

/// Drops points whose normal is not finite.
OrientedPoints dropInvalidNormals(const Points3f& points, const Points3f& normals);

/// Keypoints: for each voxel of side `spacing` the index of the point nearest the voxel's mean. Sorted, unique.
std::vector<std::uint32_t> selectKeypoints(const Points3f& points, float spacing);

/// FPFH signatures at each radius for `keypoints`, using every point of `cloud` as the search surface, as
/// pcl::FPFHEstimation defines them; each point's SPFH uses at most `max_neighbours` evenly chosen neighbours
/// (identical to PCL when no neighbourhood is larger). Keypoints with fewer than 2 neighbours are left out.
std::vector<FpfhSet> computeFpfh(const OrientedPoints& cloud, const std::vector<std::uint32_t>& keypoints,
                                 const std::vector<float>& radii, int max_neighbours = 1 << 30);

/// Keeps the `keep` signatures of `set` farthest from the set's mean signature: flat patches all look alike
/// and only dilute RANSAC's correspondences (the persistence idea of Rusu et al. 2008).
FpfhSet mostDistinctive(const FpfhSet& set, std::size_t keep);

/// Length of the global (shortlist) descriptor for a given number of FPFH radii.
int globalDescriptorSize(std::size_t radii);

/// Global descriptor of a view or cluster, compared with L2 for the shortlist: per radius the square root of
/// the mean normalised FPFH (a Hellinger embedding), then the square root of a surflet-pair histogram (Wahl et
/// al. 2003: distance and normal angles of pairs of keypoints; it carries the object's size and shape).
/// Measured on the generated benchmark, the surflet part lifted the right object's presence among the 4
/// nearest objects from 87 % (mean FPFH alone) to 98 %.
std::vector<float> globalDescriptor(const OrientedPoints& cloud, const std::vector<FpfhSet>& fpfh);

/// Everything recognition needs of a view: voxel filter, normals (towards `viewpoint`), keypoints, FPFH at
/// every configured radius and the global descriptor. Used at enrolment, and by the library for views stored
/// without descriptors for a configured radius.
void computeViewDescriptors(ModelViewData& view, const FeatureParams& params);

/// Principal extents of a point set [m], largest first (the box of the points in their PCA frame).
Eigen::Vector3f principalExtents(const Points3f& points);

}  // namespace objrec
