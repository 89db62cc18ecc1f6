// SqliteJobStore: round trips, idempotency, claim order, lifecycle, paging, crash recovery and
// concurrent claims.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "server/store/sqlite_job_store.h"
#include "tests/server/temp_dir.h"

namespace weft::server {
namespace {

using testing::TempDir;

std::string Key(char c) { return std::string(64, c); }

NewJob MakeJob(const std::string& spec, int32_t tasks = 2, int32_t priority = 0) {
  NewJob j;
  j.cache_key = Key('a');
  j.spec = spec;
  j.task_count = tasks;
  j.priority = priority;
  return j;
}

// A clock the test advances by hand: creation times are then exact.
struct FakeClock {
  std::shared_ptr<std::atomic<int64_t>> now = std::make_shared<std::atomic<int64_t>>(1'000'000);
  std::function<int64_t()> fn() const {
    auto n = now;
    return [n] { return n->load(); };
  }
};

std::unique_ptr<SqliteJobStore> OpenStore(const std::string& dir, std::function<int64_t()> clock = {},
                                          bool durable = true) {
  SqliteJobStoreOptions options;
  options.clock = std::move(clock);
  options.sqlite.durable = durable;
  auto store = SqliteJobStore::Open(dir, options);
  EXPECT_TRUE(store.ok()) << store.status().ToString();
  return store.ok() ? std::move(*store) : nullptr;
}

TEST(JobStore, CreateAndGetRoundTrip) {
  TempDir dir;
  FakeClock clock;
  auto store = OpenStore(dir.path(), clock.fn());
  NewJob nj = MakeJob(std::string("spec\0bytes\xff", 11), 3, 7);
  nj.request_id = "req-1";
  nj.labels = {{"owner", "ana"}, {"scene", "sofa"}};
  auto created = store->CreateJob(nj);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  EXPECT_TRUE(created->created);
  const JobRecord& j = created->job;
  EXPECT_EQ(j.id.rfind("jobs/", 0), 0u) << j.ToString();
  EXPECT_EQ(j.id.size(), 5u + 32u);

  auto got = store->GetJob(j.id);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->spec, nj.spec) << "spec bytes must come back unchanged, NULs and all";
  EXPECT_EQ(got->request_id, "req-1");
  EXPECT_EQ(got->cache_key, Key('a'));
  EXPECT_EQ(got->state, JobState::kQueued);
  EXPECT_EQ(got->priority, 7);
  EXPECT_EQ(got->create_time_us, 1'000'000);
  EXPECT_EQ(got->update_time_us, 1'000'000);
  EXPECT_EQ(got->labels, nj.labels);
  EXPECT_EQ(got->task_count, 3);
  EXPECT_EQ(got->tasks_done, 0);
  EXPECT_TRUE(got->result_digest.empty());

  auto tasks = store->ListTasks(j.id);
  ASSERT_TRUE(tasks.ok());
  ASSERT_EQ(tasks->size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ((*tasks)[i].index, i);
    EXPECT_EQ((*tasks)[i].state, TaskState::kQueued) << (*tasks)[i].ToString();
    EXPECT_EQ((*tasks)[i].attempts, 0);
  }
  EXPECT_EQ(store->GetJob("jobs/nope").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(store->GetTask(j.id, 3).status().code(), StatusCode::kNotFound);
}

TEST(JobStore, ValidationNamesTheField) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  NewJob bad = MakeJob("s");
  bad.cache_key = "ABC";
  auto r = store->CreateJob(bad);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message().rfind("cache_key:", 0), 0u) << r.status().ToString();

  bad = MakeJob("s", 0);
  r = store->CreateJob(bad);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message().rfind("task_count:", 0), 0u) << r.status().ToString();

  bad = MakeJob("");
  r = store->CreateJob(bad);
  EXPECT_EQ(r.status().message().rfind("spec:", 0), 0u) << r.status().ToString();

  bad = MakeJob(std::string(kMaxSpecBytes + 1, 'x'));
  EXPECT_EQ(store->CreateJob(bad).status().code(), StatusCode::kResourceExhausted);

  bad = MakeJob("s");
  bad.labels[""] = "v";
  EXPECT_EQ(store->CreateJob(bad).status().message().rfind("labels:", 0), 0u);

  // Nothing half-created by the rejected calls.
  auto page = store->ListJobs({});
  ASSERT_TRUE(page.ok());
  EXPECT_TRUE(page->jobs.empty());
}

