// SqliteJobStore: the JobStore of a single weftd, in one SQLite database (WAL mode) at
// <data_dir>/jobs.sqlite. See job_store.h for the contract; this header adds what is specific.
//
// - Durability: synchronous=FULL by default (a committed call survives power loss); the schema is
//   versioned in schema_migrations and migrated forward on Open (never backwards).
// - Concurrency: one connection per object, guarded by a mutex, so calls on one object are
//   serialised. Several objects or processes may open the same directory: mutations use
//   BEGIN IMMEDIATE, so ClaimNextTask stays atomic across connections, and a writer waits up to
//   busy_timeout_ms for another's transaction (then Unavailable).
// - Crash: the object may be destroyed or the process killed at any point; Open + RequeueRunning
//   recover every committed change (tests/server/job_store_test.cpp kills a child process).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "server/store/job_store.h"
#include "server/store/sqlite_db.h"

namespace weft::server {

struct SqliteJobStoreOptions {
  SqliteOptions sqlite;  // durable=true, busy_timeout_ms=5000
  // Microseconds since the Unix epoch; defaults to the system clock. Tests inject a fake clock.
  std::function<int64_t()> clock;
};

class SqliteJobStore final : public JobStore {
 public:
  // Creates data_dir if needed and opens or creates data_dir/jobs.sqlite.
  static StatusOr<std::unique_ptr<SqliteJobStore>> Open(const std::string& data_dir,
                                                         SqliteJobStoreOptions options = {});
  ~SqliteJobStore() override;

  StatusOr<CreateJobResult> CreateJob(const NewJob& job) override;
  StatusOr<JobRecord> GetJob(const std::string& job_id) override;
  StatusOr<std::optional<JobRecord>> FindActiveJobByCacheKey(const std::string& cache_key) override;
  StatusOr<ListJobsPage> ListJobs(const ListJobsQuery& query) override;
  StatusOr<JobRecord> CancelJob(const std::string& job_id, const std::string& reason) override;
  StatusOr<std::optional<ClaimedTask>> ClaimNextTask(const std::string& worker) override;
  Status SaveCheckpoint(const TaskLease& lease, const std::string& checkpoint, int64_t photons_done) override;
  StatusOr<int32_t> CompleteTask(const TaskLease& lease, const std::string& final_tally,
                                 int64_t photons_done) override;
  Status RequeueTask(const TaskLease& lease, const std::string& checkpoint, int64_t photons_done) override;
  StatusOr<JobRecord> FinishJob(const std::string& job_id, const std::string& result_digest) override;
  StatusOr<JobRecord> FailJob(const std::string& job_id, const std::string& error) override;
  StatusOr<TaskRecord> GetTask(const std::string& job_id, int32_t index) override;
  StatusOr<std::vector<TaskRecord>> ListTasks(const std::string& job_id) override;
  StatusOr<int64_t> RequeueRunning() override;
  StatusOr<std::vector<JobRecord>> ListJobsReadyToFinish() override;
  StatusOr<JobStoreStats> Stats() override;
  StatusOr<int64_t> DeleteFinishedJobs(int64_t before_us) override;

  // The database file's path.
  const std::string& path() const { return path_; }

 private:
  SqliteJobStore(std::string path, std::unique_ptr<SqliteDb> db, SqliteJobStoreOptions options);

  struct JobRow;
  int64_t Now() const;
  StatusOr<JobRow> LoadJobLocked(const std::string& job_id);
  StatusOr<JobRecord> LoadJobRecordLocked(int64_t seq, bool include_spec = true);
  StatusOr<TaskRecord> LoadTaskLocked(int64_t seq, const std::string& job_id, int32_t index);
  // Checks the job is live and the lease current; returns the job's seq.
  StatusOr<int64_t> CheckLeaseLocked(const TaskLease& lease, int64_t photons_done);
  StatusOr<JobRecord> TerminateLocked(const std::string& job_id, JobState state, const std::string& message);

  const std::string path_;
  const SqliteJobStoreOptions options_;
  std::mutex mu_;
  std::unique_ptr<SqliteDb> db_;  // guarded by mu_
};

}  // namespace weft::server
