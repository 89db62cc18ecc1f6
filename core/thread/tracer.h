// Photon tracing inside one thread (infinite cylinder, axis world z), all bands at once.
//
// One engine, any boundary: TraceIn<G> runs the project's one walk (core/transport/walk.h, the
// loop `weft slab` runs too) with the thread's path (ThreadTracer::Path below: K band weights) in
// any geometry G of the TransportGeometry concept (core/transport/geometry.h), e.g.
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
// Hero selection (SetHeroWeights; the beam estimator's pilot sets it, thread_job.cpp): the hero
// may be picked with probabilities pi_k instead of 1 / K. The one-sample MIS denominator is then
// sum_k pi_k p_k, so w_b = f_b / sum_k pi_k p_k = a_b r_b / mean_k r_k with r_k = pi_k / pi_h at the
// start (then times p_k / p_h as before) and a_b = w0 / (K pi_b): unbiased for any pi > 0 (sum over
// h of pi_h p_h f_b / sum_k pi_k p_k = f_b), bounded by 1 / min pi. Every photon still starts with
// w_b = w0 in every band; the rarely picked bands' weights carry the 1 / (K pi_b). The roulettes
// see these weights unchanged (weighing them by pi_b / pi_max instead, so that bands picked rarely
// count less, was measured worse: the minor bands' errors grew more than the main ones' fell).
// Uniform (empty pi) is bit for bit the earlier walk.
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
// The M directions of a collision are the points of a randomly shifted rank-1 lattice in (phase
// sample u, azimuth) (forced_lattice.h, SetForcedLattice; each point alone uniform, so the same
// expectation), or independent draws with the lattice off.
//
// Forced-exit roulette (forced_roulette = tau > 0; 0, the default, is off): most forced exits
// start far from the wall and carry almost nothing (cotton example: ~80 % of the records below
// 1e-3). A record's largest band weight has the bound
//     B2 = max_k(a_k albedo_k r'_k) e^{-sigma_t,min t} (1 - F) / (M mean_k r'_k) >= max_b w_b,
// and the record is kept with probability min(1, B2 / tau), its weights times tau / B2 if below:
// unbiased for any B2 > 0, and the survivors' largest weight stays <= tau. That roulette is run
// as a chain on looser bounds known earlier, so that dropped records (and whole collisions) cost
// less: B0 = C e^{-sigma_t,min d} for the whole collision before any forced direction is drawn
// (d = the geometry's lower bound on the wall distance, ThreadWall::MinDistanceToWall: R - |q_xy|;
// C = (K / M) max_k a_k r_k / sum_j r_j inf_mu(p_j / p_k), ForcedRatioBound with the phase-ratio
// bounds of SpectralPhaseTable (per group of 4 bands j beyond 16 bands): C e^{-sigma_t,min t} (1 - F) >= B2
// whatever the direction),
// then B1 = C (1 - F) e^{-sigma_t,min t} per record once its wall distance t and Fresnel F are
// known (before its table rows are read; in geometries with ExitDistanceAndCosine, ThreadWall,
// first C e^{-sigma_t,min t} from t alone, before the snapped hit and Fresnel), then B2. Each stage with bound B below the limit so far
// (tau at first) keeps with probability B / limit and sets limit = B; a survivor is scaled by
// tau / limit. The probabilities telescope: a record survives with min(1, B0, B1, B2) / tau and is
// scaled by the inverse, unbiased whatever the bounds; with B0 >= B1 >= B2 (tested) that is
// min(1, B2 / tau) and tau / B2, the single roulette on B2 in distribution for each record. The
// one difference: the records of one collision now share the draw at B0 (kept or dropped
// together), which adds a covariance between them (its effect on the cotton example's error at
// equal photons: bench/README.md, thread). The beam estimator passes its tally roulette's
// threshold: a record then goes through both roulettes with the same tau, and their composition
// is that roulette alone in distribution (survival (B2 / tau)(w_max tau / B2) / tau = w_max / tau,
// weight tau / w_max); only the work of the records it drops is saved. Dropped records are not
// counted in counters.exits; counters.forced_skipped counts the collisions dropped at B0. Whatever
// uses the weights (R, T, A, the cross-section) then sees unbiased, slightly noisier values.
// Tested: tests/thread/forced_roulette_test.cpp (exit tallies with and without, bin by bin and band
// by band within Monte Carlo error; the bounds; A against the tallied absorption).
// In the thread's own wall (ThreadWall) a batch's per-direction work up to the first bound runs in
// vectors (forced_batch.h: the rotation in the frame of d built once per collision, the wall
// distance, the incidence cosine and TIR test, e^{-sigma_t,min t} by band_math's exp), then the
// roulette decisions one by one in the walk's order; std::exp is evaluated only where the vector
// exp cannot decide with a wide margin and for survivors (SurvivesExp), so the bits are those of
// the scalar loop (tests/thread/forced_batch_test.cpp).
//
// Per-band arithmetic: the loops over the K bands (segment ratios with an exp per band, absorption
// tally, phase ratios, forced-exit weights) run in band_math.h's kernels, 4 bands per vector with
// their own exp (<= 2 ulp of std::exp; the same bits on AVX2 and SSE2). The hero's phase samples
// of a collision (its scattering and its forced exits) are drawn together
// (SpectralPhaseTable::SampleRowsBatch) so that their table reads overlap, and each sample's
// table rows are reused for the per-band densities (no second search).
//
// Thread safety: a ThreadTracer is immutable; Trace may run concurrently with per-call Rng,
// scratch and counters.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "core/base/rng.h"
#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/optics/fresnel.h"
#include "core/thread/band_math.h"
#include "core/thread/cylinder.h"
#include "core/thread/forced_batch.h"
#include "core/thread/forced_lattice.h"
#include "core/thread/spectral_phase.h"
#include "core/thread/thread_model.h"
#include "core/transport/direction.h"
#include "core/transport/exponential.h"
#include "core/transport/geometry.h"
#include "core/transport/walk.h"

