// The photon tracer: one photon history inside a homogeneous medium bounded by a geometry
// (SlabGeometry, CylinderGeometry or any TransportGeometry), and the entry through a smooth
// dielectric surface. The same code runs for every geometry; only Exit/Snap differ.
//
// One step of TracePhoton:
//  1. free path s = Exp(1) / sigma_t (ziggurat, exponential.h). The media are convex, so the
//     path stays inside iff its end point does (geometry.Contains): then step 3. Otherwise the
//     wall distance t from geometry.Exit, decided by the direction, and s < t still means an
//     interaction (rounding at the wall). A fresh s after every boundary reflection is exact
//     (memorylessness).
//  2. the path leaves: move to the wall (re-projected), Fresnel for unpolarised light with
//     eta = n_outside / n_inside: reflect with probability R (R = 1 under total internal
//     reflection) and continue, or refract out: sink.OnExit, Fate::kExited.
//  3. the path ends inside: an interaction (counted as an event). Analog: absorbed with P =
//    sigma_a / sigma_t (sink.OnAbsorb(w), Fate::kAbsorbed). Weighted: sink.OnAbsorb(w (1 -
//    albedo)), w *= albedo, then Russian roulette below the threshold (sink.OnRoulette(delta) with
//    delta = -w for a kill, (boost - 1) w for a survivor: E[delta] = 0).
//  4. scattering: cos theta from the phase function, azimuth uniform (direction.h). A photon that
//     would exceed max_scatterings ends here instead (sink.OnDiscard, Fate::kScatterCap).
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
inline EntryResult EnterThroughSurface(Photon* ph, const Vec3& n, double n_outside,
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
  double g;
  double operator()(double u) const {
    const double t = 1.0 - g + 2.0 * g * u;
    const double num = 2.0 * (1.0 + g * g) * u * (1.0 - g + g * u) - (1.0 - g) * (1.0 - g);
    return Clamp(num / (t * t), -1.0, 1.0);
  }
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
        sigma_t_(medium.sigma_t()),
        inv_sigma_t_(sigma_t_ > 0 ? 1.0 / sigma_t_ : 0.0),
        albedo_(medium.albedo()),
        survive_p_(1.0 / opt.roulette_boost),
        n_in_(geometry.n_inside()),
        analog_(opt.mode == TransportMode::kAnalog) {}

  // Traces *ph inside the medium until it ends; returns why. See the file comment.
  template <typename Sink>
  Fate Trace(Photon* ph, Rng& rng, Sink& sink, TransportCounters* counters) const {
    uint64_t events = 0, scatterings = 0, hits = 0, reflections = 0;
    auto finish = [&](Fate fate) {
      counters->events += events;
      counters->scatterings += scatterings;
      counters->boundary_hits += hits;
      counters->internal_reflections += reflections;
      counters->CountEnd(ph->n_scatter);
      return fate;
    };
    for (int64_t step = 0;; ++step) {
      if (step >= opt_.max_steps) {
        ++counters->step_cap_hits;
        sink.OnDiscard(*ph, Fate::kStepCap);
        return finish(Fate::kStepCap);
      }
      // The free path ends inside (the medium is convex, so the whole path is inside) or, when
      // the end point is outside, the wall decides: only then is Exit solved. The second test
      // keeps the exact s < t semantics where rounding makes Contains ambiguous (a photon on the
      // wall with a path shorter than the wall's rounding).
      const double s = sigma_t_ > 0 ? SampleExponential(rng, exp_tables_) * inv_sigma_t_
                                    : std::numeric_limits<double>::infinity();
      const Vec3 q = ph->p + ph->d * s;
      BoundaryHit hit;
      bool interacts = sigma_t_ > 0 && geometry_.Contains(q);
      if (!interacts) {
        hit = geometry_.Exit(ph->p, ph->d);
        interacts = s < hit.t;
      }
      if (interacts) {
        // Interaction at q.
        ph->p = q;
        ++events;
        if (analog_) {
          if (rng.Uniform() >= albedo_) {
            sink.OnAbsorb(*ph, ph->w);
            return finish(Fate::kAbsorbed);
          }
        } else {
          const double absorbed = ph->w * (1.0 - albedo_);
          if (absorbed > 0) sink.OnAbsorb(*ph, absorbed);
          ph->w -= absorbed;
          if (ph->w < opt_.roulette_threshold) {
            if (rng.Uniform() < survive_p_) {
              sink.OnRoulette(*ph, ph->w * (opt_.roulette_boost - 1.0));
              ph->w *= opt_.roulette_boost;
              ++counters->roulette_survivals;
            } else {
              sink.OnRoulette(*ph, -ph->w);
              ++counters->roulette_kills;
              return finish(Fate::kRouletteKilled);
            }
          }
        }
        if (ph->n_scatter >= opt_.max_scatterings) {
          ++counters->scatter_cap_stops;
          sink.OnDiscard(*ph, Fate::kScatterCap);
          return finish(Fate::kScatterCap);
        }
        const double mu = phase_(rng.Uniform());
        const CosSin phi = SampleAzimuth(rng);
        ph->d = RotateDirection(ph->d, mu, phi.c, phi.s);
        ++ph->n_scatter;
        ++scatterings;
        continue;
      }
      if (!std::isfinite(hit.t)) {
        // No wall ahead and no interaction: only possible in a clear medium.
        ++counters->lost;
        sink.OnDiscard(*ph, Fate::kLost);
        return finish(Fate::kLost);
      }
      // At the wall.
      ph->p = geometry_.Snap(ph->p + ph->d * hit.t, hit);
      ++hits;
      const double cos_i = Dot(ph->d, hit.n);  // >= 0 up to rounding
      if (hit.n_outside == n_in_ && cos_i > 0) {
        // Matched index: no reflection, no bending (R = 0 exactly).
        sink.OnExit(*ph, ph->d, hit);
        return finish(Fate::kExited);
      }
      const double eta = hit.n_outside / n_in_;
      Vec3 wo;
      // Refract(-d, -n): incident side is the inside, whose normal is -n.
      const bool can_refract = cos_i > 0 && Refract(-ph->d, -hit.n, eta, &wo);
      if (can_refract) {
        const double fr = FresnelDielectric(cos_i, eta);
        if (!(rng.Uniform() < fr)) {
          sink.OnExit(*ph, wo, hit);
          return finish(Fate::kExited);
        }
      }
      // Reflect back inside: remove twice the outward component (if rounding made it negative the
      // photon already heads inwards and is left alone).
      if (cos_i > 0) ph->d -= hit.n * (2.0 * cos_i);
      ++reflections;
    }
  }

 private:
  const G& geometry_;
  const PhaseSampler phase_;
  const TransportOptions opt_;
  const ziggurat_internal::Tables& exp_tables_;
  double sigma_t_, inv_sigma_t_, albedo_, survive_p_, n_in_;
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
