// End-to-end fabric jobs: a real weftd runs a fabric job (its thread jobs through the server's
// cache, the fabric Monte Carlo in tasks over incident cells); its EXR equals `weft run`'s brdf.exr
// byte for byte; a resubmit is a cache hit; cached thread results are reused (no child job, no
// photons); identical threads of concurrent fabric jobs are computed once; the CACHE_CHECK stage;
// bad fabric specs. Kill -9 and resume: fabric_durability_test.cpp.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "tests/e2e/fabric_spec.h"

namespace weft::e2e {
namespace {

using weft::v1::Job;

std::vector<Job> AllJobs(weft::v1::Weft::Stub& stub) {
  std::vector<Job> out;
  weft::v1::ListJobsRequest req;
  req.set_page_size(1000);
  weft::v1::ListJobsResponse resp;
  auto c = Ctx();
  EXPECT_TRUE(stub.ListJobs(c.get(), req, &resp).ok());
  for (const Job& j : resp.jobs()) out.push_back(j);
  return out;
}

// Thread jobs that traced photons (not answered from the cache).
int ComputedThreadJobs(weft::v1::Weft::Stub& stub) {
  int n = 0;
  for (const Job& j : AllJobs(stub))
    if (j.spec().has_thread() && !j.cache_hit()) ++n;
  return n;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream b;
  b << in.rdbuf();
  return b.str();
}

class FabricServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    server_ = new Weftd(dir_->path() + "/data", {"--workers", "2", "--photons-per-task", std::to_string(kPerTask)});
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  static weft::v1::Weft::Stub& stub() { return server_->stub(); }
  static TempDir* dir_;
  static Weftd* server_;
};
TempDir* FabricServiceTest::dir_ = nullptr;
Weftd* FabricServiceTest::server_ = nullptr;

TEST_F(FabricServiceTest, FabricJobEqualsWeftRunAndResubmitIsACacheHit) {
  const std::string json = FabricJson(6000, 256, 7);
  const Job submitted = Submit(stub(), FabricSpec(6000, 256, 7));
  // The fabric job looks its thread results up after it exists: its first snapshot says so.
  EXPECT_EQ(submitted.progress().stage(), weft::v1::Progress::CACHE_CHECK);
  EXPECT_EQ(submitted.state(), Job::QUEUED);
  const auto events = WatchToEnd(stub(), submitted.name(), 240);
  ASSERT_FALSE(events.empty());
  const Job done = events.back().job();
  ASSERT_EQ(done.state(), Job::SUCCEEDED) << done.error();
  EXPECT_EQ(done.progress().tasks_total(), 5);
  EXPECT_EQ(done.result().photons(), 36u * 256u);
  EXPECT_FALSE(done.cache_hit());

  std::string exr_digest, sum_digest;
  const std::string exr = ReadBlob(stub(), ByName(done.name(), weft::v1::EXR), &exr_digest);
  const std::string summary = ReadBlob(stub(), ByName(done.name(), weft::v1::SUMMARY), &sum_digest);
  EXPECT_EQ(exr_digest, server::Sha256Hex(exr));
  EXPECT_NE(summary.find("\"format\": \"weft-fabric-summary\""), std::string::npos);
  EXPECT_NE(summary.find("\"tasks\": 5"), std::string::npos);

  // `weft run` in process, with the server's task size for the thread jobs: the same bytes.
  const std::string spec_path = dir_->path() + "/fabric.json", out = dir_->path() + "/run";
  std::ofstream(spec_path) << json;
  const std::string cmd = std::string(WEFT_PATH) + " run " + spec_path + " --out " + out + " --threads 2" +
                          " --photons-per-task " + std::to_string(kPerTask) + " > " + dir_->path() + "/run.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << ReadFile(dir_->path() + "/run.log");
  const std::string local = ReadFile(out + "/brdf.exr");
  ASSERT_FALSE(local.empty());
  EXPECT_TRUE(local == exr) << "weftd's fabric EXR differs from weft run's (" << exr.size() << " vs " << local.size()
                            << " bytes)";

  // The thread was computed once, by a child job of the fabric job.
  EXPECT_EQ(ComputedThreadJobs(stub()), 1);

  // Resubmit: answered from the cache at once, no photons traced.
  const Job again = Submit(stub(), FabricSpec(6000, 256, 7));
  EXPECT_EQ(again.state(), Job::SUCCEEDED);
  EXPECT_TRUE(again.cache_hit());
  EXPECT_EQ(again.progress().photons_traced(), 0u);
  EXPECT_EQ(again.result().exr_digest(), exr_digest);

  // Another fabric job on the same thread (more rays): the thread result comes from the cache, no
  // child job is created and no thread photons are traced.
  const Job other = Submit(stub(), FabricSpec(6000, 512, 7));
  const Job other_done = WatchToEnd(stub(), other.name(), 240).back().job();
  ASSERT_EQ(other_done.state(), Job::SUCCEEDED) << other_done.error();
  EXPECT_EQ(ComputedThreadJobs(stub()), 1);
  for (const Job& j : AllJobs(stub())) {
    auto it = j.labels().find("weft.parent");
    EXPECT_FALSE(it != j.labels().end() && it->second == other.name()) << "a child job of the second fabric job";
  }
}

TEST_F(FabricServiceTest, ConcurrentFabricJobsComputeTheirSharedThreadOnce) {
  const int before = ComputedThreadJobs(stub());
  // A new thread (seed 8) shared by two different fabric jobs submitted together.
  const Job a = Submit(stub(), FabricSpec(6000, 256, 8));
  const Job b = Submit(stub(), FabricSpec(6000, 320, 8));
  const Job da = WatchToEnd(stub(), a.name(), 240).back().job();
  const Job db = WatchToEnd(stub(), b.name(), 240).back().job();
  ASSERT_EQ(da.state(), Job::SUCCEEDED) << da.error();
  ASSERT_EQ(db.state(), Job::SUCCEEDED) << db.error();
  EXPECT_EQ(ComputedThreadJobs(stub()), before + 1);
  weft::v1::CacheStats stats;
  weft::v1::GetCacheStatsRequest sreq;
  auto c = Ctx();
  ASSERT_TRUE(stub().GetCacheStats(c.get(), sreq, &stats).ok());
  EXPECT_GE(stats.joins() + stats.hits(), 1);
}

TEST_F(FabricServiceTest, CancelStopsARunningFabricJob) {
  // 36 tasks of one incident cell each (8000 rays): long enough to be cancelled while it runs.
  const Job j = Submit(stub(), FabricSpec(6000, 8000, 10));
  const bool running = PollUntil(
      [&] {
        const Job g = GetJob(stub(), j.name());
        return (g.state() == Job::RUNNING && g.progress().tasks_done() >= 1) || IsTerminal(g);
      },
      std::chrono::seconds(240));
  ASSERT_TRUE(running);
  ASSERT_EQ(GetJob(stub(), j.name()).state(), Job::RUNNING);
  weft::v1::CancelJobRequest req;
  req.set_name(j.name());
  Job cancelled;
  auto c = Ctx();
  ASSERT_TRUE(stub().CancelJob(c.get(), req, &cancelled).ok());
  EXPECT_EQ(cancelled.state(), Job::CANCELLED);
  // It stays cancelled, with tasks left undone, and nothing runs on for it.
  const Job later = WatchToEnd(stub(), j.name(), 60).back().job();
  EXPECT_EQ(later.state(), Job::CANCELLED);
  EXPECT_LT(later.progress().tasks_done(), later.progress().tasks_total());
}

TEST_F(FabricServiceTest, BadFabricSpecsNameTheField) {
  grpc::Status s;
  auto bad = FabricSpec(6000, 256, 9);
  (*bad.mutable_fabric()->mutable_geometry()->mutable_weft()->mutable_thread_ref()) = "missing";
  Submit(stub(), bad, "", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("spec.fabric.geometry.weft.thread_ref"), std::string::npos) << s.error_message();

  auto mixed = FabricSpec(6000, 256, 9);
  mixed.mutable_output_grid()->set_resolution_deg(30);  // a thread-job field in a fabric job
  Submit(stub(), mixed, "", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("spec.output_grid"), std::string::npos) << s.error_message();

  auto few = FabricSpec(6000, 256, 9);
  few.mutable_fabric()->set_rays_per_cell(3);
  Submit(stub(), few, "", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("spec.fabric.rays_per_cell"), std::string::npos) << s.error_message();
}

}  // namespace
}  // namespace weft::e2e
