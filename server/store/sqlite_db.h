// A thin RAII layer over SQLite shared by the job store, the blob index and the result cache:
// move-only handles, one mapping of SQLite result codes to weft::Status, versioned migrations.
//
// Thread safety: a SqliteDb (one connection) and its Stmts are NOT thread-safe; every owner in
// server/ guards its SqliteDb with a mutex. Several SqliteDb objects (threads or processes) may
// open the same file: WAL mode lets readers run beside one writer, and writers wait up to
// busy_timeout_ms for the write lock before failing with Unavailable.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "core/base/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace weft::server {

// SQLite result code -> Status (the one place this mapping lives):
//   BUSY, LOCKED (write lock not obtained within the busy timeout), IOERR -> Unavailable (retry);
//   CORRUPT, NOTADB -> DataLoss; FULL, TOOBIG -> ResourceExhausted;
//   CANTOPEN, PERM, READONLY -> FailedPrecondition (the data directory needs fixing);
//   CONSTRAINT -> AlreadyExists; anything else -> Internal.
Status SqliteStatus(int rc, sqlite3* db, std::string_view what);

struct SqliteOptions {
  // synchronous=FULL: a committed transaction survives power loss, not just a process crash.
  // NORMAL (false) survives a process crash only; used for indexes whose loss is harmless.
  bool durable = true;
  int busy_timeout_ms = 5000;
};

class Stmt {
 public:
  Stmt() = default;
  Stmt(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  ~Stmt();
  Stmt(Stmt&& other) noexcept;
  Stmt& operator=(Stmt&& other) noexcept;
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  // Parameters are 1-based as in SQLite. A bad index is a programming error (WEFT_CHECK).
  Stmt& Bind(int index, int64_t value);
  Stmt& BindText(int index, std::string_view value);
  Stmt& BindBlob(int index, std::string_view value);
  Stmt& BindNull(int index);

  // Advances: true if a row is available, false when done, or an error.
  StatusOr<bool> Step();
  // Steps to completion, ignoring rows (INSERT/UPDATE/DELETE).
  Status Run();
  // Makes the statement ready to run again and clears its bindings.
  void Reset();

  // Columns are 0-based.
  int64_t ColumnInt(int col) const;
  std::string ColumnText(int col) const;
  std::string ColumnBlob(int col) const;
  bool ColumnIsNull(int col) const;

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

struct Migration {
  int version;              // 1, 2, 3, ... applied in order
  const char* description;  // recorded in schema_migrations
  const char* sql;          // may hold several statements
};

class SqliteDb {
 public:
  // Opens (creating if needed) `path` in WAL mode with foreign keys on.
  static StatusOr<std::unique_ptr<SqliteDb>> Open(const std::string& path, const SqliteOptions& options);
  ~SqliteDb();
  SqliteDb(const SqliteDb&) = delete;
  SqliteDb& operator=(const SqliteDb&) = delete;

  // Runs one or more statements without results.
  Status Exec(std::string_view sql);
  StatusOr<Stmt> Prepare(std::string_view sql);
  // Rows changed by the last INSERT/UPDATE/DELETE on this connection.
  int64_t Changes() const;

  // Creates schema_migrations if needed and applies, each in its own transaction, every migration
  // whose version is above the recorded one. A database whose recorded version is newer than the
  // newest known migration gives FailedPrecondition (written by a newer program; never downgrade).
  Status Migrate(std::span<const Migration> migrations, int64_t now_us);
  // Highest applied migration version (0 for a new database).
  StatusOr<int64_t> SchemaVersion();

  sqlite3* raw() const { return db_; }

 private:
  explicit SqliteDb(sqlite3* db) : db_(db) {}
  sqlite3* db_;
};

// BEGIN IMMEDIATE ... COMMIT. IMMEDIATE takes the write lock at the start, so a read-then-write
// transaction (claiming a task) cannot be interleaved with another connection's write. Rolls back
// in the destructor unless Commit() succeeded.
class Transaction {
 public:
  explicit Transaction(SqliteDb& db) : db_(db) {}
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  Status Begin();
  Status Commit();

 private:
  SqliteDb& db_;
  bool open_ = false;
};

}  // namespace weft::server
