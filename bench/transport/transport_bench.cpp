// Interaction events per second on the van de Hulst slab used in the MCML manual
// (Wang, Jacques & Zheng 1995: n = 1, mua = 10, mus = 90, g = 0.75, d = 0.02), for
//  * our engine (the one walk step of core/transport/walk.h, the step the thread engine runs too,
//    with the one-band path, stepped four photons at a time by WalkX4 (walk_x4.h: the common
//    step in AVX2 vectors, the same bits) as `weft slab` runs it): weighted mode (implicit
//    capture + Russian roulette, as MCML) and analog mode; BM_TracerPortable forces the 4-lane
//    walk's baseline x86-64 (SSE2) build, what a CPU without AVX2 runs,
//  * a plain MCML-style loop written here as the peer: weighted with roulette (threshold 1e-4,
//    survival 1/10), step -log(U)/mut, HG by MCML's formula, direction update by MCML's
//    formula with trigonometric azimuth (cos, sqrt), one photon at a time. Same Rng.
//  * the runner with 1 and 2 threads (scaling).
// An "event" is an interaction (absorption/scattering site); boundary hits are not counted.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/transport/slab_experiment.h"

namespace weft {
namespace {

SlabSpec VanDeHulst(TransportMode mode) {
  SlabSpec s;
  s.n = s.n_above = s.n_below = 1.0;
  s.mua = 10;
  s.mus = 90;
  s.g = 0.75;
  s.thickness = 0.02;
  s.transport.mode = mode;
  return s;
}

void BM_Tracer(benchmark::State& state) {
  const SlabSpec spec =
      VanDeHulst(state.range(0) ? TransportMode::kAnalog : TransportMode::kWeighted);
  uint64_t batch = 0, events = 0;
  for (auto _ : state) {
    SlabTally tally;
    Rng rng(7, 0, batch++);
    RunSlabBatch(spec, 100000, rng, &tally);
    events += tally.counters.events;
    benchmark::DoNotOptimize(tally.r_diffuse.sum);
  }
  state.counters["events_per_s"] = benchmark::Counter(static_cast<double>(events),
                                                      benchmark::Counter::kIsRate);
  state.SetLabel(state.range(0) ? "analog" : "weighted");
}
BENCHMARK(BM_Tracer)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_TracerPortable(benchmark::State& state) {
  const SlabSpec spec = VanDeHulst(TransportMode::kWeighted);
  uint64_t batch = 0, events = 0;
  for (auto _ : state) {
    SlabTally tally;
    Rng rng(7, 0, batch++);
    slab_internal::RunSlabBatchIsa(spec, 100000, rng, &tally, slab_internal::Isa::kPortable);
    events += tally.counters.events;
    benchmark::DoNotOptimize(tally.r_diffuse.sum);
  }
  state.counters["events_per_s"] = benchmark::Counter(static_cast<double>(events),
                                                      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TracerPortable)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Long histories: semi-infinite, mua = 1, mus = 99, g = 0.75 (~180 events per photon), so the
// per-event cost shows without the per-photon launch/exit/tally cost of the thin slab.
void BM_TracerDeep(benchmark::State& state) {
  SlabSpec spec = VanDeHulst(TransportMode::kWeighted);
  spec.mua = 1;
  spec.mus = 99;
  spec.thickness = INFINITY;
  uint64_t batch = 0, events = 0;
  for (auto _ : state) {
    SlabTally tally;
    Rng rng(8, 0, batch++);
    RunSlabBatch(spec, 2000, rng, &tally);
    events += tally.counters.events;
    benchmark::DoNotOptimize(tally.r_diffuse.sum);
  }
  state.counters["events_per_s"] = benchmark::Counter(static_cast<double>(events),
                                                      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TracerDeep)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// The MCML peer (after Wang, Jacques & Zheng 1995, sections 3.3-3.8; written from the paper's
// equations, not from mcml.c). Matched boundaries (n = 1), so a photon reaching a face leaves.
struct McmlTally {
  double rd = 0, tt = 0, a = 0;
  uint64_t events = 0;
};

void McmlPhotons(uint64_t count, Rng& rng, McmlTally* out) {
  const double mua = 10, mus = 90, g = 0.75, d = 0.02, mut = mua + mus;
  const double albedo = mus / mut;
  for (uint64_t i = 0; i < count; ++i) {
    double z = 0, ux = 0, uy = 0, uz = 1, w = 1;  // MCML: z down into the slab
    for (;;) {
      double s = -std::log(rng.UniformOpenZero()) / mut;
      // Hop, checking the boundaries.
      if (uz < 0 && z + s * uz <= 0) { out->rd += w; break; }
      if (uz > 0 && z + s * uz >= d) { out->tt += w; break; }
      z += s * uz;
      // Drop.
      ++out->events;
      const double dw = w * (1 - albedo);
      out->a += dw;
      w -= dw;
      // Spin: HG (eq. 3.28) and the direction update (eqs. 3.24-3.26).
      const double tmp = (1 - g * g) / (1 - g + 2 * g * rng.Uniform());
      const double cost = (1 + g * g - tmp * tmp) / (2 * g);
      const double sint = std::sqrt(1 - cost * cost);
      const double psi = kTwoPi * rng.Uniform();
      const double cosp = std::cos(psi);
      const double sinp = psi < kPi ? std::sqrt(1 - cosp * cosp) : -std::sqrt(1 - cosp * cosp);
      if (std::fabs(uz) > 0.99999) {
        ux = sint * cosp;
        uy = sint * sinp;
        uz = cost * (uz >= 0 ? 1 : -1);
      } else {
        const double temp = std::sqrt(1 - uz * uz);
        const double nux = sint * (ux * uz * cosp - uy * sinp) / temp + ux * cost;
        const double nuy = sint * (uy * uz * cosp + ux * sinp) / temp + uy * cost;
        uz = -sint * cosp * temp + uz * cost;
        ux = nux;
        uy = nuy;
      }
      // Roulette (section 3.8).
      if (w < 1e-4) {
        if (rng.Uniform() <= 0.1) w *= 10; else break;
      }
    }
  }
}

void BM_McmlPeer(benchmark::State& state) {
  uint64_t batch = 0, events = 0;
  double rd = 0, n = 0;
  for (auto _ : state) {
    McmlTally t;
    Rng rng(7, 1, batch++);
    McmlPhotons(100000, rng, &t);
    events += t.events;
    rd += t.rd;
    n += 100000;
  }
  state.counters["events_per_s"] = benchmark::Counter(static_cast<double>(events),
                                                      benchmark::Counter::kIsRate);
  state.counters["Rd"] = rd / n;  // sanity: 0.0974 (van de Hulst 1980)
}
BENCHMARK(BM_McmlPeer)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Ours against the peer in the same run: batches of 20000 photons of each, alternated, each
// timed by the thread's CPU clock. On a shared machine the load then falls on both alike, so
// `ratio` (our events per CPU second over the peer's) is the number to read; the per-benchmark
// rates above drift with the load between benchmarks.
double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void BM_TracerVsPeer(benchmark::State& state) {
  const SlabSpec spec =
      VanDeHulst(state.range(0) ? TransportMode::kAnalog : TransportMode::kWeighted);
  constexpr uint64_t kPhotons = 20000;
  uint64_t batch = 0, ours_events = 0, peer_events = 0;
  double ours_s = 0, peer_s = 0;
  for (auto _ : state) {
    SlabTally tally;
    Rng rng(7, 0, batch);
    const double t0 = ThreadCpuSeconds();
    RunSlabBatch(spec, kPhotons, rng, &tally);
    const double t1 = ThreadCpuSeconds();
    McmlTally peer;
    Rng peer_rng(7, 1, batch++);
    McmlPhotons(kPhotons, peer_rng, &peer);
    const double t2 = ThreadCpuSeconds();
    ours_s += t1 - t0;
    peer_s += t2 - t1;
    ours_events += tally.counters.events;
    peer_events += peer.events;
    benchmark::DoNotOptimize(tally.r_diffuse.sum);
    benchmark::DoNotOptimize(peer.rd);
  }
  const double ours = static_cast<double>(ours_events) / ours_s;
  const double peer = static_cast<double>(peer_events) / peer_s;
  state.counters["ours_per_cpu_s"] = ours;
  state.counters["peer_per_cpu_s"] = peer;
  state.counters["ratio"] = ours / peer;
  state.SetLabel(state.range(0) ? "analog" : "weighted");
}
BENCHMARK(BM_TracerVsPeer)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The deterministic runner with 1 and 2 worker threads: wall-clock events per second.
void BM_Runner(benchmark::State& state) {
  SlabSpec spec = VanDeHulst(TransportMode::kWeighted);
  spec.threads = static_cast<int>(state.range(0));
  spec.photons = 2'000'000;
  uint64_t events = 0;
  // Process CPU time (all threads): on a shared, overloaded machine wall-clock scaling says
  // little, but events per CPU second across threads shows the parallel overhead.
  const std::clock_t cpu0 = std::clock();
  for (auto _ : state) {
    StatusOr<SlabResult> r = RunSlab(spec);
    events += r->tally.counters.events;
    ++spec.seed;
  }
  const double cpu_s = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
  state.counters["events_per_s"] = benchmark::Counter(static_cast<double>(events),
                                                      benchmark::Counter::kIsRate);
  state.counters["events_per_cpu_s"] = static_cast<double>(events) / cpu_s;
}
BENCHMARK(BM_Runner)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace
}  // namespace weft

BENCHMARK_MAIN();
