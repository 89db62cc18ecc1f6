#include "server/store/sqlite_db.h"

#include <sqlite3.h>

#include "core/base/check.h"

namespace weft::server {

Status SqliteStatus(int rc, sqlite3* db, std::string_view what) {
  if (rc == SQLITE_OK || rc == SQLITE_DONE || rc == SQLITE_ROW) return Status::Ok();
  std::string msg = std::string(what) + ": " + sqlite3_errstr(rc);
  if (db != nullptr) {
    const char* detail = sqlite3_errmsg(db);
    if (detail != nullptr && msg.find(detail) == std::string::npos) msg += std::string(" (") + detail + ")";
  }
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_IOERR:
      return Status(StatusCode::kUnavailable, msg);
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return DataLoss(msg);
    case SQLITE_FULL:
    case SQLITE_TOOBIG:
      return ResourceExhausted(msg);
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
    case SQLITE_READONLY:
      return FailedPrecondition(msg);
    case SQLITE_CONSTRAINT:
      return Status(StatusCode::kAlreadyExists, msg);
    default:
      return Internal(msg);
  }
}

Stmt::~Stmt() {
  if (stmt_ != nullptr) sqlite3_finalize(stmt_);
}

Stmt::Stmt(Stmt&& other) noexcept : db_(other.db_), stmt_(other.stmt_) { other.stmt_ = nullptr; }

Stmt& Stmt::operator=(Stmt&& other) noexcept {
  if (this != &other) {
    if (stmt_ != nullptr) sqlite3_finalize(stmt_);
    db_ = other.db_;
    stmt_ = other.stmt_;
    other.stmt_ = nullptr;
  }
  return *this;
}

Stmt& Stmt::Bind(int index, int64_t value) {
  WEFT_CHECK(sqlite3_bind_int64(stmt_, index, value) == SQLITE_OK);
  return *this;
}

Stmt& Stmt::BindText(int index, std::string_view value) {
  WEFT_CHECK(sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8) ==
             SQLITE_OK);
  return *this;
}

Stmt& Stmt::BindBlob(int index, std::string_view value) {
  // A zero-length blob must still be a blob, not NULL: sqlite3_bind_blob64 with a null pointer
  // binds NULL, so point at a static byte.
  static const char kEmpty = 0;
  const void* data = value.empty() ? &kEmpty : value.data();
  WEFT_CHECK(sqlite3_bind_blob64(stmt_, index, data, value.size(), SQLITE_TRANSIENT) == SQLITE_OK);
  return *this;
}

Stmt& Stmt::BindNull(int index) {
  WEFT_CHECK(sqlite3_bind_null(stmt_, index) == SQLITE_OK);
  return *this;
}

StatusOr<bool> Stmt::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqliteStatus(rc, db_, "sqlite step");
}

Status Stmt::Run() {
  for (;;) {
    StatusOr<bool> row = Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status::Ok();
  }
}

void Stmt::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

int64_t Stmt::ColumnInt(int col) const { return sqlite3_column_int64(stmt_, col); }

std::string Stmt::ColumnText(int col) const {
  const unsigned char* p = sqlite3_column_text(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p), n);
}

