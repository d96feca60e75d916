// The model database schema: its SQL, its versions and migrations, and the checks made when a file is opened.
#pragma once

#include "sqlite.hpp"

#include <cstdint>
#include <string>

namespace objrec::schema {

/// The schema version this build creates, reads and migrates to (the last migration's version).
int currentVersion();

/// Makes a freshly opened connection usable: per-connection pragmas (foreign keys, synchronous=FULL), then
/// checks the file is an objrec database of a supported version. With `read_write` the file is switched to WAL
/// mode, an empty file is initialised when `create` is set, and an older schema is migrated (one transaction).
/// Without `read_write` an older schema is accepted when every missing migration is readable without (see
/// Migration in schema.cpp). Throws objrec::Error(Database) for a read-only file when `read_write`, a non-SQLite
/// or corrupt file, another application's database, an empty file that may not be created, a newer schema
/// version, or (without `read_write`) an older one that needs migrating first.
void initialise(sqlite::Connection& connection, bool read_write, bool create);

/// Adds 1 to the catalogue version. Call inside the write transaction of the change it counts.
void bumpCatalogueVersion(sqlite::Connection& connection);

/// The committed catalogue version (in the current transaction's snapshot when one is open).
std::uint64_t catalogueVersion(sqlite::Connection& connection);

/// The current time as ISO-8601 UTC with seconds, e.g. "2024-05-01T12:34:56Z".
std::string utcNow();

}  // namespace objrec::schema
