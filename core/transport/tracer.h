// The photon tracer of one band: one photon history inside a homogeneous medium bounded by a
// geometry (SlabGeometry, CylinderGeometry or any TransportGeometry), and the entry through a
// smooth dielectric surface. The loop is the project's one walk (walk.h: free path, convex
// end-point test, wall, Fresnel); this file supplies its one-band path (SingleBandPath):
//  * collision (counted as an event). Analog (the source's algorithm): absorbed with P =
//    sigma_a / sigma_t (sink.OnAbsorb(w), Fate::kAbsorbed). Weighted: sink.OnAbsorb(w (1 -
//    albedo)), w *= albedo, then Russian roulette below the threshold (sink.OnRoulette(delta) with
//    delta = -w for a kill, (boost - 1) w for a survivor: E[delta] = 0).
//  * scattering: cos theta from the phase function, azimuth uniform (direction.h). A photon that
//    would exceed max_scatterings ends here instead (sink.OnDiscard, Fate::kScatterCap).
//  * refraction out: sink.OnExit, Fate::kExited.
// Termination: analog photons end by absorption or exit (absorption probability per event >= 1 -
// albedo); weighted photons end by exit or roulette (their weight falls geometrically). Both are
// unbiased. max_steps is a safety net only: reaching it is counted as a rare event
// (step_cap_hits) and the photon's weight goes to sink.OnDiscard, never silently.
//
// Energy bookkeeping: for a photon of starting weight w0, the sink sees
//   w0 = sum OnExit weights + sum OnAbsorb + sum OnDiscard - sum OnRoulette deltas
// exactly up to rounding (analog: exactly one of the three, with weight 1).
//
// The sink is any type with these members (all may be empty, they are inlined):
//   void OnExit(const Photon& ph, const Vec3& wo, const BoundaryHit& hit);
//       ph: state at the wall (ph.p on the surface, ph.d the inside direction, ph.w the weight
//       leaving, ph.n_scatter its order); wo the refracted direction outside (unit, pointing away
//       from the surface); hit the surface (normal, id).
//   void OnAbsorb(const Photon& ph, double w);     at ph.p
//   void OnRoulette(const Photon& ph, double delta);
//   void OnDiscard(const Photon& ph, Fate why);    ph.w is the discarded weight
// Thread safety: TracePhoton touches only its arguments; run one Rng, sink and counters per batch.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/base/rng.h"
#include "core/optics/fresnel.h"
#include "core/transport/direction.h"
#include "core/transport/exponential.h"
#include "core/transport/geometry.h"
#include "core/transport/options.h"
#include "core/transport/photon.h"
#include "core/transport/walk.h"