TEST(JobStore, RetriedSubmitWithSameRequestIdReturnsTheExistingJob) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  NewJob nj = MakeJob("spec-1");
  nj.request_id = "client-42";
  auto first = store->CreateJob(nj);
  ASSERT_TRUE(first.ok());
  auto second = store->CreateJob(nj);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_FALSE(second->created);
  EXPECT_EQ(second->job.id, first->job.id);

  // Also after the job moved on, and across a reopen.
  ASSERT_TRUE(store->CancelJob(first->job.id, "user").ok());
  store.reset();
  store = OpenStore(dir.path());
  auto third = store->CreateJob(nj);
  ASSERT_TRUE(third.ok());
  EXPECT_FALSE(third->created);
  EXPECT_EQ(third->job.id, first->job.id);
  EXPECT_EQ(third->job.state, JobState::kCancelled);

  // Same request id, different spec: refused, naming request_id.
  NewJob other = nj;
  other.spec = "spec-2";
  auto clash = store->CreateJob(other);
  EXPECT_EQ(clash.status().code(), StatusCode::kAlreadyExists);
  EXPECT_EQ(clash.status().message().rfind("request_id:", 0), 0u) << clash.status().ToString();

  // No request id: every submit is a new job.
  NewJob anon = MakeJob("spec-1");
  auto a1 = store->CreateJob(anon);
  auto a2 = store->CreateJob(anon);
  ASSERT_TRUE(a1.ok() && a2.ok());
  EXPECT_NE(a1->job.id, a2->job.id);
  EXPECT_TRUE(a1->created && a2->created);
}

TEST(JobStore, ClaimOrderIsPriorityThenAgeThenTaskIndex) {
  TempDir dir;
  FakeClock clock;
  auto store = OpenStore(dir.path(), clock.fn());
  auto make = [&](const char* name, int priority, int64_t t) {
    clock.now->store(t);
    auto r = store->CreateJob(MakeJob(name, 2, priority));
    EXPECT_TRUE(r.ok());
    return r->job.id;
  };
  const std::string a = make("A", 0, 100);
  const std::string d = make("D", 0, 100);  // same time as A, submitted after it
  const std::string c = make("C", 5, 300);
  const std::string b = make("B", 5, 200);  // older than C at the same priority
  const std::string neg = make("N", -3, 50);  // oldest, but lowest priority
  const std::vector<std::pair<std::string, int>> expected = {
      {b, 0}, {b, 1}, {c, 0}, {c, 1}, {a, 0}, {a, 1}, {d, 0}, {d, 1}, {neg, 0}, {neg, 1}};
  for (const auto& [job, index] : expected) {
    auto claim = store->ClaimNextTask("w");
    ASSERT_TRUE(claim.ok()) << claim.status().ToString();
    ASSERT_TRUE(claim->has_value());
    EXPECT_EQ((*claim)->task.job_id, job) << "claimed " << (*claim)->job.ToString();
    EXPECT_EQ((*claim)->task.index, index);
    EXPECT_EQ((*claim)->task.state, TaskState::kRunning);
    EXPECT_EQ((*claim)->task.attempts, 1);
    EXPECT_EQ((*claim)->task.worker, "w");
    EXPECT_EQ((*claim)->job.state, JobState::kRunning);
    EXPECT_EQ((*claim)->job.spec.size(), 1u);
  }
  auto none = store->ClaimNextTask("w");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
}

