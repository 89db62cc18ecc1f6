// Model-based test of SqliteJobStore: random sequences of operations (fixed seeds) are applied to
// the store and to a plain in-memory model of the contract in job_store.h; every result code,
// every claim and, periodically, the whole state must agree. Restarts (close, reopen,
// RequeueRunning) are part of the sequence.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "server/store/sqlite_job_store.h"
#include "tests/server/temp_dir.h"

namespace weft::server {
namespace {

using testing::TempDir;

struct ModelTask {
  TaskState state = TaskState::kQueued;
  int32_t attempts = 0;
  int64_t photons = 0;
  std::string checkpoint;
};

struct ModelJob {
  std::string id;
  JobState state = JobState::kQueued;
  int32_t priority = 0;
  int64_t create_us = 0;
  int64_t order = 0;  // submission order
  int32_t tasks_done = 0;
  std::vector<ModelTask> tasks;
};

class Model {
 public:
  std::vector<ModelJob> jobs;

  ModelJob* Find(const std::string& id) {
    for (auto& j : jobs) {
      if (j.id == id) return &j;
    }
    return nullptr;
  }

  // The task ClaimNextTask must return, per the header's order.
  std::optional<std::pair<size_t, int32_t>> NextClaim() const {
    std::optional<std::pair<size_t, int32_t>> best;
    for (size_t j = 0; j < jobs.size(); ++j) {
      const ModelJob& job = jobs[j];
      if (IsTerminal(job.state)) continue;
      int32_t first = -1;
      for (size_t t = 0; t < job.tasks.size(); ++t) {
        if (job.tasks[t].state == TaskState::kQueued) {
          first = static_cast<int32_t>(t);
          break;
        }
      }
      if (first < 0) continue;
      if (!best) {
        best = {{j, first}};
        continue;
      }
      const ModelJob& b = jobs[best->first];
      const bool sooner = job.priority != b.priority ? job.priority > b.priority
                          : job.create_us != b.create_us ? job.create_us < b.create_us
                                                         : job.order < b.order;
      if (sooner) best = {{j, first}};
    }
    return best;
  }

  // Expected status of SaveCheckpoint/CompleteTask/RequeueTask for a lease.
  StatusCode LeaseCode(const TaskLease& lease, int64_t photons) {
    ModelJob* job = Find(lease.job_id);
    if (job == nullptr) return StatusCode::kNotFound;
    if (job->state == JobState::kCancelled) return StatusCode::kCancelled;
    if (IsTerminal(job->state)) return StatusCode::kFailedPrecondition;
    const ModelTask& t = job->tasks[lease.index];
    if (t.attempts != lease.attempt) return StatusCode::kFailedPrecondition;
    if (t.state != TaskState::kRunning) return StatusCode::kFailedPrecondition;
    if (photons < t.photons) return StatusCode::kInvalidArgument;
    return StatusCode::kOk;
  }

