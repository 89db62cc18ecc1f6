// weftd over loopback: submit latency, cache-hit latency (submit + read the EXR), throughput of
// many small jobs, and the service's overhead over the in-process engine on the same job.
// The server runs in this process (JobManager + the gRPC service on 127.0.0.1:0) and the client
// talks to it through a real loopback channel, so every call pays the gRPC and store costs.
#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "proto/convert/thread_convert.h"
#include "server/runner/job_runner.h"
#include "server/service/job_manager.h"
#include "server/service/weft_service.h"

namespace weft::server {
namespace {

weft::v1::JobSpec Spec(uint64_t photons, uint64_t seed) {
  auto s = convert::ParseJobSpecJson(R"({
    "thread": {"radius_um": 60,
      "medium": {"host_index": 1.557,
        "host_absorption_per_um": {"wavelengths_nm": [450, 650], "values": [0.02, 0.001]},
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]},
    "output_grid": {"resolution_deg": 30}})");
  s->mutable_accuracy()->set_photons(photons);
  s->set_seed(seed);
  return *s;
}

struct LocalServer {
  explicit LocalServer(int workers, uint64_t per_task) {
    char t[] = "/tmp/weft_service_bench_XXXXXX";
    dir = mkdtemp(t);
    ManagerOptions o;
    o.data_dir = dir + "/data";
    o.workers = workers;
    o.runner.photons_per_task = per_task;
    manager = std::move(JobManager::Open(o)).value();
    service = std::make_unique<WeftServiceImpl>(manager.get());
    grpc::ServerBuilder b;
    int port = 0;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    b.RegisterService(service.get());
    server = b.BuildAndStart();
    stub = weft::v1::Weft::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
  ~LocalServer() {
    (void)manager->Stop(std::chrono::steady_clock::now() + std::chrono::seconds(5));
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
    server.reset();
    manager.reset();
    std::filesystem::remove_all(dir);
  }
  weft::v1::Job Submit(const weft::v1::JobSpec& spec) {
    weft::v1::SubmitJobRequest r;
    *r.mutable_spec() = spec;
    weft::v1::Job j;
    grpc::ClientContext c;
    grpc::Status s = stub->SubmitJob(&c, r, &j);
    if (!s.ok()) std::fprintf(stderr, "submit: %s\n", s.error_message().c_str());
    return j;
  }
  weft::v1::Job WaitDone(const std::string& name) {
    weft::v1::WatchJobRequest w;
    w.set_name(name);
    grpc::ClientContext c;
    auto reader = stub->WatchJob(&c, w);
    weft::v1::JobEvent ev;
    weft::v1::Job last;
    while (reader->Read(&ev)) last = ev.job();
    reader->Finish();
    return last;
  }
  std::string Read(const std::string& name) {
    weft::v1::ReadResultRequest r;
    r.set_name(name);
    grpc::ClientContext c;
    auto reader = stub->ReadResult(&c, r);
    weft::v1::ResultChunk ch;
    std::string out;
    while (reader->Read(&ch)) out += ch.data();
    reader->Finish();
    return out;
  }
  std::string dir;
  std::unique_ptr<JobManager> manager;
  std::unique_ptr<WeftServiceImpl> service;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<weft::v1::Weft::Stub> stub;
};

// SubmitJob of a new small job (new seed each time: validation, Mie tables of 3 bands, cache key,
// cache miss, store transaction); the jobs then run in the background on 1 worker.
void BM_SubmitLatency(benchmark::State& state) {
  LocalServer s(1, 4096);
  uint64_t seed = 1;
  for (auto _ : state) benchmark::DoNotOptimize(s.Submit(Spec(16, seed++)));
}
BENCHMARK(BM_SubmitLatency)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(50);

// A cache hit: SubmitJob of a computed spec (verified blobs, a SUCCEEDED job created) plus
// ReadResult of its EXR. Target < 10 ms on loopback.
void BM_CacheHitLatency(benchmark::State& state) {
  LocalServer s(2, 4096);
  const auto spec = Spec(4096, 7);
  s.WaitDone(s.Submit(spec).name());
  size_t bytes = 0;
  for (auto _ : state) {
    const weft::v1::Job j = s.Submit(spec);
    if (!j.cache_hit()) state.SkipWithError("not a cache hit");
    bytes = s.Read(j.name()).size();
  }
  state.counters["exr_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_CacheHitLatency)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(50);

// Many small jobs (2 tasks of 2048 photons each) submitted at once, all waited for.
void BM_SmallJobThroughput(benchmark::State& state) {
  LocalServer s(2, 2048);
  const int n = static_cast<int>(state.range(0));
  uint64_t seed = 1000;
  for (auto _ : state) {
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) names.push_back(s.Submit(Spec(4096, seed++)).name());
    for (const auto& name : names) s.WaitDone(name);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_SmallJobThroughput)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

// The same job (8 tasks of Arg photons each: 32768, and weftd's default task of 262144 = a few
// seconds) in-process (RunJobInProcess, 2 threads) and through the service (2 workers): wall times
// and the overhead in percent. Target < 2 %.
void BM_ServiceOverhead(benchmark::State& state) {
  const uint64_t per_task = static_cast<uint64_t>(state.range(0));
  LocalServer s(2, per_task);
  RunnerOptions ro;
  ro.photons_per_task = per_task;
  auto runner = MakeThreadJobRunner(ro);
  uint64_t seed = 5000;
  double t_in = 0, t_svc = 0;
  for (auto _ : state) {
    const auto spec_a = Spec(8 * per_task, seed++);  // the same job both ways (no cache: in-process has none)
    auto t0 = std::chrono::steady_clock::now();
    auto prepared = runner->Prepare(spec_a);
    auto out = RunJobInProcess(**prepared, 2);
    benchmark::DoNotOptimize(out);
    auto t1 = std::chrono::steady_clock::now();
    const auto done = s.WaitDone(s.Submit(spec_a).name());
    benchmark::DoNotOptimize(s.Read(done.name()));
    auto t2 = std::chrono::steady_clock::now();
    t_in += std::chrono::duration<double>(t1 - t0).count();
    t_svc += std::chrono::duration<double>(t2 - t1).count();
  }
  state.counters["in_process_s"] = t_in / state.iterations();
  state.counters["service_s"] = t_svc / state.iterations();
  state.counters["overhead_pct"] = 100.0 * (t_svc - t_in) / t_in;
}
BENCHMARK(BM_ServiceOverhead)->Arg(32768)->Arg(262144)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace weft::server

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