TEST(JobStore, TaskLifecycleCheckpointCompleteFinish) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  auto job = store->CreateJob(MakeJob("s", 2));
  ASSERT_TRUE(job.ok());
  const std::string id = job->job.id;
  auto c0 = store->ClaimNextTask("w0");
  auto c1 = store->ClaimNextTask("w1");
  ASSERT_TRUE(c0.ok() && c0->has_value() && c1.ok() && c1->has_value());
  const TaskLease l0 = (*c0)->lease(), l1 = (*c1)->lease();

  ASSERT_TRUE(store->SaveCheckpoint(l0, "tally@100", 100).ok());
  ASSERT_TRUE(store->SaveCheckpoint(l0, "tally@200", 200).ok());
  auto t0 = store->GetTask(id, 0);
  ASSERT_TRUE(t0.ok());
  EXPECT_EQ(t0->checkpoint, "tally@200");
  EXPECT_EQ(t0->photons_done, 200);
  Status down = store->SaveCheckpoint(l0, "tally@150", 150);
  EXPECT_EQ(down.code(), StatusCode::kInvalidArgument) << down.ToString();
  EXPECT_EQ(down.message().rfind("photons_done:", 0), 0u);

  auto early = store->FinishJob(id, Key('d'));
  EXPECT_EQ(early.status().code(), StatusCode::kFailedPrecondition) << early.status().ToString();

  auto done0 = store->CompleteTask(l0, "final0", 300);
  ASSERT_TRUE(done0.ok()) << done0.status().ToString();
  EXPECT_EQ(*done0, 1);
  EXPECT_EQ(store->SaveCheckpoint(l0, "late", 400).code(), StatusCode::kFailedPrecondition);
  auto done1 = store->CompleteTask(l1, "final1", 300);
  ASSERT_TRUE(done1.ok());
  EXPECT_EQ(*done1, 2);

  EXPECT_EQ(store->FinishJob(id, "xyz").status().code(), StatusCode::kInvalidArgument);
  auto fin = store->FinishJob(id, Key('d'));
  ASSERT_TRUE(fin.ok()) << fin.status().ToString();
  EXPECT_EQ(fin->state, JobState::kSucceeded);
  EXPECT_EQ(fin->result_digest, Key('d'));
  EXPECT_EQ(fin->tasks_done, 2);
  auto tasks = store->ListTasks(id);
  ASSERT_TRUE(tasks.ok());
  EXPECT_EQ((*tasks)[0].checkpoint, "final0");
  EXPECT_EQ((*tasks)[1].state, TaskState::kSucceeded);
  // Terminal stays terminal.
  auto cancel = store->CancelJob(id, "too late");
  ASSERT_TRUE(cancel.ok());
  EXPECT_EQ(cancel->state, JobState::kSucceeded);
  EXPECT_EQ(store->FinishJob(id, Key('e')).status().code(), StatusCode::kFailedPrecondition);
}

TEST(JobStore, CancelStopsClaimsAndTellsRunningWorkers) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  auto job = store->CreateJob(MakeJob("s", 3));
  ASSERT_TRUE(job.ok());
  auto c = store->ClaimNextTask("w");
  ASSERT_TRUE(c.ok() && c->has_value());
  auto active = store->FindActiveJobByCacheKey(Key('a'));
  ASSERT_TRUE(active.ok() && active->has_value());
  EXPECT_EQ((*active)->id, job->job.id);

  auto cancelled = store->CancelJob(job->job.id, "user asked");
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  EXPECT_EQ(cancelled->error_message, "user asked");
  EXPECT_EQ(store->SaveCheckpoint((*c)->lease(), "x", 1).code(), StatusCode::kCancelled);
  EXPECT_EQ(store->CompleteTask((*c)->lease(), "x", 1).status().code(), StatusCode::kCancelled);
  auto next = store->ClaimNextTask("w");
  ASSERT_TRUE(next.ok());
  EXPECT_FALSE(next->has_value());
  auto tasks = store->ListTasks(job->job.id);
  ASSERT_TRUE(tasks.ok());
  for (const auto& t : *tasks) EXPECT_EQ(t.state, TaskState::kCancelled) << t.ToString();
  active = store->FindActiveJobByCacheKey(Key('a'));
  ASSERT_TRUE(active.ok());
  EXPECT_FALSE(active->has_value());
  EXPECT_EQ(store->CancelJob("jobs/none", "").status().code(), StatusCode::kNotFound);
}