namespace weft {

// A sink that ignores everything: derive from it and hide the members you need.
struct NullSink {
  void OnExit(const Photon&, const Vec3&, const BoundaryHit&) {}
  void OnAbsorb(const Photon&, double) {}
  void OnRoulette(const Photon&, double) {}
  void OnDiscard(const Photon&, Fate) {}
};

// Entry of light through a smooth interface from outside.
struct EntryResult {
  bool entered = false;      // true: *ph now travels inside with the refracted direction
  double reflected = 0;      // weight reflected specularly (deterministic in weighted mode)
  Vec3 reflected_dir;        // mirror direction outside (pointing away from the surface)
};

// A photon of weight ph->w arrives at surface point ph->p (on the surface) travelling along
// ph->d with Dot(ph->d, n) < 0, n the outward unit normal. eta = n_inside / n_outside.
// Weighted mode: R w is reflected, (1 - R) w enters. Analog mode: a coin flip with P = R decides
// between full reflection (entered = false, reflected = w) and entry with weight w.
// Always inlined: an out-of-line call taking the Rng and the Photon by address would keep both in
// memory in the caller's whole photon loop (measured: ~8 extra loads/stores per random draw).
[[gnu::always_inline]] inline EntryResult EnterThroughSurface(Photon* ph, const Vec3& n, double n_outside,
                                       double n_inside, TransportMode mode, Rng& rng) {
  EntryResult r;
  const Vec3 wi = -ph->d;  // towards the light, on the outside
  const double cos_i = Dot(wi, n);
  const double eta = n_inside / n_outside;
  const double fr = FresnelDielectric(cos_i, eta);
  r.reflected_dir = Reflect(wi, n);
  Vec3 wt;
  const bool can_refract = cos_i > 0 && Refract(wi, n, eta, &wt);
  if (!can_refract) {  // grazing: everything reflects
    r.reflected = ph->w;
    return r;
  }
  if (mode == TransportMode::kWeighted) {
    r.reflected = ph->w * fr;
    ph->w -= r.reflected;
  } else if (rng.Uniform() < fr) {
    r.reflected = ph->w;
    return r;
  }
  ph->d = wt;
  r.entered = true;
  return r;
}

// Phase samplers for TracePhotonWith: callables u -> cos theta.
// VirtualPhase calls the medium's PhaseFunction (any kind, Mie tables included).
struct VirtualPhase {
  const PhaseFunction* phase;
  double operator()(double u) const { return phase->SampleCosTheta(u); }
};
// InlineHgPhase: Henyey-Greenstein inlined into the loop; the same algebra as
// HenyeyGreensteinPhase::SampleCosTheta (core/medium/phase.cpp), so the same bits
// (tests/transport/tracer_test.cpp checks it).
struct InlineHgPhase {
  explicit InlineHgPhase(double g)
      : g(g), a(1.0 - g), b(2.0 * g), c(2.0 * (1.0 + g * g)), a2((1.0 - g) * (1.0 - g)) {}
  double g;
  double a, b, c, a2;  // the sampler's constants, rounded as the medium's sampler rounds them
  double operator()(double u) const {
    const double t = a + b * u;
    const double num = c * u * (a + g * u) - a2;
    // Clamp to [-1, 1] written as max/min (one instruction each, no branch); the same values as
    // Clamp for every non-NaN input.
    const double v = num / (t * t);
    const double lo = v < -1.0 ? -1.0 : v;
    return lo > 1.0 ? 1.0 : lo;
  }
};

// The one-band path of the walk (walk.h): the photon's weight in *ph, analog or weighted
// transport, the sink and the counters (*counters, counted as they happen; Flush adds the
// history's scattering order when it ends). One path may serve several histories in turn (the
// pair driver, walk_pair.h): Begin() starts the next one on the same *ph.
template <typename PhaseSampler, typename Sink>
class SingleBandPath {
 public:
  SingleBandPath(Photon* ph, Sink& sink, TransportCounters* counters, const PhaseSampler& phase,
                 const ziggurat_internal::Tables& exp_tables,
                 const direction_internal::AzimuthTable& azimuth, double sigma_t,
                 double inv_sigma_t, double albedo, double survive_p, bool analog,
                 const TransportOptions& opt)
      : ph_(ph), sink_(sink), c_(counters), phase_(phase), exp_tables_(exp_tables), azimuth_(azimuth),
        sigma_t_(sigma_t),
        inv_sigma_t_(inv_sigma_t), albedo_(albedo), survive_p_(survive_p),
        roulette_threshold_(opt.roulette_threshold), roulette_boost_(opt.roulette_boost),
        max_scatterings_(opt.max_scatterings), analog_(analog) {}

  // Starts a new history of *ph (its state already set). (This and the other small members are
  // always inlined: the 4-lane slab walk's four kernels make its function big enough for GCC to
  // leave them as calls otherwise.)
  [[gnu::always_inline]] void Begin() {
    fate = Fate::kExited;
    n_scatter0_ = ph_->n_scatter;
  }