namespace weft::thread {

enum class VolumeOrder { kSingle, kMultiple };

struct TraceCounters {
  uint64_t photons = 0;                 // photons traced inside the thread
  uint64_t collisions = 0;              // scattering events sampled
  uint64_t collisions_after_first = 0;  // of those, after the first one (0 for kSingle)
  uint64_t wall_hits = 0;               // hits of the wall from inside
  uint64_t exits = 0;                   // refractions out
  uint64_t roulette_kills = 0;
  uint64_t forced_skipped = 0;          // collisions whose forced exits were all rouletted at once
  uint64_t forced_directions = 0;       // forced-exit directions drawn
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

  // Hero selection probabilities pi_k (file comment, "Hero selection"): one per band, each > 0 and
  // finite, normalised here. Empty: uniform (1 / K, the default; bit for bit the earlier walk).
  Status SetHeroWeights(std::vector<double> pi);
  const std::vector<double>& hero_weights() const { return hero_pi_; }

  // A collision's forced-exit directions as a shifted rank-1 lattice (forced_lattice.h; the
  // default) or independent draws (false: bit for bit the engine before the lattice).
  void SetForcedLattice(bool on) { forced_lattice_ = on; }
  bool forced_lattice() const { return forced_lattice_; }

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
             TraceCounters* counters, OnExit&& on_exit, int forced_exits = 0,
             double forced_roulette = 0) const {
    TraceIn(ThreadWall(radius_, n_host_), Vec3(px, py, 0.0), d, w0, rng, scratch, absorbed,
            counters,
            [&](const Vec3& p, const BoundaryHit&, const Vec3& wo, const double* w, int order) {
              on_exit(AngleOf(p.x, p.y), wo, w, order);
            },
            forced_exits, forced_roulette);
  }

  // The same walk in any geometry: a photon just refracted into the medium of `geom` at p (on
  // or inside its boundary) with inward unit direction d and weight w0 in every band. The
  // medium's refractive index is geom.n_inside(), the index across a wall hit.n_outside (the
  // model's radius and n_host are not used). on_exit(p, hit, wo, w, order): p the exit point
  // (snapped onto the wall), hit the wall (hit.surface tells which), the rest as for Trace.
  template <TransportGeometry G, class OnExit>
  void TraceIn(const G& geom, Vec3 p, Vec3 d, double w0, Rng& rng, double* scratch,
               double* absorbed, TraceCounters* counters, OnExit&& on_exit,
               int forced_exits = 0, double forced_roulette = 0) const;

