// End-to-end: a real weftd on loopback, talked to with the generated stubs. Submit -> watch ->
// read equals the in-process result bit for bit; cache hit; join; cancel; list; corrupt blob;
// bad input and limits; health.
#include <grpcpp/generic/generic_stub.h>

#include <filesystem>
#include <fstream>
#include <cstring>
#include <set>

#include "core/io/exr_brdf.h"
#include "core/thread/thread_job.h"
#include "server/runner/job_runner.h"
#include "tests/e2e/weftd_process.h"

namespace weft::e2e {
namespace {

using weft::v1::Job;

constexpr uint64_t kPerTask = 4096;

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    server_ = new Weftd(dir_->path() + "/data",
                        {"--workers", "2", "--photons-per-task", std::to_string(kPerTask),
                         "--max-photons-per-job", "50000000"});
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  static weft::v1::Weft::Stub& stub() { return server_->stub(); }
  static std::string DataDir() { return dir_->path() + "/data"; }

  static TempDir* dir_;
  static Weftd* server_;
};
TempDir* ServiceTest::dir_ = nullptr;
Weftd* ServiceTest::server_ = nullptr;

std::string InProcessExr(const weft::v1::JobSpec& spec, std::string* summary = nullptr) {
  server::RunnerOptions o;
  o.photons_per_task = kPerTask;
  auto runner = server::MakeThreadJobRunner(o);
  auto p = runner->Prepare(spec);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  if (!p.ok()) return "";
  auto out = server::RunJobInProcess(**p, 2);
  EXPECT_TRUE(out.ok()) << out.status().ToString();
  if (!out.ok()) return "";
  if (summary) *summary = out->summary;
  return out->exr;
}

weft::v1::ReadResultRequest ByName(const std::string& name, weft::v1::ResultBlob blob, int64_t offset = 0) {
  weft::v1::ReadResultRequest r;
  r.set_name(name);
  r.set_blob(blob);
  r.set_offset(offset);
  return r;
}

TEST_F(ServiceTest, SubmitWatchReadEqualsInProcessBitForBit) {
  const auto spec = SmallSpec(3 * kPerTask, 11);
  const Job submitted = Submit(stub(), spec, "req-a");
  ASSERT_FALSE(submitted.name().empty());
  EXPECT_EQ(submitted.progress().tasks_total(), 3);
  EXPECT_EQ(submitted.cache_key().size(), 64u);
  const auto events = WatchToEnd(stub(), submitted.name());
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().job().name(), submitted.name());
  const Job done = events.back().job();
  ASSERT_EQ(done.state(), Job::SUCCEEDED) << done.error();
  EXPECT_EQ(done.progress().stage(), weft::v1::Progress::DONE);
  EXPECT_EQ(done.progress().tasks_done(), 3);
  EXPECT_EQ(done.progress().photons_traced(), 3 * kPerTask);
  EXPECT_GT(done.result().error_estimate(), 0);
  // Tasks done never decrease along the stream.
  for (size_t i = 1; i < events.size(); ++i)
    EXPECT_GE(events[i].job().progress().tasks_done(), events[i - 1].job().progress().tasks_done());

  // A retried submit with the same request id returns the same job.
  EXPECT_EQ(Submit(stub(), spec, "req-a").name(), submitted.name());

  std::string digest, summary_digest, summary_ref;
  const std::string exr = ReadBlob(stub(), ByName(done.name(), weft::v1::EXR), &digest);
  EXPECT_EQ(digest, done.result().exr_digest());
  EXPECT_EQ(server::Sha256Hex(exr), digest);
  EXPECT_EQ(static_cast<int64_t>(exr.size()), done.result().exr_size());
  const std::string summary = ReadBlob(stub(), ByName(done.name(), weft::v1::SUMMARY), &summary_digest);
  EXPECT_EQ(summary_digest, done.result().summary_digest());

