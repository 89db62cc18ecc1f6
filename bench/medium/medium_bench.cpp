// Phase-function sampling throughput (HG, tabulated) and the cost of building tables and
// per-band medium optics. Results and the command line: bench/README.md, section "medium".
#include <benchmark/benchmark.h>

#include "core/base/rng.h"
#include "core/medium/medium.h"
#include "core/medium/phase.h"
#include "core/medium/tabulated_phase.h"

namespace weft {
namespace {

// One cos theta sample per iteration, u from the project's generator (its cost is included).
void SampleLoop(benchmark::State& state, const PhaseFunction& p) {
  Rng rng(1, 2, 3);
  double sink = 0;
  for (auto _ : state) {
    sink += p.SampleCosTheta(rng.Uniform());
  }
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
}

void BM_UniformOnly(benchmark::State& state) {  // the generator alone, for reference
  Rng rng(1, 2, 3);
  double sink = 0;
  for (auto _ : state) sink += rng.Uniform();
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_UniformOnly);

void BM_SampleIsotropic(benchmark::State& state) { SampleLoop(state, IsotropicPhase()); }
BENCHMARK(BM_SampleIsotropic);

void BM_SampleHg(benchmark::State& state) {
  SampleLoop(state, HenyeyGreensteinPhase(state.range(0) / 1000.0));
}
BENCHMARK(BM_SampleHg)->Arg(0)->Arg(900)->Arg(999);

TabulatedPhase HgTable(double g) {
  HenyeyGreensteinPhase hg(g);
  return *TabulatedPhase::FromScalarFunction([&](double mu) { return hg.Eval(mu); });
}

void BM_SampleTabulatedHg(benchmark::State& state) {
  const TabulatedPhase t = HgTable(state.range(0) / 1000.0);
  state.counters["nodes"] = static_cast<double>(t.size());
  SampleLoop(state, t);
}
BENCHMARK(BM_SampleTabulatedHg)->Arg(0)->Arg(900)->Arg(999);

MediumDescription MonoMedium(double n_rel, double radius_um) {
  MediumDescription m;
  ParticlePopulation p;
  p.n = Spectrum(n_rel * m.host_index);
  p.size.radius_um = radius_um;
  p.concentration = {Concentration::Kind::kNumberDensity, 0.01};
  m.particles.push_back(p);
  return m;
}

// x = 2 pi 1.557 r / 0.55 um: r = 0.0562 x.
void BM_SampleTabulatedMie(benchmark::State& state) {
  const double x = static_cast<double>(state.range(0));
  auto o = ComputeMediumOptics(MonoMedium(1.1, 0.0562 * x), *SpectralGrid::FromWavelengths({550}));
  const auto& t = dynamic_cast<const TabulatedPhase&>(*o->bands[0].phase);
  state.counters["nodes"] = static_cast<double>(t.size());
  state.counters["g"] = t.MeanCosine();
  SampleLoop(state, t);
}
BENCHMARK(BM_SampleTabulatedMie)->Arg(1)->Arg(10)->Arg(100);

void BM_BuildTabulatedHg(benchmark::State& state) {
  const double g = state.range(0) / 1000.0;
  HenyeyGreensteinPhase hg(g);
  TabulationReport rep;
  for (auto _ : state) {
    auto t = TabulatedPhase::FromScalarFunction([&](double mu) { return hg.Eval(mu); }, {}, &rep);
    benchmark::DoNotOptimize(t);
  }
  state.counters["nodes"] = rep.nodes;
  state.counters["passes"] = rep.passes;
}
BENCHMARK(BM_BuildTabulatedHg)->Arg(0)->Arg(900)->Arg(999)->Unit(benchmark::kMillisecond);

// One band of a monodisperse Mie medium: efficiencies plus the adaptive phase table.
void BM_BuildMieBand(benchmark::State& state) {
  const double x = static_cast<double>(state.range(0));
  const MediumDescription m = MonoMedium(1.1, 0.0562 * x);
  const SpectralGrid grid = *SpectralGrid::FromWavelengths({550});
  long long calls = 0, angles = 0;
  for (auto _ : state) {
    auto o = ComputeMediumOptics(m, grid);
    calls = o->stats.mie_calls;
    angles = o->stats.mie_angles;
    benchmark::DoNotOptimize(o);
  }
  state.counters["mie_calls"] = static_cast<double>(calls);
  state.counters["mie_angles"] = static_cast<double>(angles);
}
BENCHMARK(BM_BuildMieBand)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

// All 33 default bands of a log-normal population (sigma_g 1.5, median x ~ 9 at 550 nm).
void BM_BuildLogNormalMedium33(benchmark::State& state) {
  MediumDescription m;
  ParticlePopulation p;
  p.n = Spectrum(1.0);  // air bubbles, m = 0.64
  p.size.kind = ParticleSize::Kind::kLogNormal;
  p.size.median_radius_um = 0.5;
  p.size.sigma_g = 1.5;
  p.concentration = {Concentration::Kind::kVolumeFraction, 0.02};
  m.particles.push_back(p);
  long long calls = 0;
  for (auto _ : state) {
    auto o = ComputeMediumOptics(m, SpectralGrid());
    calls = o->stats.mie_calls;
    benchmark::DoNotOptimize(o);
  }
  state.counters["mie_calls"] = static_cast<double>(calls);
}
BENCHMARK(BM_BuildLogNormalMedium33)->Unit(benchmark::kMillisecond)->Iterations(1);

// Large absorbing log-normal particles (issue 7, slow media conversion): r_med = 3 um,
// sigma_g = 1.7, n = 1.6 + 0.05 i in the default host (x_med ~ 53 at 550 nm, the distribution
// reaching x ~ 2000), one band. The cost is the size-averaged phase function: ~1600 sizes, each
// evaluated at the table's angles.
void BM_BuildLogNormalAbsorbingLarge(benchmark::State& state) {
  MediumDescription m;
  ParticlePopulation p;
  p.n = Spectrum(1.6);
  p.k = Spectrum(0.05);
  p.size.kind = ParticleSize::Kind::kLogNormal;
  p.size.median_radius_um = 3;
  p.size.sigma_g = 1.7;
  p.concentration = {Concentration::Kind::kVolumeFraction, 0.01};
  m.particles.push_back(p);
  const SpectralGrid grid = *SpectralGrid::FromWavelengths({550});
  long long calls = 0, angles = 0;
  for (auto _ : state) {
    auto o = ComputeMediumOptics(m, grid);
    if (!o.ok()) {
      state.SkipWithError(o.status().ToString().c_str());
      break;
    }
    calls = o->stats.mie_calls;
    angles = o->stats.mie_angles;
    benchmark::DoNotOptimize(o);
  }
  state.counters["mie_calls"] = static_cast<double>(calls);
  state.counters["mie_angles"] = static_cast<double>(angles);
}
BENCHMARK(BM_BuildLogNormalAbsorbingLarge)->Unit(benchmark::kMillisecond)->Iterations(1);
}  // namespace
}  // namespace weft

BENCHMARK_MAIN();
