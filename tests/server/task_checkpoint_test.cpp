// Checkpoints inside a running thread task (docs/server.md, "Checkpoints inside a task"): a task
// stopped after some rounds with its state saved, then resumed from that checkpoint, gives the
// uninterrupted task's tally bytes; so does resuming from the checkpoint of any round; a
// checkpoint of another task is ignored (the task starts over, same bytes).
#include <gtest/gtest.h>

#include <vector>

#include "server/runner/job_runner.h"
#include "tests/support/thread_json.h"

namespace weft::server {
namespace {

// Three bands, one task (16 strata x 2048 photons per round).
std::shared_ptr<const PreparedJob> Prepare(uint64_t photons, uint64_t seed) {
  const weft::v1::JobSpec spec = weft::testing::SmallThreadJobSpec(photons, seed);  // tests/support/thread_json.h
  RunnerOptions o;
  o.photons_per_task = 1 << 20;  // one task
  auto p = MakeThreadJobRunner(o)->Prepare(spec);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? *p : nullptr;
}

constexpr uint64_t kPhotons = 3 * 16 * 2048;

struct Saved {
  std::string bytes;
  uint64_t photons;
};

TEST(TaskCheckpoint, StopAfterARoundThenResumeGivesTheUninterruptedTally) {
  auto job = Prepare(kPhotons, 5);
  ASSERT_TRUE(job);
  ASSERT_EQ(job->task_count(), 1);
  auto plain = job->RunTask(0, nullptr, nullptr);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();

  // Stopped at the first round (should_stop is polled between rounds): one checkpoint, saved on stop.
  std::vector<Saved> saved;
  TaskCheckpointing save;
  save.interval_s = 1e9;  // only the save on stop
  save.save = [&](const std::string& b, uint64_t n) { saved.push_back({b, n}); };
  auto stopped = job->RunTask(0, [] { return true; }, nullptr, save);
  ASSERT_EQ(stopped.status().code(), StatusCode::kCancelled);
  ASSERT_EQ(saved.size(), 1u);
  EXPECT_GT(saved[0].photons, 0u);
  EXPECT_LT(saved[0].photons, kPhotons);

  // Resumed: it continues after the saved round (its first progress report is past it).
  TaskCheckpointing resume;
  resume.resume = saved[0].bytes;
  std::vector<uint64_t> reports;
  auto resumed = job->RunTask(0, nullptr, [&](uint64_t n) { reports.push_back(n); }, resume);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  ASSERT_FALSE(reports.empty());
  EXPECT_GT(reports.front(), saved[0].photons);
  EXPECT_EQ(reports.size(), 2u);  // rounds 2 and 3 only
  EXPECT_EQ(resumed->photons, plain->photons);
  EXPECT_EQ(resumed->tally, plain->tally);

  auto a = job->Finalize({plain->tally});
  auto b = job->Finalize({resumed->tally});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->exr, b->exr);
  EXPECT_EQ(a->summary, b->summary);
}

TEST(TaskCheckpoint, ResumingFromEveryRoundGivesTheSameBytes) {
  auto job = Prepare(kPhotons, 9);
  ASSERT_TRUE(job);
  std::vector<Saved> saved;
  TaskCheckpointing save;
  save.interval_s = 0;  // every round but the last
  save.save = [&](const std::string& b, uint64_t n) { saved.push_back({b, n}); };
  auto plain = job->RunTask(0, nullptr, nullptr, save);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  ASSERT_EQ(saved.size(), 2u);
  EXPECT_LT(saved[0].photons, saved[1].photons);
  // Saving does not change the result.
  auto bare = job->RunTask(0, nullptr, nullptr);
  ASSERT_TRUE(bare.ok());
  EXPECT_EQ(bare->tally, plain->tally);
  for (const Saved& s : saved) {
    TaskCheckpointing resume;
    resume.resume = s.bytes;
    auto r = job->RunTask(0, nullptr, nullptr, resume);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->tally, plain->tally) << "resumed after " << s.photons << " photons";
  }
}

TEST(TaskCheckpoint, ACheckpointOfAnotherTaskOrTruncatedIsIgnored) {
  constexpr uint64_t kTwoRounds = 2 * 16 * 2048;
  auto job = Prepare(kTwoRounds, 5), other = Prepare(kTwoRounds, 6);
  ASSERT_TRUE(job && other);
  std::string foreign;
  TaskCheckpointing save;
  save.interval_s = 0;
  save.save = [&](const std::string& b, uint64_t) { if (foreign.empty()) foreign = b; };
  ASSERT_TRUE(other->RunTask(0, nullptr, nullptr, save).ok());
  ASSERT_FALSE(foreign.empty());
  std::string own;
  TaskCheckpointing save_own;
  save_own.interval_s = 0;
  save_own.save = [&](const std::string& b, uint64_t) { if (own.empty()) own = b; };
  auto plain = job->RunTask(0, nullptr, nullptr, save_own);
  ASSERT_TRUE(plain.ok());
  ASSERT_FALSE(own.empty());
  for (const std::string& bad : {foreign, own.substr(0, own.size() - 8), own + "x"}) {
    TaskCheckpointing resume;
    resume.resume = bad;
    std::vector<uint64_t> reports;
    auto r = job->RunTask(0, nullptr, [&](uint64_t n) { reports.push_back(n); }, resume);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(reports.size(), 2u);  // from scratch
    EXPECT_EQ(r->tally, plain->tally);
  }
}

}  // namespace
}  // namespace weft::server
