// The collimated-beam estimator (docs/thread.md, "Estimator (b)").
//
// World: axis z, light travelling along -wi with wi = (sin a, 0, cos a) (a = alpha, the inclination
// to the axis; the light's transverse direction is +x). A photon enters at impact parameter
// b ~ U(-R, R); it exits at angular position psi_B with direction wo. In B's frame
// wi_B = (cos a, sin a sin psi_B, sin a cos psi_B): polar axis x, polar angle a, azimuth psi_B, so
// d omega_i = sin a da dpsi. One photon carries E_perp 2R L sin a / N of power; B's bin has area
// R dpsi L; alpha has density p(a). Per photon and exit the tally X = w 2 sin^2 a / p(a) gives
//     E[sum X 1{cell, bin}] / N = integral_cell d omega_i integral_bin f cos theta_o d omega_o,
// so f(cell, bin) = sum X / (N Omega_cell Omega_perp,bin). We sample p(a) = (2/pi) sin^2 a
// (restricted to the inclinations that reach the selected cells), which makes X = pi P_domain w
// constant: every photon counts the same.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "core/base/math.h"
#include "core/optics/fresnel.h"
#include "core/thread/estimators.h"

namespace weft::thread::internal {
namespace {

// F(a) = P(alpha <= a) for p = (2/pi) sin^2 on [0, pi].
double AlphaCdf(double a) { return (a - std::sin(a) * std::cos(a)) / kPi; }

// Solves AlphaCdf(a) = v on [lo, hi] (monotone) by safeguarded Newton.
double InvertAlphaCdf(double v, double lo, double hi) {
  double a = 0.5 * (lo + hi);
  for (int it = 0; it < 100; ++it) {
    const double f = AlphaCdf(a) - v;
    if (f > 0) hi = a; else lo = a;
    const double d = (2.0 / kPi) * Sqr(std::sin(a));
    double next = d > 0 ? a - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - a) < 1e-15 || hi - lo < 1e-15) return next;
    a = next;
  }
  return a;
}

struct Interval {
  double lo, hi;
};

// Inclinations that can reach the selected incident cells (and their mirror images when folding):
// wi_B.x = cos a = sin theta cos phi over the cell.
std::vector<Interval> AlphaDomain(const BrdfGrid& g, const std::vector<uint8_t>& selected, bool fold) {
  bool all = true;
  for (uint8_t s : selected) all = all && s;
  if (all) return {{0.0, kPi}};
  std::vector<Interval> raw;
  const auto& te = g.theta_in.edges();
  const auto& pe = g.phi_in.edges();
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti) {
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
      if (!selected[ti * g.phi_in.bins() + pi]) continue;
      double xmin = 1, xmax = -1;
      const int n = 24;
      for (int i = 0; i <= n; ++i) {
        const double th = te[ti] + (te[ti + 1] - te[ti]) * i / n;
        for (int j = 0; j <= n; ++j) {
          const double ph = pe[pi] + (pe[pi + 1] - pe[pi]) * j / n;
          const double x = std::sin(th) * std::cos(ph);
          xmin = std::min(xmin, x);
          xmax = std::max(xmax, x);
        }
      }
      const double m = 0.02;  // margin for the sampling of the cell: a superset only costs photons
      const Interval iv{std::acos(std::min(1.0, xmax + m)), std::acos(std::max(-1.0, xmin - m))};
      raw.push_back(iv);
      if (fold) raw.push_back({kPi - iv.hi, kPi - iv.lo});
    }
  }
  std::sort(raw.begin(), raw.end(), [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
  std::vector<Interval> out;
  for (const Interval& iv : raw) {
    if (!out.empty() && iv.lo <= out.back().hi) out.back().hi = std::max(out.back().hi, iv.hi);
    else out.push_back(iv);
  }
  return out;
}

struct BeamBatch {
  std::vector<double> frac;     // [(alpha_bin * K + band) * 9 + quantity]
  std::vector<uint64_t> frac_n; // photons per alpha bin
  std::vector<double> cross;    // [((ai * n_cross + ao) * K + band) * 2 + {sum, sum of squares}]
  TraceCounters counters;
  uint64_t photons = 0;
};

}  // namespace