  [[gnu::always_inline]] double FreePath(Rng& rng) const {
    return sigma_t_ > 0 ? SampleExponential(rng, exp_tables_) * inv_sigma_t_ : HUGE_VAL;
  }
  // Always inlined (also when a driver steps two lanes): out of line, the Rng would be passed by
  // address and its state kept in memory.
  template <class G>
  [[gnu::always_inline]] bool Collide(const G&, const Vec3&, Vec3* d, Rng& rng) {
    if (analog_) {
      if (rng.Uniform() >= albedo_) {
        sink_.OnAbsorb(*ph_, ph_->w);
        fate = Fate::kAbsorbed;
        ++c_->events;
        return false;
      }
    } else {
      const double absorbed = ph_->w * (1.0 - albedo_);
      if (absorbed > 0) sink_.OnAbsorb(*ph_, absorbed);
      ph_->w -= absorbed;
      if (ph_->w < roulette_threshold_) {
        if (rng.Uniform() < survive_p_) {
          sink_.OnRoulette(*ph_, ph_->w * (roulette_boost_ - 1.0));
          ph_->w *= roulette_boost_;
          ++c_->roulette_survivals;
        } else {
          sink_.OnRoulette(*ph_, -ph_->w);
          ++c_->roulette_kills;
          fate = Fate::kRouletteKilled;
          ++c_->events;
          return false;
        }
      }
    }
    if (ph_->n_scatter >= max_scatterings_) {
      ++c_->scatter_cap_stops;
      sink_.OnDiscard(*ph_, Fate::kScatterCap);
      fate = Fate::kScatterCap;
      ++c_->events;
      return false;
    }
    // One 64-bit draw for both angles: the top 32 bits are the phase sampler's u (in [0, 1), a
    // 2^-32 grid), the low 32 the azimuth (AzimuthFromBits: branch-free, on a 2^32 grid).
    const uint64_t bits = rng.NextU64();
    const double mu = phase_(static_cast<double>(static_cast<int64_t>(bits >> 32)) * 0x1.0p-32);
    const CosSin phi = AzimuthFromBits(static_cast<uint32_t>(bits), azimuth_);
    *d = RotateDirection(*d, mu, phi.c, phi.s);
    ++ph_->n_scatter;
    return true;
  }
  [[gnu::always_inline]] void OnWall(double) { ++c_->boundary_hits; }
  [[gnu::always_inline]] void Exit(const Vec3&, const Vec3&, const BoundaryHit& hit,
                                   const Vec3& wo) {
    sink_.OnExit(*ph_, wo, hit);
    fate = Fate::kExited;
  }
  [[gnu::always_inline]] bool OnReflect(Rng&) {
    ++c_->internal_reflections;
    return true;
  }
  [[gnu::always_inline]] void End(Fate why) {
    if (why == Fate::kStepCap) ++c_->step_cap_hits;
    if (why == Fate::kLost) ++c_->lost;
    sink_.OnDiscard(*ph_, why);
    fate = why;
  }

  // The history ended: adds its scatterings (each one an event; the collisions that ended a
  // history were counted where they happened) and final order to the counters.
  [[gnu::always_inline]] void Flush() const {
    const auto scatterings = static_cast<uint64_t>(ph_->n_scatter - n_scatter0_);
    c_->scatterings += scatterings;
    c_->events += scatterings;
    c_->CountEnd(ph_->n_scatter);
  }

  Fate fate = Fate::kExited;

  // The constants, for drivers that re-express this path's arithmetic (the 4-lane slab walk,
  // walk_x4.h: the same operations on the same values).
  const PhaseSampler& phase() const { return phase_; }
  const ziggurat_internal::Tables& exp_tables() const { return exp_tables_; }
  const direction_internal::AzimuthTable& azimuth() const { return azimuth_; }
  double sigma_t() const { return sigma_t_; }
  double inv_sigma_t() const { return inv_sigma_t_; }
  double albedo() const { return albedo_; }
  double roulette_threshold() const { return roulette_threshold_; }
  int max_scatterings() const { return max_scatterings_; }
  bool analog() const { return analog_; }

