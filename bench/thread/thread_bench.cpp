// Thread-engine benchmarks (bench/README.md, section "thread"):
//  - CottonThread/N/M: the example (examples/cotton-thread.json), all 33 bands, 10-degree
//    grid, a fixed photon budget on N threads, M forced exits per collision (0: plain walk): wall time, photons/s, energy-weighted error, and the
//    time a 3 % table would need by error ~ 1/sqrt(time) (seconds_to_3pct).
//  - Estimator/beam|vsf: both estimators on the same medium (the example's 550 nm band), 30-degree
//    output grid, equal photons: cost at equal error = time x error^2 (lower is better).
//  - Spectral/shared|independent: 8 bands of the example, 30-degree grid: time x error^2.
// Photon budgets can be scaled with WEFT_BENCH_SCALE (default 1).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/thread/thread_job.h"
#include "proto/convert/thread_convert.h"

namespace {

using weft::thread::ThreadJob;

double Scale() {
  const char* s = std::getenv("WEFT_BENCH_SCALE");
  return s ? std::atof(s) : 1.0;
}

ThreadJob CottonJob(const std::vector<double>& bands_nm = {}) {
  std::ifstream in(std::string(WEFT_SOURCE_DIR) + "/examples/cotton-thread.json");
  std::stringstream buf;
  buf << in.rdbuf();
  auto spec = weft::convert::ParseJobSpecJson(buf.str());
  if (!spec.ok()) std::abort();
  for (double b : bands_nm) spec->mutable_effects()->add_band_wavelengths_nm(b);
  auto job = weft::convert::ThreadJobFromProto(*spec);
  if (!job.ok()) std::abort();
  return job->job;
}

void Report(benchmark::State& state, const weft::thread::ThreadResult& r) {
  state.counters["photons"] = static_cast<double>(r.photons_launched);
  state.counters["photons_per_s"] = r.photons_launched / r.seconds;
  state.counters["collisions_per_photon"] = static_cast<double>(r.counters.collisions) / r.photons_launched;
  state.counters["error_volume"] = r.volume_error;
  state.counters["error_total"] = r.total_error;
  state.counters["seconds"] = r.seconds;
  state.counters["time_x_err2"] = r.seconds * r.volume_error * r.volume_error;
  state.counters["seconds_to_3pct"] = r.seconds * (r.volume_error / 0.03) * (r.volume_error / 0.03);
}

void BM_CottonThread(benchmark::State& state) {
  ThreadJob job = CottonJob();
  job.threads = static_cast<int>(state.range(0));
  job.forced_exits = static_cast<int>(state.range(1));
  job.accuracy.photons = static_cast<uint64_t>((job.forced_exits ? 100000 : 400000) * Scale());
  for (auto _ : state) {
    auto r = weft::thread::RunThreadJob(job);
    if (!r.ok()) state.SkipWithError(r.status().ToString().c_str());
    else Report(state, *r);
  }
}
BENCHMARK(BM_CottonThread)->Args({1, 0})->Args({2, 0})->Args({1, 2})->Args({2, 2})->Args({1, 8})->Args({2, 8})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_Estimator(benchmark::State& state) {
  ThreadJob job = CottonJob({550});
  job.grid = weft::BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.threads = 2;
  job.forced_exits = 0;  // the two estimators' plain walks
  const bool vsf = state.range(0) == 1;
  job.estimator = vsf ? weft::thread::Estimator::kVsf : weft::thread::Estimator::kBeam;
  job.accuracy.photons = static_cast<uint64_t>(400000 * Scale());
  state.SetLabel(vsf ? "vsf" : "beam");
  for (auto _ : state) {
    auto r = weft::thread::RunThreadJob(job);
    if (!r.ok()) state.SkipWithError(r.status().ToString().c_str());
    else Report(state, *r);
  }
}
BENCHMARK(BM_Estimator)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_Spectral(benchmark::State& state) {
  ThreadJob job = CottonJob({420, 460, 500, 540, 580, 620, 660, 700});
  job.grid = weft::BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.threads = 2;
  const bool indep = state.range(0) == 1;
  job.spectral = indep ? weft::thread::SpectralMode::kIndependent : weft::thread::SpectralMode::kShared;
  job.accuracy.photons = static_cast<uint64_t>(200000 * Scale());
  state.SetLabel(indep ? "independent (8 x photons)" : "shared");
  for (auto _ : state) {
    auto r = weft::thread::RunThreadJob(job);
    if (!r.ok()) state.SkipWithError(r.status().ToString().c_str());
    else Report(state, *r);
  }
}
BENCHMARK(BM_Spectral)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
