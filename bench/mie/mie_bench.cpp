// Mie evaluation speed (issue 2, "Benchmarks"). Targets: >= 5e5 evaluations/s per core at
// x <= 20, and x = 1e4 in under 10 ms. Results and the command are in bench/README.md.
//
// BM_MieEfficiencies: Compute(m, x) -> Q_ext, Q_sca, Q_abs, Q_back, g (the series and its sums),
//   m = 1.33 + 1e-3 i (weakly absorbing water-like inclusion), x = 0.1 ... 1e4, and
//   m = 10 + 10 i (strongly absorbing: the continued fraction's worst case is large |m| x).
// BM_MieAngular: the same plus S1, S2 and p(mu) at 181 angles (what a tabulated phase function
//   needs).
// BM_LogNormal: the polydisperse average (cross-sections, g, phase at 181 angles) at the default
//   tolerances, for an absorbing and a non-absorbing resonant distribution.
#include <benchmark/benchmark.h>

#include <cmath>
#include <complex>
#include <vector>

#include "core/mie/lognormal.h"
#include "core/mie/mie.h"

namespace {

using weft::mie::Compute;

void BM_MieEfficiencies(benchmark::State& state, std::complex<double> m) {
  const double x = static_cast<double>(state.range(0)) / 10.0;  // range is 10 x
  for (auto _ : state) {
    auto r = Compute(m, x);
    benchmark::DoNotOptimize(r);
  }
  state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["x"] = x;
}
BENCHMARK_CAPTURE(BM_MieEfficiencies, m1p33_k1e-3, std::complex<double>(1.33, 1e-3))
    ->Arg(1)->Arg(10)->Arg(100)->Arg(200)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_MieEfficiencies, m10_k10, std::complex<double>(10, 10))
    ->Arg(10)->Arg(100)->Arg(100000)->Unit(benchmark::kMicrosecond);

void BM_MieAngular(benchmark::State& state) {
  const double x = static_cast<double>(state.range(0)) / 10.0;
  std::vector<double> mus;
  for (int i = 0; i <= 180; ++i) mus.push_back(std::cos(i * M_PI / 180));
  for (auto _ : state) {
    auto r = weft::mie::ComputeAngular({1.33, 1e-3}, x, mus);
    benchmark::DoNotOptimize(r);
  }
  state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MieAngular)->Arg(10)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_LogNormal(benchmark::State& state, std::complex<double> m) {
  std::vector<double> mus;
  for (int i = 0; i <= 180; ++i) mus.push_back(std::cos(i * M_PI / 180));
  int evals = 0;
  for (auto _ : state) {
    // r_g = 0.5 um, sigma_g = 1.5, lambda = 550 nm, fibre host 1.557: x_g ~ 8.9.
    auto r = weft::mie::ComputeLogNormal({0.5, 1.5}, m, 550, 1.557, mus);
    if (!r.ok()) state.SkipWithError(r.status().ToString().c_str());
    else evals = r->evaluations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["mie_evals"] = evals;
}
BENCHMARK_CAPTURE(BM_LogNormal, absorbing_1p2_k1e-3, std::complex<double>(1.2, 1e-3))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LogNormal, bubbles_0p64, std::complex<double>(0.64, 0))->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
