// Enrolment: turning captured frames and dataset folders into stored model views (paper 003 section IV: "Each
// model is obtained by accumulating points from multiple frames in order to fill gaps of the cloud produced by
// stereo vision. Then a voxel grid filter is applied."), plus the maintenance jobs on a model database that need
// the recogniser's code (re-indexing descriptors, exporting a view as a cloud file, checking descriptors).
//
// The view itself is built by objrec::buildView (view_builder.hpp); this layer adds what an operator needs
// around it: naming, optional registration of a new view to the object's enrolled views, dataset import in
// parallel with per-view errors, and one SQLite transaction per stored view (ModelDatabase::addView), so an
// import killed at any moment leaves only whole views behind.
//
// Threading: an Enroller uses its ModelDatabase from the calling thread only (importDataset and reindex build
// views on worker threads and write them from the calling thread), so it honours ModelDatabase's one-thread rule.
#pragma once

#include "objrec/cloud.hpp"
#include "objrec/cloud_io.hpp"
#include "objrec/model_db.hpp"
#include "objrec/params.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace objrec {

/// objrec::loadCloud, but first refuses with Error(InvalidInput) the PCD files that PCL 1.13's reader crashes on
/// instead of failing: a header without a FIELDS line, e.g. an empty or text file named .pcd
/// (PointCloudLibrary/pcl#5854, fixed in PCL 1.14). Every file from a user goes through this until loadCloud
/// checks PCD headers itself.
PointCloud loadCloudChecked(const std::string& path, const InputLimits& limits = {});

/// How a new view was brought into its object's frame (EnrolmentParams::register_to_object).
struct ViewRegistration {
  bool performed = false;  ///< false: registration was off, or the object had no other view to register to
  /// Paper 003 eq. 1 of the new view against all the object's enrolled views together: the share of its points
  /// (voxel-filtered) with an enrolled point within scoring.inlier_distance, [0, 1].
  double fitness = 0;
  /// The recogniser's coverage of the winning alignment: the share of the model surface it aligned to (the
  /// object, or one enrolled view), as seen from the view's sensor, that the view explains, [0, 1].
  double coverage = 0;
  /// Maps the frames as given into the object frame (p_object = T_object_input p_input). Identity when not
  /// performed.
  Eigen::Isometry3d T_object_input = Eigen::Isometry3d::Identity();
  std::size_t reference_views = 0;  ///< enrolled views the new view was registered to
};

/// What Enroller::addView stored.
struct AddViewResult {
  std::int64_t view_id = 0;  ///< database id of the stored view
  std::size_t points = 0;    ///< points of the stored view (after voxel and outlier filtering)
  bool replaced = false;     ///< an older view of the same name was replaced
  ViewRegistration registration;
};

/// Options of Enroller::importDataset.
struct ImportOptions {
  bool replace = false;        ///< false: views that already exist are skipped; true: they are rebuilt and replaced
  bool stop_on_error = false;  ///< false: a bad file is reported and the import goes on with the next one
  int jobs = 0;                ///< threads building views; 0 = all cores. Results do not depend on it.
};

/// One file of an import that could not be enrolled.
struct ImportIssue {
  std::string file;     ///< the model file, as found under DIR/models/
  std::string object;
  std::string view;
  ErrorCode code = ErrorCode::InvalidInput;
  std::string message;  ///< names the file and the problem
};

/// Progress of an import, reported after each file (stored, skipped or failed), from the calling thread.
struct ImportProgress {
  std::size_t done = 0;   ///< files finished so far
  std::size_t total = 0;  ///< model files found
  std::size_t imported = 0, skipped = 0, failed = 0;
  std::string file;       ///< the file just finished
  double elapsed_s = 0;   ///< since the import started
};
using ImportProgressFn = std::function<void(const ImportProgress&)>;

struct ImportReport {
  std::size_t files = 0;     ///< model files found under DIR/models/
  std::size_t imported = 0;  ///< views stored (new or replacing an old one)
  std::size_t replaced = 0;  ///< of which replaced an existing view
  std::size_t skipped = 0;   ///< already in the database (not replaced)
  std::vector<ImportIssue> errors;  ///< one per failed file, in file order
  bool stopped = false;      ///< stop_on_error ended the import early
  double seconds = 0;        ///< wall time
};

/// What Enroller::reindex did.
struct ReindexReport {
  std::size_t views = 0;    ///< views re-described
  std::size_t changed = 0;  ///< of which the descriptors differ from the stored ones
  /// Things reindex cannot fix, e.g. a view filtered at another voxel size than the current config's (its
  /// points are stored at that resolution; re-enrol it from its frames).
  std::vector<std::string> warnings;
  double seconds = 0;
};

