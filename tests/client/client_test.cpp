// weft::Client against a real weftd on loopback: submit/wait/fetch, download with resume and digest
// check, watch detaching and re-attaching across a server restart (SIGKILL mid-job, same port),
// cancel, list, cache stats, unreachable server, error mapping.
#include "client/lib/client.h"

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "core/io/exr_brdf.h"
#include "tests/client/test_server.h"

namespace weft::client_test {
namespace {

using v1::Job;
constexpr uint64_t kPerTask = 4096;

ClientOptions Options(const std::string& address) {
  ClientOptions o;
  o.address = address;
  o.heartbeat_s = 1;
  o.retry_budget = std::chrono::milliseconds(20000);
  return o;
}

class ClientTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    server_ = new TestServer(dir_->path() + "/data", {"--workers", "1", "--photons-per-task", std::to_string(kPerTask)});
    ASSERT_TRUE(server_->Start());
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  static TempDir* dir_;
  static TestServer* server_;
};
TempDir* ClientTest::dir_ = nullptr;
TestServer* ClientTest::server_ = nullptr;

TEST_F(ClientTest, SubmitWaitFetchAndDownload) {
  Client c(Options(server_->address()));
  auto job = c.Submit(SmallSpec(2 * kPerTask, 5));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  auto done = c.Wait(job->name(), std::chrono::seconds(120));
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  ASSERT_EQ(done->state(), Job::SUCCEEDED) << done->error();

  auto brdf = c.FetchBrdf(job->name());
  ASSERT_TRUE(brdf.ok()) << brdf.status().ToString();
  EXPECT_EQ(brdf->bands(), 3u);
  EXPECT_TRUE(brdf->Validate().ok());

  auto bytes = c.ReadBlob(job->name(), v1::EXR);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ(static_cast<int64_t>(bytes->size()), done->result().exr_size());
  EXPECT_EQ(Sha256Hex(*bytes), done->result().exr_digest());
  // By digest gives the same bytes.
  auto by_digest = c.ReadBlob("", v1::EXR, done->result().exr_digest());
  ASSERT_TRUE(by_digest.ok());
  EXPECT_EQ(*by_digest, *bytes);

  // Download to a file equals the blob; the file reads as the same table.
  const std::string path = dir_->path() + "/a.exr";
  ASSERT_TRUE(c.Download(job->name(), v1::EXR, path).ok());
  std::ifstream in(path, std::ios::binary);
  std::stringstream buf;
  buf << in.rdbuf();
  EXPECT_EQ(buf.str(), *bytes);
  auto from_file = ReadBrdfExr(path);
  ASSERT_TRUE(from_file.ok());
  EXPECT_TRUE(std::equal(from_file->values().begin(), from_file->values().end(), brdf->values().begin()));

  // Resume: a .part holding the first half is continued, not restarted.
  const std::string path2 = dir_->path() + "/b.exr";
  { std::ofstream(path2 + ".part", std::ios::binary) << bytes->substr(0, bytes->size() / 2); }
  ASSERT_TRUE(c.Download(job->name(), v1::EXR, path2).ok());
  std::ifstream in2(path2, std::ios::binary);
  std::stringstream buf2;
  buf2 << in2.rdbuf();
  EXPECT_EQ(buf2.str(), *bytes);
  EXPECT_FALSE(std::filesystem::exists(path2 + ".part"));

  // A corrupt .part prefix fails the digest check: DATA_LOSS, nothing at the path, .part removed.
  const std::string path3 = dir_->path() + "/c.exr";
  {
    std::string bad = bytes->substr(0, 100);
    bad[50] ^= 0x5a;
    std::ofstream(path3 + ".part", std::ios::binary) << bad;
  }
  Status s = c.Download(job->name(), v1::EXR, path3);
  EXPECT_EQ(s.code(), StatusCode::kDataLoss) << s.ToString();
  EXPECT_FALSE(std::filesystem::exists(path3));
  EXPECT_FALSE(std::filesystem::exists(path3 + ".part"));

  // The summary blob too.
  auto summary = c.ReadBlob(job->name(), v1::SUMMARY);
  ASSERT_TRUE(summary.ok());
  EXPECT_NE(summary->find("{"), std::string::npos);

  // A second identical submit is answered by the cache.
  auto again = c.Submit(SmallSpec(2 * kPerTask, 5));
  ASSERT_TRUE(again.ok());
  auto again_done = c.Wait(again->name(), std::chrono::seconds(30));
  ASSERT_TRUE(again_done.ok());
  EXPECT_EQ(again_done->state(), Job::SUCCEEDED);
  EXPECT_EQ(again_done->result().exr_digest(), done->result().exr_digest());
  auto stats = c.CacheStats();
  ASSERT_TRUE(stats.ok());
  EXPECT_GE(stats->hits() + stats->joins(), 1);
}

TEST_F(ClientTest, RetriedSubmitWithSameRequestIdIsOneJob) {
  Client c(Options(server_->address()));
  v1::SubmitJobRequest r;
  *r.mutable_spec() = SmallSpec(kPerTask, 77);
  r.set_request_id("client-test-idem");
  auto a = c.Submit(r), b = c.Submit(r);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->name(), b->name());
  // Without a request id the client makes one up: two submits are two requests (the second may
  // join the first, the server decides), and both name a job.
  auto x = c.Submit(SmallSpec(kPerTask, 78));
  ASSERT_TRUE(x.ok());
  EXPECT_FALSE(x->request_id().empty());
  ASSERT_TRUE(c.Wait(a->name(), std::chrono::seconds(120)).ok());
  ASSERT_TRUE(c.Wait(x->name(), std::chrono::seconds(120)).ok());
}

