#include "sqlite.hpp"

#include <cerrno>
#include <cstring>

namespace objrec::sqlite {

namespace {

// The SQL of a statement, shortened to one line for error messages.
std::string brief(const std::string& sql) {
  std::string out;
  for (char c : sql) {
    const bool space = c == ' ' || c == '\n' || c == '\t';
    if (space && (out.empty() || out.back() == ' ')) continue;
    out += space ? ' ' : c;
  }
  if (out.size() > 90) out = out.substr(0, 87) + "...";
  return out;
}

}  // namespace

Error makeError(const std::string& path, int rc, int system_errno, bool read_write, const std::string& what,
                const std::string& detail, std::chrono::milliseconds busy_timeout) {
  const std::string tail = what + ": " + detail + " [sqlite rc " + std::to_string(rc) + "]";
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Error(ErrorCode::Busy, "model database " + path + " is locked by another process (gave up after " +
                                        std::to_string(busy_timeout.count()) + " ms) while " + tail);
    case SQLITE_READONLY:
      if (!read_write && (rc == SQLITE_READONLY_DIRECTORY || rc == SQLITE_READONLY_CANTINIT ||
                          rc == SQLITE_READONLY_RECOVERY || rc == SQLITE_READONLY_CANTLOCK)) {
        // A WAL reader needs <path>-shm; it cannot create it in a read-only directory.
        return Error(ErrorCode::Database,
                     "model database " + path + " cannot be read: it is in WAL mode and SQLite must create or "
                     "write " + path + "-shm, but the directory or that file is not writable by this process "
                     "(give this user write access to the directory); " + tail);
      }
      return Error(ErrorCode::Database, "model database " + path + " is read-only; " + tail);
    case SQLITE_NOTADB:
    case SQLITE_CORRUPT:
      return Error(ErrorCode::Database, path + " is not an objrec model database or is corrupt: " + detail +
                                            " (while " + what + ") [sqlite rc " + std::to_string(rc) + "]");
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
    case SQLITE_AUTH:
      if (read_write && (system_errno == EACCES || system_errno == EROFS || system_errno == EPERM)) {
        return Error(ErrorCode::Database, "model database " + path +
                                              " is read-only (the file or its directory cannot be written: " +
                                              std::strerror(system_errno) + "); " + tail);
      }
      return Error(ErrorCode::Database,
                   "model database " + path + " cannot be opened" +
                       (system_errno != 0 ? std::string(" (") + std::strerror(system_errno) + ")" : "") + " while " +
                       tail);
    case SQLITE_FULL:
      return Error(ErrorCode::Database, "model database " + path + ": the disk is full (or the file reached "
                                        "enrolment.db_max_mib) while " + tail + "; nothing was changed");
    default:
      return Error(ErrorCode::Database, "model database " + path + ": error while " + tail);
  }
}

// ---- Connection ---------------------------------------------------------------------------------------------

Connection::Connection(const std::string& path, int flags, std::chrono::milliseconds busy_timeout)
    : path_(path), read_write_((flags & SQLITE_OPEN_READWRITE) != 0), busy_timeout_(busy_timeout) {
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_EXRESCODE, nullptr);
  if (rc != SQLITE_OK) {
    const std::string detail = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    const int system_errno = db_ ? sqlite3_system_errno(db_) : 0;
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw makeError(path_, rc, system_errno, read_write_, "opening the file", detail, busy_timeout_);
  }
  const int timeout_rc = sqlite3_busy_timeout(db_, static_cast<int>(busy_timeout.count()));
  if (timeout_rc != SQLITE_OK) {
    const Error error = makeError(path_, timeout_rc, 0, read_write_, "setting the busy timeout",
                                  sqlite3_errmsg(db_), busy_timeout_);
    sqlite3_close_v2(db_);
    throw error;
  }
}

Connection::~Connection() {
  statements_.clear();  // finalize every statement before closing
  // sqlite3_close_v2 cannot fail once the statements are finalized; it also checkpoints and removes the WAL
  // when this is the last connection to the file.
  sqlite3_close_v2(db_);
}

void Connection::exec(const std::string& sql, const std::string& what) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    const std::string detail = message ? message : sqlite3_errmsg(db_);
    sqlite3_free(message);
    throw makeError(path_, rc, sqlite3_system_errno(db_), read_write_, what, detail, busy_timeout_);
  }
}

Query Connection::use(const char* sql) {
  auto& slot = statements_[sql];
  if (!slot) slot = std::make_unique<Statement>(*this, sql);
  return Query(*slot);
}

void Connection::fail(int rc, const std::string& what) const {
  throw makeError(path_, rc, sqlite3_system_errno(db_), read_write_, what, sqlite3_errmsg(db_), busy_timeout_);
}

