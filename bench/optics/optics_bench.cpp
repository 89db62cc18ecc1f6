// Throughput of the optics core: Fresnel, visible-normal sampling, Cook-Torrance Eval / Sample,
// the lobe albedo quadrature and the albedo table. Results and the command: bench/README.md,
// section "optics".
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/base/rng.h"
#include "core/optics/albedo_table.h"
#include "core/optics/cook_torrance.h"
#include "core/optics/fresnel.h"
#include "core/optics/microfacet.h"
#include "core/optics/sampling.h"

namespace weft {
namespace {

MicrofacetModel ModelOf(const benchmark::State& state) {
  return state.range(0) == 0 ? MicrofacetModel::kBeckmann : MicrofacetModel::kGgx;
}

const Vec3 kWo(0.5, 0.1, 0.86023252670426265);  // about 31 degrees off the normal

void BM_FresnelDielectric(benchmark::State& state) {
  Rng rng(1);
  double sink = 0;
  for (auto _ : state) sink += FresnelDielectric(rng.Uniform(), 1.5);
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FresnelDielectric);

void BM_SampleVisibleNormal(benchmark::State& state) {
  const MicrofacetDistribution d(ModelOf(state), 0.3, 0.3);
  Rng rng(2);
  double sink = 0;
  for (auto _ : state) sink += d.SampleVisibleNormal(kWo, {rng.Uniform(), rng.Uniform()}).z;
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(MicrofacetModelName(ModelOf(state)));
}
BENCHMARK(BM_SampleVisibleNormal)->Arg(0)->Arg(1);

void BM_CookTorranceEval(benchmark::State& state) {
  const CookTorranceLobe lobe(MicrofacetDistribution(ModelOf(state), 0.3, 0.3), 1.5);
  Rng rng(3);
  double sink = 0;
  for (auto _ : state)
    sink += lobe.Eval(kWo, SampleUniformHemisphere({rng.Uniform(), rng.Uniform()}));
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(MicrofacetModelName(ModelOf(state)));
}
BENCHMARK(BM_CookTorranceEval)->Arg(0)->Arg(1);

void BM_CookTorranceSample(benchmark::State& state) {
  const CookTorranceLobe lobe(MicrofacetDistribution(ModelOf(state), 0.3, 0.3), 1.5);
  Rng rng(4);
  double sink = 0;
  for (auto _ : state) {
    const auto s = lobe.Sample(kWo, {rng.Uniform(), rng.Uniform()});
    if (s) sink += s->pdf;
  }
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(MicrofacetModelName(ModelOf(state)));
}
BENCHMARK(BM_CookTorranceSample)->Arg(0)->Arg(1);

void BM_LobeAlbedo(benchmark::State& state) {  // one rho(wo) at the default 96^2 quadrature
  const CookTorranceLobe lobe(MicrofacetDistribution(ModelOf(state), 0.3, 0.3), 1.5);
  double sink = 0;
  for (auto _ : state) sink += lobe.Albedo(kWo);
  benchmark::DoNotOptimize(sink);
  state.SetLabel(MicrofacetModelName(ModelOf(state)));
}
BENCHMARK(BM_LobeAlbedo)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_AlbedoTableLookup(benchmark::State& state) {
  const AlbedoTable table(
      CookTorranceLobe(MicrofacetDistribution(MicrofacetModel::kGgx, 0.3, 0.3), 1.5), 91, 10, 24);
  Rng rng(5);
  double sink = 0;
  for (auto _ : state)
    sink += table.Albedo(SampleUniformHemisphere({rng.Uniform(), rng.Uniform()}));
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AlbedoTableLookup);

}  // namespace
}  // namespace weft

BENCHMARK_MAIN();
