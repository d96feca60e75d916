// The model store: objects, views and descriptors on top of the SQLite layer (sqlite.hpp) and schema (schema.hpp).
#include "objrec/model_db.hpp"

#include "schema.hpp"
#include "sqlite.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>
#include <unordered_map>

namespace objrec {

namespace {

namespace fs = std::filesystem;
using sqlite::Query;
using sqlite::Transaction;

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "Points3f must be packed x, y, z floats");
static_assert(sizeof(float) == 4 && sizeof(std::uint32_t) == 4, "blobs hold 4-byte values");
constexpr bool kLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
constexpr std::size_t kPointBytes = 3 * sizeof(float);

// ---- blob encoding: 4-byte values, little-endian ------------------------------------------------------------

// The little-endian bytes of `count` 4-byte values: the values themselves on a little-endian host.
class LittleEndianBytes {
 public:
  LittleEndianBytes(const void* values, std::size_t count) : data_(values), size_(count * 4) {
    if constexpr (!kLittleEndian) {
      swapped_.resize(count);
      std::memcpy(swapped_.data(), values, size_);
      for (auto& v : swapped_) v = __builtin_bswap32(v);
      data_ = swapped_.data();
    }
  }
  const void* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  const void* data_;
  std::size_t size_;
  std::vector<std::uint32_t> swapped_;
};

// Copies `count` little-endian 4-byte values from `bytes` to `out`.
void copyFromLittleEndian(const void* bytes, std::size_t count, void* out) {
  if (count == 0) return;
  std::memcpy(out, bytes, count * 4);
  if constexpr (!kLittleEndian) {
    auto* v = static_cast<std::uint32_t*>(out);
    for (std::size_t i = 0; i < count; ++i) v[i] = __builtin_bswap32(v[i]);
  }
}

// ---- names in messages --------------------------------------------------------------------------------------

std::string quoted(const std::string& name) { return "'" + name + "'"; }

std::string viewLabel(const std::string& object, const std::string& view, std::int64_t id) {
  return "view '" + object + "/" + view + "' (id " + std::to_string(id) + ")";
}

// "2 views: 'a', 'b'" for at most 10 names, then "and N more"; `noun` is singular.
std::string listNames(const std::vector<std::string>& names, const std::string& noun) {
  std::string out = std::to_string(names.size()) + " " + noun + (names.size() == 1 ? "" : "s") + ": ";
  for (std::size_t i = 0; i < names.size() && i < 10; ++i) out += (i ? ", " : "") + quoted(names[i]);
  if (names.size() > 10) out += " and " + std::to_string(names.size() - 10) + " more";
  return out;
}

// ---- validation of what the caller hands in -----------------------------------------------------------------

[[noreturn]] void invalid(const std::string& path, const std::string& what, const std::string& why) {
  throw Error(ErrorCode::InvalidInput, "cannot store " + what + " in " + path + ": " + why);
}

void validateDescriptors(const std::string& path, const std::string& what, const std::vector<FpfhSet>& fpfh,
                         std::size_t point_count) {
  std::set<float> radii;
  for (const auto& set : fpfh) {
    const std::string which = "FPFH set of radius " + std::to_string(set.radius);
    if (!std::isfinite(set.radius) || set.radius <= 0.f) invalid(path, what, which + ": radius must be > 0");
    if (!radii.insert(set.radius).second) invalid(path, what, which + " appears twice");
    if (set.values.size() != set.keypoints.size() * kFpfhSize) {
      invalid(path, what, which + " has " + std::to_string(set.values.size()) + " values for " +
                              std::to_string(set.keypoints.size()) + " keypoints (expected keypoints * " +
                              std::to_string(kFpfhSize) + ")");
    }
    for (std::uint32_t k : set.keypoints) {
      if (k >= point_count) {
        invalid(path, what, which + " has keypoint index " + std::to_string(k) + " but the view has " +
                                std::to_string(point_count) + " points");
      }
    }
  }
}

void validateView(const std::string& path, const ModelViewData& view) {
  const std::string what = "view '" + view.object + "/" + view.name + "'";
  if (view.object.empty()) invalid(path, what, "the object name is empty");
  if (view.name.empty()) invalid(path, what, "the view name is empty");
  if (view.cloud.points.empty()) invalid(path, what, "it has no points");
  if (!view.cloud.normals.empty() && view.cloud.normals.size() != view.cloud.points.size()) {
    invalid(path, what, "it has " + std::to_string(view.cloud.normals.size()) + " normals for " +
                            std::to_string(view.cloud.points.size()) + " points");
  }
  if (!std::isfinite(view.voxel_size) || view.voxel_size < 0.f) invalid(path, what, "voxel_size must be >= 0");
  if (view.frames < 1) invalid(path, what, "frames must be >= 1");
  const bool all_finite = view.viewpoint.allFinite();
  const bool all_nan = view.viewpoint.array().isNaN().all();
  if (!all_finite && !all_nan) invalid(path, what, "the viewpoint must be all finite or all NaN (unknown)");
  validateDescriptors(path, what, view.fpfh, view.cloud.points.size());
}

// ---- primitives ----------------------------------------------------------------------------------------------

// The shortest decimal that reads back as `v` ("0.05", not "0.050000").
std::string decimal(double v) {
  char buf[32];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// "" when `p` is a valid primitive, else what is wrong with it.
std::string primitiveProblem(const Primitive& p) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  switch (p.shape) {
    case PrimitiveShape::Cylinder:
      if (!positive(p.radius)) return "the cylinder's radius must be > 0 m (got " + decimal(p.radius) + ")";
      if (!(std::isfinite(p.length) && p.length >= 0))
        return "the cylinder's length must be > 0 (or 0: not given) m (got " + decimal(p.length) + ")";
      return "";
    case PrimitiveShape::Box:
      for (int i = 0; i < 3; ++i)
        if (!positive(p.sides[i]))
          return "box side " + std::to_string(i + 1) + " must be > 0 m (got " + decimal(p.sides[i]) + ")";
      return "";
  }
  return "unknown shape";
}

// Reads a primitive from columns shape, radius, length, size_x, size_y, size_z starting at `first`.
Primitive decodePrimitive(const Query& q, int first) {
  Primitive p;
  p.shape = q.text(first) == "box" ? PrimitiveShape::Box : PrimitiveShape::Cylinder;
  auto value = [&](int i) { return q.isNull(first + i) ? 0.0 : q.real(first + i); };
  p.radius = value(1);
  p.length = value(2);
  p.sides = Eigen::Vector3d(value(3), value(4), value(5));
  return p;
}
#define OBJREC_PRIMITIVE_COLUMNS "p.shape, p.radius, p.length, p.size_x, p.size_y, p.size_z"

// ---- decoding of stored rows --------------------------------------------------------------------------------

// Columns of a view row, in this order, for every query that decodes views.
#define OBJREC_VIEW_COLUMNS                                                                               \
  "v.id, o.name, v.name, v.source, v.voxel_size, v.frames, v.added_at, v.point_count, v.points, v.normals, " \
  "v.viewpoint_x, v.viewpoint_y, v.viewpoint_z, v.descriptor_signature"
// Columns of a descriptor row.
#define OBJREC_DESCRIPTOR_COLUMNS \
  "d.view_id, d.kind, d.radius, d.dim, d.count, d.keypoints, d.feature_values"

[[noreturn]] void corrupt(const std::string& path, const std::string& what, const std::string& why) {
  throw Error(ErrorCode::Database, "model database " + path + ": " + what + " is damaged: " + why +
                                       " (restore the file from a backup or re-enrol the view)");
}

std::string sizeMismatch(const char* blob, std::size_t bytes, std::size_t expected, const std::string& why) {
  return std::string(blob) + " blob has " + std::to_string(bytes) + " bytes, expected " + std::to_string(expected) +
         " for " + why;
}

// Decodes the current row of a query over OBJREC_VIEW_COLUMNS (descriptors are added separately).
ModelViewData decodeView(const Query& q, const std::string& path) {
  ModelViewData view;
  view.id = q.integer(0);
  view.object = q.text(1);
  view.name = q.text(2);
  view.source = q.text(3);
  view.voxel_size = static_cast<float>(q.real(4));
  view.frames = static_cast<int>(q.integer(5));
  view.added_at = q.text(6);
  const std::string what = viewLabel(view.object, view.name, view.id);
  const std::int64_t count = q.integer(7);
  if (count <= 0) corrupt(path, what, "point count " + std::to_string(count));
  const auto n = static_cast<std::size_t>(count);
  const std::string n_points = std::to_string(n) + " points";

  const auto [points, points_bytes] = q.blob(8);
  if (points_bytes != n * kPointBytes) corrupt(path, what, sizeMismatch("points", points_bytes, n * kPointBytes, n_points));
  view.cloud.points.resize(n);
  copyFromLittleEndian(points, 3 * n, view.cloud.points.data());

  if (!q.isNull(9)) {
    const auto [normals, normals_bytes] = q.blob(9);
    if (normals_bytes != n * kPointBytes) {
      corrupt(path, what, sizeMismatch("normals", normals_bytes, n * kPointBytes, n_points));
    }
    view.cloud.normals.resize(n);
    copyFromLittleEndian(normals, 3 * n, view.cloud.normals.data());
  }
  if (!q.isNull(10) && !q.isNull(11) && !q.isNull(12)) {
    view.viewpoint = Eigen::Vector3f(static_cast<float>(q.real(10)), static_cast<float>(q.real(11)),
                                     static_cast<float>(q.real(12)));
  }
  view.descriptor_signature = q.text(13);
  return view;
}

// Decodes the current row of a query over OBJREC_DESCRIPTOR_COLUMNS into `view`.
void decodeDescriptor(const Query& q, const std::string& path, ModelViewData& view) {
  const std::string kind = q.text(1);
  const double radius = q.real(2);
  const std::int64_t dim = q.integer(3);
  const std::int64_t count = q.integer(4);
  const std::string what =
      viewLabel(view.object, view.name, view.id) + " " + kind + " descriptor (radius " + std::to_string(radius) + ")";
  if (dim <= 0 || count < 0) corrupt(path, what, "dim " + std::to_string(dim) + ", count " + std::to_string(count));
  const auto n = static_cast<std::size_t>(count);
  const auto d = static_cast<std::size_t>(dim);
  const auto [values, values_bytes] = q.blob(6);
  if (values_bytes != n * d * 4) {
    corrupt(path, what, sizeMismatch("feature_values", values_bytes, n * d * 4,
                                     std::to_string(n) + " x " + std::to_string(d) + " values"));
  }
  if (kind == "global") {
    if (n != 1) corrupt(path, what, "count " + std::to_string(n) + " (a global descriptor has count 1)");
    view.global_descriptor.resize(d);
    copyFromLittleEndian(values, d, view.global_descriptor.data());
    return;
  }
  if (kind != "fpfh") corrupt(path, what, "unknown descriptor kind");
  if (d != static_cast<std::size_t>(kFpfhSize)) corrupt(path, what, "dim " + std::to_string(d) + " for FPFH");
  const auto [keypoints, keypoints_bytes] = q.blob(5);
  if (keypoints_bytes != n * 4) {
    corrupt(path, what, sizeMismatch("keypoints", keypoints_bytes, n * 4, std::to_string(n) + " keypoints"));
  }
  FpfhSet set;
  set.radius = static_cast<float>(radius);
  set.keypoints.resize(n);
  copyFromLittleEndian(keypoints, n, set.keypoints.data());
  for (std::uint32_t k : set.keypoints) {
    if (k >= view.cloud.points.size()) {
      corrupt(path, what, "keypoint index " + std::to_string(k) + " >= " + std::to_string(view.cloud.size()) +
                              " points");
    }
  }
  set.values.resize(n * d);
  copyFromLittleEndian(values, n * d, set.values.data());
  view.fpfh.push_back(std::move(set));
}

}  // namespace

