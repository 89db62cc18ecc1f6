#include "server/store/sqlite_job_store.h"

#include <openssl/rand.h>

#include <chrono>
#include <filesystem>
#include <system_error>

#include <spdlog/spdlog.h>

#include "core/base/check.h"

namespace weft::server {
namespace {

// Schema history. Append new migrations; never edit an applied one.
constexpr Migration kMigrations[] = {
    {1, "jobs, labels, tasks",
     R"sql(
CREATE TABLE jobs (
  seq           INTEGER PRIMARY KEY AUTOINCREMENT,  -- submission order, never reused
  id            TEXT NOT NULL UNIQUE,
  request_id    TEXT UNIQUE,                        -- NULL when the client gave none
  cache_key     TEXT NOT NULL,
  spec          BLOB NOT NULL,
  state         INTEGER NOT NULL,                   -- JobState
  priority      INTEGER NOT NULL,                   -- larger runs sooner
  create_us     INTEGER NOT NULL,
  update_us     INTEGER NOT NULL,
  error         TEXT NOT NULL DEFAULT '',
  result_digest TEXT NOT NULL DEFAULT '',
  task_count    INTEGER NOT NULL,
  tasks_done    INTEGER NOT NULL DEFAULT 0,
  queued_tasks  INTEGER NOT NULL                    -- tasks in QUEUED state (claim index)
);
CREATE INDEX jobs_by_create ON jobs(create_us, seq);
CREATE INDEX jobs_by_cache_key ON jobs(cache_key, state);
CREATE INDEX jobs_claimable ON jobs(priority DESC, create_us, seq)
  WHERE queued_tasks > 0 AND state IN (0, 1);
CREATE TABLE job_labels (
  job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
  key     TEXT NOT NULL,
  value   TEXT NOT NULL,
  PRIMARY KEY (job_seq, key)
);
CREATE INDEX job_labels_by_key ON job_labels(key, value);
CREATE TABLE tasks (
  job_seq      INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
  idx          INTEGER NOT NULL,
  state        INTEGER NOT NULL,                    -- TaskState
  attempts     INTEGER NOT NULL DEFAULT 0,
  photons_done INTEGER NOT NULL DEFAULT 0,
  checkpoint   BLOB NOT NULL DEFAULT x'',
  worker       TEXT NOT NULL DEFAULT '',
  update_us    INTEGER NOT NULL,
  PRIMARY KEY (job_seq, idx)
);
CREATE INDEX tasks_queued ON tasks(job_seq, idx) WHERE state = 0;
CREATE INDEX tasks_running ON tasks(state) WHERE state = 1;
)sql"},
};

constexpr char kJobColumns[] =
    "seq, id, request_id, cache_key, spec, state, priority, create_us, update_us, error, result_digest, "
    "task_count, tasks_done";

int64_t SystemNowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string NewJobId() {
  unsigned char bytes[16];
  WEFT_CHECK(RAND_bytes(bytes, sizeof bytes) == 1);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id = "jobs/";
  for (unsigned char b : bytes) {
    id.push_back(kHex[b >> 4]);
    id.push_back(kHex[b & 0xf]);
  }
  return id;
}

bool IsHex64(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

JobRecord ReadJobColumns(const Stmt& q) {
  JobRecord j;
  j.id = q.ColumnText(1);
  j.request_id = q.ColumnIsNull(2) ? std::string() : q.ColumnText(2);
  j.cache_key = q.ColumnText(3);
  j.spec = q.ColumnBlob(4);
  j.state = static_cast<JobState>(q.ColumnInt(5));
  j.priority = static_cast<int32_t>(q.ColumnInt(6));
  j.create_time_us = q.ColumnInt(7);
  j.update_time_us = q.ColumnInt(8);
  j.error_message = q.ColumnText(9);
  j.result_digest = q.ColumnText(10);
  j.task_count = static_cast<int32_t>(q.ColumnInt(11));
  j.tasks_done = static_cast<int32_t>(q.ColumnInt(12));
  return j;
}

// 64-bit FNV-1a: binds a page token to the filter it was issued for (not a security boundary).
uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string FilterFingerprint(const ListJobsQuery& q) {
  std::string f = q.state ? std::to_string(static_cast<int>(*q.state)) : "-";
  f += '\x1f';
  f += q.label_key ? "k" + *q.label_key : "-";
  f += '\x1f';
  f += q.label_value ? "v" + *q.label_value : "-";
  return std::to_string(Fnv1a(f));
}

std::string HexEncode(const std::string& s) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : s) {
    out.push_back(kHex[c >> 4]);
    out.push_back(kHex[c & 0xf]);
  }
  return out;
}

bool HexDecode(const std::string& s, std::string* out) {
  if (s.size() % 2 != 0) return false;
  auto val = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  out->clear();
  for (size_t i = 0; i < s.size(); i += 2) {
    const int hi = val(s[i]), lo = val(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out->push_back(static_cast<char>(hi * 16 + lo));
  }
  return true;
}

// Page token: hex("v1:<create_us>:<seq>:<filter fingerprint>") of the last job on the page.
std::string EncodePageToken(int64_t create_us, int64_t seq, const std::string& fingerprint) {
  return HexEncode("v1:" + std::to_string(create_us) + ":" + std::to_string(seq) + ":" + fingerprint);
}

Status DecodePageToken(const std::string& token, const std::string& fingerprint, int64_t* create_us,
                       int64_t* seq) {
  std::string raw;
  if (!HexDecode(token, &raw) || raw.rfind("v1:", 0) != 0) {
    return InvalidArgument("page_token", "not a token returned by ListJobs");
  }
  long long c = 0, s = 0;
  char fp[32] = {0};
  if (std::sscanf(raw.c_str() + 3, "%lld:%lld:%31s", &c, &s, fp) != 3) {
    return InvalidArgument("page_token", "not a token returned by ListJobs");
  }
  if (fingerprint != fp) {
    return InvalidArgument("page_token", "was issued for a different filter; start again without a token");
  }
  *create_us = c;
  *seq = s;
  return Status::Ok();
}

Status ValidateNewJob(const NewJob& job) {
  if (job.request_id.size() > 256) return InvalidArgument("request_id", "longer than 256 bytes");
  if (!IsHex64(job.cache_key)) return InvalidArgument("cache_key", "must be 64 lowercase hex characters (SHA-256)");
  if (job.spec.empty()) return InvalidArgument("spec", "must not be empty");
  if (job.spec.size() > kMaxSpecBytes) {
    return ResourceExhausted("spec: " + std::to_string(job.spec.size()) + " bytes exceeds the limit of " +
                             std::to_string(kMaxSpecBytes));
  }
  if (job.task_count < 1 || job.task_count > kMaxTasksPerJob) {
    return InvalidArgument("task_count", "must be in [1, " + std::to_string(kMaxTasksPerJob) + "], got " +
                                             std::to_string(job.task_count));
  }
  if (!job.finished_result_digest.empty() && !IsHex64(job.finished_result_digest))
    return InvalidArgument("finished_result_digest", "must be 64 lowercase hex characters (SHA-256)");
  if (job.labels.size() > 64) return InvalidArgument("labels", "more than 64 labels");
  for (const auto& [k, v] : job.labels) {
    if (k.empty() || k.size() > 63) return InvalidArgument("labels", "key '" + k + "' must be 1..63 bytes");
    if (v.size() > 255) return InvalidArgument("labels[" + k + "]", "value longer than 255 bytes");
  }
  return Status::Ok();
}

}  // namespace

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued: return "QUEUED";
    case JobState::kRunning: return "RUNNING";
    case JobState::kSucceeded: return "SUCCEEDED";
    case JobState::kFailed: return "FAILED";
    case JobState::kCancelled: return "CANCELLED";
  }
  return "UNKNOWN";
}