  // Resumable: the tail from an offset is the same bytes.
  const int64_t half = static_cast<int64_t>(exr.size() / 2);
  std::string d2;
  EXPECT_EQ(ReadBlob(stub(), ByName(done.name(), weft::v1::EXR, half), &d2), exr.substr(half));
  weft::v1::ReadResultRequest by_digest;
  by_digest.set_digest(digest);
  EXPECT_EQ(ReadBlob(stub(), by_digest, &d2), exr);

  // Bit for bit the in-process result of the same job.
  const std::string ref = InProcessExr(spec, &summary_ref);
  EXPECT_TRUE(ref == exr) << "service EXR (" << exr.size() << " bytes, " << digest << ") differs from in-process ("
                          << ref.size() << " bytes, " << server::Sha256Hex(ref) << ")";
  EXPECT_EQ(summary, summary_ref);
}

// A one-task job is exactly the thread engine's RunThreadJob (values and errors bit for bit).
TEST_F(ServiceTest, OneTaskJobEqualsRunThreadJob) {
  const auto spec = SmallSpec(kPerTask, 5);
  const Job j = Submit(stub(), spec);
  const Job done = WatchToEnd(stub(), j.name()).back().job();
  ASSERT_EQ(done.state(), Job::SUCCEEDED) << done.error();
  std::string digest;
  const std::string exr = ReadBlob(stub(), ByName(done.name(), weft::v1::EXR), &digest);
  const std::string path = DataDir() + "-one.exr";
  std::ofstream(path, std::ios::binary) << exr;
  auto table = ReadBrdfExr(path);
  ASSERT_TRUE(table.ok()) << table.status().ToString();

  auto conv = convert::ThreadJobFromProto(spec);
  ASSERT_TRUE(conv.ok());
  thread::ThreadJob job = conv->job;
  job.threads = 1;
  auto r = thread::RunThreadJob(job);
  ASSERT_TRUE(r.ok());
  auto ref = r->ToTable(BrdfMetadata{});
  ASSERT_TRUE(ref.ok());
  ASSERT_EQ(table->values().size(), ref->values().size());
  size_t diff = 0;
  for (size_t i = 0; i < ref->values().size(); ++i) {
    diff += std::memcmp(&table->values()[i], &ref->values()[i], sizeof(float)) != 0;
    diff += std::memcmp(&table->stderrs()[i], &ref->stderrs()[i], sizeof(float)) != 0;
  }
  EXPECT_EQ(diff, 0u) << "cells differing from RunThreadJob";
}

TEST_F(ServiceTest, SecondIdenticalSubmitIsACacheHitWithoutTracing) {
  const auto spec = SmallSpec(2 * kPerTask, 21);
  const Job first = WatchToEnd(stub(), Submit(stub(), spec).name()).back().job();
  ASSERT_EQ(first.state(), Job::SUCCEEDED);
  weft::v1::CacheStats before;
  {
    auto c = Ctx();
    ASSERT_TRUE(stub().GetCacheStats(c.get(), {}, &before).ok());
  }
  auto spec2 = spec;
  spec2.set_description("same physics, other words");  // not part of the cache key
  const Job hit = Submit(stub(), spec2);
  EXPECT_EQ(hit.state(), Job::SUCCEEDED);
  EXPECT_TRUE(hit.cache_hit());
  EXPECT_NE(hit.name(), first.name());
  EXPECT_EQ(hit.cache_key(), first.cache_key());
  EXPECT_EQ(hit.progress().photons_traced(), 0u);
  EXPECT_EQ(hit.result().exr_digest(), first.result().exr_digest());
  weft::v1::CacheStats after;
  auto c = Ctx();
  ASSERT_TRUE(stub().GetCacheStats(c.get(), {}, &after).ok());
  EXPECT_EQ(after.hits(), before.hits() + 1);
  EXPECT_EQ(after.misses(), before.misses());
  EXPECT_GT(after.bytes(), 0);
}

