// The storage pieces together, as weftd will use them: a TaskPool whose workers claim tasks from
// the JobStore, checkpoint after every photon batch and complete; the result goes to the
// BlobStore. A stand-in engine (sums of deterministic random streams per (seed, task, batch),
// added in batch order) makes the result bit-exact, so resuming from checkpoints after a stop or
// a crash must reproduce the uninterrupted result exactly.
#include <atomic>
#include <bit>
#include <cstring>
#include <latch>
#include <optional>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "server/cache/local_blob_store.h"
#include "server/cache/sha256.h"
#include "server/pool/task_pool.h"
#include "server/store/sqlite_job_store.h"
#include "tests/server/temp_dir.h"

namespace weft::server {
namespace {

using testing::TempDir;
using Clock = std::chrono::steady_clock;

constexpr int kTasks = 6, kBatches = 12, kPhotonsPerBatch = 2000;
constexpr uint64_t kSeed = 20261217;

struct Tally {
  int64_t batches = 0;
  double sum = 0.0;
  std::string Encode() const {
    std::string s(16, '\0');
    const uint64_t bits = std::bit_cast<uint64_t>(sum);
    std::memcpy(s.data(), &batches, 8);
    std::memcpy(s.data() + 8, &bits, 8);
    return s;
  }
  static Tally Decode(const std::string& s) {
    Tally t;
    if (s.size() != 16) return t;  // empty checkpoint: start from scratch
    uint64_t bits = 0;
    std::memcpy(&t.batches, s.data(), 8);
    std::memcpy(&bits, s.data() + 8, 8);
    t.sum = std::bit_cast<double>(bits);
    return t;
  }
};

struct Driver {
  JobStore* store;
  BlobStore* blobs;
  std::atomic<int64_t> batches_traced{0};
  // When set, the driver counts batches and opens `reached` after `stop_after` of them.
  int64_t stop_after = -1;
  std::latch* reached = nullptr;
  bool requeue_on_stop = true;  // false: act like a killed process (tasks stay RUNNING)

  void RunOne(const ClaimedTask& c, const TaskContext& ctx) {
    Tally t = Tally::Decode(c.task.checkpoint);
    const TaskLease lease = c.lease();
    while (t.batches < kBatches) {
      if (ctx.ShouldStop()) {
        if (ctx.stopping() && requeue_on_stop) {
          EXPECT_TRUE(store->RequeueTask(lease, t.Encode(), t.batches * kPhotonsPerBatch).ok());
        }
        return;
      }
      Rng rng(kSeed, static_cast<uint64_t>(c.task.index), static_cast<uint64_t>(t.batches));
      for (int i = 0; i < kPhotonsPerBatch; ++i) t.sum += rng.Uniform();
      t.batches += 1;
      const int64_t n = ++batches_traced;
      if (n == stop_after) reached->count_down();
      Status s = store->SaveCheckpoint(lease, t.Encode(), t.batches * kPhotonsPerBatch);
      if (s.code() == StatusCode::kCancelled) return;
      ASSERT_TRUE(s.ok()) << s.ToString();
      // A "killed" worker dies right after this checkpoint, so at least this task stays RUNNING.
      if (n == stop_after && !requeue_on_stop) return;
    }
    auto done = store->CompleteTask(lease, t.Encode(), t.batches * kPhotonsPerBatch);
    ASSERT_TRUE(done.ok()) << done.status().ToString();
    if (*done < c.job.task_count) return;
    // Last task: assemble the result in task order, store it, finish the job.
    auto tasks = store->ListTasks(c.job.id);
    ASSERT_TRUE(tasks.ok());
    std::string result;
    for (const TaskRecord& tr : *tasks) result += tr.checkpoint;
    auto digest = blobs->Put(result);
    ASSERT_TRUE(digest.ok());
    ASSERT_TRUE(store->FinishJob(c.job.id, *digest).ok());
  }

