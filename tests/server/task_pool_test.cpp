// TaskPool: exactly-once execution, priority order, cancellation between batches, graceful stop.
// Synchronisation is by latches and semaphores only; the one deadline below is a timeout that
// the test expects to expire, not a wait for something to happen.
#include <atomic>
#include <latch>
#include <mutex>
#include <semaphore>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "server/pool/task_pool.h"

namespace weft::server {
namespace {

using Clock = std::chrono::steady_clock;

PoolTask MakeTask(std::string job, int32_t index, std::function<void(const TaskContext&)> run, int32_t priority = 0) {
  PoolTask t;
  t.job_id = std::move(job);
  t.index = index;
  t.priority = priority;
  t.run = std::move(run);
  return t;
}

TEST(TaskPool, RunsEveryTaskExactlyOnce) {
  constexpr int kJobs = 10, kTasks = 200;
  std::vector<std::atomic<int>> runs(kJobs * kTasks);
  std::latch done(kJobs * kTasks);
  TaskPool pool(TaskPoolOptions{4, 100000});
  EXPECT_EQ(pool.workers(), 4);
  for (int j = 0; j < kJobs; ++j) {
    for (int i = 0; i < kTasks; ++i) {
      ASSERT_TRUE(pool.Submit(MakeTask("jobs/" + std::to_string(j), i, [&, j, i](const TaskContext& ctx) {
                        EXPECT_EQ(ctx.index(), i);
                        EXPECT_FALSE(ctx.ShouldStop());
                        runs[j * kTasks + i]++;
                        done.count_down();
                      }, j % 3)).ok());
    }
  }
  done.wait();
  for (int k = 0; k < kJobs * kTasks; ++k) ASSERT_EQ(runs[k].load(), 1) << "task " << k;
  ASSERT_TRUE(pool.Stop(Clock::now() + std::chrono::seconds(30)).ok());
  TaskPoolStats st = pool.Stats();
  EXPECT_EQ(st.submitted, kJobs * kTasks) << st.ToString();
  EXPECT_EQ(st.completed, kJobs * kTasks);
  EXPECT_EQ(st.dropped, 0);
  EXPECT_EQ(st.queued, 0);
  EXPECT_EQ(st.running, 0);
}

TEST(TaskPool, HigherPriorityFirstThenSubmitOrder) {
  TaskPool pool(TaskPoolOptions{1, 1000});
  std::latch gate_started(1), gate_open(1);
  ASSERT_TRUE(pool.Submit(MakeTask("gate", 0, [&](const TaskContext&) {
                    gate_started.count_down();
                    gate_open.wait();
                  })).ok());
  gate_started.wait();  // the only worker is busy: everything below queues
  const std::vector<std::pair<int, int>> submitted = {{0, 0}, {5, 1}, {0, 2}, {9, 3}, {5, 4}, {-1, 5}, {9, 6}};
  std::mutex mu;
  std::vector<int> order;
  std::latch done(static_cast<std::ptrdiff_t>(submitted.size()));
  for (const auto& [priority, id] : submitted) {
    ASSERT_TRUE(pool.Submit(MakeTask("j", id, [&, id = id](const TaskContext&) {
                      std::lock_guard<std::mutex> lock(mu);
                      order.push_back(id);
                      done.count_down();
                    }, priority)).ok());
  }
  gate_open.count_down();
  done.wait();
  EXPECT_EQ(order, (std::vector<int>{3, 6, 1, 4, 0, 2, 5}));
}

TEST(TaskPool, CancellationIsSeenWithinOneBatchAndDropsQueuedTasks) {
  TaskPool pool(TaskPoolOptions{1, 1000});
  std::binary_semaphore batch_started(0), batch_may_finish(0);
  std::latch task_returned(1);
  std::atomic<int> batches_done{0};
  std::atomic<bool> saw_cancel{false};
  ASSERT_TRUE(pool.Submit(MakeTask("jobs/a", 0, [&](const TaskContext& ctx) {
                    for (int batch = 0; batch < 1000; ++batch) {
                      if (ctx.ShouldStop()) {  // polled between photon batches
                        saw_cancel = ctx.cancelled() && !ctx.stopping();
                        break;
                      }
                      batch_started.release();
                      batch_may_finish.acquire();
                      batches_done++;
                    }
                    task_returned.count_down();
                  })).ok());
  // Three more tasks of the same job wait behind it; one of another job too.
  std::atomic<int> a_ran{0}, a_dropped{0};
  for (int i = 1; i <= 3; ++i) {
    PoolTask t = MakeTask("jobs/a", i, [&](const TaskContext&) { a_ran++; });
    t.on_drop = [&] { a_dropped++; };
    ASSERT_TRUE(pool.Submit(std::move(t)).ok());
  }
  std::latch b_done(1);
  std::atomic<bool> b_cancelled{true};
  ASSERT_TRUE(pool.Submit(MakeTask("jobs/b", 0, [&](const TaskContext& ctx) {
                    b_cancelled = ctx.cancelled();
                    b_done.count_down();
                  })).ok());

  batch_started.acquire();  // batch 0 is in flight
  EXPECT_EQ(pool.CancelJob("jobs/a"), 3);
  EXPECT_EQ(a_dropped.load(), 3);
  batch_may_finish.release();  // let batch 0 finish; the task must stop before batch 1
  task_returned.wait();
  EXPECT_EQ(batches_done.load(), 1) << "cancellation must take effect at the next batch boundary";
  EXPECT_TRUE(saw_cancel.load());
  b_done.wait();
  EXPECT_FALSE(b_cancelled.load()) << "another job's flag must be unaffected";
  EXPECT_EQ(a_ran.load(), 0);
  ASSERT_TRUE(pool.Stop(Clock::now() + std::chrono::seconds(30)).ok());
  EXPECT_EQ(pool.Stats().dropped, 3);
  EXPECT_EQ(pool.CancelJob("jobs/unknown"), 0);
}

TEST(TaskPool, JobFlagIsForgottenOnceItsTasksAreGone) {
  TaskPool pool(TaskPoolOptions{1, 10});
  std::latch y0_started(1), y0_release(1);
  std::atomic<bool> y0_cancelled{false};
  ASSERT_TRUE(pool.Submit(MakeTask("jobs/y", 0, [&](const TaskContext& ctx) {
                    y0_started.count_down();
                    y0_release.wait();
                    y0_cancelled = ctx.cancelled();
                  })).ok());
  y0_started.wait();
  EXPECT_EQ(pool.CancelJob("jobs/y"), 0) << "nothing queued to drop; the running task is flagged";
  y0_release.count_down();
  // With one worker, a later task of another job runs only after y0 was released by the pool.
  std::latch barrier(1);
  ASSERT_TRUE(pool.Submit(MakeTask("jobs/z", 0, [&](const TaskContext&) { barrier.count_down(); })).ok());
  barrier.wait();
  EXPECT_TRUE(y0_cancelled.load());
  // jobs/y had no task left, so its flag is gone: a new task of it starts uncancelled.
  std::latch y1_done(1);
  std::atomic<bool> y1_cancelled{true};
  ASSERT_TRUE(pool.Submit(MakeTask("jobs/y", 1, [&](const TaskContext& ctx) {
                    y1_cancelled = ctx.cancelled();
                    y1_done.count_down();
                  })).ok());
  y1_done.wait();
  EXPECT_FALSE(y1_cancelled.load());
}

TEST(TaskPool, StopLetsRunningTasksCheckpointDropsQueuedAndJoins) {
  TaskPool pool(TaskPoolOptions{2, 1000});
  std::latch both_running(2);
  std::atomic<int> checkpointed{0};
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(pool.Submit(MakeTask("jobs/long", i, [&](const TaskContext& ctx) {
                      both_running.count_down();
                      int64_t photons = 0;
                      while (!ctx.ShouldStop()) {  // photon batches until told to stop
                        photons += 1000;
                        std::this_thread::yield();
                      }
                      if (ctx.stopping() && !ctx.cancelled() && photons >= 0) checkpointed++;  // "save a checkpoint"
                    })).ok());
  }
  both_running.wait();
  std::atomic<int> dropped{0}, ran{0};
  for (int i = 0; i < 5; ++i) {
    PoolTask t = MakeTask("jobs/later", i, [&](const TaskContext&) { ran++; });
    t.on_drop = [&] { dropped++; };
    ASSERT_TRUE(pool.Submit(std::move(t)).ok());
  }
  Status s = pool.Stop(Clock::now() + std::chrono::seconds(30));
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(checkpointed.load(), 2);
  EXPECT_EQ(dropped.load(), 5);
  EXPECT_EQ(ran.load(), 0);
  EXPECT_EQ(pool.Submit(MakeTask("jobs/z", 0, [](const TaskContext&) {})).code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(pool.Stop(Clock::now()).ok()) << "Stop is idempotent";
  TaskPoolStats st = pool.Stats();
  EXPECT_EQ(st.running, 0) << st.ToString();
  EXPECT_EQ(st.completed, 2);
  EXPECT_EQ(st.dropped, 5);
}

TEST(TaskPool, StopReportsDeadlineExceededWhenATaskIgnoresIt) {
  std::latch started(1), release(1);
  auto pool = std::make_unique<TaskPool>(TaskPoolOptions{1, 10});
  ASSERT_TRUE(pool->Submit(MakeTask("jobs/stubborn", 0, [&](const TaskContext&) {
                     started.count_down();
                     release.wait();  // ignores the stop flag
                   })).ok());
  started.wait();
  Status s = pool->Stop(Clock::now() + std::chrono::milliseconds(50));
  EXPECT_EQ(s.code(), StatusCode::kDeadlineExceeded) << s.ToString();
  EXPECT_EQ(pool->Stats().running, 1);
  release.count_down();
  pool.reset();  // the destructor joins once the task returns
}

TEST(TaskPool, FullQueueAndBadTasksAreRefused) {
  TaskPool pool(TaskPoolOptions{1, 2});
  std::latch started(1), release(1);
  ASSERT_TRUE(pool.Submit(MakeTask("g", 0, [&](const TaskContext&) {
                    started.count_down();
                    release.wait();
                  })).ok());
  started.wait();
  ASSERT_TRUE(pool.Submit(MakeTask("q", 0, [](const TaskContext&) {})).ok());
  ASSERT_TRUE(pool.Submit(MakeTask("q", 1, [](const TaskContext&) {})).ok());
  Status full = pool.Submit(MakeTask("q", 2, [](const TaskContext&) {}));
  EXPECT_EQ(full.code(), StatusCode::kResourceExhausted) << full.ToString();
  EXPECT_EQ(pool.Submit(MakeTask("", 0, [](const TaskContext&) {})).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pool.Submit(MakeTask("q", 3, nullptr)).code(), StatusCode::kInvalidArgument);
  release.count_down();
}

TEST(TaskPool, ATaskThatThrowsDoesNotKillItsWorker) {
  TaskPool pool(TaskPoolOptions{1, 10});
  std::latch after(1);
  ASSERT_TRUE(pool.Submit(MakeTask("j", 0, [](const TaskContext&) { throw std::runtime_error("boom"); })).ok());
  ASSERT_TRUE(pool.Submit(MakeTask("j", 1, [&](const TaskContext&) { after.count_down(); })).ok());
  after.wait();
  ASSERT_TRUE(pool.Stop(Clock::now() + std::chrono::seconds(30)).ok());
  EXPECT_EQ(pool.Stats().task_exceptions, 1);
  EXPECT_EQ(pool.Stats().completed, 2);
}

}  // namespace
}  // namespace weft::server
