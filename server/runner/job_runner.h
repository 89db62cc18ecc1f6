// JobRunner: the physics-facing part of weftd. It turns a JobSpec into a plan of tasks, runs one
// task, and merges the tasks' tallies into the result blobs. The service around it (queue, store,
// cache, API) knows nothing about threads or fabrics; one runner per kind of job (the thread
// runner now; the fabric runner joins with the fabric engine).
//
// Determinism contract (what makes resume-after-crash bit-identical): RunTask(i) is a pure
// function of (spec, i) whatever the worker, machine load or number of workers; its tally is an
// opaque byte string that Finalize reads back exactly; Finalize merges tallies in task order.
// So a job whose tasks ran in any order, some before a crash and some after, gives the same bytes.
//
// Thread safety: a PreparedJob is immutable after Prepare; RunTask may be called concurrently for
// different (or equal) indices from any thread; Finalize too.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "weft/v1/job.pb.h"

namespace weft::server {

struct RunnerOptions {
  // Photons per task (a few seconds of one core each): progress granularity, cancel latency and
  // what a crash can lose. Part of the cache key, since it fixes the task's random streams.
  uint64_t photons_per_task = 262144;
};

struct TaskOutcome {
  std::string tally;      // opaque; Finalize's input
  uint64_t photons = 0;   // photons traced by this task
  double error = 0;       // this task's own energy-weighted relative error (0: unknown)
  double seconds = 0;
};

// Progress inside a running task: photons traced so far by it.
using TaskProgressFn = std::function<void(uint64_t photons_done)>;

// Checkpoints inside a running task (docs/server.md, "Checkpoints inside a task"). `resume`: the
// task's last saved checkpoint (empty: start from scratch; a checkpoint that does not belong to
// the task is ignored, the task then starts from scratch). `save(checkpoint, photons_done)`: called
// from the calling thread at most every `interval_s` seconds of the task's run, and once more when
// the task stops because should_stop returned true (so a graceful shutdown can requeue it with
// its latest state). Resuming from any saved checkpoint gives the uninterrupted task's bytes.
struct TaskCheckpointing {
  std::string resume;
  double interval_s = 2.0;
  std::function<void(const std::string& checkpoint, uint64_t photons_done)> save;
};

// One (incident cell, band) slice of a result for the slice cache (server/runner/slice_cache.h):
// ResultCache entry (key, ResultSlot{cell, 0}).
struct CacheSlice {
  std::string key;        // the band's slice key
  int32_t cell = 0;       // incident cell, index into the full output grid
  int64_t photons = 0;
  std::string payload;    // EncodeSliceTally
};

struct JobOutputs {
  std::string exr;        // the BRDF table, OpenEXR (docs/format.md)
  std::string summary;    // summary.json (docs/api.md); deterministic bytes
  uint64_t photons = 0;   // photons behind the result
  double error = 0;       // energy-weighted relative error of the volume part
  // Photons this job traced, when fewer than `photons` (a job planned from the slice cache).
  std::optional<uint64_t> photons_traced;
  std::vector<CacheSlice> slices;  // new or merged slices for the slice cache (may be empty)
};

class SliceableJob;  // server/runner/slice_cache.h

// A job whose tasks need the results of other jobs first (a fabric job: the thread jobs of its
// yarns). The service runs (or finds in its cache, or joins) each dependency as a job of its own.
struct JobDependency {
  weft::v1::JobSpec spec;  // the job to run
  std::string cache_key;   // its cache key (equal keys: equal results)
  std::string label;       // for logs and the child job's labels ("warp thread")
};

class PreparedJob {
 public:
  virtual ~PreparedJob() = default;
  // SHA-256 hex of the canonical encoding of everything that affects the result (defaults filled
  // in, units normalised) plus the model version.
  virtual const std::string& cache_key() const = 0;
  virtual int32_t task_count() const = 0;
  virtual uint64_t photons_planned() const = 0;
  // Runs task `index` in [0, task_count). `should_stop` is polled between photon rounds (well
  // under a second apart); when it returns true the task returns Cancelled and its work is lost.
  // `progress` (optional) is called from the calling thread between rounds.
  virtual StatusOr<TaskOutcome> RunTask(int32_t index, const std::function<bool()>& should_stop,
                                        const TaskProgressFn& progress) const = 0;
  // The same with checkpoints (see TaskCheckpointing). Jobs without in-task checkpoints (fabric,
  // kVsf, independent bands, the slice cache's planned jobs) run from scratch and never save.
  virtual StatusOr<TaskOutcome> RunTask(int32_t index, const std::function<bool()>& should_stop,
                                        const TaskProgressFn& progress, const TaskCheckpointing& /*ckpt*/) const {
    return RunTask(index, should_stop, progress);
  }
  // The combined error of finished tasks' errors (for progress), 0 if none known.
  virtual double CombinedError(const std::vector<double>& task_errors) const = 0;
  // REQUIRES tallies.size() == task_count(), tallies[i] from RunTask(i) (empty: the task was
  // skipped because the job's target error or time budget had been met).
  virtual StatusOr<JobOutputs> Finalize(const std::vector<std::string>& tallies) const = 0;
  // The jobs whose results RunTask and Finalize need (none for thread jobs).
  virtual std::vector<JobDependency> dependencies() const { return {}; }
  // Hands the dependencies' finished outputs (exr and summary; in dependencies() order) to the job.
  // REQUIRES before RunTask and Finalize of a job with dependencies (they fail with
  // FailedPrecondition otherwise). Thread-safe; calls after the first successful one return Ok
  // (the dependencies' cache keys fix their bytes).
  virtual Status ProvideDependencies(const std::vector<JobOutputs>& /*results*/) const { return Status::Ok(); }
  virtual bool dependencies_provided() const { return true; }
  // The job's view for the slice cache (issue 7); nullptr: the job cannot use slices.
  virtual const SliceableJob* sliceable() const { return nullptr; }
};

class JobRunner {
 public:
  virtual ~JobRunner() = default;
  // Validates the spec (InvalidArgument naming the field by its path, prefixed "spec.") and
  // prepares it (medium optics, grids). Cost: milliseconds (Mie tables of the bands asked for).
  virtual StatusOr<std::shared_ptr<const PreparedJob>> Prepare(const weft::v1::JobSpec& spec) const = 0;
};

// The thread-job runner (core/thread through proto/convert).
std::unique_ptr<JobRunner> MakeThreadJobRunner(RunnerOptions options = {});

// The fabric-job runner (server/runner/fabric_runner.h; core/fabric/fabric_job.h).
std::unique_ptr<JobRunner> MakeFabricJobRunner(RunnerOptions options = {});

// Every kind of job: dispatches on JobSpec's oneof (thread, fabric). What JobManager uses.
std::unique_ptr<JobRunner> MakeJobRunner(RunnerOptions options = {});

// Runs every task of `job` in order in this process and finalises: the in-process reference a
// service result must equal bit for bit (tests, benchmarks). Threads: tasks run on `threads`
// threads concurrently; the result does not depend on it.
StatusOr<JobOutputs> RunJobInProcess(const PreparedJob& job, int threads = 1);

// The model version that is part of every cache key: a new engine never serves an old result.
// thread-engine 2: the one transport walk (core/transport/walk.h) and tally roulette change the
// random sequence, so results of version 1 must not be served. thread-engine 3: the per-band
// kernels (core/thread/band_math: own exp, last-bit changes) and the forced-exit roulette before
// the per-band work (another random sequence, same expectation). thread-engine 4: the
// collision-level forced-exit roulette (one draw per collision before its forced directions) and
// the beam estimator's polar inclination window (other samples, same expectation). thread-engine 5:
// the hero band picked with the pilot's probabilities and the forced-exit bound before Fresnel
// (other samples, same expectation). thread-engine 6: a collision's forced-exit directions as a
// shifted lattice (ThreadJob::forced_lattice; other samples, same expectation).
inline constexpr char kServiceModelVersion[] = "weft 0.1.0 thread-engine 6; weftd tasks 1";

}  // namespace weft::server