TEST_F(ServiceTest, IdenticalRunningJobIsJoinedAndCancelStopsIt) {
  const auto spec = SmallSpec(400 * kPerTask, 31);  // ~1.6e6 photons: long enough to be running
  const Job a = Submit(stub(), spec);
  ASSERT_TRUE(PollUntil([&] { return GetJob(stub(), a.name()).state() == Job::RUNNING; }, std::chrono::seconds(30)));
  weft::v1::CacheStats before;
  {
    auto c = Ctx();
    ASSERT_TRUE(stub().GetCacheStats(c.get(), {}, &before).ok());
  }
  const Job b = Submit(stub(), spec);
  EXPECT_EQ(b.name(), a.name());
  weft::v1::CacheStats after;
  {
    auto c = Ctx();
    ASSERT_TRUE(stub().GetCacheStats(c.get(), {}, &after).ok());
  }
  EXPECT_EQ(after.joins(), before.joins() + 1);

  // A watcher that closes its stream does not cancel the job.
  {
    weft::v1::WatchJobRequest wr;
    wr.set_name(a.name());
    grpc::ClientContext c;
    auto reader = stub().WatchJob(&c, wr);
    weft::v1::JobEvent ev;
    ASSERT_TRUE(reader->Read(&ev));
    c.TryCancel();
    reader->Finish();
  }
  EXPECT_FALSE(IsTerminal(GetJob(stub(), a.name())));

  weft::v1::CancelJobRequest cr;
  cr.set_name(a.name());
  Job cancelled;
  {
    auto c = Ctx();
    ASSERT_TRUE(stub().CancelJob(c.get(), cr, &cancelled).ok());
  }
  EXPECT_EQ(cancelled.state(), Job::CANCELLED);
  EXPECT_EQ(WatchToEnd(stub(), a.name()).back().job().state(), Job::CANCELLED);
  // Reading a cancelled job's result is a precondition failure.
  {
    auto c = Ctx();
    auto reader = stub().ReadResult(c.get(), ByName(a.name(), weft::v1::EXR));
    weft::v1::ResultChunk ch;
    EXPECT_FALSE(reader->Read(&ch));
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  }
  // The workers are free again within a second or so: a small job completes promptly.
  const auto t0 = std::chrono::steady_clock::now();
  const Job small = WatchToEnd(stub(), Submit(stub(), SmallSpec(kPerTask, 32)).name()).back().job();
  EXPECT_EQ(small.state(), Job::SUCCEEDED);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(15));
}

TEST_F(ServiceTest, ListFiltersByLabelAndStateWithPaging) {
  std::set<std::string> mine;
  for (int i = 0; i < 3; ++i) {
    weft::v1::SubmitJobRequest req;
    *req.mutable_spec() = SmallSpec(kPerTask, 100 + i);
    (*req.mutable_labels())["suite"] = "list";
    req.set_display_name("list " + std::to_string(i));
    Job j;
    auto c = Ctx();
    ASSERT_TRUE(stub().SubmitJob(c.get(), req, &j).ok());
    mine.insert(j.name());
  }
  for (const auto& n : mine) ASSERT_EQ(WatchToEnd(stub(), n).back().job().state(), Job::SUCCEEDED);
  std::set<std::string> seen;
  std::string token;
  int pages = 0;
  do {
    weft::v1::ListJobsRequest lr;
    lr.set_label_key("suite");
    lr.set_label_value("list");
    lr.set_state(Job::SUCCEEDED);
    lr.set_page_size(2);
    lr.set_page_token(token);
    weft::v1::ListJobsResponse resp;
    auto c = Ctx();
    ASSERT_TRUE(stub().ListJobs(c.get(), lr, &resp).ok());
    for (const auto& j : resp.jobs()) {
      EXPECT_TRUE(seen.insert(j.name()).second) << "listed twice: " << j.name();
      EXPECT_EQ(j.labels().at("suite"), "list");
    }
    token = resp.next_page_token();
    ++pages;
  } while (!token.empty() && pages < 10);
  EXPECT_EQ(seen, mine);
  EXPECT_EQ(pages, 2);
}

