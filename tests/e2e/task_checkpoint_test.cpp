// End-to-end in-task checkpoints (docs/server.md, "Checkpoints inside a task"): a job of ONE big
// task, so that everything at stake is inside the running task. kill -9 after a checkpoint was
// saved, or SIGTERM (which checkpoints the running task and requeues it), then a restart: the task
// resumes from its checkpoint (photons_done > 0 in the store; the restarted server's first progress
// report is past it) and the job's result is bit-identical to an uninterrupted run.
#include <csignal>
#include <cstdio>

#include "server/runner/job_runner.h"
#include "server/store/sqlite_job_store.h"
#include "tests/e2e/weftd_process.h"

namespace weft::e2e {
namespace {

using weft::v1::Job;

constexpr uint64_t kRound = 16 * 2048;  // photons of one round of the beam estimator
constexpr uint64_t kPhotons = 12 * kRound;
constexpr uint64_t kPerTask = 1 << 20;  // one task

// Checkpoints every 200 ms (the default 2 s would let a fast machine finish the whole task
// before its first save, leaving nothing to kill mid-task).
const std::vector<std::string> kFlags = {"--workers", "1", "--photons-per-task", std::to_string(kPerTask),
                                         "--checkpoint-ms", "200"};

const std::string& InProcessDigest() {
  static const std::string digest = [] {
    server::RunnerOptions o;
    o.photons_per_task = kPerTask;
    auto p = server::MakeThreadJobRunner(o)->Prepare(SmallSpec(kPhotons, 41));
    EXPECT_TRUE(p.ok()) << p.status().ToString();
    if (!p.ok()) return std::string();
    EXPECT_EQ((*p)->task_count(), 1);
    auto out = server::RunJobInProcess(**p, 1);
    EXPECT_TRUE(out.ok()) << out.status().ToString();
    return out.ok() ? server::Sha256Hex(out->exr) : std::string();
  }();
  return digest;
}

// The stored task 0 of job `name` (the server must be down).
server::TaskRecord StoredTask(const std::string& data, const std::string& name) {
  auto store = server::SqliteJobStore::Open(data);
  EXPECT_TRUE(store.ok()) << store.status().ToString();
  if (!store.ok()) return {};
  auto tasks = (*store)->ListTasks(name);
  EXPECT_TRUE(tasks.ok() && tasks->size() == 1) << tasks.status().ToString();
  return tasks.ok() && !tasks->empty() ? tasks->front() : server::TaskRecord{};
}

uint64_t Traced(Weftd& w, const std::string& name) { return GetJob(w.stub(), name).progress().photons_traced(); }

// Restarts on `data`, checks that the first progress report is at or past `saved` photons (the
// task resumed, it did not start over) and that the job ends with the uninterrupted result.
void RestartAndCheck(const std::string& data, const std::string& name, uint64_t saved) {
  Weftd b(data, kFlags);
  uint64_t first = 0;
  ASSERT_TRUE(PollUntil([&] { return (first = Traced(b, name)) > 0; }, std::chrono::seconds(120)));
  EXPECT_GE(first, saved) << "the restarted task started over instead of resuming";
  std::printf("checkpoint at %llu photons; first report after the restart: %llu\n",
              static_cast<unsigned long long>(saved), static_cast<unsigned long long>(first));
  const Job done = WatchToEnd(b.stub(), name).back().job();
  ASSERT_EQ(done.state(), Job::SUCCEEDED) << done.error();
  EXPECT_EQ(done.progress().photons_traced(), kPhotons);
  EXPECT_EQ(done.result().exr_digest(), InProcessDigest());
}

TEST(TaskCheckpoint, SigkillMidTaskResumesFromTheCheckpointBitIdentical) {
  ASSERT_FALSE(InProcessDigest().empty());
  TempDir dir;
  const std::string data = dir.path() + "/data";
  std::string name;
  {
    Weftd a(data, kFlags);
    name = Submit(a.stub(), SmallSpec(kPhotons, 41)).name();
    // Kill once the store holds a checkpoint (the 200 ms save), whatever the machine's speed.
    ASSERT_TRUE(PollUntil([&] { return StoredTask(data, name).photons_done > 0; }, std::chrono::seconds(120)));
    const int status = a.Kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  const server::TaskRecord t = StoredTask(data, name);
  EXPECT_EQ(t.state, server::TaskState::kRunning);  // killed while running
  EXPECT_GT(t.photons_done, 0) << "no checkpoint was saved before the kill";
  EXPECT_LT(t.photons_done, static_cast<int64_t>(kPhotons));
  EXPECT_FALSE(t.checkpoint.empty());
  RestartAndCheck(data, name, static_cast<uint64_t>(t.photons_done));
}

TEST(TaskCheckpoint, SigtermCheckpointsTheRunningTaskAndTheRestartResumesIt) {
  ASSERT_FALSE(InProcessDigest().empty());
  TempDir dir;
  const std::string data = dir.path() + "/data";
  std::string name;
  {
    Weftd a(data, kFlags);
    name = Submit(a.stub(), SmallSpec(kPhotons, 41)).name();
    ASSERT_TRUE(PollUntil([&] { return Traced(a, name) >= 2 * kRound; }, std::chrono::seconds(120)));
    const auto t0 = std::chrono::steady_clock::now();
    const int status = a.Kill(SIGTERM);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
    std::printf("SIGTERM to exit: %.2f s\n", secs);
    EXPECT_LT(secs, 8.0);
  }
  const server::TaskRecord t = StoredTask(data, name);
  EXPECT_EQ(t.state, server::TaskState::kQueued);  // requeued by the shutdown
  // Saved when it stopped: at least the rounds seen before the signal.
  EXPECT_GE(t.photons_done, static_cast<int64_t>(2 * kRound));
  EXPECT_LT(t.photons_done, static_cast<int64_t>(kPhotons));
  EXPECT_FALSE(t.checkpoint.empty());
  RestartAndCheck(data, name, static_cast<uint64_t>(t.photons_done));
}

}  // namespace
}  // namespace weft::e2e