const char* TaskStateName(TaskState state) {
  switch (state) {
    case TaskState::kQueued: return "QUEUED";
    case TaskState::kRunning: return "RUNNING";
    case TaskState::kSucceeded: return "SUCCEEDED";
    case TaskState::kCancelled: return "CANCELLED";
  }
  return "UNKNOWN";
}

bool IsTerminal(JobState s) {
  return s == JobState::kSucceeded || s == JobState::kFailed || s == JobState::kCancelled;
}
bool IsTerminal(TaskState s) { return s == TaskState::kSucceeded || s == TaskState::kCancelled; }

std::string JobRecord::ToString() const {
  std::string s = "JobRecord{id=" + id + " request_id=" + request_id + " cache_key=" + cache_key +
                  " spec=" + std::to_string(spec.size()) + "B state=" + JobStateName(state) +
                  " priority=" + std::to_string(priority) + " created_us=" + std::to_string(create_time_us) +
                  " updated_us=" + std::to_string(update_time_us) + " tasks=" + std::to_string(tasks_done) + "/" +
                  std::to_string(task_count) + " result=" + result_digest + " error='" + error_message +
                  "' labels={";
  bool first = true;
  for (const auto& [k, v] : labels) {
    s += (first ? "" : ",") + k + "=" + v;
    first = false;
  }
  return s + "}}";
}