 private:
  double radius_ = 1, n_host_ = 1;
  VolumeOrder order_ = VolumeOrder::kMultiple;
  std::vector<double> sigma_t_, albedo_;
  // For band_math's kernels: -sigma_t,k; 1 - albedo_k; ones; per hero h (rows of K):
  // seg_c_[h K + k] = sigma_t,h - sigma_t,k and seg_f_[h K + k] = sigma_t,k / sigma_t,h.
  std::vector<double> neg_sigma_t_, absorption_, ones_, seg_c_, seg_f_;
  double sigma_t_min_ = 0;
  bool same_sigma_t_ = true;
  SpectralPhaseTable phase_;
  const ziggurat_internal::Tables* exp_tables_ = nullptr;
  // Non-uniform hero selection (empty: uniform): pi_k, their cumulative sums, 1 / (K pi_k).
  std::vector<double> hero_pi_, hero_cdf_, inv_k_pi_;
  bool forced_lattice_ = true;
  size_t DrawHero(Rng& rng) const {
    if (hero_cdf_.empty()) return rng.UniformInt(static_cast<uint32_t>(sigma_t_.size()));
    const double u = rng.Uniform();
    const size_t h = static_cast<size_t>(std::upper_bound(hero_cdf_.begin(), hero_cdf_.end(), u) -
                                         hero_cdf_.begin());
    return std::min(h, hero_cdf_.size() - 1);
  }

  template <class OnExit>
  class Path;
};

// ---- implementation ----

// The thread engine's path for the walk (core/transport/walk.h): K band weights with the spectral
// MIS ratios, forced exits at collisions, single scattering. See the file comment. The per-band
// loops run in band_math.h's kernels (4 bands per vector, their own exp).
template <class OnExit>
class ThreadTracer::Path {
 public:
  static constexpr int kBatch = 16;  // phase samples drawn together (Collide)

  Path(const ThreadTracer& t, double w0, Rng& rng, double* scratch, double* absorbed,
       TraceCounters* counters, OnExit& on_exit, int forced_exits, double forced_roulette)
      : t_(t),
        K_(t.bands()),
        r_(scratch),
        a_(scratch + K_),
        w_(scratch + 3 * K_),
        rf_(scratch + 4 * K_),
        absorbed_(absorbed),
        counters_(counters),
        on_exit_(on_exit),
        forced_exits_(forced_exits),
        forced_roulette_(forced_roulette > 0 ? forced_roulette : 0.0),
        lattice_(forced_exits > 1 && t.forced_lattice_ ? &LatticeOffsetsFor(forced_exits) : nullptr),
        w0_(w0),
        hero_(K_ == 1 ? 0 : t.DrawHero(rng)),
        st_h_(t.sigma_t_[hero_]),
        inv_st_h_(st_h_ > 0 ? 1.0 / st_h_ : 0.0),
        seg_c_(&t.seg_c_[hero_ * K_]),
        seg_f_(&t.seg_f_[hero_ * K_]),
        no_collisions_(!(st_h_ > 0)) {
    if (t.hero_pi_.empty()) {
      for (size_t k = 0; k < K_; ++k) {
        r_[k] = 1.0;
        a_[k] = w0;
      }
    } else {
      // Hero picked with probability pi_h: the MIS denominator is sum_k pi_k p_k (file comment,
      // "Hero selection"), carried as r_k = pi_k / pi_h and a_k = w0 / (K pi_k).
      const double inv_pi_h = 1.0 / t.hero_pi_[hero_];
      for (size_t k = 0; k < K_; ++k) {
        r_[k] = t.hero_pi_[k] * inv_pi_h;
        a_[k] = w0 * t.inv_k_pi_[k];
      }
    }
    counters_->photons++;
  }

  double FreePath(Rng& rng) {
    s_ = no_collisions_ ? HUGE_VAL : SampleExponential(rng, *t_.exp_tables_) * inv_st_h_;
    return s_;
  }