TEST_F(ClientTest, ErrorsAreMapped) {
  Client c(Options(server_->address()));
  auto g = c.Get("jobs/00000000000000000000000000000000");
  EXPECT_EQ(g.status().code(), StatusCode::kNotFound) << g.status().ToString();
  v1::JobSpec bad = SmallSpec(kPerTask, 1);
  bad.mutable_thread()->set_radius_um(-1);
  auto s = c.Submit(bad);
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument) << s.status().ToString();
  EXPECT_NE(s.status().message().find("radius_um"), std::string::npos) << s.status().message();
}

TEST_F(ClientTest, CancelListAndDetachingWatch) {
  Client c(Options(server_->address()));
  auto job = c.Submit(SmallSpec(4000 * kPerTask, 9));
  ASSERT_TRUE(job.ok());
  // A callback returning false detaches; the job goes on.
  int events = 0;
  auto w = c.Watch(job->name(), [&](const v1::JobEvent&) { return ++events < 2; });
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  EXPECT_EQ(events, 2);
  auto still = c.Get(job->name());
  ASSERT_TRUE(still.ok());
  EXPECT_TRUE(still->state() == Job::QUEUED || still->state() == Job::RUNNING);
  // A stop flag detaches too.
  std::atomic<bool> stop{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop = true;
  });
  WatchOptions wo;
  wo.stop = &stop;
  auto w2 = c.Watch(job->name(), nullptr, wo);
  t.join();
  ASSERT_TRUE(w2.ok());
  EXPECT_FALSE(w2->state() == Job::CANCELLED);

  v1::ListJobsRequest lr;
  lr.set_page_size(1000);
  auto list = c.List(lr);
  ASSERT_TRUE(list.ok());
  bool found = false;
  for (const auto& j : list->jobs()) found |= j.name() == job->name();
  EXPECT_TRUE(found);

  auto cancelled = c.Cancel(job->name());
  ASSERT_TRUE(cancelled.ok());
  auto end = c.Wait(job->name(), std::chrono::seconds(30));
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->state(), Job::CANCELLED);
  // Wait with a timeout on a job that cannot end in time: DEADLINE_EXCEEDED.
  auto slow = c.Submit(SmallSpec(4000 * kPerTask, 10));
  ASSERT_TRUE(slow.ok());
  auto timed = c.Wait(slow->name(), std::chrono::milliseconds(500));
  EXPECT_EQ(timed.status().code(), StatusCode::kDeadlineExceeded);
  ASSERT_TRUE(c.Cancel(slow->name()).ok());
}

// The one gRPC -> weft mapping: code for code, the message prefixed with what was called.
TEST(ClientStatus, GrpcCodesMapOneToOne) {
  const std::pair<grpc::StatusCode, StatusCode> cases[] = {
      {grpc::StatusCode::INVALID_ARGUMENT, StatusCode::kInvalidArgument},
      {grpc::StatusCode::FAILED_PRECONDITION, StatusCode::kFailedPrecondition},
      {grpc::StatusCode::RESOURCE_EXHAUSTED, StatusCode::kResourceExhausted},
      {grpc::StatusCode::NOT_FOUND, StatusCode::kNotFound},
      {grpc::StatusCode::ALREADY_EXISTS, StatusCode::kAlreadyExists},
      {grpc::StatusCode::CANCELLED, StatusCode::kCancelled},
      {grpc::StatusCode::DEADLINE_EXCEEDED, StatusCode::kDeadlineExceeded},
      {grpc::StatusCode::UNAVAILABLE, StatusCode::kUnavailable},
      {grpc::StatusCode::DATA_LOSS, StatusCode::kDataLoss},
      {grpc::StatusCode::OUT_OF_RANGE, StatusCode::kOutOfRange},
      {grpc::StatusCode::INTERNAL, StatusCode::kInternal},
      {grpc::StatusCode::UNKNOWN, StatusCode::kInternal},
  };
  for (const auto& [g, w] : cases) {
    const Status s = FromGrpcStatus(grpc::Status(g, "spec.x: bad"), "SubmitJob");
    EXPECT_EQ(s.code(), w) << s.ToString();
    EXPECT_EQ(s.message(), "SubmitJob: spec.x: bad");
  }
  EXPECT_TRUE(FromGrpcStatus(grpc::Status::OK, "GetJob").ok());
}