// ---- Impl ---------------------------------------------------------------------------------------------------

struct ModelDatabase::Impl {
  sqlite::Connection db;
  OpenMode mode;

  Impl(const std::string& path, OpenMode open_mode, int flags, std::chrono::milliseconds busy_timeout)
      : db(path, flags, busy_timeout), mode(open_mode) {}

  const std::string& path() const { return db.path(); }

  void requireWritable(const std::string& what) const {
    if (mode == OpenMode::ReadOnly) {
      throw Error(ErrorCode::Database,
                  "model database " + path() + " is read-only (opened ReadOnly); cannot " + what);
    }
  }

  // A schema-2 file opened ReadOnly has no primitives table (schema.cpp: migration 3 is readable without).
  bool hasPrimitives() {
    auto q = db.use("SELECT 1 FROM sqlite_schema WHERE type = 'table' AND name = 'primitives'");
    return q.step();
  }

  std::optional<Primitive> findPrimitive(std::int64_t object_id) {
    if (!hasPrimitives()) return std::nullopt;
    auto q = db.use("SELECT " OBJREC_PRIMITIVE_COLUMNS " FROM primitives p WHERE p.object_id = ?");
    q.bind(1, object_id);
    if (!q.step()) return std::nullopt;
    return decodePrimitive(q, 0);
  }