std::string JobStoreStats::ToString() const {
  std::string s = "JobStoreStats{";
  for (int i = 0; i < 5; ++i) s += std::string(JobStateName(static_cast<JobState>(i))) + "=" + std::to_string(jobs[i]) + " ";
  return s + "tasks_queued=" + std::to_string(tasks_queued) + " tasks_running=" + std::to_string(tasks_running) + "}";
}

std::string TaskRecord::ToString() const {
  return "TaskRecord{job=" + job_id + " index=" + std::to_string(index) + " state=" + TaskStateName(state) +
         " attempts=" + std::to_string(attempts) + " photons_done=" + std::to_string(photons_done) +
         " checkpoint=" + std::to_string(checkpoint.size()) + "B worker=" + worker +
         " updated_us=" + std::to_string(update_time_us) + "}";
}

struct SqliteJobStore::JobRow {
  int64_t seq = 0;
  JobState state = JobState::kQueued;
  int32_t task_count = 0;
  int32_t tasks_done = 0;
};

SqliteJobStore::SqliteJobStore(std::string path, std::unique_ptr<SqliteDb> db, SqliteJobStoreOptions options)
    : path_(std::move(path)), options_(std::move(options)), db_(std::move(db)) {}

SqliteJobStore::~SqliteJobStore() = default;

StatusOr<std::unique_ptr<SqliteJobStore>> SqliteJobStore::Open(const std::string& data_dir,
                                                               SqliteJobStoreOptions options) {
  if (data_dir.empty()) return InvalidArgument("data_dir", "must not be empty");
  std::error_code ec;
  std::filesystem::create_directories(data_dir, ec);
  if (ec) return FailedPrecondition("data_dir " + data_dir + ": cannot create: " + ec.message());
  if (!options.clock) options.clock = SystemNowUs;
  const std::string path = (std::filesystem::path(data_dir) / "jobs.sqlite").string();
  StatusOr<std::unique_ptr<SqliteDb>> db = SqliteDb::Open(path, options.sqlite);
  if (!db.ok()) return db.status();
  WEFT_RETURN_IF_ERROR((*db)->Migrate(kMigrations, options.clock()));
  StatusOr<int64_t> version = (*db)->SchemaVersion();
  if (!version.ok()) return version.status();
  spdlog::info("job store: opened {} (schema v{})", path, *version);
  return std::unique_ptr<SqliteJobStore>(new SqliteJobStore(path, std::move(*db), std::move(options)));
}

int64_t SqliteJobStore::Now() const { return options_.clock(); }

StatusOr<SqliteJobStore::JobRow> SqliteJobStore::LoadJobLocked(const std::string& job_id) {
  StatusOr<Stmt> q = db_->Prepare("SELECT seq, state, task_count, tasks_done FROM jobs WHERE id = ?");
  if (!q.ok()) return q.status();
  q->BindText(1, job_id);
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("job " + job_id + " not found");
  JobRow r;
  r.seq = q->ColumnInt(0);
  r.state = static_cast<JobState>(q->ColumnInt(1));
  r.task_count = static_cast<int32_t>(q->ColumnInt(2));
  r.tasks_done = static_cast<int32_t>(q->ColumnInt(3));
  return r;
}

StatusOr<JobRecord> SqliteJobStore::LoadJobRecordLocked(int64_t seq, bool include_spec) {
  std::string columns = kJobColumns;
  if (!include_spec) columns.replace(columns.find(", spec,"), 7, ", x'',");  // keep column positions
  StatusOr<Stmt> q = db_->Prepare("SELECT " + columns + " FROM jobs WHERE seq = ?");
  if (!q.ok()) return q.status();
  q->Bind(1, seq);
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("job #" + std::to_string(seq) + " not found");
  JobRecord job = ReadJobColumns(*q);
  StatusOr<Stmt> l = db_->Prepare("SELECT key, value FROM job_labels WHERE job_seq = ?");
  if (!l.ok()) return l.status();
  l->Bind(1, seq);
  for (;;) {
    StatusOr<bool> lr = l->Step();
    if (!lr.ok()) return lr.status();
    if (!*lr) break;
    job.labels[l->ColumnText(0)] = l->ColumnText(1);
  }
  return job;
}