std::string Stmt::ColumnBlob(int col) const {
  const void* p = sqlite3_column_blob(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  return p == nullptr ? std::string() : std::string(static_cast<const char*>(p), n);
}

bool Stmt::ColumnIsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

StatusOr<std::unique_ptr<SqliteDb>> SqliteDb::Open(const std::string& path, const SqliteOptions& options) {
  sqlite3* raw = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  if (rc != SQLITE_OK) {
    Status s = SqliteStatus(rc, raw, "open " + path);
    sqlite3_close(raw);
    return s;
  }
  std::unique_ptr<SqliteDb> db(new SqliteDb(raw));
  sqlite3_extended_result_codes(raw, 1);
  sqlite3_busy_timeout(raw, options.busy_timeout_ms);
  // journal_mode returns the mode in effect; anything but "wal" (e.g. a filesystem without shared
  // memory) would silently weaken the concurrency contract, so it is an error.
  StatusOr<Stmt> mode = db->Prepare("PRAGMA journal_mode=WAL");
  if (!mode.ok()) return mode.status();
  StatusOr<bool> row = mode->Step();
  if (!row.ok()) return row.status();
  if (!*row || mode->ColumnText(0) != "wal") {
    return FailedPrecondition("open " + path + ": could not enable WAL journal mode");
  }
  mode = Stmt();
  WEFT_RETURN_IF_ERROR(db->Exec(options.durable ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL"));
  WEFT_RETURN_IF_ERROR(db->Exec("PRAGMA foreign_keys=ON"));
  return db;
}

SqliteDb::~SqliteDb() { sqlite3_close(db_); }

Status SqliteDb::Exec(std::string_view sql) {
  const std::string s(sql);
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
  if (err != nullptr) sqlite3_free(err);
  return SqliteStatus(rc, db_, "exec");
}

StatusOr<Stmt> SqliteDb::Prepare(std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) return SqliteStatus(rc, db_, "prepare");
  return Stmt(db_, stmt);
}

int64_t SqliteDb::Changes() const { return sqlite3_changes64(db_); }

StatusOr<int64_t> SqliteDb::SchemaVersion() {
  StatusOr<Stmt> q = Prepare("SELECT COALESCE(MAX(version), 0) FROM schema_migrations");
  if (!q.ok()) return q.status();
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  return q->ColumnInt(0);
}

Status SqliteDb::Migrate(std::span<const Migration> migrations, int64_t now_us) {
  WEFT_RETURN_IF_ERROR(Exec(
      "CREATE TABLE IF NOT EXISTS schema_migrations ("
      " version INTEGER PRIMARY KEY, description TEXT NOT NULL, applied_us INTEGER NOT NULL)"));
  for (const Migration& m : migrations) {
    Transaction txn(*this);
    WEFT_RETURN_IF_ERROR(txn.Begin());
    // Read the version inside the write transaction: two processes opening a new data directory
    // at once must not both apply the same migration.
    StatusOr<int64_t> current = SchemaVersion();
    if (!current.ok()) return current.status();
    const int newest = migrations.empty() ? 0 : migrations.back().version;
    if (*current > newest) {
      return FailedPrecondition("database schema version " + std::to_string(*current) +
                                " is newer than this program's " + std::to_string(newest) +
                                "; use a newer weftd");
    }
    if (m.version <= *current) continue;
    WEFT_CHECK(m.version == *current + 1);  // migrations are listed contiguously
    WEFT_RETURN_IF_ERROR(Exec(m.sql));
    StatusOr<Stmt> ins = Prepare("INSERT INTO schema_migrations(version, description, applied_us) VALUES(?,?,?)");
    if (!ins.ok()) return ins.status();
    ins->Bind(1, m.version).BindText(2, m.description).Bind(3, now_us);
    WEFT_RETURN_IF_ERROR(ins->Run());
    WEFT_RETURN_IF_ERROR(txn.Commit());
  }
  // Also catch a newer database when every known migration was already applied.
  StatusOr<int64_t> current = SchemaVersion();
  if (!current.ok()) return current.status();
  if (!migrations.empty() && *current > migrations.back().version) {
    return FailedPrecondition("database schema version " + std::to_string(*current) +
                              " is newer than this program's " + std::to_string(migrations.back().version) +
                              "; use a newer weftd");
  }
  return Status::Ok();
}

Transaction::~Transaction() {
  if (open_) db_.Exec("ROLLBACK");
}

Status Transaction::Begin() {
  WEFT_CHECK(!open_);
  WEFT_RETURN_IF_ERROR(db_.Exec("BEGIN IMMEDIATE"));
  open_ = true;
  return Status::Ok();
}

Status Transaction::Commit() {
  WEFT_CHECK(open_);
  Status s = db_.Exec("COMMIT");
  if (s.ok()) open_ = false;
  return s;
}

}  // namespace weft::server