TEST(JobStore, FailJobCancelsRemainingTasks) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  auto job = store->CreateJob(MakeJob("s", 2));
  ASSERT_TRUE(job.ok());
  auto failed = store->FailJob(job->job.id, "mie: did not converge");
  ASSERT_TRUE(failed.ok());
  EXPECT_EQ(failed->state, JobState::kFailed);
  EXPECT_EQ(failed->error_message, "mie: did not converge");
  auto claim = store->ClaimNextTask("w");
  ASSERT_TRUE(claim.ok());
  EXPECT_FALSE(claim->has_value());
}

TEST(JobStore, StaleLeaseCannotOverwriteANewerClaim) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  ASSERT_TRUE(store->CreateJob(MakeJob("s", 1)).ok());
  auto first = store->ClaimNextTask("old");
  ASSERT_TRUE(first.ok() && first->has_value());
  ASSERT_TRUE(store->SaveCheckpoint((*first)->lease(), "old@10", 10).ok());
  auto requeued = store->RequeueRunning();
  ASSERT_TRUE(requeued.ok());
  EXPECT_EQ(*requeued, 1);
  auto second = store->ClaimNextTask("new");
  ASSERT_TRUE(second.ok() && second->has_value());
  EXPECT_EQ((*second)->task.attempts, 2);
  EXPECT_EQ((*second)->task.checkpoint, "old@10") << "the new claim resumes from the checkpoint";
  Status stale = store->SaveCheckpoint((*first)->lease(), "old@20", 20);
  EXPECT_EQ(stale.code(), StatusCode::kFailedPrecondition) << stale.ToString();
  EXPECT_TRUE(store->SaveCheckpoint((*second)->lease(), "new@20", 20).ok());
}

TEST(JobStore, RequeueTaskKeepsCheckpointForGracefulStop) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  auto job = store->CreateJob(MakeJob("s", 1));
  ASSERT_TRUE(job.ok());
  auto c = store->ClaimNextTask("w");
  ASSERT_TRUE(c.ok() && c->has_value());
  ASSERT_TRUE(store->RequeueTask((*c)->lease(), "partial@500", 500).ok());
  auto t = store->GetTask(job->job.id, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TaskState::kQueued);
  EXPECT_EQ(t->checkpoint, "partial@500");
  EXPECT_EQ(t->photons_done, 500);
  EXPECT_EQ(store->RequeueTask((*c)->lease(), "again", 500).code(), StatusCode::kFailedPrecondition);
  auto again = store->ClaimNextTask("w2");
  ASSERT_TRUE(again.ok() && again->has_value());
  EXPECT_EQ((*again)->task.checkpoint, "partial@500");
  EXPECT_EQ((*again)->task.attempts, 2);
}