StatusOr<TaskRecord> SqliteJobStore::LoadTaskLocked(int64_t seq, const std::string& job_id, int32_t index) {
  StatusOr<Stmt> q = db_->Prepare(
      "SELECT state, attempts, photons_done, checkpoint, worker, update_us FROM tasks WHERE job_seq = ? AND idx = ?");
  if (!q.ok()) return q.status();
  q->Bind(1, seq).Bind(2, index);
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return NotFound("task " + std::to_string(index) + " of job " + job_id + " not found");
  TaskRecord t;
  t.job_id = job_id;
  t.index = index;
  t.state = static_cast<TaskState>(q->ColumnInt(0));
  t.attempts = static_cast<int32_t>(q->ColumnInt(1));
  t.photons_done = q->ColumnInt(2);
  t.checkpoint = q->ColumnBlob(3);
  t.worker = q->ColumnText(4);
  t.update_time_us = q->ColumnInt(5);
  return t;
}

StatusOr<CreateJobResult> SqliteJobStore::CreateJob(const NewJob& job) {
  WEFT_RETURN_IF_ERROR(ValidateNewJob(job));
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  // Idempotency: a retried submit with the same request id returns the job it created.
  if (!job.request_id.empty()) {
    StatusOr<Stmt> q = db_->Prepare("SELECT seq, cache_key, spec FROM jobs WHERE request_id = ?");
    if (!q.ok()) return q.status();
    q->BindText(1, job.request_id);
    StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (*row) {
      const int64_t seq = q->ColumnInt(0);
      if (q->ColumnText(1) != job.cache_key || q->ColumnBlob(2) != job.spec) {
        return Status(StatusCode::kAlreadyExists,
                      "request_id: '" + job.request_id + "' was already used for a different job spec");
      }
      StatusOr<JobRecord> existing = LoadJobRecordLocked(seq);
      if (!existing.ok()) return existing.status();
      return CreateJobResult{std::move(*existing), false};
    }
  }
  const int64_t now = Now();
  StatusOr<Stmt> ins = db_->Prepare(
      "INSERT INTO jobs(id, request_id, cache_key, spec, state, priority, create_us, update_us, task_count, "
      "queued_tasks) VALUES(?,?,?,?,?,?,?,?,?,?)");
  if (!ins.ok()) return ins.status();
  const std::string id = NewJobId();
  ins->BindText(1, id);
  if (job.request_id.empty()) {
    ins->BindNull(2);
  } else {
    ins->BindText(2, job.request_id);
  }
  const bool finished = !job.finished_result_digest.empty();
  ins->BindText(3, job.cache_key).BindBlob(4, job.spec)
      .Bind(5, static_cast<int>(finished ? JobState::kSucceeded : JobState::kQueued));
  ins->Bind(6, job.priority).Bind(7, now).Bind(8, now).Bind(9, job.task_count)
      .Bind(10, finished ? 0 : job.task_count);
  WEFT_RETURN_IF_ERROR(ins->Run());
  StatusOr<Stmt> seq_q = db_->Prepare("SELECT last_insert_rowid()");
  if (!seq_q.ok()) return seq_q.status();
  StatusOr<bool> seq_row = seq_q->Step();
  if (!seq_row.ok()) return seq_row.status();
  const int64_t seq = seq_q->ColumnInt(0);

  for (const auto& [k, v] : job.labels) {
    StatusOr<Stmt> l = db_->Prepare("INSERT INTO job_labels(job_seq, key, value) VALUES(?,?,?)");
    if (!l.ok()) return l.status();
    l->Bind(1, seq).BindText(2, k).BindText(3, v);
    WEFT_RETURN_IF_ERROR(l->Run());
  }
  if (finished) {
    StatusOr<Stmt> f = db_->Prepare("UPDATE jobs SET result_digest = ?, tasks_done = task_count WHERE seq = ?");
    if (!f.ok()) return f.status();
    f->BindText(1, job.finished_result_digest).Bind(2, seq);
    WEFT_RETURN_IF_ERROR(f->Run());
  }
  StatusOr<Stmt> t = db_->Prepare(finished ? "INSERT INTO tasks(job_seq, idx, state, update_us) VALUES(?,?,2,?)"
                                           : "INSERT INTO tasks(job_seq, idx, state, update_us) VALUES(?,?,0,?)");
  if (!t.ok()) return t.status();
  for (int32_t i = 0; i < job.task_count; ++i) {
    t->Reset();
    t->Bind(1, seq).Bind(2, i).Bind(3, now);
    WEFT_RETURN_IF_ERROR(t->Run());
  }
  StatusOr<JobRecord> created = LoadJobRecordLocked(seq);
  if (!created.ok()) return created.status();
  WEFT_RETURN_IF_ERROR(txn.Commit());
  return CreateJobResult{std::move(*created), true};
}

