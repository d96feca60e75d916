// A thin RAII layer over the SQLite C API, private to model_db. Every sqlite3 return code is checked; a failure
// throws objrec::Error with the file path, what was being done, and sqlite3_errmsg. The error class follows the
// SQLite result code: busy/locked -> "... is locked by another process", read-only -> "... is read-only",
// not-a-database/corrupt -> "... is not an objrec model database or is corrupt", anything else -> Database.
#pragma once

#include "objrec/error.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>

namespace objrec::sqlite {

class Statement;
class Query;

/// One sqlite3 connection. Owns the prepared statements it hands out (cached by SQL text), so that they are
/// finalized before the connection closes.
class Connection {
 public:
  /// Opens `path` with sqlite3_open_v2 `flags` (SQLITE_OPEN_EXRESCODE is added) and sets the busy timeout.
  Connection(const std::string& path, int flags, std::chrono::milliseconds busy_timeout);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  std::chrono::milliseconds busyTimeout() const { return busy_timeout_; }

  /// Runs one or more SQL statements without results (sqlite3_exec). `what` describes them for the message.
  void exec(const std::string& sql, const std::string& what);

  /// The prepared statement for `sql`, prepared on first use and reset, with bindings cleared, when the returned
  /// Query goes out of scope. Only one Query per SQL text may be alive at a time.
  Query use(const char* sql);

  /// Throws the objrec::Error for result code `rc` of the last call on this connection.
  [[noreturn]] void fail(int rc, const std::string& what) const;

  /// True when SQLite opened the main database read-only (e.g. the file is not writable by this process).
  bool readOnly() const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  bool read_write_ = false;
  std::chrono::milliseconds busy_timeout_;
  std::unordered_map<std::string, std::unique_ptr<Statement>> statements_;
};

/// Builds the objrec::Error for SQLite result code `rc` (with `detail`, usually sqlite3_errmsg) about `path`.
/// `read_write` says whether the connection was meant to write (a permission error is then "read-only").
Error makeError(const std::string& path, int rc, int system_errno, bool read_write, const std::string& what,
                const std::string& detail, std::chrono::milliseconds busy_timeout);

/// A prepared statement. Use it through Connection::use.
class Statement {
 public:
  Statement(Connection& connection, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

 private:
  friend class Query;
  Connection& connection_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
  bool in_use_ = false;
};

/// A cached statement in use: bind (1-based indices), step, read columns (0-based), then the destructor resets
/// it, which also ends the implicit read transaction of a SELECT that was not stepped to the end.
class Query {
 public:
  explicit Query(Statement& statement);
  ~Query();
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  Query(Query&& other) noexcept : s_(std::exchange(other.s_, nullptr)) {}

  Query& bind(int index, std::int64_t value);
  Query& bind(int index, double value);
  Query& bind(int index, const std::string& text);
  Query& bindNull(int index);
  /// Binds a copy of `size` bytes (SQLITE_TRANSIENT); an empty blob is stored as a zero-length blob, not NULL.
  Query& bindBlob(int index, const void* data, std::size_t size);

  /// Steps once: true when a row is available, false when the statement is done.
  bool step();
  /// Steps a statement that returns no rows.
  void run();

  bool isNull(int column) const;
  std::int64_t integer(int column) const;
  double real(int column) const;
  std::string text(int column) const;  ///< "" for NULL
  /// Blob bytes, valid until the next step or the end of the Query; {nullptr, 0} for NULL or an empty blob.
  std::pair<const void*, std::size_t> blob(int column) const;

 private:
  [[noreturn]] void fail(int rc, const std::string& what) const;
  Statement* s_;
};

/// A transaction: BEGIN IMMEDIATE (takes the write lock now, so a commit can never fail on a lock) or BEGIN
/// DEFERRED (a read snapshot). The destructor rolls back unless commit() was called.
class Transaction {
 public:
  enum class Kind { Read, Write };
  Transaction(Connection& connection, Kind kind);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& connection_;
  bool open_ = false;
};

}  // namespace objrec::sqlite