  std::vector<std::string> objectNames() {
    std::vector<std::string> names;
    auto q = db.use("SELECT name FROM objects ORDER BY name");
    while (q.step()) names.push_back(q.text(0));
    return names;
  }

  std::optional<std::int64_t> findObject(const std::string& object) {
    auto q = db.use("SELECT id FROM objects WHERE name = ?");
    q.bind(1, object);
    if (!q.step()) return std::nullopt;
    return q.integer(0);
  }

  // The object's id, or NotFound naming what exists.
  std::int64_t objectId(const std::string& object) {
    if (auto id = findObject(object)) return *id;
    const auto names = objectNames();
    throw Error(ErrorCode::NotFound, "model database " + path() + " has no object " + quoted(object) +
                                         (names.empty() ? " (it has no objects)"
                                                        : " (" + listNames(names, "object") + ")"));
  }

  std::optional<std::int64_t> findView(std::int64_t object_id, const std::string& view) {
    auto q = db.use("SELECT id FROM views WHERE object_id = ? AND name = ?");
    q.bind(1, object_id).bind(2, view);
    if (!q.step()) return std::nullopt;
    return q.integer(0);
  }

  // The view's id, or NotFound naming the views the object has.
  std::int64_t viewId(const std::string& object, const std::string& view) {
    const std::int64_t object_id = objectId(object);
    if (auto id = findView(object_id, view)) return *id;
    std::vector<std::string> names;
    {
      auto q = db.use("SELECT name FROM views WHERE object_id = ? ORDER BY name");
      q.bind(1, object_id);
      while (q.step()) names.push_back(q.text(0));
    }
    throw Error(ErrorCode::NotFound, "model database " + path() + ": object " + quoted(object) + " has no view " +
                                         quoted(view) +
                                         (names.empty() ? " (it has no views)"
                                                        : " (" + listNames(names, "view") + ")"));
  }