 private:
  Photon* ph_;
  Sink& sink_;
  TransportCounters* const c_;
  const PhaseSampler phase_;  // a copy: one load less per use than through a reference
  const ziggurat_internal::Tables& exp_tables_;
  const direction_internal::AzimuthTable& azimuth_;
  const double sigma_t_, inv_sigma_t_, albedo_, survive_p_;
  const double roulette_threshold_, roulette_boost_;
  const int max_scatterings_;
  const bool analog_;
  int n_scatter0_ = ph_->n_scatter;
};

// A tracer bound to one geometry, medium, phase sampler and options, with the per-medium
// constants (1 / sigma_t, albedo, ...) computed once: construct it once per batch and call Trace
// per photon. Holds a reference to the geometry (which must outlive it) and copies of the small
// phase sampler and the options; the medium's phase function must outlive it too.
// Thread safety: Trace is const and touches only its arguments; one Tracer may serve all workers.
template <TransportGeometry G, typename PhaseSampler>
class Tracer {
 public:
  Tracer(const G& geometry, const TransportMedium& medium, const PhaseSampler& phase,
         const TransportOptions& opt)
      : geometry_(geometry),
        phase_(phase),
        opt_(opt),
        exp_tables_(ExponentialTables()),
        azimuth_(AzimuthTables()),
        sigma_t_(medium.sigma_t()),
        inv_sigma_t_(sigma_t_ > 0 ? 1.0 / sigma_t_ : 0.0),
        albedo_(medium.albedo()),
        survive_p_(1.0 / opt.roulette_boost),
        analog_(opt.mode == TransportMode::kAnalog) {}

  // Traces *ph inside the medium until it ends (the walk of walk.h with a SingleBandPath);
  // returns why. See the file comment.
  template <typename Sink>
  Fate Trace(Photon* ph, Rng& rng, Sink& sink, TransportCounters* counters) const {
    SingleBandPath<PhaseSampler, Sink> path = Path(ph, sink, counters);
    Walk(geometry_, path, ph->p, ph->d, rng, opt_.max_steps);
    path.Flush();
    return path.fate;
  }

  // The one-band path for histories of *ph with this tracer's medium and options (Trace's, for
  // drivers that step the walk themselves, e.g. WalkPair in walk_pair.h, WalkX4 in walk_x4.h).
  template <typename Sink>
  SingleBandPath<PhaseSampler, Sink> Path(Photon* ph, Sink& sink,
                                          TransportCounters* counters) const {
    return SingleBandPath<PhaseSampler, Sink>(ph, sink, counters, phase_, exp_tables_, azimuth_, sigma_t_,
                                              inv_sigma_t_, albedo_, survive_p_, analog_, opt_);
  }
  const G& geometry() const { return geometry_; }
  int64_t max_steps() const { return opt_.max_steps; }

 private:
  const G& geometry_;
  const PhaseSampler phase_;
  const TransportOptions opt_;
  const ziggurat_internal::Tables& exp_tables_;
  const direction_internal::AzimuthTable& azimuth_;
  double sigma_t_, inv_sigma_t_, albedo_, survive_p_;
  bool analog_;
};

// One photon with a given phase sampler (see Tracer; this builds one per call).
template <TransportGeometry G, typename Sink, typename PhaseSampler>
Fate TracePhotonWith(const G& geometry, const TransportMedium& medium, const PhaseSampler& phase,
                     const TransportOptions& opt, Photon* ph, Rng& rng, Sink& sink,
                     TransportCounters* counters) {
  return Tracer<G, PhaseSampler>(geometry, medium, phase, opt).Trace(ph, rng, sink, counters);
}

// The general entry point: the medium's own phase function through its virtual interface.
template <TransportGeometry G, typename Sink>
Fate TracePhoton(const G& geometry, const TransportMedium& medium, const TransportOptions& opt,
                 Photon* ph, Rng& rng, Sink& sink, TransportCounters* counters) {
  return TracePhotonWith(geometry, medium, VirtualPhase{medium.phase}, opt, ph, rng, sink,
                         counters);
}

}  // namespace weft