TEST(JobStore, ListJobsFiltersAndPages) {
  TempDir dir;
  FakeClock clock;
  auto store = OpenStore(dir.path(), clock.fn());
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) {
    clock.now->store(1000 + (i / 2));  // pairs share a creation time: paging must break ties by order
    NewJob nj = MakeJob("s" + std::to_string(i), 1);
    nj.labels["team"] = i % 2 ? "odd" : "even";
    if (i == 3) nj.labels["vip"] = "";
    auto r = store->CreateJob(nj);
    ASSERT_TRUE(r.ok());
    ids.push_back(r->job.id);
  }
  ASSERT_TRUE(store->CancelJob(ids[1], "").ok());
  ASSERT_TRUE(store->CancelJob(ids[4], "").ok());

  // All jobs, three per page, newest first, each exactly once.
  std::vector<std::string> seen;
  ListJobsQuery q;
  q.page_size = 3;
  int pages = 0;
  do {
    auto page = store->ListJobs(q);
    ASSERT_TRUE(page.ok()) << page.status().ToString();
    ++pages;
    for (const auto& j : page->jobs) seen.push_back(j.id);
    q.page_token = page->next_page_token;
  } while (!q.page_token.empty());
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(seen, std::vector<std::string>(ids.rbegin(), ids.rend()));

  ListJobsQuery by_state;
  by_state.state = JobState::kCancelled;
  auto cancelled = store->ListJobs(by_state);
  ASSERT_TRUE(cancelled.ok());
  ASSERT_EQ(cancelled->jobs.size(), 2u);
  EXPECT_EQ(cancelled->jobs[0].id, ids[4]);
  EXPECT_EQ(cancelled->jobs[1].id, ids[1]);

  ListJobsQuery by_label;
  by_label.label_key = "team";
  by_label.label_value = "odd";
  by_label.state = JobState::kQueued;
  auto odd = store->ListJobs(by_label);
  ASSERT_TRUE(odd.ok());
  ASSERT_EQ(odd->jobs.size(), 2u);  // 3 and 5 (1 is cancelled)
  EXPECT_EQ(odd->jobs[0].id, ids[5]);
  EXPECT_EQ(odd->jobs[1].id, ids[3]);

  ListJobsQuery has_key;
  has_key.label_key = "vip";
  auto vip = store->ListJobs(has_key);
  ASSERT_TRUE(vip.ok());
  ASSERT_EQ(vip->jobs.size(), 1u);
  EXPECT_EQ(vip->jobs[0].id, ids[3]);

  // Bad tokens and sizes name the field.
  ListJobsQuery bad;
  bad.page_token = "zz";
  auto r = store->ListJobs(bad);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message().rfind("page_token:", 0), 0u) << r.status().ToString();
  ListJobsQuery first;
  first.page_size = 2;
  auto p1 = store->ListJobs(first);
  ASSERT_TRUE(p1.ok());
  ASSERT_FALSE(p1->next_page_token.empty());
  ListJobsQuery other_filter;
  other_filter.state = JobState::kQueued;
  other_filter.page_token = p1->next_page_token;
  EXPECT_EQ(store->ListJobs(other_filter).status().code(), StatusCode::kInvalidArgument);
  ListJobsQuery big;
  big.page_size = 5000;
  EXPECT_EQ(store->ListJobs(big).status().message().rfind("page_size:", 0), 0u);
}

TEST(JobStore, CrashBeforeFinishJobLeavesJobReadyToFinish) {
  TempDir dir;
  std::string id;
  {
    auto store = OpenStore(dir.path());
    auto job = store->CreateJob(MakeJob("s", 2));
    auto other = store->CreateJob(MakeJob("t", 2));  // not done: must not be listed
    ASSERT_TRUE(job.ok() && other.ok());
    id = job->job.id;
    for (int i = 0; i < 2; ++i) {
      auto c = store->ClaimNextTask("w");
      ASSERT_TRUE(c.ok() && c->has_value());
      ASSERT_EQ((*c)->task.job_id, id);
      ASSERT_TRUE(store->CompleteTask((*c)->lease(), "final", 10).ok());
    }
  }  // "crash" before FinishJob
  auto store = OpenStore(dir.path());
  ASSERT_TRUE(store->RequeueRunning().ok());
  auto ready = store->ListJobsReadyToFinish();
  ASSERT_TRUE(ready.ok()) << ready.status().ToString();
  ASSERT_EQ(ready->size(), 1u);
  EXPECT_EQ((*ready)[0].id, id);
  EXPECT_EQ((*ready)[0].tasks_done, 2);
  ASSERT_TRUE(store->FinishJob(id, Key('f')).ok());
  ready = store->ListJobsReadyToFinish();
  ASSERT_TRUE(ready.ok());
  EXPECT_TRUE(ready->empty());
}

