// JobStore: the durable state of weftd (jobs, their tasks, and task checkpoints), as an interface
// so that the SQLite store used by one server and a PostgreSQL store shared by many servers can
// implement the same contract (docs/service-storage.md).
//
// Model. A job is one submitted JobSpec. It is split into tasks 0..task_count-1 (incident
// directions x photon batches), each claimed by one worker at a time. A worker saves checkpoints
// (an opaque blob of partial tallies plus the photons done) as it goes and completes the task with
// its final tally. When every task is done the server assembles the result, stores it in the
// BlobStore, and calls FinishJob with its digest.
//
// Job states:  QUEUED -> RUNNING -> SUCCEEDED | FAILED | CANCELLED  (QUEUED -> CANCELLED too).
// Task states: QUEUED -> RUNNING -> SUCCEEDED, RUNNING -> QUEUED (RequeueTask, RequeueRunning),
//              any non-terminal -> CANCELLED (job cancelled or failed).
// Terminal states never change again.
//
// Priority: a larger `priority` runs sooner. ClaimNextTask orders by job priority (descending),
// then job age (older first: creation time, then submission order), then task index.
//
// Times are microseconds since the Unix epoch (UTC), from the store's clock.
//
// Durability: every mutating call is one transaction. When it returns OK its effect survives a
// crash of the process (and, with SqliteJobStore's default options, loss of power). A crash mid-call
// leaves either all or none of it. After a crash, tasks that were RUNNING are still RUNNING in
// the store; the server calls RequeueRunning() once at start-up, before any worker claims, which
// puts them back to QUEUED with their last saved checkpoint and photons_done intact. A crash
// between a job's last CompleteTask and its FinishJob leaves a job with every task SUCCEEDED but
// not finished; ListJobsReadyToFinish() finds those so the server can assemble their results.
//
// Errors (weft::Status): unknown job/task -> NotFound; an illegal transition (checkpointing a task
// that is not RUNNING, finishing a job with tasks left) -> FailedPrecondition; an operation on a
// job that was cancelled meanwhile -> Cancelled (a worker that gets it stops and discards its
// work); invalid arguments -> InvalidArgument naming the field; a reused request id with a
// different spec -> AlreadyExists; storage busy or I/O failure -> Unavailable (retry); corrupt
// storage -> DataLoss.
//
// Thread safety: every method may be called from any thread concurrently. Implementations make
// ClaimNextTask atomic: a task is handed to exactly one caller even when several processes share
// the store.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft::server {

enum class JobState { kQueued = 0, kRunning = 1, kSucceeded = 2, kFailed = 3, kCancelled = 4 };
enum class TaskState { kQueued = 0, kRunning = 1, kSucceeded = 2, kCancelled = 3 };

const char* JobStateName(JobState state);    // "QUEUED", ...
const char* TaskStateName(TaskState state);
bool IsTerminal(JobState state);
bool IsTerminal(TaskState state);

struct JobRecord {
  std::string id;           // "jobs/" + 32 lowercase hex characters, assigned by the store
  std::string request_id;   // client-chosen idempotency key; empty = none
  std::string cache_key;    // 64 lowercase hex (SHA-256 of the canonical spec)
  std::string spec;         // opaque serialised JobSpec, returned byte for byte
  JobState state = JobState::kQueued;
  int32_t priority = 0;     // larger runs sooner
  int64_t create_time_us = 0;
  int64_t update_time_us = 0;
  std::string error_message;  // set when FAILED (or a reason when CANCELLED)
  std::map<std::string, std::string> labels;
  std::string result_digest;  // hex SHA-256 of the result blob, set when SUCCEEDED
  int32_t task_count = 0;
  int32_t tasks_done = 0;     // tasks in SUCCEEDED state

  std::string ToString() const;  // every field except spec bytes (its size instead)
};

struct TaskRecord {
  std::string job_id;
  int32_t index = 0;
  TaskState state = TaskState::kQueued;
  int32_t attempts = 0;       // times claimed (a task resumed after a crash is claimed again)
  int64_t photons_done = 0;   // as of the last checkpoint or completion
  std::string checkpoint;     // opaque partial tallies (the final tally once SUCCEEDED); may be empty
  std::string worker;         // who claimed it last
  int64_t update_time_us = 0;

  std::string ToString() const;  // checkpoint as its size
};

struct NewJob {
  std::string request_id;   // optional; at most 256 bytes
  std::string cache_key;    // required: 64 lowercase hex
  std::string spec;         // required: non-empty
  int32_t priority = 0;
  std::map<std::string, std::string> labels;  // <= 64; key 1..63 bytes, value <= 255 bytes
  int32_t task_count = 1;   // 1 .. kMaxTasksPerJob
  // Non-empty (64 lowercase hex): the job is created already SUCCEEDED with this result_digest and
  // every task SUCCEEDED with an empty tally (a result served from the cache: nothing to run).
  std::string finished_result_digest;
};

inline constexpr int32_t kMaxTasksPerJob = 1 << 20;
inline constexpr size_t kMaxSpecBytes = 16u << 20;  // larger specs: ResourceExhausted

// Names one claim of a task. `attempt` is TaskRecord::attempts as returned by ClaimNextTask; calls
// with an older attempt (a worker that lost its claim, e.g. after RequeueRunning) get
// FailedPrecondition, so a stale worker can never overwrite a newer claim's checkpoint.
struct TaskLease {
  std::string job_id;
  int32_t index = 0;
  int32_t attempt = 0;
};

