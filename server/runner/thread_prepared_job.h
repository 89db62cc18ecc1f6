// The thread runner's PreparedJob (thread_runner.cpp) and its slice-cache side (slice_cache.h):
// internal to weft_runner, shared by thread_runner.cpp (the plain job: photon-batch tasks) and
// thread_planned_job.cpp (the job the slice cache planned: runs over cell x band rectangles).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/thread/thread_job.h"
#include "proto/convert/thread_convert.h"
#include "server/runner/job_runner.h"
#include "server/runner/slice_cache.h"
#include "server/runner/thread_tally.h"

namespace weft::server {

// Random streams of a task: task `index` of a run that starts at photon offset `stream` of its
// slices (0: a fresh run; then task 0 has the job's own seed, so a one-task job is exactly the
// in-process engine's run). Distinct (stream, index) give distinct seeds.
uint64_t TaskSeed(uint64_t seed, uint64_t stream, int32_t index);

// Tasks of `photons` split into tasks of at most `per_task` (at least 16 photons each).
struct TaskSplit {
  int32_t tasks = 1;
  uint64_t per_task = 16;
  uint64_t Budget(int32_t task, uint64_t photons) const;  // photons of task `task`
};
TaskSplit SplitPhotons(uint64_t photons, uint64_t per_task);

class ThreadPreparedJob final : public PreparedJob,
                                public SliceableJob,
                                public std::enable_shared_from_this<ThreadPreparedJob> {
 public:
  ThreadPreparedJob(weft::v1::JobSpec spec, convert::ConvertedThreadJob conv, RunnerOptions opt);
  Status Init();

  // PreparedJob
  const std::string& cache_key() const override { return key_; }
  int32_t task_count() const override { return split_.tasks; }
  uint64_t photons_planned() const override { return conv_.job.accuracy.photons; }
  StatusOr<TaskOutcome> RunTask(int32_t index, const std::function<bool()>& should_stop,
                                const TaskProgressFn& progress) const override;
  StatusOr<TaskOutcome> RunTask(int32_t index, const std::function<bool()>& should_stop,
                                const TaskProgressFn& progress, const TaskCheckpointing& ckpt) const override;
  double CombinedError(const std::vector<double>& task_errors) const override;
  StatusOr<JobOutputs> Finalize(const std::vector<std::string>& tallies) const override;
  const SliceableJob* sliceable() const override { return sliceable_ ? this : nullptr; }

  // SliceableJob
  const std::vector<std::string>& slice_keys() const override { return slice_keys_; }
  const std::vector<int32_t>& slice_cells() const override { return cells_; }
  uint64_t slice_photons() const override { return conv_.job.accuracy.photons; }
  StatusOr<std::shared_ptr<const PreparedJob>> WithSlicePlan(const weft::v1::SlicePlan& plan,
                                                             std::vector<CachedSlice> cached) const override;

  // For the planned job.
  const thread::ThreadJob& job() const { return conv_.job; }
  uint64_t photons_per_task() const { return opt_.photons_per_task; }
  // Runs `job` (a copy of job() with a budget, seed, bands and directions of one task) as a task.
  // `ckpt` (optional): in-task checkpoints (kBeam with shared bands; others ignore it).
  StatusOr<TaskOutcome> RunPart(thread::ThreadJob job, const std::function<bool()>& should_stop,
                                const TaskProgressFn& progress, const TaskCheckpointing* ckpt = nullptr) const;
  // The result's EXR and summary; `tasks` goes to the summary's run fields with `extra`.
  StatusOr<JobOutputs> Outputs(const thread::ThreadResult& r, int32_t tasks,
                               const std::vector<std::pair<std::string, std::string>>& extra) const;
  // The slice of incident cell `cell` and band `band_in_tally` of a merged tally of layout
  // (ib, ob, band), its photons from one run at `stream`.
  SliceTally SliceOf(const ThreadTally& t, int32_t cell, size_t band_in_tally, size_t bands_in_tally,
                     uint64_t stream) const;

 private:
  weft::v1::JobSpec spec_;
  convert::ConvertedThreadJob conv_;
  RunnerOptions opt_;
  TaskSplit split_;
  std::string key_;
  bool sliceable_ = false;
  std::vector<std::string> slice_keys_;  // per band of conv_.job.model.bands
  std::vector<int32_t> cells_;           // requested incident cells, ascending
};

}  // namespace weft::server
