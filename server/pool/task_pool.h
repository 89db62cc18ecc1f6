// TaskPool: N worker threads running tasks from an in-memory priority queue, with a cancel flag
// per job and a graceful stop. weftd feeds it from the JobStore (a task's callback claims,
// checkpoints and completes through the store); the pool itself knows nothing about storage.
//
// Queue contract (after tensorflow/serving batching/batch_scheduler.h):
//   - Submit never blocks. It returns ResourceExhausted when `max_queued` tasks are already
//     waiting, FailedPrecondition once Stop() has begun, InvalidArgument for an empty job id or
//     callback. On OK the pool owns the task until it has run or been dropped.
//   - Order: larger `priority` first; equal priorities in Submit order (FIFO).
//   - Each submitted task runs at most once, on one worker. Tasks of a cancelled job that have not
//     started are dropped (never run); `on_drop`, if set, is called for each, on the thread that
//     dropped it (CancelJob's or Stop's caller), without pool locks held.
//
// Cancellation and stop, as seen by a running task through its TaskContext:
//   - ctx.cancelled(): the job was cancelled (CancelJob). The task should return promptly and
//     discard its work. Workers poll it between photon batches (style.md item 16).
//   - ctx.stopping(): the pool is stopping (Stop). The task should save a checkpoint and return;
//     it resumes later from the checkpoint (after a restart, from the JobStore).
//   - ctx.ShouldStop() is either. The flags are std::atomic<bool> and may be read from any thread.
//   A cancel flag belongs to a job while the pool holds any task of it; once the last one has run
//   or been dropped the flag is forgotten, so a later Submit for that job id starts uncancelled
//   (the caller consults the JobStore before resubmitting).
//
// Stop(deadline): stops taking tasks, drops the queued ones (they are durable in the JobStore),
// raises stopping() for running tasks and waits until they return or the deadline passes.
// Returns OK when every worker has returned, else DeadlineExceeded (the workers are still
// joined by the destructor, which blocks until they finish). Stop is idempotent.
//
// Exceptions: a task callback must not throw. If one does, the exception is caught, counted in
// Stats().task_exceptions and the worker carries on.
//
// Thread safety: all methods may be called from any thread, including from inside a task
// (except Stop, which would wait for its own caller: Stop from a task returns DeadlineExceeded at
// the deadline). A mutex guards the queue, the job table and counters; the flags are atomics.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/base/status.h"

namespace weft::server {

class TaskContext {
 public:
  TaskContext(const std::string& job_id, int32_t index, const std::atomic<bool>& cancelled,
              const std::atomic<bool>& stopping)
      : job_id_(job_id), index_(index), cancelled_(cancelled), stopping_(stopping) {}

  const std::string& job_id() const { return job_id_; }
  int32_t index() const { return index_; }
  bool cancelled() const { return cancelled_.load(std::memory_order_acquire); }
  bool stopping() const { return stopping_.load(std::memory_order_acquire); }
  bool ShouldStop() const { return cancelled() || stopping(); }
  // The raw flags, for engine loops that take a `const std::atomic<bool>&`.
  const std::atomic<bool>& cancel_flag() const { return cancelled_; }
  const std::atomic<bool>& stop_flag() const { return stopping_; }

 private:
  const std::string& job_id_;
  const int32_t index_;
  const std::atomic<bool>& cancelled_;
  const std::atomic<bool>& stopping_;
};

struct PoolTask {
  std::string job_id;
  int32_t index = 0;     // the task's index in its job (for logs and the context)
  int32_t priority = 0;  // larger runs sooner
  std::function<void(const TaskContext&)> run;
  std::function<void()> on_drop;  // optional: called if the task is dropped without running
};

struct TaskPoolOptions {
  int workers = 0;          // 0 = std::thread::hardware_concurrency() (at least 1)
  size_t max_queued = 100000;
};

struct TaskPoolStats {
  int64_t submitted = 0;
  int64_t completed = 0;       // callbacks that returned (whatever the task decided)
  int64_t dropped = 0;         // never started: job cancelled or pool stopped
  int64_t task_exceptions = 0;
  int64_t queued = 0;          // now
  int64_t running = 0;         // now
  std::string ToString() const;
};

class TaskPool {
 public:
  explicit TaskPool(TaskPoolOptions options = {});
  // Stops with no deadline wait (Stop(now)) and joins every worker.
  ~TaskPool();
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  Status Submit(PoolTask task);

  // Raises the job's cancel flag and drops its queued tasks. Returns how many were dropped.
  // A job with no task in the pool is not remembered (returns 0).
  int64_t CancelJob(const std::string& job_id);

  Status Stop(std::chrono::steady_clock::time_point deadline);

  // Blocks until no task is queued or running (tasks submitted meanwhile are waited for too).
  // For drains and tests; must not be called from inside a task (it would wait for itself).
  void WaitIdle();

  int workers() const { return static_cast<int>(threads_.size()); }
  TaskPoolStats Stats() const;

 private:
  struct JobEntry {
    std::shared_ptr<std::atomic<bool>> cancelled = std::make_shared<std::atomic<bool>>(false);
    int64_t live = 0;  // tasks of this job queued or running
  };
  struct Queued {
    int32_t priority;
    int64_t seq;  // Submit order
    std::shared_ptr<PoolTask> task;
  };
  struct Sooner {  // the set's first element runs next: larger priority, then earlier Submit
    bool operator()(const Queued& a, const Queued& b) const {
      if (a.priority != b.priority) return a.priority > b.priority;
      return a.seq < b.seq;
    }
  };

  void WorkerLoop();
  // REQUIRES mu_. Decrements the job's live count, forgetting the job at zero.
  void ReleaseLocked(const std::string& job_id);

  const size_t max_queued_;
  std::atomic<bool> stopping_{false};
  mutable std::mutex mu_;
  std::condition_variable work_cv_;  // signalled on Submit and Stop
  std::condition_variable idle_cv_;  // signalled when a worker finishes a task or exits
  std::set<Queued, Sooner> queue_;                                 // guarded by mu_
  std::map<std::string, JobEntry> jobs_;                           // guarded by mu_
  int64_t next_seq_ = 0;                                           // guarded by mu_
  int live_workers_ = 0;                                           // guarded by mu_
  TaskPoolStats stats_;                                            // guarded by mu_
  std::vector<std::thread> threads_;  // written only in the constructor
};

}  // namespace weft::server
