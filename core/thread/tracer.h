// Photon tracing inside one thread (infinite cylinder, axis world z), all bands at once.
//
// One engine, any boundary: TraceIn<G> runs the walk below in any geometry G of the
// TransportGeometry concept (core/transport/geometry.h: Exit / Snap / Contains / n_inside), e.g.
// core/transport's SlabGeometry, where it is validated against the published slab references
// (tests/thread/slab_validation_test.cpp). Trace(px, py, ...) is TraceIn in the thread's own
// cylinder (ThreadWall, cylinder.h) with the exit point reported as its angular position. The
// medium (bands, phase functions) comes from the ThreadModel; index and walls from G.
//
// Transport (method.md, "Monte Carlo photon tracing inside the thread"): free paths from
// exp(-sigma_t l), the wall found analytically (cylinder.h), Fresnel at the wall from inside
// (reflection, total internal reflection or refraction out, chosen with probability F: the
// interface does not depend on wavelength, so the choice is shared by all bands), new directions
// from the phase function. Absorption is carried as a weight (each collision multiplies band b by its
// albedo), so a path ends only at the wall or by Russian roulette (unbiased: survivors are divided
// by their survival probability).
//
// Spectral MIS (one path, every band). A photon picks a hero band h uniformly and samples its free
// paths and scattering angles from band h's densities. Its contribution to band b is
//     w_b = f_b(path) / ((1/K) sum_k p_k(path)),
// the balance heuristic over the K bands' path densities p_k (one-sample MIS, Veach 1997, ch. 9),
// where f_b = prod(sigma_s,b e^{-sigma_t,b l} p_b(mu)) e^{-sigma_t,b l_last} and p_k is the same
// with sigma_t,k in place of sigma_s,k. Hence f_b = albedo_b^n p_b, w_b = albedo_b^n r_b / mean_k r_k
// with r_k = p_k / p_h accumulated per segment and per collision. The estimator is unbiased for
// every band and bounded (w_b <= K). With K = 1 it is ordinary weighted ("implicit capture")
// transport.
//
// Effects: kMultiple follows every order; kSingle samples collisions only until the first
// scattering, after which the photon is attenuated deterministically by e^{-sigma_t,b l} along its
// straight path (and its wall reflections) to the exit: it returns scattering orders 0 and 1 only,
// and counters.collisions_after_first stays 0.
//
// Forced exits (next-event estimation towards the wall, forced_exits = M > 0): at every collision
// M extra directions are drawn from the hero's phase function and each is followed straight to the
// wall, where its refracted part leaves with weight
//     a_b albedo_b r'_b e^{-sigma_t,b t} (1 - F) / (M mean_k r'_k),   r'_k = r_k p_k(mu) / p_h(mu),
// i.e. the same balance heuristic with the exit segment evaluated instead of sampled. The real walk
// then does not tally an exit through the first wall hit after a collision (that path class is
// what the forced exits estimate); exits after an internal reflection, and unscattered ones, are
// tallied as before. Unbiased (every path class is estimated once), with M tallies per collision
// instead of ~1 per photon. on_exit is then called many times per photon.
//
// Thread safety: a ThreadTracer is immutable; Trace may run concurrently with per-call Rng,
// scratch and counters.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/base/rng.h"
#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/optics/fresnel.h"
#include "core/thread/cylinder.h"
#include "core/thread/spectral_phase.h"
#include "core/thread/thread_model.h"
#include "core/transport/geometry.h"

namespace weft::thread {

enum class VolumeOrder { kSingle, kMultiple };

struct TraceCounters {
  uint64_t photons = 0;                 // photons traced inside the thread
  uint64_t collisions = 0;              // scattering events sampled
  uint64_t collisions_after_first = 0;  // of those, after the first one (0 for kSingle)
  uint64_t wall_hits = 0;               // hits of the wall from inside
  uint64_t exits = 0;                   // refractions out
  uint64_t roulette_kills = 0;
  uint64_t step_limit = 0;              // rare: paths ended at the event cap (reported, biased)
  int max_order = 0;                    // highest scattering order that exited
  void Add(const TraceCounters& o);
  std::string ToString() const;
};

class ThreadTracer {
 public:
  static constexpr uint64_t kMaxEvents = 20'000'000;  // collisions + wall hits per photon
  // Roulette when the largest band weight falls below this fraction of the entry weight w0.
  static constexpr double kRouletteThreshold = 0.05;

  // `model` must validate.
  static StatusOr<ThreadTracer> Create(const ThreadModel& model, VolumeOrder order);

  size_t bands() const { return sigma_t_.size(); }
  double radius() const { return radius_; }
  double n_host() const { return n_host_; }
  VolumeOrder order() const { return order_; }
  const SpectralPhaseTable& phase_table() const { return phase_; }

