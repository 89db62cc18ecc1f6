// Fabric benchmarks (docs/fabric.md, bench/README.md "fabric"):
//  - BM_FabricRays: rays per second through the plain-weave tile with thread scattering (the fabric
//    Monte Carlo's inner loop: trace, sample the thread's exit, continue until escape), 33 bands,
//    Lambertian-like synthetic thread table of albedo 0.8 on a 10-degree thread grid.
//  - BM_EmbreeRaw: Embree's own single-ray throughput (rtcIntersect1 via TileScene::IntersectRaw)
//    on the same geometry in the same run: the physical limit of the tracing part.
// Time and error of the examples/ fabric job are measured with `weft run` (bench/README.md).
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "core/scene/tile_scene.h"

namespace weft::fabric {
namespace {

struct Setup {
  FabricGeometry geo;
  TileScene scene;
  ThreadSampler sampler;
  std::vector<double> wl;
  static Setup& Get() {
    static Setup* s = [] {
      FabricGeometryParams p;
      auto geo = FabricGeometry::Build(p).value();
      auto scene = TileScene::Build(geo).value();
      BrdfMetadata m;
      std::vector<double> wl;
      for (int k = 0; k < 33; ++k) wl.push_back(390 + 10 * k);
      m.wavelengths_nm = wl;
      m.convention = kThreadConvention;
      auto t = TabulatedBrdf::Create(BrdfGrid::ThreadGrid(9, 36), m).value();
      auto v = t.mutable_values();
      const auto& g = t.grid();
      for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
        for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
          const double c = std::max(0.0, t.IncidentDirection(ti, pi).z);
          for (size_t o = 0; o < g.outgoing_bins(); ++o)
            for (size_t k = 0; k < 33; ++k) v[t.Index(ti, pi, o / 36, o % 36, k)] = 0.8 * c * kInvPi * (0.5 + k / 64.0);
        }
      auto sampler = ThreadSampler::Build(t).value();
      return new Setup{std::move(geo), std::move(scene), std::move(sampler), wl};
    }();
    return *s;
  }
};

void BM_FabricRays(benchmark::State& state) {
  Setup& s = Setup::Get();
  const BrdfGrid g{BrdfAxis::Theta({0, 0.5}).value(), BrdfAxis::UniformPhi(1), BrdfAxis::UniformTheta(0, kPi, 18),
                   BrdfAxis::UniformPhi(36)};
  FabricMcOptions o;
  o.photons_per_cell = 20000;
  uint64_t rays = 0, hits = 0;
  for (auto _ : state) {
    auto r = RunFabricMonteCarlo(s.scene, s.sampler, s.sampler, g, s.wl, o).value();
    rays += r.counters.rays;
    hits += r.counters.hits;
    benchmark::DoNotOptimize(r.value.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["segments_per_s"] =
      benchmark::Counter(static_cast<double>(rays + hits), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FabricRays)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_EmbreeRaw(benchmark::State& state) {
  Setup& s = Setup::Get();
  Rng rng(1, 0, 0);
  uint64_t n = 0;
  for (auto _ : state) {
    for (int i = 0; i < 1024; ++i) {
      const double ct = 0.5 + 0.5 * rng.Uniform(), ph = 2 * kPi * rng.Uniform(), st = std::sqrt(1 - ct * ct);
      const Vec3 o(rng.Uniform() * s.scene.tile_x(), rng.Uniform() * s.scene.tile_y(), s.scene.z_top());
      benchmark::DoNotOptimize(s.scene.IntersectRaw(o, Vec3(st * std::cos(ph), st * std::sin(ph), -ct), 1e4f));
    }
    n += 1024;
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EmbreeRaw)->MinTime(2.0);

}  // namespace
}  // namespace weft::fabric

BENCHMARK_MAIN();