  void insertDescriptors(std::int64_t view_id, const std::vector<FpfhSet>& fpfh,
                         const std::vector<float>& global_descriptor) {
    const char* sql =
        "INSERT INTO descriptors (view_id, kind, radius, dim, count, keypoints, feature_values) "
        "VALUES (?, ?, ?, ?, ?, ?, ?)";
    for (const auto& set : fpfh) {
      const LittleEndianBytes keypoints(set.keypoints.data(), set.keypoints.size());
      const LittleEndianBytes values(set.values.data(), set.values.size());
      db.use(sql)
          .bind(1, view_id)
          .bind(2, std::string("fpfh"))
          .bind(3, double{set.radius})
          .bind(4, std::int64_t{kFpfhSize})
          .bind(5, static_cast<std::int64_t>(set.keypoints.size()))
          .bindBlob(6, keypoints.data(), keypoints.size())
          .bindBlob(7, values.data(), values.size())
          .run();
    }
    if (!global_descriptor.empty()) {
      const LittleEndianBytes values(global_descriptor.data(), global_descriptor.size());
      db.use(sql)
          .bind(1, view_id)
          .bind(2, std::string("global"))
          .bind(3, 0.0)
          .bind(4, static_cast<std::int64_t>(global_descriptor.size()))
          .bind(5, std::int64_t{1})
          .bindNull(6)
          .bindBlob(7, values.data(), values.size())
          .run();
    }
  }

  // Loads one view with its descriptors, inside the caller's transaction; NotFound if the id does not exist.
  ModelViewData loadView(std::int64_t view_id) {
    ModelViewData view;
    {
      auto q = db.use("SELECT " OBJREC_VIEW_COLUMNS
                      " FROM views v JOIN objects o ON o.id = v.object_id WHERE v.id = ?");
      q.bind(1, view_id);
      if (!q.step()) {
        throw Error(ErrorCode::NotFound, "model database " + path() + " has no view with id " +
                                             std::to_string(view_id));
      }
      view = decodeView(q, path());
    }
    auto q = db.use("SELECT " OBJREC_DESCRIPTOR_COLUMNS
                    " FROM descriptors d WHERE d.view_id = ? ORDER BY d.kind, d.radius");
    q.bind(1, view_id);
    while (q.step()) decodeDescriptor(q, path(), view);
    return view;
  }

  // Runs `change` in one write transaction that also bumps the catalogue version.
  template <typename F>
  auto change(const std::string& what, F&& f) {
    requireWritable(what);
    Transaction tx(db, Transaction::Kind::Write);
    if constexpr (std::is_void_v<decltype(f())>) {
      f();
      schema::bumpCatalogueVersion(db);
      tx.commit();
    } else {
      auto result = f();
      schema::bumpCatalogueVersion(db);
      tx.commit();
      return result;
    }
  }
};

// ---- primitives --------------------------------------------------------------------------------------------

std::string describe(const Primitive& p) {
  if (p.shape == PrimitiveShape::Box)
    return "box, sides " + decimal(p.sides.x()) + " x " + decimal(p.sides.y()) + " x " + decimal(p.sides.z()) + " m";
  return "cylinder, radius " + decimal(p.radius) + " m, length " +
         (p.length > 0 ? decimal(p.length) + " m" : std::string("not given"));
}

// ---- ModelDatabase ------------------------------------------------------------------------------------------

int ModelDatabase::supportedSchemaVersion() { return schema::currentVersion(); }

