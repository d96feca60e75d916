#include "schema.hpp"

#include <ctime>
#include <vector>

#ifndef OBJREC_VERSION
#define OBJREC_VERSION "unknown"
#endif

namespace objrec::schema {

namespace {

// 'objr': PRAGMA application_id, so that `file models.db` says whose database it is.
constexpr int kApplicationId = 0x6f626a72;
constexpr const char* kApplicationName = "objrec";
constexpr int kNewFilePageSize = 16384;

// Bootstrap tables. They never change between schema versions: `meta` is what tells a build which version a
// file has, `schema_migrations` records which migrations made it.
//   meta keys: application ('objrec'), schema_version (integer), catalogue_version (integer, +1 per committed
//   change), created_at (ISO-8601 UTC), created_by (objrec and SQLite versions of the creating build).
constexpr const char* kBootstrapSql = R"sql(
CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value ANY NOT NULL
) STRICT;
CREATE TABLE schema_migrations (
  version     INTEGER PRIMARY KEY,
  description TEXT NOT NULL,
  applied_at  TEXT NOT NULL
) STRICT;
)sql";

// Version 1. Blobs are little-endian: points/normals are point_count * 3 float32 (x, y, z), keypoints are
// count uint32, feature_values are count * dim float32 row-major. The global descriptor is stored with
// kind 'global', radius 0, count 1 and no keypoints. Ids are AUTOINCREMENT so that they are never reused.
constexpr const char* kSchemaV1Sql = R"sql(
CREATE TABLE objects (
  id         INTEGER PRIMARY KEY AUTOINCREMENT,
  name       TEXT NOT NULL UNIQUE CHECK (length(name) > 0),
  created_at TEXT NOT NULL,
  metadata   TEXT CHECK (metadata IS NULL OR json_valid(metadata))
) STRICT;
CREATE TABLE views (
  id          INTEGER PRIMARY KEY AUTOINCREMENT,
  object_id   INTEGER NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
  name        TEXT NOT NULL CHECK (length(name) > 0),
  source      TEXT NOT NULL,
  voxel_size  REAL NOT NULL CHECK (voxel_size >= 0),
  frames      INTEGER NOT NULL CHECK (frames >= 1),
  added_at    TEXT NOT NULL,
  point_count INTEGER NOT NULL CHECK (point_count > 0),
  points      BLOB NOT NULL,
  normals     BLOB,
  viewpoint_x REAL,
  viewpoint_y REAL,
  viewpoint_z REAL,
  UNIQUE (object_id, name)
) STRICT;
CREATE TABLE descriptors (
  view_id        INTEGER NOT NULL REFERENCES views(id) ON DELETE CASCADE,
  kind           TEXT NOT NULL CHECK (kind IN ('fpfh', 'global')),
  radius         REAL NOT NULL,
  dim            INTEGER NOT NULL CHECK (dim > 0),
  count          INTEGER NOT NULL CHECK (count >= 0),
  keypoints      BLOB,
  feature_values BLOB NOT NULL,
  PRIMARY KEY (view_id, kind, radius)
) STRICT;
)sql";

// Version 3: an object can be a parametric primitive instead of a set of views (issue 11 section 2). One row per
// primitive object; a cylinder has a radius and an optional length (NULL: not given), a box its three sides.
// The columns of the other shape are NULL. A primitive object has no views (checked by the code and by check).
constexpr const char* kSchemaV3Sql = R"sql(
CREATE TABLE primitives (
  object_id INTEGER PRIMARY KEY REFERENCES objects(id) ON DELETE CASCADE,
  shape     TEXT NOT NULL CHECK (shape IN ('cylinder', 'box')),
  radius    REAL CHECK (radius IS NULL OR radius > 0),
  length    REAL CHECK (length IS NULL OR length > 0),
  size_x    REAL CHECK (size_x IS NULL OR size_x > 0),
  size_y    REAL CHECK (size_y IS NULL OR size_y > 0),
  size_z    REAL CHECK (size_z IS NULL OR size_z > 0),
  CHECK ((shape = 'cylinder' AND radius IS NOT NULL AND size_x IS NULL AND size_y IS NULL AND size_z IS NULL) OR
         (shape = 'box' AND radius IS NULL AND length IS NULL AND size_x IS NOT NULL AND size_y IS NOT NULL AND
          size_z IS NOT NULL))
) STRICT;
)sql";

