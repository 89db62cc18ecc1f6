#include "core/transport/slab_experiment.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/base/cpu.h"
#include "core/base/math.h"
#include "core/medium/phase.h"
#include "core/transport/runner.h"
#include "core/transport/slab.h"
#include "core/transport/tracer.h"
#include "core/transport/walk_x4.h"

namespace weft {
namespace {

// Tallies one photon. A history ends at most once, by one exit or one discard, so those add
// their weight (and its square) to the tally directly: the per-photon sums of the exit
// quantities are that one weight, and the other quantities' contributions are 0 (adding 0 and
// 0^2 changes no sum). Absorption and roulette can happen several times per history and are summed
// per photon first. The top exits also add r_specular x r_diffuse of their photon (the cross term
// of r_total's sum of squares, see SlabTally::DeriveTotals).
struct SlabSink : NullSink {
  SlabTally* tally = nullptr;
  double r_specular = 0;  // this photon's specular part
  double absorbed = 0, roulette = 0;
  // The exit's quantity picked without a branch (which one is a coin flip for the branch
  // predictor); r_cross gets r_specular x 0 = +0 from a bottom exit, which leaves it unchanged
  // (it is a sum of products of non-negative numbers, never -0).
  [[gnu::always_inline]] void OnExit(const Photon& ph, const Vec3&, const BoundaryHit& hit) {
    const bool top = hit.surface == SlabGeometry::kTop;
    Moments* const out[3] = {&tally->t_diffuse, &tally->t_unscattered, &tally->r_diffuse};
    out[top ? 2 : ph.n_scatter == 0]->Add(ph.w);
    tally->r_cross += r_specular * (top ? ph.w : 0.0);
  }
  [[gnu::always_inline]] void OnAbsorb(const Photon&, double w) { absorbed += w; }
  [[gnu::always_inline]] void OnRoulette(const Photon&, double delta) { roulette += delta; }
  [[gnu::always_inline]] void OnDiscard(const Photon& ph, Fate) { tally->discarded.Add(ph.w); }
};

bool FiniteNonNegative(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

Status SlabSpec::Validate() const {
  WEFT_RETURN_IF_ERROR(SlabGeometry::Validate(thickness, n, n_above, n_below));
  if (!FiniteNonNegative(mua)) return InvalidArgument("mua", "must be finite and >= 0");
  if (!FiniteNonNegative(mus)) return InvalidArgument("mus", "must be finite and >= 0");
  if (!(g > -1 && g < 1)) return InvalidArgument("g", "must be in (-1, 1)");
  if (!(theta >= 0 && theta < kPi / 2)) return InvalidArgument("theta", "must be in [0, 90) deg");
  if (photons == 0) return InvalidArgument("photons", "must be >= 1");
  if (threads < 1 || threads > 1024) return InvalidArgument("threads", "must be in [1, 1024]");
  if (batch_size == 0) return InvalidArgument("batch", "must be >= 1");
  if (std::isinf(thickness) && mua + mus == 0) {
    return InvalidArgument("thickness", "a clear semi-infinite slab never returns the light");
  }
  return transport.Validate("transport");
}

void SlabTally::Merge(const SlabTally& o) {
  r_specular.Merge(o.r_specular);
  r_diffuse.Merge(o.r_diffuse);
  t_unscattered.Merge(o.t_unscattered);
  t_diffuse.Merge(o.t_diffuse);
  absorbed.Merge(o.absorbed);
  discarded.Merge(o.discarded);
  roulette.Merge(o.roulette);
  r_total.Merge(o.r_total);
  t_total.Merge(o.t_total);
  r_cross += o.r_cross;
  counters.Merge(o.counters);
}

void SlabTally::DeriveTotals() {
  // Per photon r_total = r_specular + r_diffuse, so its sum of squares is the parts' plus twice
  // the cross term; t_unscattered and t_diffuse never both occur in one history (one exit).
  r_total = {r_specular.sum + r_diffuse.sum, r_specular.sum_sq + 2.0 * r_cross + r_diffuse.sum_sq};
  t_total = {t_unscattered.sum + t_diffuse.sum, t_unscattered.sum_sq + t_diffuse.sum_sq};
}

namespace {

using SlabTracer = Tracer<SlabGeometry, InlineHgPhase>;

// How light enters the slab: collimated light enters every photon the same way, so the weighted
// split is computed once (a deterministic function of the direction); the analog coin flip is
// still drawn per photon. Lambertian light draws each photon's direction.
struct SlabSource {
  SlabSource(const SlabSpec& spec, Rng& rng)
      : collimated(spec.incidence == Incidence::kCollimated),
        weighted(spec.transport.mode == TransportMode::kWeighted), n_above(spec.n_above),
        n(spec.n), mode(spec.transport.mode) {
    beam.d = {std::sin(spec.theta), 0.0, -std::cos(spec.theta)};
    const EntryResult e =
        EnterThroughSurface(&beam, kUp, spec.n_above, spec.n, TransportMode::kWeighted, rng);
    beam_r = e.reflected;  // Fresnel R of the beam
    beam_enters = e.entered;
    // Emit's photon when it draws nothing: collimated light that enters, weighted (the split is
    // fixed) or analog with no specular reflection (the coin is not drawn).
    if (collimated && beam_enters && (weighted || !(beam_r > 0))) {
      fresh.d = beam.d;
      fresh.w = weighted ? beam.w : 1.0;
      fresh_reflected = weighted ? beam_r : 0.0;
      draws_nothing = true;
    }
  }
  // A new photon in *ph, entered (or not) through the top; returns the entry.
  [[gnu::always_inline]] EntryResult Emit(Photon* ph, Rng& rng) const {
    ph->p = {};
    ph->w = 1.0;
    ph->n_scatter = 0;
    EntryResult entry;
    if (collimated) {
      ph->d = beam.d;
      if (weighted) {
        ph->w = beam.w;
        entry.reflected = beam_r;
        entry.entered = beam_enters;
      } else if (!beam_enters || (beam_r > 0 && rng.Uniform() < beam_r)) {
        entry.reflected = 1.0;
      } else {
        entry.entered = true;
      }
    } else {
      // Lambertian: cos theta = sqrt(u) (density 2 cos sin on the hemisphere); the azimuth does
      // not matter for a laterally infinite slab.
      const double cos_t = std::sqrt(rng.Uniform());
      ph->d = {SafeSqrt(1.0 - cos_t * cos_t), 0.0, -cos_t};
      entry = EnterThroughSurface(ph, kUp, n_above, n, mode, rng);
    }
    return entry;
  }

  static constexpr Vec3 kUp{0, 0, 1};
  Photon beam;
  double beam_r = 0;
  bool beam_enters = false;
  Photon fresh;                // with draws_nothing: the photon Emit gives (p = 0, n_scatter 0)
  double fresh_reflected = 0;  // and its entry's reflected weight
  bool draws_nothing = false;
  bool collimated, weighted;
  double n_above, n;
  TransportMode mode;
};

// One lane of the 4-lane driver (walk_x4.h): `count` photons of the batch, traced with the
// lane's own generator and tallied into the lane's tally when each one ends.
struct SlabLane {
  SlabLane(const SlabTracer& tracer, const SlabSource& source, SlabTally* tally, uint64_t count)
      : path(tracer.Path(&ph, sink, &counters)), source_(source), tally_(tally), left_(count) {
    sink.tally = tally;
  }
  SlabLane(const SlabLane&) = delete;  // path points at ph, sink and counters

  [[gnu::always_inline]] bool Start(Rng& rng) {
    for (; left_ > 0; --left_) {
      const EntryResult entry = source_.Emit(&ph, rng);
      tally_->r_specular.Add(entry.reflected);
      if (entry.entered) {
        Begin(entry.reflected);
        return true;
      }
      counters.CountEnd(0);  // reflected at entry (its absorption and roulette are 0)
    }
    return false;
  }
  [[gnu::always_inline]] void Finish() {
    path.Flush();
    tally_->absorbed.Add(sink.absorbed);
    if (sink.roulette != 0) tally_->roulette.Add(sink.roulette);
  }
  // The 4-lane walk's matched-wall restart (walk_x4.h, MatchedWallRestart): the photon with
  // weight w, n_scatter scatterings and absorbed sum `absorbed` leaves through the top (or
  // bottom) wall of matched index: CrossWall's OnWall and Exit (the sink reads the weight, the
  // scattering count and the surface), Finish, and Start's Emit when it draws nothing - the same
  // tally additions in the same order. REQUIRES: photons_left() > 0. The new photon's state
  // (ph, absorbed(), steps) is the walk's to hold (its vectors; it puts them back before any
  // scalar step), so only what the walk does not hold is set here.
  [[gnu::always_inline]] void RestartAtMatchedWall(bool top, double w, int n_scatter,
                                                   double absorbed) {
    ph.w = w;
    ph.n_scatter = n_scatter;
    sink.absorbed = absorbed;
    path.OnWall(0.0);
    BoundaryHit hit;
    hit.surface = top ? SlabGeometry::kTop : SlabGeometry::kBottom;
    path.Exit(ph.p, ph.d, hit, ph.d);
    Finish();
    ph.n_scatter = source_.fresh.n_scatter;  // (0: path.Begin's starting order)
    tally_->r_specular.Add(source_.fresh_reflected);
    --left_;
    sink.r_specular = source_.fresh_reflected;
    sink.roulette = 0;
    path.Begin();
  }
  const Photon* restart_photon() const {
    return source_.draws_nothing ? &source_.fresh : nullptr;
  }
  uint64_t photons_left() const { return left_; }

  Vec3& pos() { return ph.p; }
  Vec3& dir() { return ph.d; }
  double& absorbed() { return sink.absorbed; }  // SlabSink::OnAbsorb only adds to it

  Photon ph;  // the current photon
  SlabSink sink;
  TransportCounters counters;
  SingleBandPath<InlineHgPhase, SlabSink> path;
  int64_t steps = 0;

 private:
  // The entered photon's history starts (reflected: its entry's specular weight).
  [[gnu::always_inline]] void Begin(double reflected) {
    --left_;
    sink.r_specular = reflected;
    sink.absorbed = sink.roulette = 0;
    steps = 0;
    path.Begin();
  }

  const SlabSource& source_;
  SlabTally* const tally_;
  uint64_t left_;
};

// The four lanes: with AVX2, the 4-lane walk (walk_x4.h); otherwise the same lanes with scalar
// steps, two WalkPairs (lanes 0 and 1, then 2 and 3; GCC's SSE2 lowering of the 4-wide code
// measured 2x slower than this). Each lane's photons, draws and tally are the same either way
// (walk_x4_test checks both against Walk and the two batches' tallies bit for bit), so the
// results are the same bits. This file is built with -fno-math-errno (the vector square root is
// then one instruction; its value is the same).
using WalkLanesFn = void (*)(const SlabGeometry&, SlabLane* const*, Rng*, int64_t);
void WalkLanesPortable(const SlabGeometry& slab, SlabLane* const* lanes, Rng* rngs,
                       int64_t max_steps) {
  WalkPair(slab, *lanes[0], rngs[0], *lanes[1], rngs[1], max_steps);
  WalkPair(slab, *lanes[2], rngs[2], *lanes[3], rngs[3], max_steps);
}
#if defined(__x86_64__)
[[gnu::target("avx2")]] void WalkLanesAvx2(const SlabGeometry& slab, SlabLane* const* lanes,
                                           Rng* rngs, int64_t max_steps) {
  WalkX4(slab, lanes, rngs, max_steps);
}
#endif

WalkLanesFn PickWalkLanes(slab_internal::Isa isa) {
#if defined(__x86_64__)
  // A function-local static: safe whatever the order of static initialisation.
  static const bool avx2 = CpuHasAvx2();
  if (isa != slab_internal::Isa::kPortable && avx2) return WalkLanesAvx2;
#endif
  return WalkLanesPortable;
}

}  // namespace

namespace slab_internal {
bool HasAvx2() { return CpuHasAvx2(); }

void RunSlabBatchIsa(const SlabSpec& spec, uint64_t count, Rng& batch_rng, SlabTally* tally,
                     Isa isa) {
  const SlabGeometry slab(spec.thickness, spec.n, spec.n_above, spec.n_below);
  const HenyeyGreensteinPhase hg(spec.g);
  const TransportMedium medium{spec.mus, spec.mua, &hg};
  const SlabTracer tracer(slab, medium, InlineHgPhase{spec.g}, spec.transport);
  const SlabSource source(spec, batch_rng);
  // Four lanes, lane i with photons [i count / 4, (i + 1) count / 4) in effect (the first
  // count % 4 lanes one more), each with its own tally. Lane 0 draws from the batch's
  // generator, lane i > 0 from a stream keyed by lane 0's first draw and i.
  const uint64_t key = batch_rng.NextU64();
  Rng rngs[4] = {batch_rng, Rng(key, 0, 1), Rng(key, 0, 2), Rng(key, 0, 3)};
  SlabTally lane_tally[4];
  SlabLane l0(tracer, source, &lane_tally[0], count / 4 + (count % 4 > 0)),
      l1(tracer, source, &lane_tally[1], count / 4 + (count % 4 > 1)),
      l2(tracer, source, &lane_tally[2], count / 4 + (count % 4 > 2)),
      l3(tracer, source, &lane_tally[3], count / 4);
  SlabLane* const lanes[4] = {&l0, &l1, &l2, &l3};
  PickWalkLanes(isa)(slab, lanes, rngs, tracer.max_steps());
  batch_rng = rngs[0];
  // Merged in lane order: the same sums whatever the machine.
  for (int i = 0; i < 4; ++i) {
    tally->Merge(lane_tally[i]);
    tally->counters.Merge(lanes[i]->counters);
  }
}
}  // namespace slab_internal

void RunSlabBatch(const SlabSpec& spec, uint64_t count, Rng& batch_rng, SlabTally* tally) {
  slab_internal::RunSlabBatchIsa(spec, count, batch_rng, tally, slab_internal::Isa::kBest);
}

StatusOr<SlabResult> RunSlab(const SlabSpec& spec) {
  WEFT_RETURN_IF_ERROR(spec.Validate());
  RunOptions run;
  run.seed = spec.seed;
  run.task = 0;
  run.photons = spec.photons;
  run.batch_size = spec.batch_size;
  run.threads = spec.threads;
  const auto start = std::chrono::steady_clock::now();
  StatusOr<SlabTally> tally = RunBatches<SlabTally>(
      run, [] { return SlabTally{}; },
      [&spec](uint64_t, uint64_t count, Rng& rng, SlabTally* t) {
        RunSlabBatch(spec, count, rng, t);
      });
  if (!tally.ok()) return tally.status();
  SlabResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.tally = std::move(tally).value();
  r.tally.DeriveTotals();
  r.photons = spec.photons;
  return r;
}

namespace {
void AppendField(std::string* out, const char* name, double v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "\"%s\":%.8g,", name, v);
  *out += buf;
}
}  // namespace

std::string SlabResult::ToJson() const {
  std::string s = "{";
  const std::pair<const char*, const Moments*> q[] = {
      {"r_specular", &tally.r_specular},       {"r_diffuse", &tally.r_diffuse},
      {"t_unscattered", &tally.t_unscattered}, {"t_diffuse", &tally.t_diffuse},
      {"absorbed", &tally.absorbed},           {"r_total", &tally.r_total},
      {"t_total", &tally.t_total}};
  for (const auto& [name, m] : q) AppendField(&s, name, Mean(*m));
  for (const auto& [name, m] : q) {
    AppendField(&s, (std::string(name) + "_stderr").c_str(), StdErr(*m));
  }
  AppendField(&s, "discarded", Mean(tally.discarded));
  AppendField(&s, "roulette_net", Mean(tally.roulette));
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "\"photons\":%llu,\"events\":%llu,\"events_per_second\":%.4g,\"seconds\":%.4g,"
                "\"step_cap_hits\":%llu,\"lost\":%llu}",
                static_cast<unsigned long long>(photons),
                static_cast<unsigned long long>(tally.counters.events), EventsPerSecond(), seconds,
                static_cast<unsigned long long>(tally.counters.step_cap_hits),
                static_cast<unsigned long long>(tally.counters.lost));
  s += buf;
  return s;
}

std::string SlabResult::ToString() const {
  std::string s;
  char buf[160];
  const std::pair<const char*, const Moments*> q[] = {
      {"r_specular", &tally.r_specular},       {"r_diffuse", &tally.r_diffuse},
      {"t_unscattered", &tally.t_unscattered}, {"t_diffuse", &tally.t_diffuse},
      {"absorbed", &tally.absorbed},           {"discarded", &tally.discarded},
      {"roulette_net", &tally.roulette},       {"r_total", &tally.r_total},
      {"t_total", &tally.t_total}};
  s += "quantity          fraction     std. error\n";
  for (const auto& [name, m] : q) {
    std::snprintf(buf, sizeof buf, "%-16s  %-11.6f  %.2e\n", name, Mean(*m), StdErr(*m));
    s += buf;
  }
  std::snprintf(buf, sizeof buf,
                "photons %llu, interaction events %llu (%.3g per second, %.3g s)\n",
                static_cast<unsigned long long>(photons),
                static_cast<unsigned long long>(tally.counters.events), EventsPerSecond(),
                seconds);
  s += buf;
  if (tally.counters.step_cap_hits || tally.counters.lost) {
    std::snprintf(buf, sizeof buf, "rare events: %llu photons hit the step cap, %llu lost\n",
                  static_cast<unsigned long long>(tally.counters.step_cap_hits),
                  static_cast<unsigned long long>(tally.counters.lost));
    s += buf;
  }
  return s;
}

}  // namespace weft