ModelDatabase ModelDatabase::open(const std::string& path, OpenMode mode, bool create_if_missing,
                                  std::chrono::milliseconds busy_timeout) {
  const bool read_write = mode == OpenMode::ReadWrite;
  const bool create = read_write && create_if_missing;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    if (!create) {
      throw Error(ErrorCode::NotFound, "model database " + path + " does not exist" +
                                           (read_write ? " (pass create_if_missing to create it)" : ""));
    }
    const fs::path parent = fs::absolute(path, ec).parent_path();
    if (!fs::is_directory(parent, ec)) {
      throw Error(ErrorCode::NotFound, "cannot create model database " + path + ": directory " + parent.string() +
                                           " does not exist");
    }
  } else if (fs::is_directory(path, ec)) {
    throw Error(ErrorCode::Database, "model database " + path + " is a directory, not a file");
  }
  // NOMUTEX: one ModelDatabase is used by one thread at a time (see the header).
  const int flags = (read_write ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY) | (create ? SQLITE_OPEN_CREATE : 0) |
                    SQLITE_OPEN_NOMUTEX;
  auto impl = std::make_unique<Impl>(path, mode, flags, busy_timeout);
  schema::initialise(impl->db, read_write, create);
  return ModelDatabase(std::move(impl));
}