/// What Enroller::check found.
struct CheckReport {
  std::vector<std::string> problems;  ///< damage to the file (ModelDatabase::integrityCheck); empty = sound
  /// Things that make recognition worse but that the file is fine with: views without descriptors for a
  /// configured FPFH radius (recognition computes them at every start; run reindex), views filtered at another
  /// voxel size, view-based objects without views (a primitive has none by design).
  std::vector<std::string> warnings;
  bool ok() const { return problems.empty(); }
};

/// Enrolment operations on one open database with one configuration.
class Enroller {
 public:
  /// `db` must outlive the Enroller and be opened ReadWrite for the operations that change it (addView,
  /// importDataset, reindex); exportView and check also work on a ReadOnly database. `config` is validated
  /// (validateConfig) here: Error(Config) for a bad value.
  Enroller(ModelDatabase& db, Config config);

  /// Builds one view of `object` named `view` from `frames` and stores it (one transaction).
  ///
  /// `frames` are the frames of one viewpoint, in metres, in the object's frame -- or, when
  /// `enrolment.register_to_object` is set and the object already has other views, in any frame close to a
  /// rigid motion of it: the view is then first registered to the object's enrolled views with the recogniser
  /// itself (a one-object library, RANSAC + ICP + verification as for a query; run against the whole object and
  /// against each enrolled view alone, keeping the answer with the best fitness against all of them) and the
  /// frames are moved into the object frame by the inverse of the pose found.
  /// `viewpoint` is the sensor origin in the frames' frame; when not given, the first frame whose PCD VIEWPOINT
  /// is plausible (viewpointOf) supplies it, else it is unknown (normals then point away from the centroid).
  /// `source` is stored with the view (file paths, "dds:<client>", ...).
  ///
  /// Throws Error(InvalidInput) for an empty object or view name, frames without finite points, a view with
  /// fewer than `enrolment.min_points` points after filtering, an existing view when `if_exists` is Fail
  /// (checked before any work), and a registration whose fitness is below `enrolment.register_min_fitness`
  /// (the message gives the fitness; nothing is stored). Error(Database) from the store.
  AddViewResult addView(const std::string& object, const std::string& view, const std::vector<PointCloud>& frames,
                        const std::string& source, const std::optional<Eigen::Vector3f>& viewpoint = std::nullopt,
                        IfViewExists if_exists = IfViewExists::Fail);

  /// Imports every `DIR/models/<object>/<view>.pcd|.ply` of a dataset folder (docs/dataset-format.md) as one
  /// view (one frame per file, viewpoint from the file's PCD VIEWPOINT via viewpointOf, no registration: a
  /// dataset's views share their object's frame by contract). Files are processed in sorted (object, view)
  /// order and written in that order, so ids do not depend on `options.jobs`; views are built in parallel.
  /// Files with other extensions are ignored. A view name present as both .pcd and .ply is an error for that
  /// view. Per-file errors (unreadable, corrupt, too few points) are collected in the report; the import goes
  /// on unless `options.stop_on_error`. Database errors (locked, read-only, corrupt file) stop it and throw.
  /// Throws Error(NotFound) when DIR or DIR/models does not exist, Error(InvalidInput) when it holds no model
  /// file.
  ImportReport importDataset(const std::string& dir, const ImportOptions& options = {},
                             const ImportProgressFn& progress = {});

  /// Writes a stored view's points and normals (object frame) as binary PCD or PLY, chosen by the extension of
  /// `path`. Error(NotFound) for an unknown object or view, Error(InvalidInput) for another extension,
  /// Error(Io) when the file cannot be written.
  void exportView(const std::string& object, const std::string& view, const std::string& path);

  /// Recomputes the descriptors (keypoints, FPFH at every configured radius, global descriptor) of every
  /// stored view for the current feature parameters and stores them (ModelDatabase::replaceDescriptors, one
  /// transaction per view), e.g. after `features.fpfh_radii` or `features.keypoint_spacing` changed. Points and
  /// normals are kept as stored. `jobs` as in ImportOptions; `progress(done, total)` after each view.
  ReindexReport reindex(int jobs = 0, const std::function<void(std::size_t, std::size_t)>& progress = {});

  /// Integrity of the file plus the descriptor checks described in CheckReport. Reads every page.
  CheckReport check();

  ModelDatabase& database() { return db_; }
  const Config& config() const { return config_; }

 private:
  ModelDatabase& db_;
  Config config_;
};

}  // namespace objrec