  // Traces a photon just refracted into the thread at wall point (px, py) with inward unit
  // direction d, carrying weight w0 (the Fresnel transmittance of the entry) in every band.
  // on_exit(psi, wo, w, order) is called at each tallied exit (at most once if forced_exits = 0,
  // at the refraction out): psi the exit point's
  // angular position in [0, 2 pi), wo the outgoing world direction, w[0..K) the band weights (already
  // times w0), order the number of scatterings. absorbed[0..K) accumulates the weight absorbed
  // (the same MIS weights); it is an independent estimate of A used to check the bookkeeping.
  // scratch must hold 6 K doubles.
  template <class OnExit>
  void Trace(double px, double py, Vec3 d, double w0, Rng& rng, double* scratch, double* absorbed,
             TraceCounters* counters, OnExit&& on_exit, int forced_exits = 0) const {
    TraceIn(ThreadWall(radius_, n_host_), Vec3(px, py, 0.0), d, w0, rng, scratch, absorbed,
            counters,
            [&](const Vec3& p, const BoundaryHit&, const Vec3& wo, const double* w, int order) {
              on_exit(AngleOf(p.x, p.y), wo, w, order);
            },
            forced_exits);
  }

  // The same walk in any geometry: a photon just refracted into the medium of `geom` at p (on
  // or inside its boundary) with inward unit direction d and weight w0 in every band. The
  // medium's refractive index is geom.n_inside(), the index across a wall hit.n_outside (the
  // model's radius and n_host are not used). on_exit(p, hit, wo, w, order): p the exit point
  // (snapped onto the wall), hit the wall (hit.surface tells which), the rest as for Trace.
  template <TransportGeometry G, class OnExit>
  void TraceIn(const G& geom, Vec3 p, Vec3 d, double w0, Rng& rng, double* scratch,
               double* absorbed, TraceCounters* counters, OnExit&& on_exit,
               int forced_exits = 0) const;

