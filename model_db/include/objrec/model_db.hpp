// The model database: objrec's multi-view object models stored in ONE SQLite file in WAL mode.
//
// What it stores is what the enrolment code hands it (`ModelViewData`: points, normals, FPFH sets, a global
// descriptor); it computes nothing. Every change is one SQLite transaction (BEGIN IMMEDIATE ... COMMIT) that also
// bumps the catalogue version, so a process killed at any moment leaves the file as before or as after the
// change, never half-written, and a reader that sees version N sees exactly the first N changes.
//
// Concurrency contract:
//  - One `ModelDatabase` object is used from one thread at a time (the connection is opened without SQLite's
//    mutex). Use one object per thread, or guard it. Do not carry an open object across fork().
//  - Any number of `ModelDatabase` objects, in any number of processes, may open the same file. Readers and
//    the writer do not wait for each other (WAL): a service keeps reading while an enrolment tool writes. Writers take
//    the file's write lock in turn; a writer that cannot get it within `busy_timeout` fails with
//    ErrorCode::Database ("... is locked by another process").
//  - A reader notices changes by polling `catalogueVersion()` (one indexed row read, ~10 microseconds).
//  - WAL needs `<file>-shm` beside the file: even a ReadOnly open fails (with a message saying so) in a
//    directory this process cannot write, unless the -shm file is already there and writable.
//
// Durability: `PRAGMA synchronous=FULL` in WAL mode, i.e. every commit is fsync'ed before the call returns, so a
// reported enrolment survives a process kill *and* a power cut (robots get switched off at the switch).
// NORMAL would already be safe against a process kill (the WAL is in the OS page cache) but may lose the last
// commits on power loss; enrolment is rare and human-paced, so the extra fsync (milliseconds) is worth it.
//
// Errors: every failure throws objrec::Error whose message names the file. NotFound for a missing file or an
// unknown object/view, InvalidInput for unusable data from the caller, Database for everything about the file
// (not SQLite, corrupt, another application's, locked, read-only, newer schema, truncated blobs).
//
// The file is inspectable with the `sqlite3` shell; the schema is written out in model_db/src/schema.cpp.
#pragma once

#include "objrec/error.hpp"
#include "objrec/model.hpp"
#include "objrec/primitive.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

enum class OpenMode {
  ReadWrite,  ///< enrolment tools; fails at open if the file or its directory is read-only
  ReadOnly,   ///< the recognition service and inspection tools; every change throws ErrorCode::Database
};

/// What `addView` does when the object already has a view of that name.
enum class IfViewExists {
  Fail,     ///< throw ErrorCode::InvalidInput naming the view
  Replace,  ///< delete the old view (and its descriptors) and store the new one, in the same transaction
};

// PrimitiveShape, Primitive and toString(PrimitiveShape) are in objrec/primitive.hpp (objrec_core: the recogniser
// matches clusters against them).
/// "cylinder, radius 0.05 m, length 1.2 m" / "cylinder, radius 0.05 m, length not given" /
/// "box, sides 0.4 x 0.3 x 0.2 m" (shortest round-trip decimals).
std::string describe(const Primitive& primitive);

/// One row of `listObjects()`.
struct ObjectInfo {
  std::int64_t id = 0;
  std::string name;
  std::size_t view_count = 0;
  std::size_t total_points = 0;  ///< sum of the views' point counts
  std::string created_at;        ///< ISO-8601 UTC
  std::string metadata;          ///< JSON text set by `setObjectMetadata`, empty when none
  std::optional<Primitive> primitive;  ///< set for a parametric primitive (then view_count is 0)
};

/// Which descriptor a view has stored (one row of the descriptors table, without the data).
struct DescriptorInfo {
  std::string kind;   ///< "fpfh" or "global"
  float radius = 0;   ///< [m] FPFH support radius; 0 for the global descriptor
  int dim = 0;        ///< values per descriptor (kFpfhSize for FPFH)
  std::size_t count = 0;  ///< number of descriptors (keypoints for FPFH, 1 for the global descriptor)
};

/// One row of `listViews()`: everything about a view except its points and descriptor values.
struct ViewInfo {
  std::int64_t id = 0;
  std::string object;
  std::string name;
  std::size_t points = 0;
  bool has_normals = false;
  std::string source;
  float voxel_size = 0;  ///< [m]
  int frames = 1;
  std::string added_at;  ///< ISO-8601 UTC
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  std::vector<DescriptorInfo> descriptors;  ///< ordered by kind, then radius
};

/// A connection to one model database file. Move-only (a moved-from object may only be destroyed or assigned
/// to); closing (destruction) never throws.
class ModelDatabase {
 public:
  /// Schema version this build writes and reads. Files with a lower version are migrated when opened
  /// ReadWrite; files with a higher one are refused. Opened ReadOnly, a lower version is read as it is when
  /// the missing migrations only add what such a file cannot hold (2 -> 3: primitives), else refused.
  static int supportedSchemaVersion();

  static constexpr std::chrono::milliseconds kDefaultBusyTimeout{5000};

  /// Opens (or, with `create_if_missing` and ReadWrite, creates) the database at `path`.
  /// Sets WAL mode, synchronous=FULL and foreign keys, checks that the file is an objrec database of a
  /// supported schema version (migrating an older one, in one transaction, when ReadWrite). `busy_timeout` is how long any
  /// operation waits for another process's lock before failing.
  /// Throws: NotFound if the file (or, when creating, its directory) does not exist; Database if it is not an
  /// SQLite file or is corrupt, belongs to another application, has a newer schema (or, ReadOnly, an older one
  /// this build cannot read unmigrated), or is read-only (file or
  /// directory) while ReadWrite was asked for; Busy if it is locked longer than `busy_timeout` (then, or by any
  /// later call, so that a caller can tell "retry" from "broken").
  static ModelDatabase open(const std::string& path, OpenMode mode = OpenMode::ReadWrite,
                            bool create_if_missing = false,
                            std::chrono::milliseconds busy_timeout = kDefaultBusyTimeout);