TEST(JobStore, StatsCountJobsAndTheQueue) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  auto a = store->CreateJob(MakeJob("a", 3));
  auto b = store->CreateJob(MakeJob("b", 2));
  auto c = store->CreateJob(MakeJob("c", 1));
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_TRUE(store->CancelJob(c->job.id, "").ok());
  auto claim = store->ClaimNextTask("w");  // a's task 0
  ASSERT_TRUE(claim.ok() && claim->has_value());
  auto st = store->Stats();
  ASSERT_TRUE(st.ok()) << st.status().ToString();
  EXPECT_EQ(st->jobs_in(JobState::kRunning), 1) << st->ToString();
  EXPECT_EQ(st->jobs_in(JobState::kQueued), 1);
  EXPECT_EQ(st->jobs_in(JobState::kCancelled), 1);
  EXPECT_EQ(st->tasks_queued, 4);  // a: 2 left, b: 2; c's task is cancelled
  EXPECT_EQ(st->tasks_running, 1);
}

TEST(JobStore, DeleteFinishedJobsKeepsLiveOnesAndFreesRequestIds) {
  TempDir dir;
  FakeClock clock;
  auto store = OpenStore(dir.path(), clock.fn());
  NewJob old_done = MakeJob("old", 1);
  old_done.request_id = "r-old";
  old_done.labels["k"] = "v";
  auto o = store->CreateJob(old_done);
  auto live = store->CreateJob(MakeJob("live", 1));
  ASSERT_TRUE(o.ok() && live.ok());
  ASSERT_TRUE(store->CancelJob(o->job.id, "").ok());
  clock.now->store(5'000'000);
  auto recent = store->CreateJob(MakeJob("recent", 1));
  ASSERT_TRUE(recent.ok());
  ASSERT_TRUE(store->CancelJob(recent->job.id, "").ok());

  auto deleted = store->DeleteFinishedJobs(/*before_us=*/2'000'000);
  ASSERT_TRUE(deleted.ok()) << deleted.status().ToString();
  EXPECT_EQ(*deleted, 1);
  EXPECT_EQ(store->GetJob(o->job.id).status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(store->GetJob(live->job.id).ok()) << "a QUEUED job is never deleted, however old";
  EXPECT_TRUE(store->GetJob(recent->job.id).ok());
  ListJobsQuery by_label;
  by_label.label_key = "k";
  auto page = store->ListJobs(by_label);
  ASSERT_TRUE(page.ok());
  EXPECT_TRUE(page->jobs.empty()) << "labels go with the job";
  auto again = store->CreateJob(old_done);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->created) << "the request id is free again";
}

TEST(JobStore, ListingCanLeaveOutSpecs) {
  TempDir dir;
  auto store = OpenStore(dir.path());
  ASSERT_TRUE(store->CreateJob(MakeJob(std::string(1000, 's'), 1)).ok());
  ListJobsQuery q;
  q.include_spec = false;
  auto page = store->ListJobs(q);
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->jobs.size(), 1u);
  EXPECT_TRUE(page->jobs[0].spec.empty());
  EXPECT_EQ(page->jobs[0].state, JobState::kQueued) << "other columns keep their positions";
  EXPECT_EQ(page->jobs[0].task_count, 1);
  auto full = store->ListJobs({});
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->jobs[0].spec.size(), 1000u);
}

