// JobManager: the transport-free heart of weftd. It owns the durable job store, the result cache
// and blob store, the worker pool and the JobRunner, and implements every RPC's behaviour in terms
// of weft::v1 messages and weft::Status; the gRPC service (weft_service.h) only maps them.
//
// Flow of a submit (docs/server.md): validate and prepare the spec (JobRunner::Prepare) -> cache
// key -> (1) an identical job QUEUED or RUNNING is joined (returned as it is); (2) a verified cached
// result creates a job SUCCEEDED at once (cache_hit, no photons traced); (3) else a QUEUED job of
// task_count tasks is created in the JobStore. A dispatcher thread claims tasks from the store
// (priority order: larger priority first, then older jobs, then task index) and feeds the pool;
// a worker runs the task, stores its tally as the task's final checkpoint, and the worker that
// completes the last task merges the tallies in task order, stores EXR + summary + manifest
// content-addressed, records the cache entry and finishes the job.
//
// Durability: the JobStore is the truth. After a crash, Open() requeues the tasks that were
// running (their work since the last completed task is lost: at most one task per worker) and
// finishes jobs whose tasks were all done. Completed tasks are never rerun, so a resumed job's
// result is bit-identical to an uninterrupted run.
//
// Thread safety: every public method may be called concurrently from any thread. mu_ guards the
// in-memory maps; submit_mu_ serialises submits (so two identical submits never both start a job).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/base/status.h"
#include "server/cache/local_blob_store.h"
#include "server/cache/result_cache.h"
#include "server/pool/task_pool.h"
#include "server/runner/job_runner.h"
#include "server/store/job_store.h"
#include "weft/v1/server_internal.pb.h"
#include "weft/v1/service.pb.h"

namespace weft::server {

struct ManagerOptions {
  std::string data_dir;                  // required; created if missing
  int workers = 0;                       // worker threads; 0 = all cores
  int64_t cache_max_bytes = 0;           // cap of the result blobs, bytes; 0 = unlimited
  uint64_t max_photons_per_job = 10'000'000'000ull;  // larger budgets: RESOURCE_EXHAUSTED
  int64_t max_queued_jobs = 10000;       // QUEUED + RUNNING jobs; more: RESOURCE_EXHAUSTED
  RunnerOptions runner;                  // photons per task
  double checkpoint_interval_s = 2.0;    // in-task checkpoints of running thread tasks
  std::string worker_name = "weftd";     // recorded on claimed tasks
};

class JobManager {
 public:
  // Opens (or creates) the data directory, recovers after a crash, starts the workers.
  static StatusOr<std::unique_ptr<JobManager>> Open(ManagerOptions options);
  ~JobManager();  // Stop(now + 2 s) if not stopped
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  StatusOr<weft::v1::Job> Submit(const weft::v1::SubmitJobRequest& request);
  StatusOr<weft::v1::Job> Get(const std::string& name);
  StatusOr<weft::v1::ListJobsResponse> List(const weft::v1::ListJobsRequest& request);
  StatusOr<weft::v1::Job> Cancel(const std::string& name);

  // The verified bytes of a result blob and its digest (ReadResult streams them).
  struct Blob {
    std::string digest;
    std::string bytes;
  };
  StatusOr<Blob> ReadResult(const weft::v1::ReadResultRequest& request);
  weft::v1::CacheStats CacheStats();

  // A counter bumped on every change of any job. WaitForChange returns as soon as it differs from
  // `seen` or the timeout passes (or Stop begins), with its current value.
  uint64_t version() const { return version_.load(); }
  uint64_t WaitForChange(uint64_t seen, std::chrono::milliseconds timeout);

  // Graceful stop (SIGTERM): refuse new submits (FAILED_PRECONDITION), stop claiming, let running
  // tasks stop at their next round and requeue them (durable), wait for the workers up to
  // `deadline`. Idempotent.
  Status Stop(std::chrono::steady_clock::time_point deadline);
  bool stopping() const { return stopping_.load(); }

  int workers() const { return pool_->workers(); }
  uint64_t photons_per_task() const { return options_.runner.photons_per_task; }

 private:
  struct LiveJob {  // progress of an active job, in memory
    uint64_t photons_done = 0;                 // finished tasks
    std::map<int32_t, uint64_t> running;       // photons so far of running tasks
    std::vector<double> task_errors;
    std::chrono::steady_clock::time_point first_start{};
    bool started = false;
    double seconds_running = 0;
  };

