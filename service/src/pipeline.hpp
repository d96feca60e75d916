// The pipeline's stages as plain functions (internal to the core; recognizer.cpp strings them together).
// Frames: the sensor frame of the input; the work frame W (the world frame when a world transform is given, else
// the sensor frame); each object's own frame. T_a_b maps points of frame b into frame a.
#pragma once

#include "objrec/model.hpp"
#include "objrec/params.hpp"
#include "objrec/result.hpp"
#include "objrec/search.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

namespace objrec::pipeline {

using Deadline = std::optional<std::chrono::steady_clock::time_point>;
/// Throws Error(Timeout) naming `stage` when the deadline has passed.
void checkDeadline(const Deadline& deadline, const char* stage);

/// The filtered scene in the work frame.
struct Scene {
  Points3f points;                   ///< voxel-filtered, outliers removed (the plane, if removed, is not here)
  Points3f normals;                  ///< of `points`, towards the sensor (NaN where undefined); see addSceneNormals
  Points3f plane;                    ///< the removed dominant plane (a table): it can hide a model's surface too
  Eigen::Isometry3f T_sensor_work = Eigen::Isometry3f::Identity();
  float voxel_size = 0;              ///< [m] of `points`
  std::size_t input_points = 0;
  std::size_t finite_points = 0;
  std::size_t doubtful_points = 0;   ///< finite points dropped below PreprocessParams::min_point_confidence
  float depth_noise = 0;             ///< [m] measured along the rays (smoothNoisySurfaces)
  bool smoothed = false;
};

/// Conversion to the work frame, crop box, voxel grid, statistical outlier removal, optional plane removal
/// (paper 003 section III). Throws Error(InvalidInput) for an empty, all-NaN or too small cloud.
Scene prepareScene(const PointCloud& cloud, const PreprocessParams& params, const InputLimits& limits);

/// Normals of the scene's points, oriented towards the sensor: computed once per request for every cluster.
void addSceneNormals(Scene& scene, const FeatureParams& features);

/// Removes veil points (mixed pixels along the viewing rays, PreprocessParams::veil_cos). Needs the normals.
void removeVeils(Scene& scene, const PreprocessParams& params);

/// Measures the scene's depth noise and, above params.smooth_min_noise, moves every point along its ray onto its
/// neighbours' plane and filters the scene again (PreprocessParams). Sets scene.depth_noise and scene.smoothed.
/// Runs before addSceneNormals: the normals are those of the smoothed surface.
void smoothNoisySurfaces(Scene& scene, const PreprocessParams& params);

/// A cluster: indices into Scene::points.
using ClusterIndices = std::vector<std::uint32_t>;

/// Euclidean clusters of the scene (points closer than cluster_tolerance are connected), largest first (ties
/// broken by position, so the order is deterministic).
std::vector<ClusterIndices> extractClusters(const Scene& scene, const PreprocessParams& params, std::size_t* dropped);

/// Adds the time from its construction to its destruction to `total` [ms]: the one way stages are timed.
class StageClock {
 public:
  explicit StageClock(double& total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  ~StageClock() { total_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count(); }
  StageClock(const StageClock&) = delete;
  StageClock& operator=(const StageClock&) = delete;

 private:
  double& total_;
  std::chrono::steady_clock::time_point start_;
};

/// A cluster ready for matching: work-frame points, normals towards the sensor, FPFH and global descriptor.
struct ClusterFeatures {
  OrientedPoints cloud;                 ///< work frame
  std::vector<FpfhSet> fpfh;            ///< per configured radius
  std::vector<float> global;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f extent = Eigen::Vector3f::Zero();  ///< sorted principal extents [m]
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();  ///< work frame
  std::vector<std::uint32_t> score_points;  ///< evenly spread subset used to score RANSAC hypotheses
  ProximityGrid near;                       ///< "a scene point near here, same facing" (RANSAC's model side)
  OrientedPoints context;                   ///< scene points around the cluster (itself included), for ICP
  float noise = 0;                          ///< [m] measured noise of the cluster's surface (surfaceNoise)
  std::shared_ptr<const PointIndex> index;  ///< over cloud.points: where the cluster's surface ends (verify)
};

/// `scene` gives the sensor origin and the points near the cluster (within `context` metres of its box) that
/// RANSAC's model side may count as explained: a model's parts that fell into another cluster. The cluster's
/// extent is measured between the `extent_trim` and 1 - `extent_trim` quantiles (ShortlistParams).
ClusterFeatures describeCluster(const ClusterIndices& cluster, const Scene& scene, const FeatureParams& features,
                                const RansacParams& ransac, float context, float noise_radius, float extent_trim);

/// Candidate views for a cluster: the objects nearest by their views' global descriptors (max_objects), then
/// the objects its local features vote for (vote_objects), each after the size checks, and each object's
/// nearest views. `allowed` (may be empty = all) restricts the objects. Returned in increasing descriptor distance.
std::vector<const ModelView*> shortlistViews(const ClusterFeatures& cluster, const ModelLibrary& library,
                                             const ShortlistParams& params, const std::vector<const ObjectModel*>& allowed);

/// Per object of the library (objects() order): how many of the cluster's keypoints (first FPFH radius) have one
/// of the object's model keypoints, over every view, among their `neighbours` nearest. All zero when the library
/// was built without votes (ShortlistParams::vote_objects 0).
std::vector<std::size_t> localFeatureVotes(const ClusterFeatures& cluster, const ModelLibrary& library, int neighbours);

/// A rigid alignment of a cluster to a model: T_object_work maps cluster (work-frame) points into the object.
struct Alignment {
  bool valid = false;
  Eigen::Isometry3f T_object_work = Eigen::Isometry3f::Identity();
  float fitness = 0;      ///< share of the cluster's score points with a fused-model point within delta_th
  float score = 0;        ///< RANSAC's two-sided score (geometric mean of both directions' inlier shares)
  int inliers = 0;
  float radius = 0;       ///< FPFH radius that produced it
  int iterations = 0;
};

/// RANSAC initial alignment of the cluster to one view of `object` from FPFH correspondences at one radius.
/// Hypotheses are scored against the object's fused model (all views), so that scores compare across views.
/// `seed` fixes the random stream.
Alignment ransacAlign(const ClusterFeatures& cluster, std::size_t radius_index, const ModelView& view,
                      const ObjectModel& object, const RansacParams& params, float fitness_distance, std::uint64_t seed);

/// Point-to-plane ICP of the cluster (`max_points` of it, evenly spread) against the object's fused model,
/// starting from `initial`, for at most `max_iterations`.
Alignment icpRefine(const ClusterFeatures& cluster, const ObjectModel& object, const Alignment& initial,
                    const IcpParams& params, int max_points, int max_iterations, float fitness_distance);

/// Rotations S of `object`'s frame that map at least params.min_overlap (and less than max_overlap) of its
/// fused model onto itself: the near-symmetries whose twin poses a partial view may not tell apart. Needs the
/// object's index. Deterministic; empty when params.enabled is false.
std::vector<Eigen::Isometry3f> nearSymmetries(const ObjectModel& object, const IcpParams& icp,
                                              const AlternativeParams& params, float inlier_distance);

/// The axis of `object`'s near-revolution, if it has one: a near-symmetry that is a turn about an axis, where
/// every twelfth of a turn about it maps at least params.revolution_min_overlap of the model onto itself and not
/// all of them reach max_overlap. Reads object.near_symmetries; needs the object's index.
std::optional<RevolutionAxis> nearRevolutionAxis(const ObjectModel& object, const AlternativeParams& params,
                                                 float inlier_distance);

class DepthBuffer;

/// How well an aligned model explains the cluster and the cluster explains the model.
struct Verification {
  double fitness = 0;    ///< paper 003 eq. 1: cluster points with a model point within delta_th / cluster points
  double coverage = 0;   ///< visible model points with a scene point within delta_th / visible model points
  /// the same with visible model points where the sensor returned nothing weighted by unobserved_weight
  double identity_coverage = 0;
  int inliers = 0;
  double rmse = 0;
  int visible = 0;       ///< model points seen from the sensor and not hidden by the scene
  Evidence evidence;     ///< what the sensor saw, at the inlier distance its noise calls for
};

/// Z-buffer around the sensor on the plane z = 1 of the sensor frame: per cell, the smallest range seen.
class DepthBuffer {
 public:
  /// A cell by its column and row on the z = 1 plane.
  struct Cell {
    std::int64_t u = 0, v = 0;
  };
  /// `cell` is the cell side on the z = 1 plane (about the angular resolution in radians).
  DepthBuffer(const Eigen::Isometry3f& T_sensor_work, float cell);
  void insert(const Eigen::Vector3f& p_work);
  /// Cell of a work-frame point and its range from the sensor; false when the point is behind the sensor.
  bool locate(const Eigen::Vector3f& p_work, std::int64_t& cell, float& range) const;
  bool locate(const Eigen::Vector3f& p_work, Cell& cell, float& range) const;
  /// Smallest range inserted in `cell`, or +inf.
  float depth(std::int64_t cell) const;
  float depth(const Cell& cell) const;
  /// Replaces the content by these located cells and ranges (as many of each). When the cells' bounding window
  /// is small enough the buffer is a dense array over it: a lookup is then an index, not a hash. Either way
  /// depth() answers what inserting every point would give.
  void assign(const std::vector<Cell>& cells, const std::vector<float>& ranges);
  bool empty() const { return cells_.empty() && !filled_; }
  /// A buffer with the same frame and cell size and no content.
  DepthBuffer emptyLike() const;