  ModelDatabase(ModelDatabase&&) noexcept;
  ModelDatabase& operator=(ModelDatabase&&) noexcept;
  ~ModelDatabase();

  const std::string& path() const;
  OpenMode mode() const;

  /// Caps the file's size for this connection (PRAGMA max_page_count, rounded down to whole pages; 0 = no cap):
  /// a change that would grow it further fails with Database ("the disk is full") and is rolled back.
  void setMaxSize(std::uint64_t bytes);

  // ---- changes: each is one transaction and bumps catalogueVersion() by exactly 1 ---------------------------

  /// Stores `view` (its `id` is ignored), creating `view.object` if it does not exist yet, and returns the new
  /// view id. Ids are never reused, also not by Replace, so an id always names the same content.
  /// `added_at` is stored as given, or the current UTC time when empty.
  /// Throws InvalidInput (nothing stored) when: object or view name is empty; there are no points; normals are
  /// neither empty nor one per point; voxel_size is negative or not finite; frames < 1; the viewpoint is partly
  /// NaN or infinite; an FPFH set has a radius that is not > 0 and finite, a duplicate radius, values that are
  /// not keypoints * kFpfhSize, or a keypoint index >= the number of points; the view exists and
  /// `if_exists` is Fail; or `view.object` is a primitive (which has no views).
  std::int64_t addView(const ModelViewData& view, IfViewExists if_exists = IfViewExists::Fail);

  /// Replaces all descriptors of view `view_id` by `fpfh` and `global_descriptor` (empty = none), e.g. after
  /// re-indexing with other radii, and records the feature parameters they were computed with (`signature`,
  /// see features.hpp). Same validation as addView; NotFound if the id does not exist.
  void replaceDescriptors(std::int64_t view_id, const std::vector<FpfhSet>& fpfh,
                          const std::vector<float>& global_descriptor, const std::string& signature = "");

  /// Removes one view and its descriptors. The object stays, possibly with no views (remove it with
  /// removeObject). NotFound if the object or view does not exist.
  void removeView(const std::string& object, const std::string& view);

  /// Removes an object with all its views and descriptors, or a primitive. NotFound if it does not exist.
  void removeObject(const std::string& object);

  /// Stores `object` as the parametric primitive `primitive` and returns the object's id. With `replace`, an
  /// existing primitive of that name gets the new shape (same id). Throws InvalidInput (nothing stored) when the
  /// name is empty; a radius or box side is not > 0 and finite; a length is negative or not finite; the name is
  /// a view-based object (even one whose views were all removed); or it is a primitive and `replace` is false.
  std::int64_t addPrimitive(const std::string& object, const Primitive& primitive, bool replace = false);

  /// Sets an object's free-form metadata (JSON text; empty clears it). InvalidInput if it is not valid JSON,
  /// NotFound if the object does not exist.
  void setObjectMetadata(const std::string& object, const std::string& metadata_json);

  // ---- reads: never change catalogueVersion() --------------------------------------------------------------

  /// Number of committed changes since the file was created (0 for a new file). Cheap enough to poll.
  std::uint64_t catalogueVersion();

  /// All objects, ordered by name.
  std::vector<ObjectInfo> listObjects();

  /// The primitive `object` is, or nullopt for a view-based object. NotFound if the object does not exist.
  std::optional<Primitive> getPrimitive(const std::string& object);

  /// The views of `object`, ordered by name (none for a primitive). NotFound if the object does not exist.
  std::vector<ViewInfo> listViews(const std::string& object);

  /// One view with points, normals and descriptors (FPFH sets ordered by radius).
  /// NotFound if the object, view or id does not exist; Database if a stored blob has the wrong size.
  ModelViewData getView(const std::string& object, const std::string& view);
  ModelViewData getView(std::int64_t view_id);

  /// Every view of every object (primitives have none), ordered by (object name, view name) byte-wise (the order of std::string's
  /// operator<), read from one consistent snapshot. When `catalogue_version` is given it receives the version
  /// of that same snapshot, so a caller that builds a library from the result labels it correctly even if a
  /// writer commits meanwhile. When `primitives` is given it receives every primitive of that same snapshot, by
  /// object name (none from a schema-2 file). Database if a stored blob has the wrong size (the message names the view).
  std::vector<ModelViewData> loadAllViews(std::uint64_t* catalogue_version = nullptr,
                                          std::vector<NamedPrimitive>* primitives = nullptr);

  /// Checks the file: SQLite's `PRAGMA integrity_check` and `foreign_key_check`, that every stored blob has
  /// the size its counts say, and that every primitive has a valid shape and no views. Returns the problems found, empty when the database is sound. Reads every page:
  /// takes time proportional to the file size.
  std::vector<std::string> integrityCheck();

 private:
  struct Impl;
  explicit ModelDatabase(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The recogniser's catalogue from a database file, as the tools load it: open read-only, loadAllViews (one
/// snapshot, labelled with its version, with the primitives), ModelLibrary::build. Throws as open() and loadAllViews() do.
std::shared_ptr<const ModelLibrary> loadModelLibrary(const std::string& path, const RecognitionParams& params);

}  // namespace objrec