TEST(ClientUnreachable, UnavailableAfterBoundedRetries) {
  ClientOptions o;
  o.address = "127.0.0.1:" + std::to_string(ClosedPort());
  o.retry_budget = std::chrono::milliseconds(600);
  Client c(o);
  const auto t0 = std::chrono::steady_clock::now();
  auto g = c.Get("jobs/x");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(g.status().code(), StatusCode::kUnavailable) << g.status().ToString();
  EXPECT_LT(s, 5.0);  // the budget (0.6 s) plus one attempt's connection time, generously bounded
}

// The server is killed (SIGKILL) in the middle of a watched job and restarted on the same port:
// the watch returns the terminal job, the callback having seen only a pause.
TEST(ClientRestart, WatchSurvivesServerRestart) {
  TempDir dir;
  TestServer server(dir.path() + "/data", {"--workers", "1", "--photons-per-task", std::to_string(kPerTask)});
  ASSERT_TRUE(server.Start());
  Client c(Options(server.address()));
  auto job = c.Submit(SmallSpec(64 * kPerTask, 21));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  std::atomic<int> events{0}, tasks_done{0}, killed_at{-1};
  std::atomic<bool> restarted{false};
  std::thread killer([&] {
    // Wait until the job is running and has finished a task, then kill and restart.
    PollUntil([&] { return tasks_done.load() >= 1; }, std::chrono::seconds(60));
    killed_at = tasks_done.load();
    server.Stop(SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    restarted = server.Start();
  });
  int64_t max_gap_ms = 0;
  auto last = std::chrono::steady_clock::now();
  std::atomic<int> streams{0};
  WatchOptions wo;
  wo.streams_opened = &streams;
  auto done = c.Watch(job->name(), [&](const v1::JobEvent& ev) {
    const auto now = std::chrono::steady_clock::now();
    max_gap_ms = std::max<int64_t>(max_gap_ms, std::chrono::duration_cast<std::chrono::milliseconds>(now - last).count());
    last = now;
    ++events;
    tasks_done = ev.job().progress().tasks_done();
    return true;
  }, wo);
  killer.join();
  ASSERT_TRUE(restarted.load());
  EXPECT_GE(streams.load(), 2) << "the watch should have re-attached";
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->state(), Job::SUCCEEDED) << done->error();
  EXPECT_GE(killed_at.load(), 1);
  EXPECT_LT(killed_at.load(), 64) << "the kill should come before the end";
  EXPECT_EQ(done->result().photons(), 64 * kPerTask);
  EXPECT_GT(max_gap_ms, 400);  // the pause the caller saw (the restart took at least 0.5 s)
  auto brdf = c.FetchBrdf(job->name());
  EXPECT_TRUE(brdf.ok()) << brdf.status().ToString();
}

// A server that stops answering without closing the connection (SIGSTOP: no events, no error)
// is detected by the stall rule (no event for 3 heartbeats + 2 s), and the watch re-attaches once
// the server continues (SIGCONT).
TEST(ClientRestart, WatchDetectsStalledStream) {
  TempDir dir;
  TestServer server(dir.path() + "/data", {"--workers", "1", "--photons-per-task", std::to_string(kPerTask)});
  ASSERT_TRUE(server.Start());
  Client c(Options(server.address()));  // heartbeat 1 s: stall after 5 s
  auto job = c.Submit(SmallSpec(64 * kPerTask, 22));
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  std::atomic<int> tasks_done{0}, stopped_at{-1}, streams{0};
  std::thread pauser([&] {
    PollUntil([&] { return tasks_done.load() >= 1; }, std::chrono::seconds(60));
    stopped_at = tasks_done.load();
    server.Signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::seconds(6));
    server.Signal(SIGCONT);
  });
  WatchOptions wo;
  wo.streams_opened = &streams;
  auto done = c.Watch(job->name(), [&](const v1::JobEvent& ev) {
    tasks_done = ev.job().progress().tasks_done();
    return true;
  }, wo);
  pauser.join();
  EXPECT_GE(streams.load(), 2) << "the stalled stream should have been replaced";
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(done->state(), Job::SUCCEEDED) << done->error();
  EXPECT_LT(stopped_at.load(), 64) << "the pause should come before the end";
}

}  // namespace
}  // namespace weft::client_test