  void Terminate(ModelJob& job, JobState state) {
    if (IsTerminal(job.state)) return;
    job.state = state;
    for (auto& t : job.tasks) {
      if (!IsTerminal(t.state)) t.state = TaskState::kCancelled;
    }
  }
};

void ExpectSameState(JobStore& store, Model& model, const std::string& where) {
  for (const ModelJob& mj : model.jobs) {
    auto job = store.GetJob(mj.id);
    ASSERT_TRUE(job.ok()) << where << ": " << job.status().ToString();
    EXPECT_EQ(job->state, mj.state) << where << ": " << job->ToString();
    EXPECT_EQ(job->tasks_done, mj.tasks_done) << where << ": " << job->ToString();
    auto tasks = store.ListTasks(mj.id);
    ASSERT_TRUE(tasks.ok());
    ASSERT_EQ(tasks->size(), mj.tasks.size());
    for (size_t i = 0; i < mj.tasks.size(); ++i) {
      const TaskRecord& t = (*tasks)[i];
      EXPECT_EQ(t.state, mj.tasks[i].state) << where << ": " << t.ToString();
      EXPECT_EQ(t.attempts, mj.tasks[i].attempts) << where << ": " << t.ToString();
      EXPECT_EQ(t.photons_done, mj.tasks[i].photons) << where << ": " << t.ToString();
      EXPECT_EQ(t.checkpoint, mj.tasks[i].checkpoint) << where << ": " << t.ToString();
    }
  }
  auto stats = store.Stats();
  ASSERT_TRUE(stats.ok());
  int64_t queued = 0, running = 0;
  for (const ModelJob& mj : model.jobs) {
    for (const ModelTask& t : mj.tasks) {
      queued += t.state == TaskState::kQueued && !IsTerminal(mj.state);
      running += t.state == TaskState::kRunning;
    }
  }
  EXPECT_EQ(stats->tasks_queued, queued) << where << ": " << stats->ToString();
  EXPECT_EQ(stats->tasks_running, running) << where << ": " << stats->ToString();
}

void RunSequence(uint64_t seed, int ops) {
  TempDir dir;
  auto now = std::make_shared<int64_t>(1000);
  SqliteJobStoreOptions options;
  options.sqlite.durable = false;  // durability is tested elsewhere; this test is about logic
  options.clock = [now] { return *now; };
  auto open = [&] {
    auto s = SqliteJobStore::Open(dir.path(), options);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return std::move(s).value();
  };
  std::unique_ptr<SqliteJobStore> store = open();
  Model model;
  std::vector<TaskLease> leases;  // every lease ever handed out (old ones go stale)
  Rng rng(seed);
  int64_t order = 0;
  const std::string key(64, 'c');

  for (int op = 0; op < ops; ++op) {
    const std::string where = "seed " + std::to_string(seed) + " op " + std::to_string(op);
    *now += rng.UniformInt(2);  // equal creation times happen: the tie-break is submission order
    const uint32_t kind = rng.UniformInt(100);
    if (kind < 15) {  // create
      NewJob nj;
      nj.cache_key = key;
      nj.spec = "spec" + std::to_string(op);
      nj.priority = static_cast<int32_t>(rng.UniformInt(3));
      nj.task_count = 1 + static_cast<int32_t>(rng.UniformInt(4));
      auto r = store->CreateJob(nj);
      ASSERT_TRUE(r.ok()) << where << ": " << r.status().ToString();
      ModelJob mj;
      mj.id = r->job.id;
      mj.priority = nj.priority;
      mj.create_us = *now;
      mj.order = order++;
      mj.tasks.resize(nj.task_count);
      model.jobs.push_back(mj);
    } else if (kind < 40) {  // claim
      auto expected = model.NextClaim();
      auto c = store->ClaimNextTask("w");
      ASSERT_TRUE(c.ok()) << where << ": " << c.status().ToString();
      ASSERT_EQ(c->has_value(), expected.has_value()) << where;
      if (!expected) continue;
      ModelJob& mj = model.jobs[expected->first];
      ASSERT_EQ((*c)->task.job_id, mj.id) << where << " claimed " << (*c)->task.ToString();
      ASSERT_EQ((*c)->task.index, expected->second) << where;
      ModelTask& mt = mj.tasks[expected->second];
      mt.state = TaskState::kRunning;
      mt.attempts += 1;
      mj.state = JobState::kRunning;
      EXPECT_EQ((*c)->task.checkpoint, mt.checkpoint) << where << ": a claim resumes from the checkpoint";
      leases.push_back((*c)->lease());
    } else if (kind < 75 && !leases.empty()) {  // checkpoint / complete / requeue on some lease
      const TaskLease lease = leases[rng.UniformInt(static_cast<uint32_t>(leases.size()))];
      ModelJob* mj = model.Find(lease.job_id);
      const int64_t photons = mj->tasks[lease.index].photons + static_cast<int64_t>(rng.UniformInt(5)) - 1;
      const std::string blob = "ck" + std::to_string(op);
      const StatusCode expected = model.LeaseCode(lease, photons);
      const uint32_t which = rng.UniformInt(3);
      StatusCode got;
      if (which == 0) {
        got = store->SaveCheckpoint(lease, blob, photons).code();
      } else if (which == 1) {
        got = store->CompleteTask(lease, blob, photons).status().code();
      } else {
        got = store->RequeueTask(lease, blob, photons).code();
      }
      ASSERT_EQ(got, expected) << where << " op kind " << which << " on " << lease.job_id << "#" << lease.index;
      if (expected == StatusCode::kOk) {
        ModelTask& mt = mj->tasks[lease.index];
        mt.checkpoint = blob;
        mt.photons = photons;
        if (which == 1) {
          mt.state = TaskState::kSucceeded;
          mj->tasks_done += 1;
        } else if (which == 2) {
          mt.state = TaskState::kQueued;
        }
      }
    } else if (kind < 82 && !model.jobs.empty()) {  // cancel or fail
      ModelJob& mj = model.jobs[rng.UniformInt(static_cast<uint32_t>(model.jobs.size()))];
      const bool cancel = rng.UniformInt(2) == 0;
      auto r = cancel ? store->CancelJob(mj.id, "c") : store->FailJob(mj.id, "f");
      ASSERT_TRUE(r.ok()) << where << ": " << r.status().ToString();
      model.Terminate(mj, cancel ? JobState::kCancelled : JobState::kFailed);
      EXPECT_EQ(r->state, mj.state) << where;
    } else if (kind < 92 && !model.jobs.empty()) {  // finish
      ModelJob& mj = model.jobs[rng.UniformInt(static_cast<uint32_t>(model.jobs.size()))];
      StatusCode expected = StatusCode::kOk;
      if (mj.state == JobState::kCancelled) {
        expected = StatusCode::kCancelled;
      } else if (IsTerminal(mj.state) || mj.tasks_done != static_cast<int32_t>(mj.tasks.size())) {
        expected = StatusCode::kFailedPrecondition;
      }
      auto r = store->FinishJob(mj.id, std::string(64, 'd'));
      ASSERT_EQ(r.status().code(), expected) << where << ": " << r.status().ToString();
      if (expected == StatusCode::kOk) mj.state = JobState::kSucceeded;
    } else if (kind >= 97) {  // restart: drop the object, reopen, requeue what was running
      store.reset();
      store = open();
      int64_t running = 0;
      for (auto& mj : model.jobs) {
        for (auto& t : mj.tasks) {
          if (t.state == TaskState::kRunning) {
            t.state = TaskState::kQueued;
            ++running;
          }
        }
      }
      auto r = store->RequeueRunning();
      ASSERT_TRUE(r.ok());
      ASSERT_EQ(*r, running) << where;
    }
    if (op % 25 == 0) {
      ExpectSameState(*store, model, where);
      if (::testing::Test::HasFailure()) return;
    }
  }
  ExpectSameState(*store, model, "end of seed " + std::to_string(seed));
}

TEST(JobStoreModel, RandomSequencesAgreeWithTheModel) {
  for (uint64_t seed : {1, 2, 3}) {
    RunSequence(seed, 400);
    if (HasFailure()) return;
  }
}

}  // namespace
}  // namespace weft::server