  template <class G>
  bool Collide(const G& geom, const Vec3& q, Vec3* d, Rng& rng) {
    const size_t K = K_;
    const double* ones = t_.ones_.data();
    // The scattering's random numbers (the first of this collision; nothing below draws before
    // them), so that its table reads are issued now and overlap the per-band work.
    const double u0 = rng.Uniform();
    const CosSin phi0 = SampleAzimuth(rng);
    t_.phase_.PrefetchGuide(hero_, u0);
    // Hero-sampled collision: segment ratios e^{-(sigma_t,k - sigma_t,h) s} and the sigma_t ratio
    // of the collision density.
    const double sum_r = t_.same_sigma_t_ ? SumR() : MulExpSum(r_, seg_c_, s_, seg_f_, K);
    t_.phase_.PrefetchNode(hero_, u0);
    // Absorption tally: weight times (1 - albedo) at this collision.
    AddProducts(absorbed_, a_, t_.absorption_.data(), r_, 1.0 / (sum_r / static_cast<double>(K)), K);
    counters_->collisions++;
    if (order_ >= 1) counters_->collisions_after_first++;
    // Scatter: hero's phase function; MIS ratio of every band's density at that angle, and the
    // albedo applied to a (the forced exits below use a_b albedo_b, see the file comment). Its
    // random numbers came first, then the forced exits' (the same order as before the collision
    // roulette: with forced_roulette = 0 the bits are unchanged).
    SpectralPhaseTable::Rows rows0;
    const double mu0 = t_.phase_.SampleRows(hero_, u0, &rows0);
    SumMax sm;
    if (!t_.phase_.identical()) {
      const double ph_h = rows0.v0[hero_] * (1 - rows0.t) + rows0.v1[hero_] * rows0.t;
      sm = CollisionUpdate(r_, a_, t_.albedo_.data(), rows0.v0, rows0.v1, rows0.t, 1.0 / ph_h, K);
    } else {
      sm = CollisionUpdate(r_, a_, t_.albedo_.data(), ones, ones, 0.0, 1.0, K);
    }
    const Vec3 d_in = *d;
    if (forced_exits_ > 0) {
      if (forced_roulette_ > 0) {
        ForcedExitsRouletted(geom, q, d_in, sm, rng);
      } else {
        ForcedExits(geom, q, d_in, rng);
      }
    }
    direct_ = forced_exits_ > 0;
    *d = RotateDirection(d_in, mu0, phi0.c, phi0.s);
    ++order_;
    if (t_.order_ == VolumeOrder::kSingle) no_collisions_ = frozen_ = true;
    // Keep the ratios in range (the weights depend only on their ratios).
    if (sm.sum > 1e100 || sm.sum < 1e-100) {
      const double inv = 1.0 / sm.sum;
      sm.max = 0;
      for (size_t k = 0; k < K; ++k) {
        r_[k] *= inv;
        sm.max = std::max(sm.max, a_[k] * r_[k]);
      }
      sm.sum = SumR();
    }
    return RouletteWith(rng, sm.max * (1.0 / (sm.sum / static_cast<double>(K))));
  }

  void OnWall(double t) {
    counters_->wall_hits++;
    if (frozen_) {
      MulExpSum(a_, t_.neg_sigma_t_.data(), t, t_.ones_.data(), K_);
    } else if (!t_.same_sigma_t_) {
      MulExpSum(r_, seg_c_, t, t_.ones_.data(), K_);
    }
  }

  void Exit(const Vec3& p, const Vec3&, const BoundaryHit& hit, const Vec3& wo) {
    if (direct_) return;  // estimated by the forced exits of the last collision
    const double inv_m = 1.0 / (SumR() / static_cast<double>(K_));
    for (size_t k = 0; k < K_; ++k) w_[k] = a_[k] * r_[k] * inv_m;
    counters_->exits++;
    counters_->max_order = std::max(counters_->max_order, order_);
    on_exit_(p, hit, Normalize(wo), static_cast<const double*>(w_), order_);
  }

  bool OnReflect(Rng& rng) {
    direct_ = false;
    if (!frozen_) return true;
    const double inv_m = 1.0 / (SumR() / static_cast<double>(K_));
    double wmax = 0;
    for (size_t k = 0; k < K_; ++k) wmax = std::max(wmax, a_[k] * r_[k]);
    return RouletteWith(rng, wmax * inv_m);
  }

  // Step cap, or a ray that can neither collide nor reach a wall: reported as step_limit.
  void End(Fate) { counters_->step_limit++; }

 private:
  double SumR() const {
    double s = 0;
    for (size_t k = 0; k < K_; ++k) s += r_[k];
    return s;
  }

  // Russian roulette on the largest band weight wmax; false if the photon is killed.
  bool RouletteWith(Rng& rng, double wmax) {
    if (wmax >= kRouletteThreshold * w0_) return true;
    const double q = wmax / (kRouletteThreshold * w0_);
    if (!(q > 0) || rng.Uniform() >= q) {
      counters_->roulette_kills++;
      return false;
    }
    for (size_t k = 0; k < K_; ++k) a_[k] /= q;
    return true;
  }