ModelDatabase::ModelDatabase(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ModelDatabase::ModelDatabase(ModelDatabase&&) noexcept = default;
ModelDatabase& ModelDatabase::operator=(ModelDatabase&&) noexcept = default;
ModelDatabase::~ModelDatabase() = default;

const std::string& ModelDatabase::path() const { return impl_->path(); }
OpenMode ModelDatabase::mode() const { return impl_->mode; }

void ModelDatabase::setMaxSize(std::uint64_t bytes) {
  auto& db = impl_->db;
  std::int64_t page_size = 4096;
  {
    auto q = db.use("PRAGMA page_size");
    if (q.step()) page_size = std::max<std::int64_t>(512, q.integer(0));
  }
  // 0 pages would be ignored by SQLite; the largest count it accepts is its "no limit".
  const std::int64_t pages = bytes == 0 ? std::int64_t{0xfffffffe} : std::max<std::int64_t>(1, std::int64_t(bytes / std::uint64_t(page_size)));
  db.exec("PRAGMA max_page_count = " + std::to_string(pages), "setting max_page_count");
}

std::int64_t ModelDatabase::addView(const ModelViewData& view, IfViewExists if_exists) {
  validateView(path(), view);
  return impl_->change("add view '" + view.object + "/" + view.name + "'", [&] {
    auto& db = impl_->db;
    std::optional<std::int64_t> object_id = impl_->findObject(view.object);
    if (object_id) {
      if (const auto p = impl_->findPrimitive(*object_id))
        invalid(path(), "view '" + view.object + "/" + view.name + "'",
                "object '" + view.object + "' is a primitive (" + describe(*p) +
                    "), which has no views; enrol the views under another name or remove the primitive first");
    }
    if (!object_id) {
      db.use("INSERT INTO objects (name, created_at) VALUES (?, ?)").bind(1, view.object).bind(2, schema::utcNow()).run();
      object_id = sqlite3_last_insert_rowid(db.handle());
    }
    if (auto existing = impl_->findView(*object_id, view.name)) {
      if (if_exists == IfViewExists::Fail) {
        throw Error(ErrorCode::InvalidInput, "model database " + path() + ": view '" + view.object + "/" +
                                                 view.name + "' already exists (id " + std::to_string(*existing) +
                                                 "); remove it first or replace it (IfViewExists::Replace)");
      }
      db.use("DELETE FROM views WHERE id = ?").bind(1, *existing).run();  // cascades to its descriptors
    }

    const std::size_t n = view.cloud.points.size();
    const LittleEndianBytes points(view.cloud.points.data(), 3 * n);
    const LittleEndianBytes normals(view.cloud.normals.data(), 3 * view.cloud.normals.size());
    auto q = db.use(
        "INSERT INTO views (object_id, name, source, voxel_size, frames, added_at, point_count, points, normals, "
        "viewpoint_x, viewpoint_y, viewpoint_z, descriptor_signature) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    q.bind(1, *object_id)
        .bind(2, view.name)
        .bind(3, view.source)
        .bind(4, double{view.voxel_size})
        .bind(5, std::int64_t{view.frames})
        .bind(6, view.added_at.empty() ? schema::utcNow() : view.added_at)
        .bind(7, static_cast<std::int64_t>(n))
        .bindBlob(8, points.data(), points.size());
    if (view.cloud.normals.empty()) q.bindNull(9);
    else q.bindBlob(9, normals.data(), normals.size());
    for (int axis = 0; axis < 3; ++axis) {
      if (view.viewpoint.allFinite()) q.bind(10 + axis, double{view.viewpoint[axis]});
      else q.bindNull(10 + axis);
    }
    q.bind(13, view.descriptor_signature);
    q.run();
    const std::int64_t view_id = sqlite3_last_insert_rowid(db.handle());
    impl_->insertDescriptors(view_id, view.fpfh, view.global_descriptor);
    return view_id;
  });
}

void ModelDatabase::replaceDescriptors(std::int64_t view_id, const std::vector<FpfhSet>& fpfh,
                                       const std::vector<float>& global_descriptor, const std::string& signature) {
  impl_->change("replace the descriptors of view id " + std::to_string(view_id), [&] {
    auto& db = impl_->db;
    std::size_t point_count = 0;
    std::string label;
    {
      auto q = db.use("SELECT v.point_count, o.name, v.name FROM views v JOIN objects o ON o.id = v.object_id "
                      "WHERE v.id = ?");
      q.bind(1, view_id);
      if (!q.step()) {
        throw Error(ErrorCode::NotFound, "model database " + path() + " has no view with id " +
                                             std::to_string(view_id));
      }
      point_count = static_cast<std::size_t>(q.integer(0));
      label = "descriptors of view '" + q.text(1) + "/" + q.text(2) + "'";
    }
    validateDescriptors(path(), label, fpfh, point_count);
    db.use("DELETE FROM descriptors WHERE view_id = ?").bind(1, view_id).run();
    impl_->insertDescriptors(view_id, fpfh, global_descriptor);
    db.use("UPDATE views SET descriptor_signature = ? WHERE id = ?").bind(1, signature).bind(2, view_id).run();
  });
}

void ModelDatabase::removeView(const std::string& object, const std::string& view) {
  impl_->change("remove view '" + object + "/" + view + "'", [&] {
    const std::int64_t id = impl_->viewId(object, view);
    impl_->db.use("DELETE FROM views WHERE id = ?").bind(1, id).run();  // cascades to its descriptors
  });
}

void ModelDatabase::removeObject(const std::string& object) {
  impl_->change("remove object '" + object + "'", [&] {
    const std::int64_t id = impl_->objectId(object);
    impl_->db.use("DELETE FROM objects WHERE id = ?").bind(1, id).run();  // cascades to views and descriptors
  });
}

std::int64_t ModelDatabase::addPrimitive(const std::string& object, const Primitive& primitive, bool replace) {
  const std::string what = "primitive '" + object + "'";
  if (object.empty()) invalid(path(), what, "the object name is empty");
  if (const std::string why = primitiveProblem(primitive); !why.empty()) invalid(path(), what, why);
  return impl_->change("add " + what, [&] {
    auto& db = impl_->db;
    std::optional<std::int64_t> object_id = impl_->findObject(object);
    if (object_id) {
      const auto existing = impl_->findPrimitive(*object_id);
      if (!existing) {
        std::int64_t views = 0;
        {
          auto q = db.use("SELECT count(*) FROM views WHERE object_id = ?");
          q.bind(1, *object_id);
          if (q.step()) views = q.integer(0);
        }
        invalid(path(), what, "object '" + object + "' already exists with " + std::to_string(views) +
                                  (views == 1 ? " view" : " views") +
                                  " and is not a primitive; choose another name or remove that object first");
      }
      if (!replace)
        invalid(path(), what, "primitive '" + object + "' already exists (" + describe(*existing) +
                                  "); remove it first or replace it (objrec-enroll add-primitive --replace)");
      db.use("DELETE FROM primitives WHERE object_id = ?").bind(1, *object_id).run();
    } else {
      db.use("INSERT INTO objects (name, created_at) VALUES (?, ?)").bind(1, object).bind(2, schema::utcNow()).run();
      object_id = sqlite3_last_insert_rowid(db.handle());
    }
    auto q = db.use(
        "INSERT INTO primitives (object_id, shape, radius, length, size_x, size_y, size_z) VALUES (?, ?, ?, ?, ?, ?, ?)");
    q.bind(1, *object_id).bind(2, std::string(toString(primitive.shape)));
    if (primitive.shape == PrimitiveShape::Cylinder) {
      q.bind(3, primitive.radius);
      if (primitive.length > 0) q.bind(4, primitive.length);
      else q.bindNull(4);
      for (int i = 5; i <= 7; ++i) q.bindNull(i);
    } else {
      q.bindNull(3).bindNull(4);
      for (int i = 0; i < 3; ++i) q.bind(5 + i, primitive.sides[i]);
    }
    q.run();
    return *object_id;
  });
}

std::optional<Primitive> ModelDatabase::getPrimitive(const std::string& object) {
  Transaction tx(impl_->db, Transaction::Kind::Read);
  return impl_->findPrimitive(impl_->objectId(object));
}

void ModelDatabase::setObjectMetadata(const std::string& object, const std::string& metadata_json) {
  if (!metadata_json.empty() && !nlohmann::json::accept(metadata_json)) {
    throw Error(ErrorCode::InvalidInput, "cannot store the metadata of object '" + object + "' in " + path() +
                                             ": it is not valid JSON");
  }
  impl_->change("set the metadata of object '" + object + "'", [&] {
    const std::int64_t id = impl_->objectId(object);
    auto q = impl_->db.use("UPDATE objects SET metadata = ? WHERE id = ?");
    if (metadata_json.empty()) q.bindNull(1);
    else q.bind(1, metadata_json);
    q.bind(2, id).run();
  });
}

std::uint64_t ModelDatabase::catalogueVersion() { return schema::catalogueVersion(impl_->db); }

std::vector<ObjectInfo> ModelDatabase::listObjects() {
  std::vector<ObjectInfo> objects;
  Transaction tx(impl_->db, Transaction::Kind::Read);
  const bool primitives = impl_->hasPrimitives();
  auto q = impl_->db.use(
      primitives ? "SELECT o.id, o.name, o.created_at, o.metadata, count(v.id), coalesce(sum(v.point_count), 0), "
                   "p.object_id IS NOT NULL, " OBJREC_PRIMITIVE_COLUMNS
                   " FROM objects o LEFT JOIN views v ON v.object_id = o.id LEFT JOIN primitives p ON p.object_id = o.id "
                   "GROUP BY o.id ORDER BY o.name"
                 : "SELECT o.id, o.name, o.created_at, o.metadata, count(v.id), coalesce(sum(v.point_count), 0) "
                   "FROM objects o LEFT JOIN views v ON v.object_id = o.id GROUP BY o.id ORDER BY o.name");
  while (q.step()) {
    ObjectInfo info;
    info.id = q.integer(0);
    info.name = q.text(1);
    info.created_at = q.text(2);
    info.metadata = q.text(3);
    info.view_count = static_cast<std::size_t>(q.integer(4));
    info.total_points = static_cast<std::size_t>(q.integer(5));
    if (primitives && q.integer(6) != 0) info.primitive = decodePrimitive(q, 7);
    objects.push_back(std::move(info));
  }
  return objects;
}

std::vector<ViewInfo> ModelDatabase::listViews(const std::string& object) {
  auto& db = impl_->db;
  Transaction tx(db, Transaction::Kind::Read);
  const std::int64_t object_id = impl_->objectId(object);
  std::vector<ViewInfo> views;
  std::unordered_map<std::int64_t, std::size_t> index;
  {
    auto q = db.use(
        "SELECT id, name, point_count, normals IS NOT NULL, source, voxel_size, frames, added_at, "
        "viewpoint_x, viewpoint_y, viewpoint_z FROM views WHERE object_id = ? ORDER BY name");
    q.bind(1, object_id);
    while (q.step()) {
      ViewInfo info;
      info.id = q.integer(0);
      info.object = object;
      info.name = q.text(1);
      info.points = static_cast<std::size_t>(q.integer(2));
      info.has_normals = q.integer(3) != 0;
      info.source = q.text(4);
      info.voxel_size = static_cast<float>(q.real(5));
      info.frames = static_cast<int>(q.integer(6));
      info.added_at = q.text(7);
      if (!q.isNull(8) && !q.isNull(9) && !q.isNull(10)) {
        info.viewpoint = Eigen::Vector3f(static_cast<float>(q.real(8)), static_cast<float>(q.real(9)),
                                         static_cast<float>(q.real(10)));
      }
      index[info.id] = views.size();
      views.push_back(std::move(info));
    }
  }
  auto q = db.use(
      "SELECT d.view_id, d.kind, d.radius, d.dim, d.count FROM descriptors d JOIN views v ON v.id = d.view_id "
      "WHERE v.object_id = ? ORDER BY d.view_id, d.kind, d.radius");
  q.bind(1, object_id);
  while (q.step()) {
    DescriptorInfo info;
    info.kind = q.text(1);
    info.radius = static_cast<float>(q.real(2));
    info.dim = static_cast<int>(q.integer(3));
    info.count = static_cast<std::size_t>(q.integer(4));
    views[index.at(q.integer(0))].descriptors.push_back(std::move(info));
  }
  return views;
}

ModelViewData ModelDatabase::getView(const std::string& object, const std::string& view) {
  Transaction tx(impl_->db, Transaction::Kind::Read);
  return impl_->loadView(impl_->viewId(object, view));
}

ModelViewData ModelDatabase::getView(std::int64_t view_id) {
  Transaction tx(impl_->db, Transaction::Kind::Read);
  return impl_->loadView(view_id);
}

std::vector<ModelViewData> ModelDatabase::loadAllViews(std::uint64_t* catalogue_version,
                                                     std::vector<NamedPrimitive>* primitives) {
  auto& db = impl_->db;
  Transaction tx(db, Transaction::Kind::Read);  // one snapshot for the version, the views and the descriptors
  if (catalogue_version) *catalogue_version = schema::catalogueVersion(db);
  if (primitives) {
    primitives->clear();
    if (impl_->hasPrimitives()) {
      auto q = db.use("SELECT o.name, " OBJREC_PRIMITIVE_COLUMNS
                      " FROM objects o JOIN primitives p ON p.object_id = o.id ORDER BY o.name");
      while (q.step()) primitives->push_back({q.text(0), decodePrimitive(q, 1)});
    }
  }
  std::vector<ModelViewData> views;
  std::unordered_map<std::int64_t, std::size_t> index;
  {
    auto q = db.use("SELECT " OBJREC_VIEW_COLUMNS
                    " FROM objects o JOIN views v ON v.object_id = o.id ORDER BY o.name, v.name");
    while (q.step()) {
      views.push_back(decodeView(q, path()));
      index[views.back().id] = views.size() - 1;
    }
  }
  auto q = db.use("SELECT " OBJREC_DESCRIPTOR_COLUMNS " FROM descriptors d ORDER BY d.view_id, d.kind, d.radius");
  while (q.step()) {
    const auto it = index.find(q.integer(0));
    if (it == index.end()) {
      corrupt(path(), "descriptor of view id " + std::to_string(q.integer(0)), "its view does not exist");
    }
    decodeDescriptor(q, path(), views[it->second]);
  }
  return views;
}

std::vector<std::string> ModelDatabase::integrityCheck() {
  auto& db = impl_->db;
  Transaction tx(db, Transaction::Kind::Read);
  std::vector<std::string> problems;
  {
    auto q = db.use("PRAGMA integrity_check");
    while (q.step()) {
      const std::string line = q.text(0);
      if (line != "ok") problems.push_back("integrity_check: " + line);
    }
  }
  {
    auto q = db.use("PRAGMA foreign_key_check");
    while (q.step()) {
      problems.push_back("foreign_key_check: row " + std::to_string(q.integer(1)) + " of table " + q.text(0) +
                         " refers to a missing row of " + q.text(2));
    }
  }
  try {
    schema::catalogueVersion(db);
  } catch (const Error& e) {
    problems.push_back(e.what());
  }
  // Every primitive: a valid shape (CHECK constraints can be switched off by another writer) and no views.
  if (impl_->hasPrimitives()) {
    auto q = db.use("SELECT o.name, (SELECT count(*) FROM views v WHERE v.object_id = o.id), " OBJREC_PRIMITIVE_COLUMNS
                    " FROM primitives p JOIN objects o ON o.id = p.object_id ORDER BY o.name");
    while (q.step()) {
      const std::string name = q.text(0);
      const std::int64_t views = q.integer(1);
      const std::string shape = q.text(2);
      if (views > 0)
        problems.push_back("primitive '" + name + "' has " + std::to_string(views) +
                           (views == 1 ? " view" : " views") + " (a primitive has none; remove them or the primitive)");
      if (shape != "cylinder" && shape != "box") {
        problems.push_back("primitive '" + name + "' has the unknown shape '" + shape + "'");
        continue;
      }
      const Primitive p = decodePrimitive(q, 2);
      std::string why = primitiveProblem(p);
      const bool is_box = p.shape == PrimitiveShape::Box;
      if (why.empty() && (is_box ? !(q.isNull(3) && q.isNull(4)) : !(q.isNull(5) && q.isNull(6) && q.isNull(7))))
        why = std::string("it has sizes of the other shape (") + (is_box ? "radius or length" : "box sides") + ")";
      if (!why.empty()) problems.push_back("primitive '" + name + "': " + why);
    }
  }
  // Decode every view with its descriptors: checks blob sizes, counts and keypoint indices.
  std::vector<std::int64_t> ids;
  {
    auto q = db.use("SELECT id FROM views ORDER BY id");
    while (q.step()) ids.push_back(q.integer(0));
  }
  for (std::int64_t id : ids) {
    try {
      impl_->loadView(id);
    } catch (const Error& e) {
      if (e.code() != ErrorCode::Database) throw;
      problems.push_back(e.what());
    }
  }
  return problems;
}

std::shared_ptr<const ModelLibrary> loadModelLibrary(const std::string& path, const RecognitionParams& params) {
  std::uint64_t version = 0;
  std::vector<ModelViewData> views;
  std::vector<NamedPrimitive> primitives;
  {
    ModelDatabase db = ModelDatabase::open(path, OpenMode::ReadOnly);
    views = db.loadAllViews(&version, &primitives);
  }
  return ModelLibrary::build(std::move(views), params, version, nullptr, std::move(primitives));
}

}  // namespace objrec
