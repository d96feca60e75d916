// The service's model database and model library: what it recognises against, and how live enrolment changes it.
//
// Contract for atomic enrolment: every change is first committed to the SQLite file (one transaction per view,
// by the Enroller), then the library is rebuilt from one consistent snapshot of the file
// (ModelDatabase::loadAllViews, with the version of that snapshot) reusing the unchanged objects of the current
// library, and only then published by library(). The caller swaps it into the Recognizer before it answers the
// enrolment, so a recognition sent after the reply sees the change, and one running meanwhile keeps the library
// it started with: no recognition ever sees a half-enrolled object.
//
// Threading: load() on one thread before the others start, then every other call from one thread (the
// service's enrolment thread): ModelDatabase objects are one-thread-at-a-time. library() may be called anywhere.
#pragma once

#include "objrec/enrolment.hpp"
#include "objrec/model.hpp"
#include "objrec/model_db.hpp"
#include "objrec/params.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace objrec::service {

/// One enrolment change, as the DDS request describes it (the server converts the wire message).
struct EnrolmentChange {
  enum class Op { AddView, RemoveView, RemoveObject, ImportDataset };
  Op op = Op::AddView;
  std::string object, view;
  std::vector<PointCloud> frames;             ///< AddView
  std::optional<Eigen::Vector3f> viewpoint;   ///< AddView
  bool replace = false;                       ///< AddView, ImportDataset
  bool register_view = false;                 ///< AddView
  std::string source;                         ///< AddView
  std::string dataset_dir;                    ///< ImportDataset, on this host
  int jobs = 0;                               ///< ImportDataset
  bool stop_on_error = false;                 ///< ImportDataset
};

struct EnrolmentOutcome {
  std::uint64_t catalogue_version = 0;  ///< of the library now published
  AddViewResult added;                  ///< AddView
  ImportReport imported;                ///< ImportDataset
  std::size_t removed_views = 0;        ///< RemoveView (1), RemoveObject
};

/// An object of the catalogue with its views (what the catalogue topic publishes).
struct CatalogueObject {
  ObjectInfo info;
  std::vector<ViewInfo> views;
};

class ModelStore {
 public:
  /// Opens `path` (read-only; with `create_if_missing` an empty database is created first).
  /// Throws what ModelDatabase::open throws.
  ModelStore(std::string path, Config config, bool create_if_missing);
  ~ModelStore();

  /// Builds the library from the database (the first time).
  void load();

  /// The current library (never null after load()).
  std::shared_ptr<const ModelLibrary> library() const;

  /// Applies one change and rebuilds the library. Throws objrec::Error when the change is refused (nothing
  /// changed then, or -- an import stopped by a database error -- the library reflects what was committed).
  /// The read-write connection is opened at the first change, so a service on a read-only file serves
  /// recognitions and refuses enrolment with ErrorCode::Database.
  EnrolmentOutcome apply(const EnrolmentChange& change);

  /// Rebuilds the library when the file's catalogue version changed behind the service's back (an operator's
  /// `objrec-enroll --db FILE` while the service runs). True when it did.
  bool refreshIfChanged();

  /// The catalogue as the database has it now.
  std::vector<CatalogueObject> catalogue();

  const std::string& path() const { return path_; }

 private:
  void rebuild();

  const std::string path_;
  const Config config_;
  ModelDatabase ro_;                        // reads: loads, version polls, catalogue
  std::optional<ModelDatabase> rw_;         // changes, opened at the first one
  mutable std::mutex library_mutex_;
  std::shared_ptr<const ModelLibrary> library_;
};

}  // namespace objrec::service