  // The shift of a collision's forced-direction lattice (forced_lattice.h): two random numbers.
  static LatticeShift DrawLatticeShift(Rng& rng) {
    LatticeShift s;
    s.u = rng.Uniform();
    s.v = static_cast<uint32_t>(rng.NextU64() >> 32);
    return s;
  }

  // Forced directions m..m+n-1 of the collision: u (the hero's phase sample) and the azimuth
  // (pc, ps) = (cos, sin), the points of the shifted lattice (forced_lattice.h, its tabulated
  // offsets), or independent draws in the walk's order (u then the azimuth per direction) with
  // the lattice off.
  void DrawForcedDirections(Rng& rng, const LatticeShift& shift, int m, int n, double* u, double* pc,
                            double* ps) const {
    if (lattice_ == nullptr) {
      for (int i = 0; i < n; ++i) {
        u[i] = rng.Uniform();
        const CosSin phi = SampleAzimuth(rng);
        pc[i] = phi.c;
        ps[i] = phi.s;
      }
      return;
    }
    const auto& az = AzimuthTables();
    for (int i = 0; i < n; ++i) {
      uint32_t bits;
      LatticePointAt(*lattice_, m + i, shift, &u[i], &bits);
      const CosSin phi = AzimuthFromBits(bits, az);
      pc[i] = phi.c;
      ps[i] = phi.s;
    }
  }

  // The M forced exits of the collision at p (incoming direction d), without roulette: directions
  // from the hero's phase function (drawn kBatch at a time, their table reads overlapped), each
  // followed straight to the wall and its refracted part tallied (file comment).
  template <class G>
  void ForcedExits(const G& geom, const Vec3& p, const Vec3& d, Rng& rng) {
    double u[kBatch], mu[kBatch], pc[kBatch], ps[kBatch];
    SpectralPhaseTable::Rows rows[kBatch];
    const LatticeShift shift = lattice_ ? DrawLatticeShift(rng) : LatticeShift{};
    const RotationFrame frame = FrameAround(d);
    for (int m = 0; m < forced_exits_; m += kBatch) {
      const int nb = std::min(kBatch, forced_exits_ - m);
      counters_->forced_directions += static_cast<uint64_t>(nb);
      DrawForcedDirections(rng, shift, m, nb, u, pc, ps);
      t_.phase_.SampleRowsBatch(hero_, u, static_cast<size_t>(nb), mu, rows);
      for (int i = 0; i < nb; ++i) {
        const Vec3 fd = RotateInFrame(frame, mu[i], pc[i], ps[i]);
        const BoundaryHit fhit = geom.Exit(p, fd);
        if (!std::isfinite(fhit.t)) continue;
        const double inv_eta = fhit.n_outside / geom.n_inside();
        const double fF = FresnelDielectric(std::abs(Dot(fd, fhit.n)), inv_eta);
        if (fF >= 1.0) continue;
        ForcedTally(geom, p, fd, fhit, inv_eta, fF, rows[i], 0.0, -1.0, rng);
      }
    }
  }