// The real thing: a child process writes through the store and is killed with SIGKILL (no
// destructor, no close). Everything it committed must be there after reopening.
TEST(JobStore, SurvivesSigkillAndRequeuesRunningTasksWithCheckpoints) {
  TempDir dir;
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    auto opened = SqliteJobStore::Open(dir.path());
    if (!opened.ok()) _exit(3);
    auto& store = *opened;
    NewJob nj = MakeJob("spec", 4);
    nj.request_id = "crash-1";
    auto job = store->CreateJob(nj);
    if (!job.ok()) _exit(4);
    for (int i = 0; i < 3; ++i) {
      auto c = store->ClaimNextTask("child");
      if (!c.ok() || !c->has_value()) _exit(5);
      if (!store->SaveCheckpoint((*c)->lease(), "tally-" + std::to_string(i), 100 * (i + 1)).ok()) _exit(6);
      if (i == 0 && !store->CompleteTask((*c)->lease(), "final-0", 1000).ok()) _exit(7);
    }
    const std::string& id = job->job.id;
    if (write(fds[1], id.data(), id.size()) != static_cast<ssize_t>(id.size())) _exit(8);
    close(fds[1]);
    raise(SIGKILL);
    _exit(9);  // not reached
  }
  close(fds[1]);
  char buf[64] = {0};
  const ssize_t n = read(fds[0], buf, sizeof buf - 1);
  close(fds[0]);
  int wstatus = 0;
  ASSERT_EQ(waitpid(pid, &wstatus, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(wstatus) && WTERMSIG(wstatus) == SIGKILL)
      << "child exited with code " << (WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1);
  ASSERT_GT(n, 0);
  const std::string id(buf, n);

  auto store = OpenStore(dir.path());
  auto before = store->ListTasks(id);
  ASSERT_TRUE(before.ok()) << before.status().ToString();
  ASSERT_EQ(before->size(), 4u);
  EXPECT_EQ((*before)[0].state, TaskState::kSucceeded);
  EXPECT_EQ((*before)[1].state, TaskState::kRunning) << "a crash leaves claimed tasks RUNNING";
  EXPECT_EQ((*before)[2].state, TaskState::kRunning);
  EXPECT_EQ((*before)[3].state, TaskState::kQueued);

  auto requeued = store->RequeueRunning();
  ASSERT_TRUE(requeued.ok());
  EXPECT_EQ(*requeued, 2);
  auto after = store->ListTasks(id);
  ASSERT_TRUE(after.ok());
  EXPECT_EQ((*after)[0].checkpoint, "final-0");
  EXPECT_EQ((*after)[0].photons_done, 1000);
  for (int i = 1; i < 3; ++i) {
    EXPECT_EQ((*after)[i].state, TaskState::kQueued);
    EXPECT_EQ((*after)[i].checkpoint, "tally-" + std::to_string(i)) << (*after)[i].ToString();
    EXPECT_EQ((*after)[i].photons_done, 100 * (i + 1));
    EXPECT_EQ((*after)[i].attempts, 1);
  }
  auto job = store->GetJob(id);
  ASSERT_TRUE(job.ok());
  EXPECT_EQ(job->state, JobState::kRunning);
  EXPECT_EQ(job->tasks_done, 1);
  // The three unfinished tasks are claimable again, lowest index first, resuming from checkpoints.
  for (int i = 1; i < 4; ++i) {
    auto c = store->ClaimNextTask("restarted");
    ASSERT_TRUE(c.ok() && c->has_value());
    EXPECT_EQ((*c)->task.index, i);
    EXPECT_EQ((*c)->task.attempts, i < 3 ? 2 : 1);
  }
  // The request id survived too.
  NewJob retry = MakeJob("spec", 4);
  retry.request_id = "crash-1";
  auto again = store->CreateJob(retry);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->job.id, id);
}

// A snapshot of the files taken while the store is open (the state a crash would leave on disk).
TEST(JobStore, CopyOfOpenDatabaseFilesHoldsEveryCommit) {
  TempDir dir;
  namespace fs = std::filesystem;
  fs::create_directories(dir.Sub("live"));
  fs::create_directories(dir.Sub("copy"));
  auto store = OpenStore(dir.Sub("live"));
  auto job = store->CreateJob(MakeJob("spec", 2));
  ASSERT_TRUE(job.ok());
  auto c = store->ClaimNextTask("w");
  ASSERT_TRUE(c.ok() && c->has_value());
  ASSERT_TRUE(store->SaveCheckpoint((*c)->lease(), "mid-way", 77).ok());
  for (const char* f : {"jobs.sqlite", "jobs.sqlite-wal"}) {
    ASSERT_TRUE(fs::exists(dir.Sub(std::string("live/") + f))) << f;
    fs::copy_file(dir.Sub(std::string("live/") + f), dir.Sub(std::string("copy/") + f));
  }
  auto copy = OpenStore(dir.Sub("copy"));
  ASSERT_NE(copy, nullptr);
  auto requeued = copy->RequeueRunning();
  ASSERT_TRUE(requeued.ok());
  EXPECT_EQ(*requeued, 1);
  auto t = copy->GetTask(job->job.id, 0);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->checkpoint, "mid-way");
  EXPECT_EQ(t->photons_done, 77);
  EXPECT_EQ(t->state, TaskState::kQueued);
}

