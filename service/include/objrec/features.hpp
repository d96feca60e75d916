// Point-cloud features shared by enrolment (model views) and recognition (clusters), so both sides of a match
// are computed by the same code with the same parameters.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/model.hpp"
#include "objrec/params.hpp"

#include <cstdint>
#include <limits>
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

/// Statistical outlier removal as pcl::StatisticalOutlierRemoval defines it: a point goes when its mean distance
/// to its `mean_k` nearest neighbours exceeds the mean of that over all points by `stddev` standard deviations.
/// mean_k <= 0 keeps everything. With `median_ratio` > 0, a point whose mean distance exceeds median_ratio times
/// the median of that distance is an outlier too: a veil of mixed pixels behind an object's edges can be a fifth
/// of a cluster, which widens the deviation until most of the veil passes the mean + stddev test.
Points3f removeStatisticalOutliers(const Points3f& points, int mean_k, float stddev, float median_ratio = 0.f);

/// The same test, marking outliers (1) instead of removing them, for the points with tested[i] != 0 only (every
/// point when `tested` is empty), against the mean and deviation of at most `max_statistic_points` evenly spaced
/// points of the whole cloud. Each point's k-NN search runs once. A table-top scene tests its objects against the
/// scene's statistic without a search for every table point.
std::vector<char> markStatisticalOutliers(const Points3f& points, int mean_k, float stddev,
                                          const std::vector<char>& tested = {},
                                          std::size_t max_statistic_points = std::numeric_limits<std::size_t>::max(),
                                          float median_ratio = 0.f);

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

/// FPFH of a cloud with normals, as views and clusters both get them: on a copy of the surface voxel-filtered
/// to fpfh_surface_voxel (SPFH cost grows with the square of the points per neighbourhood; the fine cloud is
/// kept for ICP and scoring), at keypoints keypoint_spacing apart, for every radius. With a `keypoint_budget`,
/// keypoints are evenly thinned to twice the budget and the more distinctive half is kept (clusters: RANSAC
/// needs a few hundred good correspondences); 0 keeps all (views). Keypoint indices refer to `cloud`.
std::vector<FpfhSet> describeSurface(const OrientedPoints& cloud, const FeatureParams& params, std::size_t keypoint_budget);

/// The feature parameters descriptors depend on, as text: stored with each view, so that descriptors computed
/// under other parameters are recognised as stale and recomputed.
std::string descriptorSignature(const FeatureParams& params);

/// Everything recognition needs of a view with normals: FPFH at every configured radius (describeSurface) and
/// the global descriptor. Used at enrolment, and by the library for views whose descriptors are stale.
void computeViewDescriptors(ModelViewData& view, const FeatureParams& params);

/// Noise of a sampled surface [m], as a standard deviation: for at most `max_points` evenly spread points, the
/// distance to the plane fitted to their neighbours within `radius`; the median of those (x 1.4826, so that it
/// estimates sigma for Gaussian noise), so that edges and corners, where no plane fits, do not count. 0 when
/// fewer than 10 points have enough neighbours. The recogniser sets its inlier distances from it.
float surfaceNoise(const Points3f& points, float radius, std::size_t max_points = 300);

/// Depth noise of a range sensor's points [m], as a sigma, measured along the viewing rays: for at most
/// `max_points` evenly spread points, the residual spread of the plane z = a + b u + c v fitted to their
/// `neighbours` nearest in the image (u = x / z, v = y / z of the sensor frame; `T_sensor_points` maps the points
/// there); their 10th percentile (scaled to a sigma), so that edges and veils do not count. Unlike surfaceNoise it does not
/// saturate when the noise is as large as a neighbourhood: the neighbours are chosen by direction, not by
/// distance. 0 when fewer than 10 neighbourhoods could be fitted.
float depthNoise(const Points3f& points, const Eigen::Isometry3f& T_sensor_points, int neighbours = 16,
                 std::size_t max_points = 400);

/// Moves every point along its viewing ray onto the plane z = a + b u + c v fitted (robustly, twice reweighted)
/// to its `neighbours` nearest in the image no farther than `max_footprint` metres at its depth: smoothing of the
/// depth image, for sensors whose noise lies along the ray (stereo, time of flight, turbid water); k neighbours
/// divide the noise by about sqrt(k). `sigma` is the depth noise (depthNoise); neighbours farther than 3 sigma from
/// the fit (another surface) do not count, and a point farther than 4 sigma from it stays where it is.
Points3f smoothAlongRays(const Points3f& points, const Eigen::Isometry3f& T_sensor_points, int neighbours,
                         float max_footprint, float sigma);

/// Veils: the mixed pixels a range sensor returns between an object's edge and what lies behind it line up along
/// the viewing rays, so their normals are nearly perpendicular to the ray. Marks (1) the points whose normal is
/// finite and within `min_cos` of perpendicular to the ray from `sensor` (|cos| < min_cos), as PCL's ShadowPoints.
std::vector<char> markVeilPoints(const Points3f& points, const Points3f& normals, const Eigen::Vector3f& sensor,
                                 float min_cos);

/// The points and normals whose entry in `marked` is 0 (markVeilPoints' output, for instance), in order.
OrientedPoints dropMarked(const Points3f& points, const Points3f& normals, const std::vector<char>& marked);

/// Principal axes of a point set about `centre`: the covariance's eigenvectors as columns, least spread first.
Eigen::Matrix3f principalAxes(const Points3f& points, const Eigen::Vector3f& centre);

/// Principal extents of a point set [m], largest first (the box of the points in their PCA frame). With `trim`
/// > 0, the box between the trim and 1 - trim quantiles along each axis, so that stray points do not count.
Eigen::Vector3f principalExtents(const Points3f& points, float trim = 0.f);

}  // namespace objrec