 private:
  // Cells as one integer, row-major with a row far wider than any image: neighbours are +-1 and +-kRow.
  static constexpr std::int64_t kRow = std::int64_t(1) << 32;
  static std::int64_t key(std::int64_t u, std::int64_t v) { return u * kRow + v; }
  Eigen::Isometry3f T_sensor_work_;
  float inv_cell_;
  std::unordered_map<std::int64_t, float> cells_;
  // The dense window (when assign() made one): columns u0_ .. u0_ + width_ - 1, rows v0_ .. v0_ + height_ - 1.
  std::vector<float> dense_;
  std::int64_t u0_ = 0, v0_ = 0, width_ = 0, height_ = 0;
  bool filled_ = false;  // the dense window holds at least one range
};

/// The evidence's inlier distance [m] for a cluster and a model of the given noise (ScoringParams).
double noiseInlierDistance(float cluster_noise, float model_noise, const ScoringParams& params);

/// `scene_depth` is the z-buffer of the whole filtered scene (see sceneDepthFor), so that model surface hidden
/// behind other objects is not held against the hypothesis; `scene_index` holds the scene points that can
/// explain the model's visible surface.
Verification verify(const ClusterFeatures& cluster, const PointIndex& scene_index, const ObjectModel& object,
                    const Eigen::Isometry3f& T_object_work, const DepthBuffer& scene_depth, const ScoringParams& params,
                    float voxel_size);

/// The scene's z-buffer with cells of `visibility_cell_voxels` voxels at the cluster's range.
DepthBuffer sceneDepthFor(const Scene& scene, const ClusterFeatures& cluster, const ScoringParams& params, float voxel_size);

/// The decision score of a verification under params.decide_by (the combined score for Calibrated: an object's
/// poses compete by it, and only the winner is calibrated).
double decisionScore(const Verification& v, const ScoringParams& params);

/// The score that chooses between objects: the decision score with identity_coverage in place of coverage.
double identityScore(const Verification& v, const ScoringParams& params);

/// A refined pose with its verification, decision score and identity score.
struct ScoredPose {
  Alignment alignment;
  Verification verification;
  double score = 0;
  double identity_score = 0;
};

/// ICP from `start` (`points` cluster points for `iterations`; none when 0), then verification and both
/// scores. Adds the time spent to `timings` (icp_ms, verify_ms).
ScoredPose refineAndScore(const ClusterFeatures& cluster, const PointIndex& scene_index, const DepthBuffer& scene_depth,
                          const ObjectModel& object, const Alignment& start, const RecognitionParams& params, int points,
                          int iterations, StageTimings& timings);

/// The best twin of `pose` under `object.near_symmetries`: each is screened by the short ICP and verified, the
/// best is refined by the full ICP. Returned only when it scores higher than `pose` by params.alternatives.margin.
/// Adds the time spent to `timings`.
std::optional<ScoredPose> bestTwin(const ClusterFeatures& cluster, const PointIndex& scene_index,
                                   const DepthBuffer& scene_depth, const ObjectModel& object, const ScoredPose& pose,
                                   const RecognitionParams& params, StageTimings& timings);

/// For an object with a near-revolution axis: `pose` turned about the axis in steps of about
/// params.alternatives.sweep_step_deg, each turn verified. The turns within sweep_tolerance of the best form an
/// arc (the hidden handle could be anywhere on it), and its middle is returned: refined by the full ICP when that
/// stays within half a step of it, else as turned. Nothing when every turn fits alike, when `pose` is already in
/// the middle, or when the arc does not hold `pose` and its middle does not score `margin` higher. Adds the time
/// spent to `timings`.
std::optional<ScoredPose> middleOfEqualTurns(const ClusterFeatures& cluster, const PointIndex& scene_index,
                                             const DepthBuffer& scene_depth, const ObjectModel& object,
                                             const ScoredPose& pose, const RecognitionParams& params,
                                             StageTimings& timings);

/// Least-squares rigid transform mapping `src` onto `dst` (Kabsch/Umeyama without scale).
Eigen::Isometry3f rigidFromPairs(const Points3f& src, const Points3f& dst);

}  // namespace objrec::pipeline