  // The same with the forced-exit roulette (forced_roulette = tau > 0; file comment, "Forced-exit
  // roulette"): a chain of upper bounds B0 >= B1 >= B2 of a record's largest band weight, each
  // known before more of its work is done, and a roulette at each on the current limit lim
  // (initially tau): B < lim survives with probability B / lim, then lim = B; a survivor is
  // scaled by tau / lim. B0 (one draw for the whole collision, before any direction is drawn)
  // bounds every record of the collision, B1 a record once its wall distance and Fresnel factor
  // are known (before its table rows are read), B2 = the record bound of the per-band weights.
  template <class G>
  void ForcedExitsRouletted(const G& geom, const Vec3& p, const Vec3& d, const SumMax& sm, Rng& rng) {
    const double tau = forced_roulette_;
    double lim0 = tau;
    const double e0 = std::exp(-t_.sigma_t_min_ * MinWallDistance(geom, p));
    double c;
    {
      // B0 = c e0 with c = ForcedBoundFactor(). Most collisions are dropped here, and c costs
      // O(K G): first the O(1) bound c_hi >= c (CheapBoundFactor), which decides the roulette as
      // B0 would wherever it is clear by a relative 1e-12 margin (the same draw: c_hi e0 below
      // tau means B0 below tau too; a draw above c_hi e0 is above B0). Otherwise, and for every
      // survivor, the exact B0 decides.
      const double c_hi = CheapBoundFactor(sm);
      if (c_hi * e0 < tau * (1 - 1e-12)) {
        const double v = rng.Uniform() * tau;  // RouletteSurvives's draw
        if (v >= c_hi * e0 * (1 + 1e-12)) {
          counters_->forced_skipped++;
          return;
        }
        c = ForcedBoundFactor();
        const double b0 = c * e0;
        if (!(b0 > 0) || v >= b0) {
          counters_->forced_skipped++;
          return;
        }
        lim0 = b0;
      } else {
        c = ForcedBoundFactor();
        if (!RouletteSurvives(rng, c * e0, &lim0)) {
          counters_->forced_skipped++;
          return;
        }
      }
    }
    struct Kept {
      Vec3 fd;
      BoundaryHit hit;
      double inv_eta, F, lim;
      double exp_t = -1;  // e^{-sigma_t,min t} if known (ForcedTally's B2 reuses it), else < 0
      int i;
    };
    double u[kBatch], mu[kBatch], pc[kBatch], ps[kBatch];
    uint32_t lo[kBatch];
    Kept kept[kBatch];
    const LatticeShift shift = lattice_ ? DrawLatticeShift(rng) : LatticeShift{};
    const RotationFrame frame = FrameAround(d);
    // The thread's wall: the batch's directions, wall distances, TIR tests and first bounds in
    // vectors (forced_batch.h); (the same bits as the scalar ExitDistanceAndCosine path).
    [[maybe_unused]] ForcedBatch fb;
    [[maybe_unused]] ForcedBatchWall fw{};
    if constexpr (kBatchedWall<G>) {
      // cos^2 of the incidence below which the wall surely reflects totally (one outside index);
      // 1 - eta^2 is the exact limit.
      const double eta = 1.0 / geom.n_inside();
      fw = {p.x, p.y, geom.radius(), (1.0 - eta * eta) * (1.0 - 1e-9), -t_.sigma_t_min_};
    }
    for (int m = 0; m < forced_exits_; m += kBatch) {
      const int nb = std::min(kBatch, forced_exits_ - m);
      counters_->forced_directions += static_cast<uint64_t>(nb);
      int nk = 0;
      if constexpr (kBatchedWall<G>) {
        // The lattice's azimuths go in as their bits (turned into cos, sin in the kernel).
        if (lattice_ != nullptr) {
          for (int i = 0; i < nb; ++i) LatticePointAt(*lattice_, m + i, shift, &u[i], &fb.bits[i]);
        } else {
          DrawForcedDirections(rng, shift, m, nb, u, fb.pc, fb.ps);
        }
        t_.phase_.SampleBatch(hero_, u, static_cast<size_t>(nb), fb.mu, lo);
        ForcedBatchGeometry(frame, fw, nb, lattice_ != nullptr ? &AzimuthTables() : nullptr, &fb);
        for (int i = 0; i < nb; ++i) {
          // B1 in two steps: c e^{-sigma_t,min t} from the wall distance alone (a bound of B1, as
          // 1 - F <= 1), before the snapped hit, its normal and Fresnel; directions surely beyond
          // the critical angle (cos^2 below tir_cos2, a relative 1e-9 under the exact limit) leave
          // nothing and are dropped at once (fb.ok). Then B1 = that times (1 - F) for the
          // survivors. SurvivesExp decides the first step as RouletteSurvives on the exact bound.
          if (!fb.ok[i]) continue;
          Kept& k = kept[nk];
          k.lim = lim0;
          if (!SurvivesExp(rng, c, fb.x[i], fb.e[i], &k.lim, &k.exp_t)) continue;
          const double b1a = c * k.exp_t;
          k.fd = Vec3(fb.dx[i], fb.dy[i], fb.dz[i]);
          k.hit = geom.ExitAt(p, k.fd, fb.t[i]);
          k.inv_eta = k.hit.n_outside / geom.n_inside();
          k.F = FresnelDielectric(std::abs(Dot(k.fd, k.hit.n)), k.inv_eta);
          if (k.F >= 1.0 || !RouletteSurvives(rng, b1a * (1.0 - k.F), &k.lim)) continue;
          k.i = i;
          mu[i] = fb.mu[i];
          t_.phase_.PrefetchRows(lo[i]);
          ++nk;
        }
      } else {
        DrawForcedDirections(rng, shift, m, nb, u, pc, ps);
        t_.phase_.SampleBatch(hero_, u, static_cast<size_t>(nb), mu, lo);
        for (int i = 0; i < nb; ++i) {
          Kept& k = kept[nk];
          k.fd = RotateInFrame(frame, mu[i], pc[i], ps[i]);
          k.lim = lim0;
          k.exp_t = -1;
          k.hit = geom.Exit(p, k.fd);
          if (!std::isfinite(k.hit.t)) continue;
          k.inv_eta = k.hit.n_outside / geom.n_inside();
          k.F = FresnelDielectric(std::abs(Dot(k.fd, k.hit.n)), k.inv_eta);
          if (k.F >= 1.0) continue;
          if (!RouletteSurvives(rng, c * (1.0 - k.F) * std::exp(-t_.sigma_t_min_ * k.hit.t), &k.lim)) continue;
          k.i = i;
          t_.phase_.PrefetchRows(lo[i]);
          ++nk;
        }
      }
      for (int j = 0; j < nk; ++j) {
        const Kept& k = kept[j];
        ForcedTally(geom, p, k.fd, k.hit, k.inv_eta, k.F, t_.phase_.RowsAt(hero_, mu[k.i], lo[k.i]),
                    k.lim, k.exp_t, rng);
      }
    }
  }