 private:
  double radius_ = 1, n_host_ = 1;
  VolumeOrder order_ = VolumeOrder::kMultiple;
  std::vector<double> sigma_t_, albedo_;
  bool same_sigma_t_ = true;
  SpectralPhaseTable phase_;
};

// ---- implementation ----

template <TransportGeometry G, class OnExit>
void ThreadTracer::TraceIn(const G& geom, Vec3 p, Vec3 d, double w0, Rng& rng, double* scratch,
                           double* absorbed, TraceCounters* counters, OnExit&& on_exit,
                           int forced_exits) const {
  const size_t K = bands();
  double* r = scratch;          // p_k / p_h (up to a common factor)
  double* a = scratch + K;      // albedo_b^n, roulette boosts, single-scattering attenuation
  double* ph = scratch + 2 * K; // phase densities at the sampled angle
  double* w = scratch + 3 * K;  // exit weights
  double* rf = scratch + 4 * K; // forced exits: ratios with the forced direction's phase
  double* phf = scratch + 5 * K;
  bool direct = false;          // no wall reflection since the last collision (forced exits only)
  const size_t hero = K == 1 ? 0 : rng.UniformInt(static_cast<uint32_t>(K));
  const double st_h = sigma_t_[hero];
  for (size_t k = 0; k < K; ++k) {
    r[k] = 1.0;
    a[k] = w0;
  }
  counters->photons++;
  int order = 0;
  bool frozen = false;  // kSingle after the first scattering: no more collisions are sampled
  const double n_in = geom.n_inside();
  auto mean_r = [&]() {
    double s = 0;
    for (size_t k = 0; k < K; ++k) s += r[k];
    return s / static_cast<double>(K);
  };
  auto roulette = [&]() -> bool {  // returns false if the photon is killed
    const double inv_m = 1.0 / mean_r();
    double wmax = 0;
    for (size_t k = 0; k < K; ++k) wmax = std::max(wmax, a[k] * r[k] * inv_m);
    if (wmax >= kRouletteThreshold * w0) return true;
    const double q = wmax / (kRouletteThreshold * w0);
    if (!(q > 0) || rng.Uniform() >= q) {
      counters->roulette_kills++;
      return false;
    }
    for (size_t k = 0; k < K; ++k) a[k] /= q;
    return true;
  };
  for (uint64_t events = 0;; ++events) {
    if (events >= kMaxEvents) {
      counters->step_limit++;
      return;
    }
    // Free path first; the wall is solved for only when the path's end point leaves the convex
    // medium (geometry.h). t_coll = inf (frozen, clear band) never lands inside.
    const double t_coll = (frozen || !(st_h > 0)) ? HUGE_VAL : -std::log(rng.UniformOpenZero()) / st_h;
    const Vec3 q = p + d * t_coll;
    if (t_coll < HUGE_VAL && geom.Contains(q)) {
      // Collision (hero-sampled): segment ratios and the sigma_t ratio of the collision density.
      p = q;
      if (!same_sigma_t_) {
        for (size_t k = 0; k < K; ++k) r[k] *= std::exp(-(sigma_t_[k] - st_h) * t_coll) * (sigma_t_[k] / st_h);
      }
      // Absorption tally: weight times (1 - albedo) at this collision.
      {
        const double inv_m = 1.0 / mean_r();
        for (size_t k = 0; k < K; ++k) absorbed[k] += a[k] * (1.0 - albedo_[k]) * r[k] * inv_m;
      }
      counters->collisions++;
      if (order >= 1) counters->collisions_after_first++;
      // Scatter: hero's phase function; MIS ratio of every band's density at that angle.
      const double mu = phase_.Sample(hero, rng.Uniform());
      const double phi = 2.0 * 3.14159265358979323846 * rng.Uniform();
      if (!phase_.identical()) {
        phase_.EvalAll(mu, ph);
        const double inv = 1.0 / ph[hero];
        for (size_t k = 0; k < K; ++k) r[k] *= ph[k] * inv;
      }
      // Forced exits from this collision (before the albedo is applied to a, see the header).
      for (int m = 0; m < forced_exits; ++m) {
        const double fmu = phase_.Sample(hero, rng.Uniform());
        const double fphi = 2.0 * 3.14159265358979323846 * rng.Uniform();
        const double fs = std::sqrt(std::max(0.0, 1.0 - fmu * fmu));
        const Frame ff = Frame::FromNormal(d);
        const Vec3 fd = Normalize(ff.FromLocal(Vec3(fs * std::cos(fphi), fs * std::sin(fphi), fmu)));
        const BoundaryHit fhit = geom.Exit(p, fd);
        const double ft = fhit.t;
        if (!std::isfinite(ft)) continue;
        const Vec3 fq = geom.Snap(p + fd * ft, fhit);
        const Vec3& fn = fhit.n;
        const double inv_eta = fhit.n_outside / n_in;
        const double fF = FresnelDielectric(std::abs(Dot(fd, fn)), inv_eta);
        Vec3 fwo;
        if (fF >= 1.0 || !Refract(-fd, -fn, inv_eta, &fwo)) continue;
        double fm = 0;
        if (!phase_.identical()) {
          phase_.EvalAll(fmu, phf);
          const double inv = 1.0 / phf[hero];
          for (size_t k = 0; k < K; ++k) {
            rf[k] = r[k] * phf[k] * inv;
            fm += rf[k];
          }
        } else {
          for (size_t k = 0; k < K; ++k) {
            rf[k] = r[k];
            fm += rf[k];
          }
        }
        const double scale = (1.0 - fF) * static_cast<double>(K) / (fm * forced_exits);
        for (size_t k = 0; k < K; ++k) w[k] = a[k] * albedo_[k] * rf[k] * std::exp(-sigma_t_[k] * ft) * scale;
        counters->exits++;
        counters->max_order = std::max(counters->max_order, order + 1);
        on_exit(fq, fhit, Normalize(fwo), static_cast<const double*>(w), order + 1);
      }
      direct = forced_exits > 0;
      for (size_t k = 0; k < K; ++k) a[k] *= albedo_[k];
      const double sin_t = std::sqrt(std::max(0.0, 1.0 - mu * mu));
      const Frame f = Frame::FromNormal(d);
      d = Normalize(f.FromLocal(Vec3(sin_t * std::cos(phi), sin_t * std::sin(phi), mu)));
      ++order;
      if (order_ == VolumeOrder::kSingle) frozen = true;
      // Keep the ratios in range (the weights depend only on their ratios).
      double rmax = 0;
      for (size_t k = 0; k < K; ++k) rmax = std::max(rmax, r[k]);
      if (rmax > 1e100 || rmax < 1e-100) {
        for (size_t k = 0; k < K; ++k) r[k] /= rmax;
      }
      if (!roulette()) return;
      continue;
    }
    const BoundaryHit hit = geom.Exit(p, d);
    const double t_wall = hit.t;
    if (!std::isfinite(t_wall)) {  // parallel to every wall in a clear band: never exits
      counters->step_limit++;
      return;
    }
    // Wall hit from inside.
    p = geom.Snap(p + d * t_wall, hit);
    counters->wall_hits++;
    if (frozen) {
      for (size_t k = 0; k < K; ++k) a[k] *= std::exp(-sigma_t_[k] * t_wall);
    } else if (!same_sigma_t_) {
      for (size_t k = 0; k < K; ++k) r[k] *= std::exp(-(sigma_t_[k] - st_h) * t_wall);
    }
    const Vec3& n = hit.n;
    const double inv_eta = hit.n_outside / n_in;
    const double cos_in = Dot(d, n);
    const double F = FresnelDielectric(std::abs(cos_in), inv_eta);
    Vec3 wo;
    if (rng.Uniform() < F || !Refract(-d, -n, inv_eta, &wo)) {
      d = Normalize(d - n * (2.0 * cos_in));
      direct = false;
      if (frozen && !roulette()) return;
      continue;
    }
    if (direct) return;  // estimated by the forced exits of the last collision
    const double inv_m = 1.0 / mean_r();
    for (size_t k = 0; k < K; ++k) w[k] = a[k] * r[k] * inv_m;
    counters->exits++;
    counters->max_order = std::max(counters->max_order, order);
    on_exit(p, hit, Normalize(wo), static_cast<const double*>(w), order);
    return;
  }
}

}  // namespace weft::thread