StatusOr<VolumeRun> RunBeam(const ThreadJob& job, const ThreadModel& model,
                            const std::vector<uint8_t>& selected, const std::vector<uint8_t>& cells,
                            uint64_t task_offset, RunClock& clock, const BeamState* resume,
                            const std::function<void(const BeamState&, bool)>* on_round) {
  const VolumeOrder order =
      job.effects.volume == VolumeEffect::kSingle ? VolumeOrder::kSingle : VolumeOrder::kMultiple;
  auto tracer_or = ThreadTracer::Create(model, order);
  if (!tracer_or.ok()) return tracer_or.status();
  const ThreadTracer& tracer = *tracer_or;
  const BrdfGrid& g = job.grid;
  const size_t K = model.bands.size();
  const size_t n_in = g.incident_bins(), n_out = g.outgoing_bins();
  const size_t n_alpha = g.theta_out.bins();
  const double R = model.radius_um, n_h = model.n_host;
  const bool fold = job.fold_symmetries;
  const double roulette = job.tally_roulette;
  const size_t n_cross = 2 * n_alpha;
  auto cross_bin = [n_cross](double incl) {
    return std::min(n_cross - 1, static_cast<size_t>(std::max(0.0, incl) / kPi * n_cross));
  };

  const std::vector<Interval> domain = AlphaDomain(g, selected, fold);
  std::vector<double> cum;  // cumulative probability of the domain's intervals
  double p_dom = 0;
  for (const Interval& iv : domain) {
    p_dom += AlphaCdf(iv.hi) - AlphaCdf(iv.lo);
    cum.push_back(p_dom);
  }
  const double X = kPi * p_dom;  // tally per photon weight (see the file comment)

  const int S = std::max(1, job.strata);
  const uint64_t per_batch = static_cast<uint64_t>(job.photons_per_batch);
  const uint64_t budget = job.accuracy.photons;
  const uint64_t per_round = per_batch * static_cast<uint64_t>(S);
  const uint64_t rounds = std::max<uint64_t>(1, (budget + per_round - 1) / per_round);
  // Photons per batch of a round: full batches, the last round shortened (equally for every
  // stratum) so that the total does not exceed the budget by more than S - 1.
  auto BatchPhotons = [&](uint64_t round) {
    if (round + 1 < rounds) return per_batch;
    const uint64_t left = budget - round * per_round;
    return std::min(per_batch, (left + S - 1) / S);
  };

  // Folding: the four images of a cell (phi_in, phi_out) -> (-phi_in, -phi_out) (y -> -y),
  // (pi - phi_in, pi - phi_out) (axis reversal) and their product. For phi axes of n equal bins from
  // 0 (n even) a bin j maps to n-1-j, (n/2-1-j) mod n and (j+n/2) mod n; every orbit has 4 cells.
  const size_t npi = g.phi_in.bins(), npo = g.phi_out.bins(), nto = g.theta_out.bins();
  auto image = [&](size_t ib, size_t ob, int im) {
    const size_t ti = ib / npi, pi = ib % npi, to = ob / npo, po = ob % npo;
    auto map = [](size_t j, size_t n, int m) -> size_t {
      switch (m) {
        case 1: return n - 1 - j;
        case 2: return (n / 2 + n - 1 - j) % n;
        case 3: return (j + n / 2) % n;
        default: return j;
      }
    };
    return (ti * npi + map(pi, npi, im)) * n_out + to * npo + map(po, npo, im);
  };
  auto Canonical = [&](size_t ib, size_t ob) {
    size_t c = image(ib, ob, 0);
    for (int im = 1; im < 4; ++im) c = std::min(c, image(ib, ob, im));
    return c;
  };
  (void)nto;
  // A tally counts if any cell of its orbit is selected.
  std::vector<uint8_t> cell_selected(n_in * n_out, 0);
  for (size_t ib = 0; ib < n_in; ++ib) {
    for (size_t ob = 0; ob < n_out; ++ob) {
      const size_t c = fold ? Canonical(ib, ob) : ib * n_out + ob;
      if (cells.empty() ? selected[ib] : cells[ib * n_out + ob]) cell_selected[c] = 1;
    }
  }
  // The table's sums in fixed point (see the tally below): 2^-28 and 2^-24 resolution.
  constexpr double kQ1 = 268435456.0, kQ2 = 16777216.0;
  BeamState st;  // the loop's state (checkpoints: ThreadJob::on_beam_round)
  std::vector<long long>& S1 = st.s1;
  std::vector<long long>& S2 = st.s2;
  std::vector<uint64_t>& tallies = st.tallies;  // records per cell (VolumeRun::cell_tallies)
  S1.assign(n_in * n_out * K, 0);
  S2.assign(n_in * n_out * K, 0);
  tallies.assign(n_in * n_out, 0);
  auto work = [&](int task, uint64_t round) {
    BeamBatch out;
    out.frac.assign(n_alpha * K * 9, 0.0);
    out.frac_n.assign(n_alpha, 0);
    out.cross.assign(n_cross * n_cross * K * 2, 0.0);
    Rng rng(job.seed, task_offset + static_cast<uint64_t>(task), round);
    std::vector<double> scratch(6 * K), absorbed(K), pr(K), pt(K), pcross(n_cross * K), acc(K);
    std::vector<uint32_t> rec_cell, order_buf;
    std::vector<double> rec_w;
    const uint64_t count = BatchPhotons(round);
    for (uint64_t p = 0; p < count; ++p) {
      out.photons++;
      // Inclination: stratum `task` of the domain's probability.
      const double u = (task + rng.Uniform()) / S * p_dom;
      size_t j = 0;
      while (j + 1 < domain.size() && u > cum[j]) ++j;
      const double base = j == 0 ? 0.0 : cum[j - 1];
      const double alpha = Clamp(InvertAlphaCdf(AlphaCdf(domain[j].lo) + (u - base), domain[j].lo, domain[j].hi),
                                 domain[j].lo, domain[j].hi);
      const double sa = std::sin(alpha), ca = std::cos(alpha);
      const Vec3 wi(sa, 0.0, ca);
      const double b = R * (2.0 * rng.Uniform() - 1.0);
      const double x0 = std::sqrt(std::max(0.0, R * R - b * b));
      const Vec3 n(x0 / R, b / R, 0.0);
      const double cos_i = Dot(wi, n);
      const double F = cos_i > 0 ? FresnelDielectric(cos_i, n_h) : 1.0;
      const size_t ab = std::min(n_alpha - 1, static_cast<size_t>(std::min(alpha, kPi - alpha) / (0.5 * kPi) * n_alpha));
      std::fill(absorbed.begin(), absorbed.end(), 0.0);
      std::fill(pr.begin(), pr.end(), 0.0);
      std::fill(pt.begin(), pt.end(), 0.0);
      std::fill(pcross.begin(), pcross.end(), 0.0);
      rec_cell.clear();
      rec_w.clear();
      const size_t ai = cross_bin(alpha);
      Vec3 d;
      if (cos_i > 0 && F < 1.0 && Refract(wi, n, n_h, &d)) {
        tracer.Trace(x0, b, Normalize(d), 1.0 - F, rng, scratch.data(), absorbed.data(), &out.counters,
                     [&](double psi, const Vec3& wo, const double* w, int) {
                       const bool lit = std::cos(psi) > 0;
                       for (size_t bnd = 0; bnd < K; ++bnd) (lit ? pr : pt)[bnd] += w[bnd];
                       // Inclination cross-section (no folding: it is the reciprocity check).
                       const size_t ao = cross_bin(std::acos(Clamp(wo.z, -1.0, 1.0)));
                       for (size_t bnd = 0; bnd < K; ++bnd) pcross[ao * K + bnd] += w[bnd];
                       // Tally roulette (see the job field): most forced-exit records carry a
                       // tiny weight (deep collisions) and cost as much as the others to bin and
                       // add; they survive with probability w_max / threshold, scaled up to it.
                       double boost = 1.0;
                       if (roulette > 0) {
                         double wmax = 0;
                         for (size_t bnd = 0; bnd < K; ++bnd) wmax = std::max(wmax, w[bnd]);
                         if (wmax < roulette) {
                           if (!(wmax > 0) || rng.Uniform() * roulette >= wmax) return;
                           boost = roulette / wmax;
                         }
                       }
                       // Tally into the table: wi and wo in B's frame. With folding, into the
                       // canonical cell of the exit's orbit under the cylinder's symmetries (the
                       // orbit's four cells share the tally at the end).
                       const Frame fb = SurfaceFrame(psi);
                       const Vec3 wib(ca, sa * std::sin(psi), sa * std::cos(psi));
                       const Vec3 wob = fb.ToLocal(wo);
                       const int ib = IncidentBin(g, wib), ob = OutgoingBin(g, wob);
                       if (ib < 0 || ob < 0) return;
                       const size_t c = fold ? Canonical(static_cast<size_t>(ib), static_cast<size_t>(ob))
                                             : static_cast<size_t>(ib) * n_out + static_cast<size_t>(ob);
                       if (!cell_selected[c]) return;
                       rec_cell.push_back(static_cast<uint32_t>(c));
                       const double xb = X * boost;
                       for (size_t bnd = 0; bnd < K; ++bnd) rec_w.push_back(xb * w[bnd]);
                     },
                     job.forced_exits);
      }
      // This photon's tallies, merged per cell (so the sums of squares are per photon), added to
      // the shared table in fixed point: integer sums are associative, so the result does not
      // depend on the order in which workers add.
      order_buf.resize(rec_cell.size());
      for (size_t i = 0; i < order_buf.size(); ++i) order_buf[i] = static_cast<uint32_t>(i);
      std::sort(order_buf.begin(), order_buf.end(),
                [&](uint32_t x, uint32_t y) { return rec_cell[x] < rec_cell[y]; });
      for (size_t i = 0; i < order_buf.size();) {
        const uint32_t c = rec_cell[order_buf[i]];
        std::fill(acc.begin(), acc.end(), 0.0);
        std::atomic_ref<uint64_t>(tallies[c]).fetch_add(1, std::memory_order_relaxed);
        for (; i < order_buf.size() && rec_cell[order_buf[i]] == c; ++i) {
          const double* w = &rec_w[static_cast<size_t>(order_buf[i]) * K];
          for (size_t bnd = 0; bnd < K; ++bnd) acc[bnd] += w[bnd];
        }
        for (size_t bnd = 0; bnd < K; ++bnd) {
          if (acc[bnd] == 0) continue;
          const size_t idx = static_cast<size_t>(c) * K + bnd;
          // Weights are >= 0: x + 0.5 truncated is round-half-up (inline; llround is a libm call).
          std::atomic_ref<long long>(S1[idx]).fetch_add(static_cast<long long>(acc[bnd] * kQ1 + 0.5),
                                                        std::memory_order_relaxed);
          std::atomic_ref<long long>(S2[idx]).fetch_add(static_cast<long long>(acc[bnd] * acc[bnd] * kQ2 + 0.5),
                                                        std::memory_order_relaxed);
        }
      }
      for (size_t ao = 0; ao < n_cross; ++ao) {
        double* q = &out.cross[(ai * n_cross + ao) * K * 2];
        for (size_t bnd = 0; bnd < K; ++bnd) {
          const double v = pcross[ao * K + bnd];
          q[2 * bnd] += v;
          q[2 * bnd + 1] += v * v;
        }
      }
      // Fractions of this photon's power.
      out.frac_n[ab]++;
      for (size_t bnd = 0; bnd < K; ++bnd) {
        const double r = F + pr[bnd], t = pt[bnd];
        const double a = 1.0 - r - t, at = absorbed[bnd];
        double* q = &out.frac[(ab * K + bnd) * 9];
        q[0] += r; q[1] += r * r; q[2] += t; q[3] += t * t; q[4] += a; q[5] += a * a;
        q[6] += at; q[7] += at * at; q[8] += F;
      }
    }
    return out;
  };

  VolumeRun run;
  std::vector<double>& frac = st.frac;
  std::vector<uint64_t>& frac_n = st.frac_n;
  std::vector<double>& cross = st.cross;
  frac.assign(n_alpha * K * 9, 0.0);
  frac_n.assign(n_alpha, 0);
  cross.assign(n_cross * n_cross * K * 2, 0.0);
  uint64_t first_round = 0;
  if (resume) {
    // Exactly the state after resume->rounds rounds of this same run (sizes and round count).
    if (resume->rounds_total != rounds || resume->rounds == 0 || resume->rounds >= rounds ||
        resume->s1.size() != S1.size() || resume->s2.size() != S2.size() ||
        resume->tallies.size() != tallies.size() || resume->frac.size() != frac.size() ||
        resume->frac_n.size() != frac_n.size() || resume->cross.size() != cross.size())
      return InvalidArgument("beam_resume", "the saved state does not belong to this job (sizes or rounds differ)");
    st = *resume;
    run.counters = resume->counters;
    run.photons = resume->photons;
    first_round = resume->rounds;
  }
  auto merge = [&](BeamBatch&& b) {
    for (size_t i = 0; i < frac.size(); ++i) frac[i] += b.frac[i];
    for (size_t i = 0; i < n_alpha; ++i) frac_n[i] += b.frac_n[i];
    for (size_t i = 0; i < cross.size(); ++i) cross[i] += b.cross[i];
    run.counters.Add(b.counters);
    run.photons += b.photons;
  };

  // Normalisation per cell: 1 / (Omega_cell Omega_perp_bin).
  std::vector<double> norm(n_in * n_out, 0.0);
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi)
      for (size_t to = 0; to < g.theta_out.bins(); ++to)
        for (size_t po = 0; po < g.phi_out.bins(); ++po) {
          const size_t ib = ti * g.phi_in.bins() + pi, ob = to * g.phi_out.bins() + po;
          norm[ib * n_out + ob] = 1.0 / (IncidentSolidAngle(g, ti, pi) * ProjectedSolidAngle(g, to, po));
        }
  auto finish = [&]() {
    const double N = static_cast<double>(run.photons);
    run.value.assign(S1.size(), 0.0);
    run.se.assign(S1.size(), 0.0);
    for (size_t c = 0; c < n_in * n_out; ++c) {
      const size_t src = fold ? Canonical(c / n_out, c % n_out) : c;
      // Folded: each of the orbit's four cells gets a quarter of every photon's tally.
      const double f1 = fold ? 0.25 : 1.0, f2 = f1 * f1;
      if (!(cells.empty() ? selected[c / n_out] : cells[c])) continue;
      for (size_t k = 0; k < K; ++k) {
        const size_t i = c * K + k, is = src * K + k;
        if (S1[is] == 0) continue;
        const double s1 = f1 * static_cast<double>(S1[is]) / kQ1, s2 = f2 * static_cast<double>(S2[is]) / kQ2;
        run.value[i] = s1 / N * norm[c];
        const double var = std::max(0.0, s2 - s1 * s1 / N) / (N * (N - 1));
        run.se[i] = std::sqrt(var) * norm[c];
      }
    }
    run.error = EnergyWeightedError(g, K, run.value, run.se, nullptr);
  };

  for (uint64_t round = first_round; round < rounds; ++round) {
    RunRound(job.threads, S, round, work, merge);
    finish();
    const bool stop = AfterRound(job, clock, run.photons, budget, run.error, &run);
    if (on_round && *on_round && round + 1 < rounds) {
      st.rounds = round + 1;
      st.rounds_total = rounds;
      st.counters = run.counters;
      st.photons = run.photons;
      (*on_round)(st, stop);
    }
    if (stop) break;
  }
  finish();
  run.cell_tallies = std::move(tallies);

  // Cross-section between inclination bands: Q / R = 4 pi integral sin^2 a P(Ao | a) da
  // = 2 pi^2 P_domain E[w 1{Ai} 1{Ao}].
  {
    const double N = static_cast<double>(run.photons);
    run.cross.assign(n_cross * n_cross * K, 0.0);
    run.cross_se.assign(run.cross.size(), 0.0);
    const double scale = 2.0 * kPi * kPi * p_dom;
    for (size_t i = 0; i < run.cross.size(); ++i) {
      const double s1 = cross[2 * i], s2 = cross[2 * i + 1];
      run.cross[i] = scale * s1 / N;
      run.cross_se[i] = scale * std::sqrt(std::max(0.0, s2 - s1 * s1 / N) / (N * (N - 1)));
    }
  }
  // Fractions.
  run.fractions.resize(n_alpha * K);
  for (size_t ab = 0; ab < n_alpha; ++ab) {
    for (size_t k = 0; k < K; ++k) {
      FractionRow& fr = run.fractions[ab * K + k];
      fr.alpha_lo_deg = 90.0 * ab / n_alpha;
      fr.alpha_hi_deg = 90.0 * (ab + 1) / n_alpha;
      fr.wavelength_nm = model.bands[k].wavelength_nm;
      fr.photons = frac_n[ab];
      const double n = static_cast<double>(frac_n[ab]);
      if (n < 2) continue;
      const double* q = &frac[(ab * K + k) * 9];
      auto mean = [&](int i) { return q[i] / n; };
      auto se = [&](int i) { return std::sqrt(std::max(0.0, q[i + 1] - q[i] * q[i] / n) / (n * (n - 1))); };
      fr.reflected = mean(0); fr.reflected_se = se(0);
      fr.transmitted = mean(2); fr.transmitted_se = se(2);
      fr.absorbed = mean(4); fr.absorbed_se = se(4);
      fr.absorbed_tallied = mean(6); fr.absorbed_tallied_se = se(6);
      fr.reflected_specular = q[8] / n;
    }
  }
  return run;
}

}  // namespace weft::thread::internal