struct CreateJobResult {
  JobRecord job;
  bool created = false;  // false: request_id was seen before and `job` is that earlier job
};

// A task handed to a worker, with its job (spec included) so that the worker needs no second call.
struct ClaimedTask {
  TaskRecord task;
  JobRecord job;
  TaskLease lease() const { return TaskLease{task.job_id, task.index, task.attempts}; }
};

struct ListJobsQuery {
  std::optional<JobState> state;        // only jobs in this state
  std::optional<std::string> label_key;  // only jobs with this label ...
  std::optional<std::string> label_value;  // ... and, if set, this value (needs label_key)
  int32_t page_size = 50;               // 1..1000; 0 means the default, 50
  std::string page_token;               // empty for the first page; else next_page_token as returned
  bool include_spec = true;             // false: JobRecord::spec left empty (cheaper listings)
};

struct JobStoreStats {
  int64_t jobs[5] = {0, 0, 0, 0, 0};  // by JobState value: queued, running, succeeded, failed, cancelled
  int64_t tasks_queued = 0;           // QUEUED tasks of QUEUED/RUNNING jobs (the queue length)
  int64_t tasks_running = 0;
  int64_t jobs_in(JobState s) const { return jobs[static_cast<int>(s)]; }
  std::string ToString() const;
};

struct ListJobsPage {
  std::vector<JobRecord> jobs;  // newest first (creation time, then submission order, descending)
  std::string next_page_token;  // empty when this is the last page
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Creates a job and its task_count QUEUED tasks atomically. If request_id is non-empty and a job
  // with it exists, returns that job with created=false (whatever its state), provided cache_key and
  // spec match; else AlreadyExists naming request_id.
  virtual StatusOr<CreateJobResult> CreateJob(const NewJob& job) = 0;

  virtual StatusOr<JobRecord> GetJob(const std::string& job_id) = 0;
  // The oldest QUEUED or RUNNING job with this cache key, if any (to join an identical job).
  virtual StatusOr<std::optional<JobRecord>> FindActiveJobByCacheKey(const std::string& cache_key) = 0;
  virtual StatusOr<ListJobsPage> ListJobs(const ListJobsQuery& query) = 0;

  // Cancels a job: the job becomes CANCELLED and its non-terminal tasks CANCELLED, with `reason`
  // stored as error_message. Cancelling a job that is already terminal changes nothing and returns
  // it as it is (AIP-151: cancel is best effort).
  virtual StatusOr<JobRecord> CancelJob(const std::string& job_id, const std::string& reason) = 0;

  // Atomically picks the next QUEUED task of a QUEUED or RUNNING job (order: see top), marks it
  // RUNNING with attempts+1 and worker=`worker`, and marks its job RUNNING. nullopt if none.
  virtual StatusOr<std::optional<ClaimedTask>> ClaimNextTask(const std::string& worker) = 0;

  // Replaces the task's checkpoint. REQUIRES the lease current and the task RUNNING (else
  // FailedPrecondition, or Cancelled if its job was cancelled). photons_done must not decrease
  // (InvalidArgument). The same REQUIRES hold for CompleteTask and RequeueTask.
  virtual Status SaveCheckpoint(const TaskLease& lease, const std::string& checkpoint, int64_t photons_done) = 0;

  // Marks a RUNNING task SUCCEEDED with its final tally (stored in `checkpoint`). Returns the job's
  // tasks_done after this call; the caller that sees tasks_done == task_count assembles the result.
  virtual StatusOr<int32_t> CompleteTask(const TaskLease& lease, const std::string& final_tally,
                                         int64_t photons_done) = 0;

  // Puts a RUNNING task back to QUEUED, saving the given checkpoint (graceful shutdown: the task
  // stopped early and will resume from it).
  virtual Status RequeueTask(const TaskLease& lease, const std::string& checkpoint, int64_t photons_done) = 0;

  // REQUIRES every task SUCCEEDED (else FailedPrecondition; Cancelled if the job was cancelled).
  // The job becomes SUCCEEDED with result_digest (64 lowercase hex).
  virtual StatusOr<JobRecord> FinishJob(const std::string& job_id, const std::string& result_digest) = 0;
  // The job becomes FAILED with `error` and its non-terminal tasks CANCELLED. A job that is
  // already terminal is returned unchanged.
  virtual StatusOr<JobRecord> FailJob(const std::string& job_id, const std::string& error) = 0;

  virtual StatusOr<TaskRecord> GetTask(const std::string& job_id, int32_t index) = 0;
  virtual StatusOr<std::vector<TaskRecord>> ListTasks(const std::string& job_id) = 0;

  // Start-up recovery: every RUNNING task goes back to QUEUED, checkpoints kept. Returns how many.
  // Call once before any worker claims (a task RUNNING at that moment is from a dead process).
  virtual StatusOr<int64_t> RequeueRunning() = 0;

  // QUEUED/RUNNING jobs whose tasks are all SUCCEEDED (awaiting FinishJob), oldest first.
  virtual StatusOr<std::vector<JobRecord>> ListJobsReadyToFinish() = 0;

  // Counts for health, metrics and admission limits (queue length -> RESOURCE_EXHAUSTED).
  virtual StatusOr<JobStoreStats> Stats() = 0;

  // Retention: deletes terminal jobs last updated before `before_us`, with their tasks, labels and
  // checkpoints; their request ids become free again. Returns how many jobs were deleted. Result
  // blobs are not touched (they live in the BlobStore, under its own eviction).
  virtual StatusOr<int64_t> DeleteFinishedJobs(int64_t before_us) = 0;
};

}  // namespace weft::server
