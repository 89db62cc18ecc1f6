// Rays per second through the fabric tile: TileScene::Trace (re-entry, hit frame, phantom guard)
// against a bare rtcIntersect1 on the same Embree scene and the same rays, for the three geometry
// kinds. Args: {kind (0 bspline, 1 triangles, 2 linear), weave (0 plain, 1 satin 8)}.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/scene/tile_scene.h"

namespace weft {
namespace {

struct Setup {
  std::unique_ptr<TileScene> scene;
  std::vector<Vec3> origin, dir;  // origins on the slab top, inside the tile
  double build_ms = 0;
};

const Setup& GetSetup(int kind, int weave) {
  static std::map<std::pair<int, int>, Setup> cache;
  auto it = cache.find({kind, weave});
  if (it != cache.end()) return it->second;
  FabricGeometryParams p;
  p.weave = weave == 0 ? Weave::Plain() : Weave::Satin8();
  const FabricGeometry g = *FabricGeometry::Build(p);
  TileSceneOptions o;
  o.kind = static_cast<TileGeometryKind>(kind);
  o.tube.points_per_crossing = 16;
  o.tube.ring_segments = 16;
  Setup s;
  const auto t0 = std::chrono::steady_clock::now();
  s.scene = std::make_unique<TileScene>(std::move(TileScene::Build(g, o)).value());
  s.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  Rng rng(99);
  for (int i = 0; i < 8192; ++i) {
    // Cosine-weighted incidence over the upper hemisphere (as a BSDF estimator would send).
    const double u = rng.Uniform(), ph = kTwoPi * rng.Uniform();
    const double st = std::sqrt(u), ct = std::sqrt(1 - u);
    s.origin.push_back({rng.Uniform() * s.scene->tile_x(), rng.Uniform() * s.scene->tile_y(), s.scene->z_top()});
    s.dir.push_back({st * std::cos(ph), st * std::sin(ph), -ct});
  }
  return cache.emplace(std::make_pair(kind, weave), std::move(s)).first->second;
}

void Label(benchmark::State& state, const Setup& s) {
  state.SetItemsProcessed(state.iterations());
  state.counters["prims"] = static_cast<double>(s.scene->primitive_count());
  state.counters["buf_KiB"] = s.scene->memory_bytes() / 1024.0;
  state.counters["build_ms"] = s.build_ms;
  state.SetLabel(std::string(TileGeometryKindName(s.scene->kind())) + (state.range(1) ? "/satin_8" : "/plain"));
}

void BM_TileTrace(benchmark::State& state) {
  const Setup& s = GetSetup(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  size_t i = 0, hits = 0, wraps = 0;
  for (auto _ : state) {
    const TraceResult r = s.scene->Trace(s.origin[i], s.dir[i]);
    hits += r.outcome == TraceOutcome::kHit;
    wraps += r.wraps;
    benchmark::DoNotOptimize(r);
    i = (i + 1) % s.origin.size();
  }
  Label(state, s);
  state.counters["hit_frac"] = static_cast<double>(hits) / state.iterations();
  state.counters["wraps_per_ray"] = static_cast<double>(wraps) / state.iterations();
}

void BM_EmbreeIntersect1(benchmark::State& state) {
  const Setup& s = GetSetup(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.scene->IntersectRaw(s.origin[i], s.dir[i], 1e30f));
    i = (i + 1) % s.origin.size();
  }
  Label(state, s);
}

// Fresh random rays every iteration (no reuse), for the rate of rejected B-spline phantom hits.
void BM_TileTraceFreshRays(benchmark::State& state) {
  const Setup& s = GetSetup(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  Rng rng(4242);
  const uint64_t before = s.scene->phantom_hits();
  for (auto _ : state) {
    const double u = rng.Uniform(), ph = kTwoPi * rng.Uniform();
    const double st = std::sqrt(u), ct = std::sqrt(1 - u);
    const Vec3 o(rng.Uniform() * s.scene->tile_x(), rng.Uniform() * s.scene->tile_y(), s.scene->z_top());
    benchmark::DoNotOptimize(s.scene->Trace(o, {st * std::cos(ph), st * std::sin(ph), -ct}));
  }
  Label(state, s);
  state.counters["phantoms_per_Mray"] =
      1e6 * static_cast<double>(s.scene->phantom_hits() - before) / state.iterations();
}

BENCHMARK(BM_TileTrace)->ArgsProduct({{0, 1, 2}, {0, 1}});
BENCHMARK(BM_EmbreeIntersect1)->ArgsProduct({{0, 1, 2}, {0, 1}});
BENCHMARK(BM_TileTraceFreshRays)->ArgsProduct({{0}, {0, 1}})->Iterations(2000000);

}  // namespace
}  // namespace weft

BENCHMARK_MAIN();