  explicit JobManager(ManagerOptions options);
  Status Init();
  void DispatchLoop();
  void RunClaimed(const ClaimedTask& claimed, const TaskContext& ctx);
  void FinalizeJob(const std::string& job_id, const PreparedJob& prepared);
  // Stores a job's outputs (EXR, summary, manifest) in the blob store: the manifest's digest.
  StatusOr<std::string> PutOutputs(const PreparedJob& prepared, const JobOutputs& out, bool served_from_cache,
                                   weft::v1::ResultManifest* manifest);
  StatusOr<std::shared_ptr<const PreparedJob>> PrepareSpec(const weft::v1::JobSpec& spec);
  StatusOr<std::shared_ptr<const PreparedJob>> PreparedFor(const JobRecord& job);
  // A verified cached result for the key: the manifest's digest, or "" if none usable.
  std::string LookupCache(const std::string& key);
  StatusOr<weft::v1::ResultManifest> Manifest(const std::string& digest);
  weft::v1::Job Snapshot(const JobRecord& record);
  void Notify();

  // ---- Jobs with dependencies (fabric jobs on their yarns' thread jobs; job_dependencies.cpp) ----
  // Submit (3): a new job with dependencies shows stage CACHE_CHECK until the dispatcher has looked
  // its dependencies up (and submitted or joined the missing ones as child jobs).
  void BeginDependencyCheck(const std::string& job_id);
  // Submit: each dependency's photon budget within the server's limit.
  Status CheckDependencyLimits(const PreparedJob& prepared);
  // Dispatcher: pool submission of a claimed task, or parking it (false) while its job's
  // dependencies are not available; parked tasks stay claimed and go to the pool once they are.
  bool ReadyOrPark(const std::shared_ptr<ClaimedTask>& claimed);
  void SubmitClaimed(const std::shared_ptr<ClaimedTask>& claimed);
  // Dispatcher, every round: pending dependency checks, then parked tasks whose jobs are ready.
  void ServiceDependencies();
  // Stop: parked tasks back to the queue.
  void RequeueParked();
  // True once the job's PreparedJob has its dependencies' outputs; false while some are missing
  // (then computed by child jobs, submitted or joined here); an error fails the job.
  StatusOr<bool> EnsureDependencies(const JobRecord& job, const PreparedJob& prepared);
  // Progress stage of a job waiting on dependencies (CACHE_CHECK or QUEUED), if any.
  std::optional<weft::v1::Progress::Stage> DependencyStage(const std::string& job_id);

  const ManagerOptions options_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<LocalBlobStore> blobs_;
  std::unique_ptr<ResultCache> cache_;
  // The slice cache (issue 7; server/runner/slice_cache.h): per (incident cell, band) tallies, in
  // their own blob store (no fsync: recomputable entries) under <data_dir>/slices.
  std::unique_ptr<LocalBlobStore> slice_blobs_;
  std::unique_ptr<ResultCache> slice_cache_;
  std::unique_ptr<TaskPool> pool_;
  std::unique_ptr<JobRunner> runner_;

  std::mutex submit_mu_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const PreparedJob>> prepared_;      // guarded by mu_; by job id
  std::map<std::string, std::shared_ptr<const PreparedJob>> spec_cache_;    // guarded by mu_; by spec bytes
  std::map<std::string, LiveJob> live_;                                     // guarded by mu_
  std::map<std::string, weft::v1::ResultManifest> manifests_;              // guarded by mu_; by digest
  std::map<std::string, std::string> joined_requests_;                      // guarded by mu_; request id -> job
  int64_t hits_ = 0, misses_ = 0, joins_ = 0;                               // guarded by mu_

  std::atomic<bool> stopping_{false};
  std::atomic<uint64_t> version_{0};
  std::mutex change_mu_;
  std::condition_variable change_cv_;
  std::condition_variable dispatch_cv_;  // with change_mu_
  std::thread dispatcher_;

  std::mutex dep_mu_;
  std::vector<std::string> dep_checks_;                                  // guarded by dep_mu_
  std::map<std::string, std::vector<std::shared_ptr<ClaimedTask>>> parked_;  // guarded by dep_mu_; by job
  std::map<std::string, std::map<std::string, std::string>> children_;  // guarded by dep_mu_; job -> key -> child
  std::map<std::string, weft::v1::Progress::Stage> dep_stage_;           // guarded by dep_mu_
};

// "jobs/<id>" check: InvalidArgument("name", ...) unless well-formed.
Status ValidateJobName(const std::string& name);

}  // namespace weft::server