// Eight threads, each with its own connection (as separate processes would have), claim until the
// queue is empty: every task is handed out exactly once.
TEST(JobStore, ConcurrentClaimsFromEightConnectionsNeverDuplicate) {
  TempDir dir;
  constexpr int kJobs = 4, kTasksPerJob = 60, kThreads = 8;
  {
    auto store = OpenStore(dir.path(), {}, /*durable=*/false);
    for (int j = 0; j < kJobs; ++j) ASSERT_TRUE(store->CreateJob(MakeJob("s" + std::to_string(j), kTasksPerJob, j)).ok());
  }
  std::vector<std::vector<std::pair<std::string, int>>> claimed(kThreads);
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      auto store = OpenStore(dir.path(), {}, /*durable=*/false);
      if (!store) {
        ++errors;
        return;
      }
      for (;;) {
        auto c = store->ClaimNextTask("w" + std::to_string(t));
        if (!c.ok()) {
          ++errors;
          ADD_FAILURE() << c.status().ToString();
          return;
        }
        if (!c->has_value()) return;
        claimed[t].emplace_back((*c)->task.job_id, (*c)->task.index);
        if (!store->CompleteTask((*c)->lease(), "t", 1).ok()) ++errors;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(errors.load(), 0);
  std::set<std::pair<std::string, int>> unique;
  size_t total = 0;
  for (const auto& v : claimed) {
    total += v.size();
    unique.insert(v.begin(), v.end());
  }
  EXPECT_EQ(total, static_cast<size_t>(kJobs * kTasksPerJob));
  EXPECT_EQ(unique.size(), total) << "a task was handed out twice";
  auto store = OpenStore(dir.path());
  auto page = store->ListJobs({});
  ASSERT_TRUE(page.ok());
  for (const auto& j : page->jobs) EXPECT_EQ(j.tasks_done, kTasksPerJob) << j.ToString();
}

// The same with threads sharing one store object (the weftd case).
TEST(JobStore, ConcurrentClaimsOnOneObjectNeverDuplicate) {
  TempDir dir;
  auto store = OpenStore(dir.path(), {}, /*durable=*/false);
  ASSERT_TRUE(store->CreateJob(MakeJob("s", 200)).ok());
  std::vector<std::atomic<int>> hits(200);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&] {
      for (;;) {
        auto c = store->ClaimNextTask("w");
        if (!c.ok() || !c->has_value()) return;
        hits[(*c)->task.index]++;
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int i = 0; i < 200; ++i) EXPECT_EQ(hits[i].load(), 1) << "task " << i;
}

TEST(JobStore, SchemaIsVersionedAndANewerSchemaIsRefused) {
  TempDir dir;
  {
    auto store = OpenStore(dir.path());
    ASSERT_NE(store, nullptr);
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(dir.Sub("jobs.sqlite").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT MAX(version) FROM schema_migrations", -1, &q, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(q, 0), 1);
  sqlite3_finalize(q);
  sqlite3_stmt* jm = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &jm, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(jm), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(jm, 0)), "wal");
  sqlite3_finalize(jm);
  ASSERT_EQ(sqlite3_exec(db, "INSERT INTO schema_migrations VALUES(99, 'future', 0)", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto reopened = SqliteJobStore::Open(dir.path());
  EXPECT_EQ(reopened.status().code(), StatusCode::kFailedPrecondition) << reopened.status().ToString();
}

TEST(JobStore, UnusableDataDirIsFailedPrecondition) {
  TempDir dir;
  // A regular file where the directory should be.
  FILE* f = std::fopen(dir.Sub("file").c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
  auto r = SqliteJobStore::Open(dir.Sub("file"));
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << r.status().ToString();
  EXPECT_EQ(SqliteJobStore::Open("").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace weft::server