StatusOr<JobRecord> SqliteJobStore::GetJob(const std::string& job_id) {
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<JobRow> row = LoadJobLocked(job_id);
  if (!row.ok()) return row.status();
  return LoadJobRecordLocked(row->seq);
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::FindActiveJobByCacheKey(const std::string& cache_key) {
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<Stmt> q = db_->Prepare(
      "SELECT seq FROM jobs WHERE cache_key = ? AND state IN (0, 1) ORDER BY create_us, seq LIMIT 1");
  if (!q.ok()) return q.status();
  q->BindText(1, cache_key);
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return std::optional<JobRecord>();
  StatusOr<JobRecord> job = LoadJobRecordLocked(q->ColumnInt(0));
  if (!job.ok()) return job.status();
  return std::optional<JobRecord>(std::move(*job));
}

StatusOr<ListJobsPage> SqliteJobStore::ListJobs(const ListJobsQuery& query) {
  int32_t page_size = query.page_size == 0 ? 50 : query.page_size;
  if (page_size < 1 || page_size > 1000) {
    return InvalidArgument("page_size", "must be in [1, 1000] (0 = 50), got " + std::to_string(query.page_size));
  }
  if (query.label_value && !query.label_key) {
    return InvalidArgument("label_value", "needs label_key");
  }
  const std::string fingerprint = FilterFingerprint(query);
  int64_t after_create = 0, after_seq = 0;
  const bool paged = !query.page_token.empty();
  if (paged) WEFT_RETURN_IF_ERROR(DecodePageToken(query.page_token, fingerprint, &after_create, &after_seq));

  std::string sql = "SELECT j.seq, j.create_us FROM jobs j";
  if (query.label_key) sql += " JOIN job_labels l ON l.job_seq = j.seq AND l.key = ?";
  if (query.label_value) sql += " AND l.value = ?";
  sql += " WHERE 1";
  if (query.state) sql += " AND j.state = ?";
  if (paged) sql += " AND (j.create_us < ? OR (j.create_us = ? AND j.seq < ?))";
  sql += " ORDER BY j.create_us DESC, j.seq DESC LIMIT ?";

  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<Stmt> q = db_->Prepare(sql);
  if (!q.ok()) return q.status();
  int p = 1;
  if (query.label_key) q->BindText(p++, *query.label_key);
  if (query.label_value) q->BindText(p++, *query.label_value);
  if (query.state) q->Bind(p++, static_cast<int>(*query.state));
  if (paged) {
    q->Bind(p, after_create).Bind(p + 1, after_create).Bind(p + 2, after_seq);
    p += 3;
  }
  q->Bind(p++, page_size + 1);  // one extra row tells whether another page exists

  std::vector<std::pair<int64_t, int64_t>> rows;
  for (;;) {
    StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    rows.emplace_back(q->ColumnInt(0), q->ColumnInt(1));
  }
  ListJobsPage page;
  const bool more = static_cast<int32_t>(rows.size()) > page_size;
  if (more) rows.resize(page_size);
  for (const auto& [seq, create] : rows) {
    StatusOr<JobRecord> job = LoadJobRecordLocked(seq, query.include_spec);
    if (!job.ok()) return job.status();
    page.jobs.push_back(std::move(*job));
  }
  if (more) page.next_page_token = EncodePageToken(rows.back().second, rows.back().first, fingerprint);
  return page;
}

StatusOr<JobRecord> SqliteJobStore::TerminateLocked(const std::string& job_id, JobState state,
                                                    const std::string& message) {
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<JobRow> row = LoadJobLocked(job_id);
  if (!row.ok()) return row.status();
  if (!IsTerminal(row->state)) {
    const int64_t now = Now();
    StatusOr<Stmt> u = db_->Prepare("UPDATE jobs SET state = ?, error = ?, update_us = ?, queued_tasks = 0 WHERE seq = ?");
    if (!u.ok()) return u.status();
    u->Bind(1, static_cast<int>(state)).BindText(2, message).Bind(3, now).Bind(4, row->seq);
    WEFT_RETURN_IF_ERROR(u->Run());
    StatusOr<Stmt> t = db_->Prepare("UPDATE tasks SET state = 3, update_us = ? WHERE job_seq = ? AND state IN (0, 1)");
    if (!t.ok()) return t.status();
    t->Bind(1, now).Bind(2, row->seq);
    WEFT_RETURN_IF_ERROR(t->Run());
  }
  StatusOr<JobRecord> job = LoadJobRecordLocked(row->seq);
  if (!job.ok()) return job.status();
  WEFT_RETURN_IF_ERROR(txn.Commit());
  return job;
}

StatusOr<JobRecord> SqliteJobStore::CancelJob(const std::string& job_id, const std::string& reason) {
  std::lock_guard<std::mutex> lock(mu_);
  return TerminateLocked(job_id, JobState::kCancelled, reason);
}

StatusOr<JobRecord> SqliteJobStore::FailJob(const std::string& job_id, const std::string& error) {
  std::lock_guard<std::mutex> lock(mu_);
  return TerminateLocked(job_id, JobState::kFailed, error);
}

StatusOr<std::optional<ClaimedTask>> SqliteJobStore::ClaimNextTask(const std::string& worker) {
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  // The partial index jobs_claimable serves this ORDER BY directly.
  StatusOr<Stmt> jq = db_->Prepare(
      "SELECT seq, id FROM jobs WHERE queued_tasks > 0 AND state IN (0, 1) "
      "ORDER BY priority DESC, create_us, seq LIMIT 1");
  if (!jq.ok()) return jq.status();
  StatusOr<bool> jrow = jq->Step();
  if (!jrow.ok()) return jrow.status();
  if (!*jrow) return std::optional<ClaimedTask>();
  const int64_t seq = jq->ColumnInt(0);
  const std::string job_id = jq->ColumnText(1);

  StatusOr<Stmt> tq = db_->Prepare("SELECT MIN(idx) FROM tasks WHERE job_seq = ? AND state = 0");
  if (!tq.ok()) return tq.status();
  tq->Bind(1, seq);
  StatusOr<bool> trow = tq->Step();
  if (!trow.ok()) return trow.status();
  if (!*trow || tq->ColumnIsNull(0)) {
    return Internal("job " + job_id + " counts queued tasks but has none");
  }
  const int32_t index = static_cast<int32_t>(tq->ColumnInt(0));

  const int64_t now = Now();
  StatusOr<Stmt> ut = db_->Prepare(
      "UPDATE tasks SET state = 1, attempts = attempts + 1, worker = ?, update_us = ? WHERE job_seq = ? AND idx = ?");
  if (!ut.ok()) return ut.status();
  ut->BindText(1, worker).Bind(2, now).Bind(3, seq).Bind(4, index);
  WEFT_RETURN_IF_ERROR(ut->Run());
  StatusOr<Stmt> uj = db_->Prepare(
      "UPDATE jobs SET state = 1, queued_tasks = queued_tasks - 1, update_us = ? WHERE seq = ?");
  if (!uj.ok()) return uj.status();
  uj->Bind(1, now).Bind(2, seq);
  WEFT_RETURN_IF_ERROR(uj->Run());

  ClaimedTask claimed;
  StatusOr<TaskRecord> task = LoadTaskLocked(seq, job_id, index);
  if (!task.ok()) return task.status();
  StatusOr<JobRecord> job = LoadJobRecordLocked(seq);
  if (!job.ok()) return job.status();
  WEFT_RETURN_IF_ERROR(txn.Commit());
  claimed.task = std::move(*task);
  claimed.job = std::move(*job);
  return std::optional<ClaimedTask>(std::move(claimed));
}

StatusOr<int64_t> SqliteJobStore::CheckLeaseLocked(const TaskLease& lease, int64_t photons_done) {
  StatusOr<JobRow> job = LoadJobLocked(lease.job_id);
  if (!job.ok()) return job.status();
  if (job->state == JobState::kCancelled) return Cancelled("job " + lease.job_id + " was cancelled");
  if (IsTerminal(job->state)) {
    return FailedPrecondition("job " + lease.job_id + " is already " + JobStateName(job->state));
  }
  StatusOr<TaskRecord> task = LoadTaskLocked(job->seq, lease.job_id, lease.index);
  if (!task.ok()) return task.status();
  if (task->attempts != lease.attempt) {
    return FailedPrecondition("task " + std::to_string(lease.index) + " of job " + lease.job_id +
                              " was claimed again (attempt " + std::to_string(task->attempts) + ", this lease " +
                              std::to_string(lease.attempt) + ")");
  }
  if (task->state != TaskState::kRunning) {
    return FailedPrecondition("task " + std::to_string(lease.index) + " of job " + lease.job_id + " is " +
                              TaskStateName(task->state) + ", not RUNNING");
  }
  if (photons_done < task->photons_done) {
    return InvalidArgument("photons_done", "decreased from " + std::to_string(task->photons_done) + " to " +
                                               std::to_string(photons_done));
  }
  return job->seq;
}

Status SqliteJobStore::SaveCheckpoint(const TaskLease& lease, const std::string& checkpoint, int64_t photons_done) {
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<int64_t> seq = CheckLeaseLocked(lease, photons_done);
  if (!seq.ok()) return seq.status();
  StatusOr<Stmt> u = db_->Prepare(
      "UPDATE tasks SET checkpoint = ?, photons_done = ?, update_us = ? WHERE job_seq = ? AND idx = ?");
  if (!u.ok()) return u.status();
  u->BindBlob(1, checkpoint).Bind(2, photons_done).Bind(3, Now()).Bind(4, *seq).Bind(5, lease.index);
  WEFT_RETURN_IF_ERROR(u->Run());
  return txn.Commit();
}

StatusOr<int32_t> SqliteJobStore::CompleteTask(const TaskLease& lease, const std::string& final_tally,
                                               int64_t photons_done) {
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<int64_t> seq = CheckLeaseLocked(lease, photons_done);
  if (!seq.ok()) return seq.status();
  const int64_t now = Now();
  StatusOr<Stmt> u = db_->Prepare(
      "UPDATE tasks SET state = 2, checkpoint = ?, photons_done = ?, update_us = ? WHERE job_seq = ? AND idx = ?");
  if (!u.ok()) return u.status();
  u->BindBlob(1, final_tally).Bind(2, photons_done).Bind(3, now).Bind(4, *seq).Bind(5, lease.index);
  WEFT_RETURN_IF_ERROR(u->Run());
  StatusOr<Stmt> uj = db_->Prepare("UPDATE jobs SET tasks_done = tasks_done + 1, update_us = ? WHERE seq = ?");
  if (!uj.ok()) return uj.status();
  uj->Bind(1, now).Bind(2, *seq);
  WEFT_RETURN_IF_ERROR(uj->Run());
  StatusOr<JobRow> job = LoadJobLocked(lease.job_id);
  if (!job.ok()) return job.status();
  WEFT_RETURN_IF_ERROR(txn.Commit());
  return job->tasks_done;
}

Status SqliteJobStore::RequeueTask(const TaskLease& lease, const std::string& checkpoint, int64_t photons_done) {
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<int64_t> seq = CheckLeaseLocked(lease, photons_done);
  if (!seq.ok()) return seq.status();
  const int64_t now = Now();
  StatusOr<Stmt> u = db_->Prepare(
      "UPDATE tasks SET state = 0, checkpoint = ?, photons_done = ?, update_us = ? WHERE job_seq = ? AND idx = ?");
  if (!u.ok()) return u.status();
  u->BindBlob(1, checkpoint).Bind(2, photons_done).Bind(3, now).Bind(4, *seq).Bind(5, lease.index);
  WEFT_RETURN_IF_ERROR(u->Run());
  StatusOr<Stmt> uj = db_->Prepare("UPDATE jobs SET queued_tasks = queued_tasks + 1, update_us = ? WHERE seq = ?");
  if (!uj.ok()) return uj.status();
  uj->Bind(1, now).Bind(2, *seq);
  WEFT_RETURN_IF_ERROR(uj->Run());
  return txn.Commit();
}

StatusOr<JobRecord> SqliteJobStore::FinishJob(const std::string& job_id, const std::string& result_digest) {
  if (!IsHex64(result_digest)) return InvalidArgument("result_digest", "must be 64 lowercase hex characters");
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<JobRow> row = LoadJobLocked(job_id);
  if (!row.ok()) return row.status();
  if (row->state == JobState::kCancelled) return Cancelled("job " + job_id + " was cancelled");
  if (IsTerminal(row->state)) return FailedPrecondition("job " + job_id + " is already " + JobStateName(row->state));
  if (row->tasks_done != row->task_count) {
    return FailedPrecondition("job " + job_id + " has " + std::to_string(row->task_count - row->tasks_done) +
                              " of " + std::to_string(row->task_count) + " tasks not done");
  }
  StatusOr<Stmt> u = db_->Prepare("UPDATE jobs SET state = 2, result_digest = ?, update_us = ? WHERE seq = ?");
  if (!u.ok()) return u.status();
  u->BindText(1, result_digest).Bind(2, Now()).Bind(3, row->seq);
  WEFT_RETURN_IF_ERROR(u->Run());
  StatusOr<JobRecord> job = LoadJobRecordLocked(row->seq);
  if (!job.ok()) return job.status();
  WEFT_RETURN_IF_ERROR(txn.Commit());
  return job;
}

StatusOr<TaskRecord> SqliteJobStore::GetTask(const std::string& job_id, int32_t index) {
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<JobRow> row = LoadJobLocked(job_id);
  if (!row.ok()) return row.status();
  return LoadTaskLocked(row->seq, job_id, index);
}

StatusOr<std::vector<TaskRecord>> SqliteJobStore::ListTasks(const std::string& job_id) {
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<JobRow> row = LoadJobLocked(job_id);
  if (!row.ok()) return row.status();
  StatusOr<Stmt> q = db_->Prepare(
      "SELECT idx, state, attempts, photons_done, checkpoint, worker, update_us FROM tasks WHERE job_seq = ? "
      "ORDER BY idx");
  if (!q.ok()) return q.status();
  q->Bind(1, row->seq);
  std::vector<TaskRecord> tasks;
  for (;;) {
    StatusOr<bool> r = q->Step();
    if (!r.ok()) return r.status();
    if (!*r) break;
    TaskRecord t;
    t.job_id = job_id;
    t.index = static_cast<int32_t>(q->ColumnInt(0));
    t.state = static_cast<TaskState>(q->ColumnInt(1));
    t.attempts = static_cast<int32_t>(q->ColumnInt(2));
    t.photons_done = q->ColumnInt(3);
    t.checkpoint = q->ColumnBlob(4);
    t.worker = q->ColumnText(5);
    t.update_time_us = q->ColumnInt(6);
    tasks.push_back(std::move(t));
  }
  return tasks;
}

StatusOr<int64_t> SqliteJobStore::RequeueRunning() {
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  const int64_t now = Now();
  StatusOr<Stmt> u = db_->Prepare("UPDATE tasks SET state = 0, update_us = ? WHERE state = 1");
  if (!u.ok()) return u.status();
  u->Bind(1, now);
  WEFT_RETURN_IF_ERROR(u->Run());
  const int64_t requeued = db_->Changes();
  // Recount rather than adjust: the count is then right whatever state the crash left.
  WEFT_RETURN_IF_ERROR(db_->Exec(
      "UPDATE jobs SET queued_tasks = (SELECT COUNT(*) FROM tasks t WHERE t.job_seq = jobs.seq AND t.state = 0) "
      "WHERE state IN (0, 1)"));
  WEFT_RETURN_IF_ERROR(txn.Commit());
  if (requeued > 0) spdlog::info("job store: requeued {} task(s) left RUNNING by a previous process", requeued);
  return requeued;
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::ListJobsReadyToFinish() {
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<Stmt> q = db_->Prepare(
      "SELECT seq FROM jobs WHERE state IN (0, 1) AND tasks_done = task_count ORDER BY create_us, seq");
  if (!q.ok()) return q.status();
  std::vector<int64_t> seqs;
  for (;;) {
    StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    seqs.push_back(q->ColumnInt(0));
  }
  std::vector<JobRecord> jobs;
  for (int64_t seq : seqs) {
    StatusOr<JobRecord> job = LoadJobRecordLocked(seq);
    if (!job.ok()) return job.status();
    jobs.push_back(std::move(*job));
  }
  return jobs;
}

StatusOr<JobStoreStats> SqliteJobStore::Stats() {
  std::lock_guard<std::mutex> lock(mu_);
  JobStoreStats st;
  StatusOr<Stmt> q = db_->Prepare("SELECT state, COUNT(*) FROM jobs GROUP BY state");
  if (!q.ok()) return q.status();
  for (;;) {
    StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    const int64_t state = q->ColumnInt(0);
    if (state >= 0 && state < 5) st.jobs[state] = q->ColumnInt(1);
  }
  StatusOr<Stmt> t = db_->Prepare(
      "SELECT COALESCE(SUM(queued_tasks), 0) FROM jobs WHERE state IN (0, 1)");
  if (!t.ok()) return t.status();
  StatusOr<bool> trow = t->Step();
  if (!trow.ok()) return trow.status();
  st.tasks_queued = t->ColumnInt(0);
  StatusOr<Stmt> r = db_->Prepare("SELECT COUNT(*) FROM tasks WHERE state = 1");
  if (!r.ok()) return r.status();
  StatusOr<bool> rrow = r->Step();
  if (!rrow.ok()) return rrow.status();
  st.tasks_running = r->ColumnInt(0);
  return st;
}

StatusOr<int64_t> SqliteJobStore::DeleteFinishedJobs(int64_t before_us) {
  std::lock_guard<std::mutex> lock(mu_);
  Transaction txn(*db_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<Stmt> d = db_->Prepare("DELETE FROM jobs WHERE state IN (2, 3, 4) AND update_us < ?");
  if (!d.ok()) return d.status();
  d->Bind(1, before_us);
  WEFT_RETURN_IF_ERROR(d->Run());  // tasks and labels go with ON DELETE CASCADE
  const int64_t deleted = db_->Changes();
  WEFT_RETURN_IF_ERROR(txn.Commit());
  if (deleted > 0) spdlog::info("job store: deleted {} finished job(s) last updated before {} us", deleted, before_us);
  return deleted;
}

}  // namespace weft::server