  // One pool task per worker slot: claim and run until the store has nothing or we must stop.
  void Start(TaskPool& pool, int slots) {
    for (int w = 0; w < slots; ++w) {
      PoolTask pt;
      pt.job_id = "dispatcher";
      pt.index = w;
      pt.run = [this, w](const TaskContext& ctx) {
        while (!ctx.stopping()) {
          auto c = store->ClaimNextTask("worker-" + std::to_string(w));
          ASSERT_TRUE(c.ok()) << c.status().ToString();
          if (!c->has_value()) return;
          RunOne(**c, ctx);
        }
      };
      ASSERT_TRUE(pool.Submit(std::move(pt)).ok());
    }
  }
};

std::string SubmitJob(JobStore& store) {
  NewJob nj;
  nj.cache_key = Sha256Hex("resume test spec");
  nj.spec = "seed=" + std::to_string(kSeed);
  nj.task_count = kTasks;
  auto r = store.CreateJob(nj);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r->job.id;
}

// Runs the job from a fresh store without interruption; returns the result digest.
std::string Uninterrupted(int workers) {
  TempDir dir;
  auto store = SqliteJobStore::Open(dir.Sub("jobs"));
  auto blobs = LocalBlobStore::Open(dir.Sub("blobs"));
  EXPECT_TRUE(store.ok() && blobs.ok());
  const std::string id = SubmitJob(**store);
  Driver d{store->get(), blobs->get()};
  {
    TaskPool pool(TaskPoolOptions{workers, 100});
    d.Start(pool, workers);
    pool.WaitIdle();  // the dispatchers return when the store has no more work
  }
  auto job = (*store)->GetJob(id);
  EXPECT_TRUE(job.ok());
  EXPECT_EQ(job->state, JobState::kSucceeded) << job->ToString();
  EXPECT_EQ(d.batches_traced.load(), kTasks * kBatches);
  return job->result_digest;
}

TEST(Resume, ResultDoesNotDependOnWorkerCount) {
  EXPECT_EQ(Uninterrupted(1), Uninterrupted(2));
}

// Interrupts a run after `stop_after` batches (graceful stop or simulated kill), reopens the
// store, and finishes. Returns the digest and the batches traced after the restart.
std::pair<std::string, int64_t> Interrupted(bool graceful, int64_t stop_after) {
  TempDir dir;
  std::string id;
  int64_t first_run = 0;
  {
    auto store = SqliteJobStore::Open(dir.Sub("jobs"));
    auto blobs = LocalBlobStore::Open(dir.Sub("blobs"));
    EXPECT_TRUE(store.ok() && blobs.ok());
    id = SubmitJob(**store);
    std::latch reached(1);
    Driver d{store->get(), blobs->get()};
    d.stop_after = stop_after;
    d.reached = &reached;
    d.requeue_on_stop = graceful;
    TaskPool pool(TaskPoolOptions{2, 100});
    d.Start(pool, 2);
    reached.wait();
    EXPECT_TRUE(pool.Stop(Clock::now() + std::chrono::seconds(30)).ok());
    first_run = d.batches_traced.load();
    auto tasks = (*store)->ListTasks(id);
    EXPECT_TRUE(tasks.ok());
    int running = 0;
    for (const auto& t : *tasks) running += t.state == TaskState::kRunning;
    if (graceful) {
      EXPECT_EQ(running, 0) << "a graceful stop requeues running tasks";
    } else {
      EXPECT_GT(running, 0) << "a killed process leaves tasks RUNNING";
    }
  }  // store closed without any further call, like a dead process
  auto store = SqliteJobStore::Open(dir.Sub("jobs"));
  auto blobs = LocalBlobStore::Open(dir.Sub("blobs"));
  EXPECT_TRUE(store.ok() && blobs.ok());
  auto requeued = (*store)->RequeueRunning();
  EXPECT_TRUE(requeued.ok());
  if (graceful) {
    EXPECT_EQ(*requeued, 0);
  }
  Driver d{store->get(), blobs->get()};
  {
    TaskPool pool(TaskPoolOptions{2, 100});
    d.Start(pool, 2);
    pool.WaitIdle();
  }
  auto job = (*store)->GetJob(id);
  EXPECT_TRUE(job.ok());
  EXPECT_EQ(job->state, JobState::kSucceeded) << job->ToString();
  // Every batch is traced once in total: the second run resumes exactly where checkpoints were.
  EXPECT_EQ(first_run + d.batches_traced.load(), kTasks * kBatches);
  auto bytes = (*blobs)->Get(job->result_digest);
  EXPECT_TRUE(bytes.ok());
  return {job->result_digest, d.batches_traced.load()};
}

TEST(Resume, GracefulStopThenRestartIsBitIdentical) {
  const std::string reference = Uninterrupted(2);
  auto [digest, second_run] = Interrupted(/*graceful=*/true, /*stop_after=*/20);
  EXPECT_EQ(digest, reference);
  EXPECT_LT(second_run, kTasks * kBatches);
}

TEST(Resume, SimulatedKillThenRequeueRunningIsBitIdentical) {
  const std::string reference = Uninterrupted(2);
  auto [digest, second_run] = Interrupted(/*graceful=*/false, /*stop_after=*/37);
  EXPECT_EQ(digest, reference);
  EXPECT_LT(second_run, kTasks * kBatches);
}

}  // namespace
}  // namespace weft::server
