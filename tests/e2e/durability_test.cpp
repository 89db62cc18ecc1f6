// End-to-end durability and concurrency: SIGKILL mid-job and restart (the result is bit-identical
// to an uninterrupted run), SIGTERM exits within seconds and the job resumes, and many clients
// submitting and watching at once (no job lost, none computed twice).
#include <atomic>
#include <map>
#include <mutex>
#include <set>

#include "server/runner/job_runner.h"
#include "tests/e2e/weftd_process.h"

namespace weft::e2e {
namespace {

using weft::v1::Job;

constexpr uint64_t kPerTask = 4096;

std::string InProcessDigest(const weft::v1::JobSpec& spec) {
  server::RunnerOptions o;
  o.photons_per_task = kPerTask;
  auto p = server::MakeThreadJobRunner(o)->Prepare(spec);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  if (!p.ok()) return "";
  auto out = server::RunJobInProcess(**p, 2);
  EXPECT_TRUE(out.ok()) << out.status().ToString();
  return out.ok() ? server::Sha256Hex(out->exr) : "";
}

std::vector<std::string> Flags(int workers) {
  return {"--workers", std::to_string(workers), "--photons-per-task", std::to_string(kPerTask)};
}

TEST(Durability, SigkillMidJobThenRestartGivesTheUninterruptedResult) {
  TempDir dir;
  const std::string data = dir.path() + "/data";
  const auto spec = SmallSpec(12 * kPerTask, 77);
  std::string name;
  int done_before = 0;
  {
    Weftd a(data, Flags(1));
    name = Submit(a.stub(), spec).name();
    ASSERT_TRUE(PollUntil([&] { return GetJob(a.stub(), name).progress().tasks_done() >= 3; },
                          std::chrono::seconds(60)));
    const int status = a.Kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  {
    Weftd b(data, Flags(2));
    const Job after = GetJob(b.stub(), name);
    done_before = after.progress().tasks_done();
    EXPECT_GE(done_before, 3);
    EXPECT_LT(done_before, 12) << "the job finished before the kill; make it longer";
    const Job done = WatchToEnd(b.stub(), name).back().job();
    ASSERT_EQ(done.state(), Job::SUCCEEDED) << done.error();
    EXPECT_EQ(done.progress().tasks_done(), 12);
    EXPECT_EQ(done.result().exr_digest(), InProcessDigest(spec));
  }
}

TEST(Durability, SigtermStopsWithinSecondsAndTheJobResumes) {
  TempDir dir;
  const std::string data = dir.path() + "/data";
  const auto spec = SmallSpec(40 * kPerTask, 78);
  std::string name;
  {
    Weftd a(data, Flags(2));
    name = Submit(a.stub(), spec).name();
    ASSERT_TRUE(PollUntil([&] { return GetJob(a.stub(), name).progress().tasks_done() >= 1; },
                          std::chrono::seconds(60)));
    const auto t0 = std::chrono::steady_clock::now();
    const int status = a.Kill(SIGTERM);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
    std::printf("SIGTERM to exit: %.2f s\n", secs);
    EXPECT_LT(secs, 8.0);
  }
  Weftd b(data, Flags(2));
  const Job done = WatchToEnd(b.stub(), name).back().job();
  ASSERT_EQ(done.state(), Job::SUCCEEDED) << done.error();
  EXPECT_EQ(done.result().exr_digest(), InProcessDigest(spec));
}

TEST(Durability, ManyClientsSubmittingAndWatchingAtOnce) {
  TempDir dir;
  Weftd server(dir.path() + "/data", Flags(2));
  constexpr int kClients = 8, kOwn = 2;
  std::mutex mu;
  std::map<std::string, std::set<std::string>> names_by_key;  // cache key -> job names
  std::vector<std::string> shared_names;
  std::atomic<int> failures{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
      auto stub = weft::v1::Weft::NewStub(channel);
      std::vector<Job> mine;
      for (int k = 0; k < kOwn; ++k) mine.push_back(Submit(*stub, SmallSpec(kPerTask, 1000 + c * kOwn + k)));
      mine.push_back(Submit(*stub, SmallSpec(2 * kPerTask, 999)));  // the same job for everyone
      for (const Job& j : mine) {
        const Job done = WatchToEnd(*stub, j.name()).back().job();
        if (done.state() != Job::SUCCEEDED) failures++;
        std::lock_guard<std::mutex> l(mu);
        names_by_key[done.cache_key()].insert(done.name());
        if (&j == &mine.back()) shared_names.push_back(done.name());
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(names_by_key.size(), static_cast<size_t>(kClients * kOwn + 1));
  // Every job the server lists, and how many were computed (not cache hits) per key: exactly one.
  std::map<std::string, int> computed;
  std::set<std::string> listed;
  std::string token;
  do {
    weft::v1::ListJobsRequest lr;
    lr.set_page_size(7);
    lr.set_page_token(token);
    weft::v1::ListJobsResponse resp;
    auto ctx = Ctx();
    ASSERT_TRUE(server.stub().ListJobs(ctx.get(), lr, &resp).ok());
    for (const Job& j : resp.jobs()) {
      EXPECT_TRUE(listed.insert(j.name()).second) << "listed twice: " << j.name();
      EXPECT_EQ(j.state(), Job::SUCCEEDED);
      if (!j.cache_hit()) computed[j.cache_key()]++;
    }
    token = resp.next_page_token();
  } while (!token.empty());
  EXPECT_EQ(computed.size(), names_by_key.size());
  for (const auto& [key, n] : computed) EXPECT_EQ(n, 1) << "key " << key << " computed " << n << " times";
  for (const auto& [key, names] : names_by_key)
    for (const auto& n : names) EXPECT_TRUE(listed.count(n)) << "lost: " << n;
}

}  // namespace
}  // namespace weft::e2e