TEST_F(ServiceTest, CorruptCachedBlobIsDroppedAndRecomputed) {
  const auto spec = SmallSpec(kPerTask, 41);
  const Job first = WatchToEnd(stub(), Submit(stub(), spec).name()).back().job();
  ASSERT_EQ(first.state(), Job::SUCCEEDED);
  const std::string digest = first.result().exr_digest();
  const std::string path = DataDir() + "/blobs/objects/" + digest.substr(0, 2) + "/" + digest;
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
    f.put('\xa5');
  }
  // Reading it now is DATA_LOSS, never the corrupt bytes.
  {
    auto c = Ctx();
    auto reader = stub().ReadResult(c.get(), ByName(first.name(), weft::v1::EXR));
    weft::v1::ResultChunk ch;
    EXPECT_FALSE(reader->Read(&ch));
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DATA_LOSS);
  }
  const Job again = Submit(stub(), spec);
  EXPECT_FALSE(again.cache_hit());
  const Job done = WatchToEnd(stub(), again.name()).back().job();
  ASSERT_EQ(done.state(), Job::SUCCEEDED);
  EXPECT_EQ(done.result().exr_digest(), digest);  // deterministic: the same bytes again
  std::string d;
  EXPECT_EQ(server::Sha256Hex(ReadBlob(stub(), ByName(done.name(), weft::v1::EXR), &d)), digest);
  weft::v1::CacheStats st;
  auto c = Ctx();
  ASSERT_TRUE(stub().GetCacheStats(c.get(), {}, &st).ok());
  EXPECT_GE(st.corrupt_drops(), 1);
}

TEST_F(ServiceTest, BadInputAndLimitsGiveClearCodes) {
  grpc::Status s;
  auto bad = SmallSpec(kPerTask, 1);
  bad.mutable_thread()->set_radius_um(-1);
  Submit(stub(), bad, "", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("spec.thread.radius_um"), std::string::npos) << s.error_message();

  Submit(stub(), SmallSpec(100'000'000, 1), "", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s.error_message().find("max-photons-per-job"), std::string::npos) << s.error_message();

  // The same request id with another spec.
  Submit(stub(), SmallSpec(kPerTask, 51), "req-conflict");
  Submit(stub(), SmallSpec(kPerTask, 52), "req-conflict", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::ALREADY_EXISTS) << s.error_message();

  weft::v1::GetJobRequest g;
  weft::v1::Job j;
  g.set_name("nonsense");
  {
    auto c = Ctx();
    EXPECT_EQ(stub().GetJob(c.get(), g, &j).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  g.set_name("jobs/0123456789abcdef0123456789abcdef");
  {
    auto c = Ctx();
    EXPECT_EQ(stub().GetJob(c.get(), g, &j).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  // The standard health service answers SERVING (a raw call: HealthCheckRequest{} is empty bytes,
  // HealthCheckResponse{status: SERVING} is field 1 = 1, i.e. bytes 08 01).
  grpc::GenericStub generic(server_->channel());
  grpc::CompletionQueue cq;
  grpc::Slice empty("");
  grpc::ByteBuffer request(&empty, 1), response;
  grpc::ClientContext hc;
  hc.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  auto call = generic.PrepareUnaryCall(&hc, "/grpc.health.v1.Health/Check", request, &cq);
  call->StartCall();
  grpc::Status hs;
  call->Finish(&response, &hs, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  ASSERT_TRUE(cq.Next(&tag, &ok));
  ASSERT_TRUE(hs.ok()) << hs.error_message();
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const auto& sl : slices) bytes.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  EXPECT_EQ(bytes, std::string("\x08\x01", 2));
}

}  // namespace
}  // namespace weft::e2e