  // C with C e^{-sigma_t,min t} (1 - F) >= the record bound B2 of every forced exit of this
  // collision, whatever its direction (t its wall distance, F its Fresnel reflectance): B2 =
  // max_k(a_k rf_k) e^{-sigma_t,min t} (1 - F) K / (M sum_j rf_j) with rf_k = r_k p_k(mu) / p_h(mu),
  // and max_k(a_k rf_k) / sum_j rf_j <= max_k a_k r_k / sum_j r_j inf(p_j / p_k) (ForcedRatioBound
  // with SpectralPhaseTable's ratio bounds, per group of bands); C = K / M times that, times
  // 1 + 1e-9 against rounding (the bound is then never below B2).
  double ForcedBoundFactor() const {
    const size_t K = K_;
    double c;
    if (t_.phase_.identical()) {
      double sum = 0, mx = 0;
      for (size_t k = 0; k < K; ++k) {
        sum += r_[k];
        mx = std::max(mx, a_[k] * r_[k]);
      }
      c = sum > 0 ? mx / sum : 0.0;
    } else {
      const SpectralPhaseTable& ph = t_.phase_;
      c = ForcedRatioBound(r_, a_, ph.GroupRatioMin(), ph.OwnGroupRatioMin(), ph.RatioGroupSize(), K);
    }
    return c * (1.0 + 1e-9) * static_cast<double>(K) / static_cast<double>(forced_exits_);
  }

  // A bound c_hi >= ForcedBoundFactor() in O(1) from the collision's sum S of r and max_k a_k r_k
  // (sm, CollisionUpdate's): each denominator of ForcedRatioBound is >= m S with m =
  // SpectralPhaseTable::MinRatio() (every ratio bound it uses is >= m, and own group's <= 1), so
  // its result is <= max_k a_k r_k / (m S); times a relative 1e-6 against rounding (ForcedRatioBound's
  // sums lose at most a few ulp of S, i.e. a relative few 1e-16 / m of m S for m >= 1e-6). HUGE_VAL
  // (no cheap bound) for identical phase functions (c is cheap there), m < 1e-6 or a sum not > 0.
  double CheapBoundFactor(const SumMax& sm) const {
    const double m = t_.phase_.MinRatio();
    if (t_.phase_.identical() || !(m >= 1e-6) || !(sm.sum > 0)) return HUGE_VAL;
    return sm.max / (m * sm.sum) * (1.0 + 1e-6) * static_cast<double>(K_) / static_cast<double>(forced_exits_);
  }

  // The geometry whose forced directions go through forced_batch.h's vector kernel: the thread's
  // own wall (the cylinder of radius R about z, one outside index).
  template <class G>
  static constexpr bool kBatchedWall = std::is_same_v<G, ThreadWall>;

  // A lower bound on the distance from p to the wall along any direction, if the geometry has one
  // (ThreadWall::MinDistanceToWall); 0 otherwise.
  template <class G>
  static double MinWallDistance(const G& geom, const Vec3& p) {
    if constexpr (requires { geom.MinDistanceToWall(p); }) {
      return geom.MinDistanceToWall(p);
    } else {
      return 0.0;
    }
  }