// Migration N takes a file from schema version N-1 to N. Append new ones (e.g. {2, "...", "ALTER TABLE ..."});
// never edit one that has shipped. Each runs inside the write transaction of the open that applies it.
// `readable_without`: this build can read a file that lacks the migration (it only adds something that such a
// file cannot hold yet), so a ReadOnly open of that file works without migrating it first.
struct Migration {
  int version;
  const char* description;
  const char* sql;
  bool readable_without;
};
const std::vector<Migration>& migrations() {
  static const std::vector<Migration> all = {
      {1, "objects, views and descriptors", kSchemaV1Sql, false},
      {2, "views remember the feature parameters of their descriptors",
       "ALTER TABLE views ADD COLUMN descriptor_signature TEXT NOT NULL DEFAULT ''", false},
      {3, "objects can be parametric primitives (cylinder, box) without views", kSchemaV3Sql, true},
  };
  return all;
}

enum class FileKind { Empty, Objrec, Foreign };

struct Inspection {
  FileKind kind = FileKind::Empty;
  int schema_version = 0;
  std::string why;  // for Foreign: what was found instead
};

// Reads what the file holds. The first read of a connection: a non-SQLite file fails here (SQLITE_NOTADB).
Inspection inspect(sqlite::Connection& connection) {
  Inspection result;
  std::vector<std::string> tables;
  {
    auto q = connection.use(
        "SELECT name FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite\\_%' ESCAPE '\\' "
        "ORDER BY name");
    while (q.step()) tables.push_back(q.text(0));
  }
  if (tables.empty()) return result;
  bool has_meta = false;
  for (const auto& t : tables) has_meta = has_meta || t == "meta";
  if (!has_meta) {
    result.kind = FileKind::Foreign;
    result.why = "it has no objrec meta table (its tables:";
    for (std::size_t i = 0; i < tables.size() && i < 8; ++i) result.why += (i ? ", " : " ") + tables[i];
    if (tables.size() > 8) result.why += ", ...";
    result.why += ")";
    return result;
  }
  {
    // Another application's `meta` table may have other columns: make sure ours are there before asking.
    auto q = connection.use("SELECT count(*) FROM pragma_table_info('meta') WHERE name IN ('key', 'value')");
    if (!q.step() || q.integer(0) != 2) {
      result.kind = FileKind::Foreign;
      result.why = "its meta table is not objrec's (no key and value columns)";
      return result;
    }
  }
  std::string application;
  std::int64_t version = -1;
  {
    auto q = connection.use("SELECT key, value FROM meta WHERE key IN ('application', 'schema_version')");
    while (q.step()) {
      if (q.text(0) == "application") application = q.text(1);
      else version = q.isNull(1) ? -1 : q.integer(1);
    }
  }
  if (application != kApplicationName || version < 0) {
    result.kind = FileKind::Foreign;
    result.why = "its meta table does not say application 'objrec' with a schema_version";
    return result;
  }
  result.kind = FileKind::Objrec;
  result.schema_version = static_cast<int>(version);
  return result;
}

[[noreturn]] void refuse(const sqlite::Connection& connection, const std::string& why) {
  throw Error(ErrorCode::Database, connection.path() + " is not an objrec model database: " + why);
}

void setWalMode(sqlite::Connection& connection) {
  std::string mode;
  {
    auto q = connection.use("PRAGMA journal_mode = WAL");
    if (q.step()) mode = q.text(0);
  }
  if (mode != "wal") {
    throw Error(ErrorCode::Database, "model database " + connection.path() +
                                         " could not be switched to WAL mode (journal mode is '" + mode +
                                         "'); is it on a file system without shared memory support?");
  }
}

// Applies the migrations after `from`, inside the caller's write transaction.
void migrate(sqlite::Connection& connection, int from) {
  for (const auto& m : migrations()) {
    if (m.version <= from) continue;
    connection.exec(m.sql, "applying schema migration " + std::to_string(m.version));
    connection.use("INSERT INTO schema_migrations (version, description, applied_at) VALUES (?, ?, ?)")
        .bind(1, std::int64_t{m.version})
        .bind(2, std::string(m.description))
        .bind(3, utcNow())
        .run();
    connection.use("UPDATE meta SET value = ? WHERE key = 'schema_version'").bind(1, std::int64_t{m.version}).run();
  }
}

