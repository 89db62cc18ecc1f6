#include "server/pool/task_pool.h"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "core/base/check.h"

namespace weft::server {

std::string TaskPoolStats::ToString() const {
  return "TaskPoolStats{submitted=" + std::to_string(submitted) + " completed=" + std::to_string(completed) +
         " dropped=" + std::to_string(dropped) + " exceptions=" + std::to_string(task_exceptions) +
         " queued=" + std::to_string(queued) + " running=" + std::to_string(running) + "}";
}

TaskPool::TaskPool(TaskPoolOptions options) : max_queued_(options.max_queued) {
  int n = options.workers;
  if (n <= 0) n = std::max(1u, std::thread::hardware_concurrency());
  live_workers_ = n;
  threads_.reserve(n);
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

TaskPool::~TaskPool() {
  Stop(std::chrono::steady_clock::now());
  for (auto& t : threads_) t.join();
}

Status TaskPool::Submit(PoolTask task) {
  if (task.job_id.empty()) return InvalidArgument("job_id", "must not be empty");
  if (!task.run) return InvalidArgument("run", "must be set");
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_.load()) return FailedPrecondition("task pool is stopping; not taking tasks");
    if (queue_.size() >= max_queued_) {
      return ResourceExhausted("task queue is full (" + std::to_string(max_queued_) + " tasks waiting)");
    }
    jobs_[task.job_id].live += 1;
    const int32_t priority = task.priority;
    queue_.insert(Queued{priority, next_seq_++, std::make_shared<PoolTask>(std::move(task))});
    stats_.submitted += 1;
  }
  work_cv_.notify_one();
  return Status::Ok();
}

void TaskPool::ReleaseLocked(const std::string& job_id) {
  auto it = jobs_.find(job_id);
  WEFT_CHECK(it != jobs_.end() && it->second.live > 0);
  if (--it->second.live == 0) jobs_.erase(it);
}

int64_t TaskPool::CancelJob(const std::string& job_id) {
  std::vector<std::shared_ptr<PoolTask>> dropped;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto job = jobs_.find(job_id);
    if (job == jobs_.end()) return 0;
    job->second.cancelled->store(true, std::memory_order_release);
    for (auto it = queue_.begin(); it != queue_.end();) {
      if (it->task->job_id == job_id) {
        dropped.push_back(it->task);
        it = queue_.erase(it);
      } else {
        ++it;
      }
    }
    stats_.dropped += static_cast<int64_t>(dropped.size());
    for (size_t i = 0; i < dropped.size(); ++i) ReleaseLocked(job_id);
  }
  idle_cv_.notify_all();
  for (const auto& t : dropped) {
    if (t->on_drop) t->on_drop();
  }
  return static_cast<int64_t>(dropped.size());
}

Status TaskPool::Stop(std::chrono::steady_clock::time_point deadline) {
  std::vector<std::shared_ptr<PoolTask>> dropped;
  std::unique_lock<std::mutex> lock(mu_);
  if (!stopping_.exchange(true)) {
    for (const Queued& q : queue_) {
      dropped.push_back(q.task);
      ReleaseLocked(q.task->job_id);
    }
    stats_.dropped += static_cast<int64_t>(queue_.size());
    queue_.clear();
    spdlog::info("task pool: stopping; {} queued task(s) dropped, {} running", dropped.size(), stats_.running);
  }
  work_cv_.notify_all();
  if (!dropped.empty()) {
    lock.unlock();
    for (const auto& t : dropped) {
      if (t->on_drop) t->on_drop();
    }
    lock.lock();
  }
  if (!idle_cv_.wait_until(lock, deadline, [this] { return live_workers_ == 0; })) {
    return Status(StatusCode::kDeadlineExceeded,
                  "task pool: " + std::to_string(stats_.running) + " task(s) still running at the stop deadline");
  }
  return Status::Ok();
}

void TaskPool::WorkerLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    work_cv_.wait(lock, [this] { return stopping_.load() || !queue_.empty(); });
    if (stopping_.load()) break;  // Stop cleared the queue; nothing more runs
    Queued next = *queue_.begin();
    queue_.erase(queue_.begin());
    // Keep the job's flag alive while the task runs, whatever happens to the table.
    std::shared_ptr<std::atomic<bool>> cancelled = jobs_.at(next.task->job_id).cancelled;
    stats_.running += 1;
    lock.unlock();

    const TaskContext ctx(next.task->job_id, next.task->index, *cancelled, stopping_);
    bool threw = false;
    try {
      next.task->run(ctx);
    } catch (const std::exception& e) {
      threw = true;
      spdlog::error("task pool: task {} of {} threw: {}", next.task->index, next.task->job_id, e.what());
    } catch (...) {
      threw = true;
      spdlog::error("task pool: task {} of {} threw a non-standard exception", next.task->index, next.task->job_id);
    }

    lock.lock();
    stats_.running -= 1;
    stats_.completed += 1;
    if (threw) stats_.task_exceptions += 1;
    ReleaseLocked(next.task->job_id);
    idle_cv_.notify_all();
  }
  live_workers_ -= 1;
  idle_cv_.notify_all();
}

void TaskPool::WaitIdle() {
  std::unique_lock<std::mutex> lock(mu_);
  idle_cv_.wait(lock, [this] { return queue_.empty() && stats_.running == 0; });
}

TaskPoolStats TaskPool::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  TaskPoolStats s = stats_;
  s.queued = static_cast<int64_t>(queue_.size());
  return s;
}

}  // namespace weft::server
