// The catalogue's acts -- add a view, import a dataset, list, show, remove, add a primitive -- behind one
// interface, with two implementations:
//  - LocalCatalogue (here): a model database file, through the Enroller and ModelDatabase. The service's enrolment
//    thread applies every change through it too (service/dds/server/model_store.cpp), so a service, a replica
//    and `objrec-enroll --db FILE` apply a change with the same code;
//  - RemoteCatalogue (clients/dds, objrec/remote_catalogue.hpp): a running objrec-service, through
//    objrec::Client's enrolment calls and its catalogue topic.
// objrec-enroll drives both (--db FILE / --service) and prints each act's result one way, so the same act prints
// the same thing whichever the target.
//
// Each act returns one struct saying what was done. The service's enrolment reply and catalogue topic carry less
// than the file does: a field only the file knows is std::nullopt from RemoteCatalogue (each such field says so).
// Errors: objrec::Error, as the underlying calls throw them (NotFound for an unknown object or view, naming the
// ones there are; InvalidInput for a refused change; Timeout when no service answers in time).
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/enrolment.hpp"
#include "objrec/model_db.hpp"
#include "objrec/params.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

/// A view to add: frames of one viewpoint, in the object frame.
struct AddViewAct {
  std::string object, view;
  std::vector<PointCloud> frames;
  std::string source;                        ///< recorded with the view (the frame files, ';'-separated)
  std::optional<Eigen::Vector3f> viewpoint;  ///< sensor origin in the frames' frame [m]; default: the frames'
  bool replace = false;                      ///< replace a view of that name (else InvalidInput)
  bool register_view = false;                ///< register to the object's enrolled views first
};

struct AddedView {
  std::string object, view;
  std::int64_t view_id = 0;
  std::size_t points = 0;  ///< of the stored view (after filtering)
  std::size_t frames = 0;
  bool replaced = false;   ///< an older view of that name was replaced
  bool registered = false;
  double fitness = 0, coverage = 0;  ///< of the registration, when registered
  Eigen::Isometry3d T_object_input = Eigen::Isometry3d::Identity();
  std::optional<std::size_t> reference_views;  ///< views registered to; file only
  std::uint64_t catalogue_version = 0;         ///< after the change
};

struct ImportedDataset {
  std::size_t files = 0, imported = 0, skipped = 0, failed = 0;
  std::optional<std::size_t> replaced;  ///< of the imported, views that replaced one; file only
  std::optional<bool> stopped;          ///< stop_on_error ended the import early; file only
  std::vector<std::string> error_messages;   ///< one per failed file
  std::optional<std::vector<ImportIssue>> issues;  ///< the same with file and code; file only
  /// Set when the import did not fully succeed: the class of the first failure and what to tell the user.
  std::optional<ErrorCode> failure;
  std::string failure_message;
  double seconds = 0;                   ///< wall time of the import (on the service's host over DDS)
  std::uint64_t catalogue_version = 0;  ///< after the import
};

struct ObjectSummary {
  std::string name;
  std::size_t views = 0, points = 0;
  std::string created_at;  ///< ISO-8601 UTC
  /// False when the target cannot tell a primitive's shape (the catalogue topic has none: RemoteCatalogue knows
  /// only that an object with views is no primitive).
  bool shape_known = true;
  std::optional<Primitive> primitive;  ///< set for a primitive (when shape_known)
};

struct CatalogueList {
  std::vector<ObjectSummary> objects;  ///< by name
  std::uint64_t catalogue_version = 0;
};

struct ShownView {
  std::int64_t id = 0;
  std::string object, view;
  std::size_t points = 0;
  int frames = 1;
  std::string added_at;  ///< ISO-8601 UTC
  // file only (the catalogue topic carries none of these):
  std::optional<bool> has_normals;
  std::optional<float> voxel_size;  ///< [m]
  std::optional<Eigen::Vector3f> viewpoint;  ///< NaN when the file has none
  std::optional<std::string> source;
  std::optional<std::vector<DescriptorInfo>> descriptors;
};

struct ShownObject {
  std::string object;
  std::optional<Primitive> primitive;  ///< a primitive has no views; file only
  std::vector<ShownView> views;        ///< all, or the one asked for
};

struct Removal {
  std::string object;
  std::string view;  ///< "" = the whole object
  std::optional<std::size_t> removed_views;  ///< 1 for a view; for an object from the file only
  /// Removing an object: the primitive it was, or nullopt inside for a view-based one; file only.
  std::optional<std::optional<Primitive>> primitive;
  std::uint64_t catalogue_version = 0;  ///< after the change
};

struct AddedPrimitive {
  std::string object;
  std::int64_t object_id = 0;
  Primitive primitive;
  bool replaced = false;
  std::uint64_t catalogue_version = 0;
};

class Catalogue {
 public:
  virtual ~Catalogue() = default;
  virtual AddedView addView(const AddViewAct& act) = 0;
  /// `dir` is read where the catalogue lives (on the service's host for RemoteCatalogue). A partly failed import
  /// returns (failed > 0); one refused as a whole throws.
  virtual ImportedDataset importDataset(const std::string& dir, const ImportOptions& options,
                                        const ImportProgressFn& progress = {}) = 0;
  virtual CatalogueList list() = 0;
  /// `view` "" = every view of the object.
  virtual ShownObject show(const std::string& object, const std::string& view = "") = 0;
  /// `view` "" = the object with all its views.
  virtual Removal remove(const std::string& object, const std::string& view = "") = 0;
  virtual AddedPrimitive addPrimitive(const std::string& object, const Primitive& primitive, bool replace) = 0;
};

/// The catalogue in a model database file opened by the caller (read-only suffices for list and show).
class LocalCatalogue : public Catalogue {
 public:
  /// Keeps a reference to `db`; one thread at a time, as ModelDatabase.
  LocalCatalogue(ModelDatabase& db, Config config);

  AddedView addView(const AddViewAct& act) override;
  ImportedDataset importDataset(const std::string& dir, const ImportOptions& options,
                                const ImportProgressFn& progress = {}) override;
  CatalogueList list() override;
  ShownObject show(const std::string& object, const std::string& view = "") override;
  Removal remove(const std::string& object, const std::string& view = "") override;
  AddedPrimitive addPrimitive(const std::string& object, const Primitive& primitive, bool replace) override;

 private:
  ModelDatabase& db_;
  Config config_;
};

}  // namespace objrec