  // One forced exit in direction fd from p, reaching the wall at fhit with Fresnel reflectance fF
  // < 1: its per-band weights tallied. rows: the hero's table at the direction's mu. lim > 0: the
  // roulette's limit so far (ForcedExitsRouletted); the record bound B2 < lim survives with
  // probability B2 / lim and the survivor is scaled by tau / min(lim, B2). lim = 0: no roulette.
  // exp_t: std::exp(-sigma_t,min fhit.t) if the caller has it (B1's), or < 0.
  template <class G>
  void ForcedTally(const G& geom, const Vec3& p, const Vec3& fd, const BoundaryHit& fhit,
                   double inv_eta, double fF, const SpectralPhaseTable::Rows& rows, double lim,
                   double exp_t, Rng& rng) {
    const size_t K = K_;
    const double ft = fhit.t;
    const Vec3& fn = fhit.n;
    // rf_k = r_k p_k(mu) / p_h(mu); sm.max = max_k a_k rf_k (a already times the albedo).
    SumMax sm;
    if (!t_.phase_.identical()) {
      const double ph_h = rows.v0[hero_] * (1 - rows.t) + rows.v1[hero_] * rows.t;
      sm = ForcedRatios(r_, a_, rows.v0, rows.v1, rows.t, 1.0 / ph_h, rf_, K);
    } else {
      const double* ones = t_.ones_.data();
      sm = ForcedRatios(r_, a_, ones, ones, 0.0, 1.0, rf_, K);
    }
    double scale = (1.0 - fF) * static_cast<double>(K) / (sm.sum * forced_exits_);
    if (lim > 0) {
      // w_k = a_k rf_k e^{-sigma_t,k t} scale <= max_k(a_k rf_k) e^{-sigma_t,min t} scale.
      const double e = exp_t >= 0 ? exp_t : std::exp(-t_.sigma_t_min_ * ft);
      if (!RouletteSurvives(rng, sm.max * e * scale, &lim)) return;
      if (lim < forced_roulette_) scale *= forced_roulette_ / lim;
    }
    Vec3 fwo;
    if (!Refract(-fd, -fn, inv_eta, &fwo)) return;
    ExpWeights(a_, rf_, t_.neg_sigma_t_.data(), ft, scale, w_, K);
    const Vec3 fq = geom.Snap(p + fd * ft, fhit);
    counters_->exits++;
    counters_->max_order = std::max(counters_->max_order, order_ + 1);
    on_exit_(fq, fhit, Normalize(fwo), static_cast<const double*>(w_), order_ + 1);
  }

  const ThreadTracer& t_;
  const size_t K_;
  double* const r_;    // p_k / p_h (up to a common factor)
  double* const a_;    // albedo_b^n, roulette boosts, single-scattering attenuation
  double* const w_;    // exit weights
  double* const rf_;   // forced exits: ratios with the forced direction's phase
  double* const absorbed_;
  TraceCounters* const counters_;
  OnExit& on_exit_;
  const int forced_exits_;
  const double forced_roulette_;
  const LatticeOffsets* const lattice_;  // the forced directions' lattice; null: independent draws
  const double w0_;
  const size_t hero_;
  const double st_h_, inv_st_h_;
  const double* const seg_c_;  // st_h - st_k (the exponent of the segment ratio per unit length)
  const double* const seg_f_;  // st_k / st_h
  bool no_collisions_;   // clear hero band, or frozen
  bool frozen_ = false;  // kSingle after the first scattering: no more collisions are sampled
  bool direct_ = false;  // no wall reflection since the last collision (forced exits only)
  int order_ = 0;
  double s_ = 0;         // the last free path
};

template <TransportGeometry G, class OnExit>
void ThreadTracer::TraceIn(const G& geom, Vec3 p, Vec3 d, double w0, Rng& rng, double* scratch,
                           double* absorbed, TraceCounters* counters, OnExit&& on_exit,
                           int forced_exits, double forced_roulette) const {
  Path<std::remove_reference_t<OnExit>> path(*this, w0, rng, scratch, absorbed, counters, on_exit,
                                             forced_exits, forced_roulette);
  Walk(geom, path, p, d, rng, static_cast<int64_t>(kMaxEvents));
}

}  // namespace weft::thread