bool Connection::readOnly() const { return sqlite3_db_readonly(db_, "main") == 1; }

// ---- Statement / Query --------------------------------------------------------------------------------------

Statement::Statement(Connection& connection, const char* sql) : connection_(connection), sql_(sql) {
  const int rc = sqlite3_prepare_v3(connection.handle(), sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt_);
    stmt_ = nullptr;
    connection.fail(rc, "preparing `" + brief(sql_) + "`");
  }
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Query::Query(Statement& statement) : s_(&statement) {
  if (s_->in_use_) {
    throw Error(ErrorCode::Internal, "statement `" + brief(s_->sql_) + "` is already in use");
  }
  s_->in_use_ = true;
}

Query::~Query() {
  if (!s_) return;
  // The result of reset repeats the last step's error, which was already reported.
  sqlite3_reset(s_->stmt_);
  sqlite3_clear_bindings(s_->stmt_);
  s_->in_use_ = false;
}

void Query::fail(int rc, const std::string& what) const {
  s_->connection_.fail(rc, what + " `" + brief(s_->sql_) + "`");
}

Query& Query::bind(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(s_->stmt_, index, value);
  if (rc != SQLITE_OK) fail(rc, "binding parameter " + std::to_string(index) + " of");
  return *this;
}

Query& Query::bind(int index, double value) {
  const int rc = sqlite3_bind_double(s_->stmt_, index, value);
  if (rc != SQLITE_OK) fail(rc, "binding parameter " + std::to_string(index) + " of");
  return *this;
}

Query& Query::bind(int index, const std::string& text) {
  const int rc = sqlite3_bind_text64(s_->stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) fail(rc, "binding parameter " + std::to_string(index) + " of");
  return *this;
}

Query& Query::bindNull(int index) {
  const int rc = sqlite3_bind_null(s_->stmt_, index);
  if (rc != SQLITE_OK) fail(rc, "binding parameter " + std::to_string(index) + " of");
  return *this;
}

Query& Query::bindBlob(int index, const void* data, std::size_t size) {
  const int rc = size == 0 ? sqlite3_bind_zeroblob(s_->stmt_, index, 0)
                           : sqlite3_bind_blob64(s_->stmt_, index, data, size, SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) fail(rc, "binding parameter " + std::to_string(index) + " of");
  return *this;
}

bool Query::step() {
  const int rc = sqlite3_step(s_->stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail(rc, "running");
}

void Query::run() {
  if (step()) throw Error(ErrorCode::Internal, "unexpected result row from `" + brief(s_->sql_) + "`");
}

bool Query::isNull(int column) const { return sqlite3_column_type(s_->stmt_, column) == SQLITE_NULL; }

std::int64_t Query::integer(int column) const { return sqlite3_column_int64(s_->stmt_, column); }

double Query::real(int column) const { return sqlite3_column_double(s_->stmt_, column); }

std::string Query::text(int column) const {
  const auto* data = sqlite3_column_text(s_->stmt_, column);
  if (!data) {
    // NULL, or out of memory while converting: only the latter sets an error code.
    const int rc = sqlite3_errcode(s_->connection_.handle());
    if (rc == SQLITE_NOMEM) fail(rc, "reading column " + std::to_string(column) + " of");
    return {};
  }
  return std::string(reinterpret_cast<const char*>(data),
                     static_cast<std::size_t>(sqlite3_column_bytes(s_->stmt_, column)));
}

std::pair<const void*, std::size_t> Query::blob(int column) const {
  const void* data = sqlite3_column_blob(s_->stmt_, column);  // first the pointer, then the size (SQLite docs)
  const int bytes = sqlite3_column_bytes(s_->stmt_, column);
  if (!data && bytes == 0 && !isNull(column)) {
    const int rc = sqlite3_errcode(s_->connection_.handle());
    if (rc == SQLITE_NOMEM) fail(rc, "reading column " + std::to_string(column) + " of");
  }
  return {data, static_cast<std::size_t>(bytes)};
}

// ---- Transaction --------------------------------------------------------------------------------------------

Transaction::Transaction(Connection& connection, Kind kind) : connection_(connection) {
  connection_.exec(kind == Kind::Write ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED",
                   kind == Kind::Write ? "starting a write transaction" : "starting a read transaction");
  open_ = true;
}

Transaction::~Transaction() {
  // An error may already have rolled the transaction back (e.g. SQLITE_FULL); only roll back what is open.
  if (open_ && !sqlite3_get_autocommit(connection_.handle())) {
    sqlite3_exec(connection_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::commit() {
  connection_.exec("COMMIT", "committing");
  open_ = false;
}

}  // namespace objrec::sqlite
