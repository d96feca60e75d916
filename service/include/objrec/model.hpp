// The in-memory model library the recogniser searches: every enrolled view with its cached descriptors and search
// structures, and per object a fused model (all views merged in the object's frame) for ICP and verification.
// A library is immutable once built and shared by pointer, so a recognition always sees one consistent catalogue
// while enrolment builds the next one beside it.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/params.hpp"
#include "objrec/primitive.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

/// Number of bins of an FPFH signature.
constexpr int kFpfhSize = 33;

/// FPFH signatures of one view (or cluster) at one radius, computed at a subset of its points (keypoints).
struct FpfhSet {
  float radius = 0.f;                     ///< [m]
  std::vector<std::uint32_t> keypoints;   ///< indices into the cloud's points
  std::vector<float> values;              ///< keypoints.size() * kFpfhSize, row-major
  std::size_t size() const { return keypoints.size(); }
  const float* row(std::size_t i) const { return values.data() + i * kFpfhSize; }
};

/// What the model database stores for one view: points and normals in the object's frame, with descriptors
/// computed at enrolment.
struct ModelViewData {
  std::int64_t id = 0;          ///< database id (0 = not stored yet)
  std::string object;           ///< object name
  std::string name;             ///< view name, unique within the object
  std::string source;           ///< where the frames came from (file paths, "dds:<client>", ...)
  float voxel_size = 0.f;       ///< [m] resolution the view was filtered at
  int frames = 1;               ///< number of frames accumulated
  std::string added_at;         ///< ISO-8601 UTC
  OrientedPoints cloud;         ///< object frame, metres, unit normals pointing away from the surface
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
                                ///< sensor origin in the object frame (NaN when unknown)
  std::vector<FpfhSet> fpfh;    ///< one per radius
  std::vector<float> global_descriptor;  ///< shortlist descriptor (see features.hpp)
  std::string descriptor_signature;      ///< the feature parameters the descriptors were computed with
};

struct ViewIndex;    // search structures of a view (k-d trees over points and features), defined in the .cpp
struct ObjectIndex;  // search structures of an object's fused model

/// A view ready for search.
struct ModelView {
  ModelViewData data;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  ///< object frame
  std::shared_ptr<const ViewIndex> index;
};

/// A line in the object's frame about which every turn maps most of the model onto itself, though not all of it:
/// the axis of a mug's body, whose handle alone breaks the symmetry.
struct RevolutionAxis {
  Eigen::Vector3f point = Eigen::Vector3f::Zero();       ///< a point on the axis (object frame) [m]
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();  ///< unit vector (object frame)
};

/// An object: its views plus the fused model in the object's frame.
struct ObjectModel {
  std::string name;
  std::vector<std::shared_ptr<const ModelView>> views;
  OrientedPoints fused;          ///< all views merged and voxel-filtered, object frame
  Eigen::Vector3f extent = Eigen::Vector3f::Zero();  ///< sorted principal extents [m], largest first
  float diameter = 0.f;          ///< [m] largest distance between two model points
  float noise = 0.f;             ///< [m] measured noise of the fused model's surface (surfaceNoise)
  /// Rotations S (object frame) that map much of the model onto itself without being exact symmetries: the
  /// poses T and T * S^-1 a partial view may not tell apart (see AlternativeParams).
  std::vector<Eigen::Isometry3f> near_symmetries;
  /// Set when the object nearly revolves about an axis: a view that hides what breaks the symmetry (the handle)
  /// leaves the turn about it open, and the recogniser answers the middle of the turns that fit (AlternativeParams).
  std::optional<RevolutionAxis> near_revolution;
  std::shared_ptr<const ObjectIndex> index;
};

/// An immutable snapshot of the catalogue.
class ModelLibrary {
 public:
  /// Builds a library from stored views. Views whose descriptors are missing for a configured radius get them
  /// computed here (and `missingDescriptors()` says how many, so the caller can warn or re-index).
  /// Reuses the objects of `previous` whose views are unchanged, so a live enrolment rebuilds only what changed.
  /// `primitives` are the enrolled parametric primitives (objects without views), matched to clusters by a fit
  /// (PrimitiveParams). Error(Database) for a primitive whose name is also a view-based object's, or whose sizes
  /// are not > 0.
  static std::shared_ptr<const ModelLibrary> build(std::vector<ModelViewData> views, const RecognitionParams& params,
                                                   std::uint64_t catalogue_version,
                                                   const std::shared_ptr<const ModelLibrary>& previous = nullptr,
                                                   std::vector<NamedPrimitive> primitives = {});

  const std::vector<std::shared_ptr<const ObjectModel>>& objects() const { return objects_; }
  /// All views of all objects, in a fixed order (object name, then view name).
  const std::vector<std::shared_ptr<const ModelView>>& views() const { return views_; }
  const ObjectModel* findObject(const std::string& name) const;
  /// The enrolled primitives, by object name.
  const std::vector<NamedPrimitive>& primitives() const { return primitives_; }
  const NamedPrimitive* findPrimitive(const std::string& name) const;
  std::uint64_t catalogueVersion() const { return catalogue_version_; }
  std::size_t missingDescriptors() const { return missing_descriptors_; }
  const FeatureParams& featureParams() const { return params_; }
  /// Distance the views' proximity grids answer for (RANSAC's inlier distance).
  float proximityDistance() const { return proximity_distance_; }

  struct GlobalIndex;  // FLANN index over the views' global descriptors
  const GlobalIndex* globalIndex() const { return global_index_.get(); }

 private:
  ModelLibrary() = default;
  std::vector<std::shared_ptr<const ObjectModel>> objects_;
  std::vector<std::shared_ptr<const ModelView>> views_;
  std::vector<NamedPrimitive> primitives_;
  std::map<std::string, std::size_t> object_by_name_;
  std::shared_ptr<const GlobalIndex> global_index_;
  std::uint64_t catalogue_version_ = 0;
  std::size_t missing_descriptors_ = 0;
  FeatureParams params_;
  float proximity_distance_ = 0.f;
  std::vector<double> symmetry_inputs_;  ///< what near_symmetries and near_revolution were computed from
};

}  // namespace objrec