// Creates an objrec database in an empty file, inside the caller's write transaction.
void create(sqlite::Connection& connection) {
  connection.exec(kBootstrapSql, "creating the meta tables");
  connection.exec("PRAGMA application_id = " + std::to_string(kApplicationId), "setting the application id");
  const std::string created_by = std::string("objrec ") + OBJREC_VERSION + ", SQLite " + sqlite3_libversion();
  const char* insert = "INSERT INTO meta (key, value) VALUES (?, ?)";
  connection.use(insert).bind(1, std::string("application")).bind(2, std::string(kApplicationName)).run();
  connection.use(insert).bind(1, std::string("schema_version")).bind(2, std::int64_t{0}).run();
  connection.use(insert).bind(1, std::string("catalogue_version")).bind(2, std::int64_t{0}).run();
  connection.use(insert).bind(1, std::string("created_at")).bind(2, utcNow()).run();
  connection.use(insert).bind(1, std::string("created_by")).bind(2, created_by).run();
  migrate(connection, 0);
}

}  // namespace

int currentVersion() { return migrations().back().version; }

static bool readableWithoutMigrating(int version) {
  for (const auto& m : migrations())
    if (m.version > version && !m.readable_without) return false;
  return true;
}

void initialise(sqlite::Connection& connection, bool read_write, bool create_if_empty) {
  // Per-connection setting, it does not touch the file: foreign_keys makes ON DELETE CASCADE work.
  connection.exec("PRAGMA foreign_keys = ON", "enabling foreign keys");
  if (read_write) {
    if (connection.readOnly()) {
      throw Error(ErrorCode::Database, "model database " + connection.path() +
                                           " is read-only (this process may not write the file); "
                                           "open it ReadOnly to read it");
    }
  }

  Inspection found = inspect(connection);
  if (found.kind == FileKind::Foreign) refuse(connection, found.why);
  // Every commit is fsync'ed (see "Durability" in model_db.hpp).
  if (read_write) connection.exec("PRAGMA synchronous = FULL", "setting synchronous = FULL");
  if (found.kind == FileKind::Empty && !(read_write && create_if_empty)) {
    refuse(connection, "it is an empty SQLite file (open it ReadWrite with create_if_missing to initialise it)");
  }
  if (found.kind == FileKind::Objrec && found.schema_version > currentVersion()) {
    throw Error(ErrorCode::Database, "model database " + connection.path() + ": schema version " +
                                         std::to_string(found.schema_version) +
                                         " is newer than this build supports (" +
                                         std::to_string(currentVersion()) + "); upgrade objrec");
  }
  if (!read_write) {
    if (found.schema_version < currentVersion() && !readableWithoutMigrating(found.schema_version)) {
      throw Error(ErrorCode::Database, "model database " + connection.path() + ": schema version " +
                                           std::to_string(found.schema_version) + " is older than this build's (" +
                                           std::to_string(currentVersion()) +
                                           "); open it ReadWrite once to migrate it");
    }
    return;
  }

  if (found.kind == FileKind::Empty) {
    // Only possible before the first write. A view is ~150 KB of blobs (3,000 points): 16 KiB pages make its
    // overflow chains 4x shorter; loadAllViews of 1,000 views takes ~25% less CPU than with 4 KiB pages.
    connection.exec("PRAGMA page_size = " + std::to_string(kNewFilePageSize), "setting the page size");
  }
  // WAL must be set outside a transaction; it is persistent, so this is a no-op for an existing objrec file.
  setWalMode(connection);
  if (found.kind == FileKind::Empty || found.schema_version < currentVersion()) {
    sqlite::Transaction tx(connection, sqlite::Transaction::Kind::Write);
    found = inspect(connection);  // another process may have created or migrated it meanwhile
    if (found.kind == FileKind::Foreign) refuse(connection, found.why);
    if (found.kind == FileKind::Empty) create(connection);
    else migrate(connection, found.schema_version);
    tx.commit();
  }
}

void bumpCatalogueVersion(sqlite::Connection& connection) {
  connection.use("UPDATE meta SET value = value + 1 WHERE key = 'catalogue_version'").run();
  if (sqlite3_changes(connection.handle()) != 1) {
    throw Error(ErrorCode::Database, "model database " + connection.path() + " has no catalogue_version in meta");
  }
}

std::uint64_t catalogueVersion(sqlite::Connection& connection) {
  auto q = connection.use("SELECT value FROM meta WHERE key = 'catalogue_version'");
  if (!q.step()) {
    throw Error(ErrorCode::Database, "model database " + connection.path() + " has no catalogue_version in meta");
  }
  return static_cast<std::uint64_t>(q.integer(0));
}

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

}  // namespace objrec::schema
