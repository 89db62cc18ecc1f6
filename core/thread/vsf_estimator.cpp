// The source's estimator (method.md, "Monte Carlo photon tracing inside the thread" and "From the
// VSF to the BRDF"; docs/thread.md, "Estimator (a)").
//
// Reference element A at psi = 0 (world normal +x), its frame the thread frame (x = axis). For every
// cell of the VSF's incident grid over A's hemisphere, photons enter A as from a uniform radiance
// over the cell: wi_A with density ~ cos theta_A over the cell, every photon carrying the same flux.
// (The VSF is per unit incident flux; the flux-weighted cell average is what the loop's
// cos theta_in weighting needs: it removes the first-order bias of a uniform-solid-angle average.) Each exit is registered by its angular offset dpsi = psi_B - psi_A (the axial
// offset is integrated out: summing VSF over the elements A_j along the axis needs only that
// integral) and by wo in B's frame:
//     q(cell, dpsi bin, wo bin) = E[exit weight in the bins] per photon entering A.
// The VSF integrated along the axis is G = q / (dpsi Omega_perp,bin) per unit incident flux, and the
// source's loop sums over lit elements around the circumference (steps dpsi_A = dpsi):
//     f(wi_B, wo_B) = sum_j cos theta_in,j H(cos theta_in,j) dpsi_A G(cell(wi_A,j), dpsi_j, wo)
//                   = sum_j cos theta_in,j H(.) q(cell(wi_A,j), dpsi_j, wo) / Omega_perp,bin,
// with wi_A,j = wi expressed in the frame of the element at psi_A = -dpsi_j (B at psi = 0).
#include <algorithm>
#include <cmath>
#include <map>

#include "core/base/math.h"
#include "core/optics/fresnel.h"
#include "core/thread/cylinder.h"
#include "core/thread/estimators.h"

namespace weft::thread::internal {
namespace {

// R, T, A per inclination of the light to the axis (docs/thread.md, "R, T, A per incident
// direction"): a beam of inclination alpha with p(alpha) ~ sin^2 alpha, entering uniformly in
// impact parameter, has exactly the flux-weighted (cos theta d omega) distribution of entry
// directions over an element's hemisphere, with wi_A.x = cos alpha (polar axis x, azimuth = entry
// position). So the beam's fraction for an inclination bin is the flux-weighted average, over the
// VSF photons whose wi_A has |wi_A.x| in that bin, of each photon's fractions. Every photon of VSF
// cell A stands for the flux Omega_perp(A) / photons per cell (equal photon counts per cell): a
// weighted mean (FracSums) with weight v = Omega_perp(A).

struct VsfBatch {
  std::vector<uint32_t> bins;
  std::vector<double> weights;
  FracSums frac;
  TraceCounters counters;
  uint64_t photons = 0;
};

constexpr size_t kMaxVsfEntries = 30'000'000;

}  // namespace

StatusOr<VolumeRun> RunVsf(const ThreadJob& job, const ThreadModel& model,
                           const std::vector<uint8_t>& selected, const std::vector<uint8_t>& cells,
                           uint64_t task_offset, RunClock& clock) {
  const VolumeOrder order =
      job.effects.volume == VolumeEffect::kSingle ? VolumeOrder::kSingle : VolumeOrder::kMultiple;
  auto tracer_or = ThreadTracer::Create(model, order);
  if (!tracer_or.ok()) return tracer_or.status();
  const ThreadTracer& tracer = *tracer_or;
  const BrdfGrid& g = job.grid;
  const size_t K = model.bands.size();
  const size_t n_out = g.outgoing_bins();
  const int nat = job.vsf_theta_bins > 0 ? job.vsf_theta_bins : static_cast<int>(g.theta_out.bins());
  const int nap = job.vsf_phi_bins > 0 ? job.vsf_phi_bins : static_cast<int>(g.phi_in.bins());
  const int npsi = job.vsf_psi_bins > 0 ? job.vsf_psi_bins : static_cast<int>(g.phi_out.bins());
  if (job.fold_symmetries && nap % 2 != 0)
    return InvalidArgument("vsf_phi_bins", "must be even when folding symmetries");
  const size_t nA = static_cast<size_t>(nat) * nap;
  const size_t entries = nA * npsi * n_out * K;
  if (entries > kMaxVsfEntries)
    return ResourceExhausted("estimator VSF: table of " + std::to_string(entries) +
                             " entries exceeds " + std::to_string(kMaxVsfEntries) +
                             "; use fewer bands, a coarser grid or the beam estimator");
  const BrdfAxis a_theta = BrdfAxis::UniformTheta(0, 0.5 * kPi, nat);
  const BrdfAxis a_phi = BrdfAxis::UniformPhi(nap);
  const BrdfAxis a_psi = BrdfAxis::UniformPhi(npsi);
  const double R = model.radius_um, n_h = model.n_host;
  const bool fold = job.fold_symmetries;
  const Frame frame_a = SurfaceFrame(0.0);
  const uint64_t per_batch = static_cast<uint64_t>(job.photons_per_batch);
  const uint64_t budget = job.accuracy.photons;
  const uint64_t per_round = per_batch * nA;
  const uint64_t rounds = std::max<uint64_t>(1, (budget + per_round - 1) / per_round);
  auto BatchPhotons = [&](uint64_t round) {  // the last round shortened, equally for every cell
    if (round + 1 < rounds) return per_batch;
    return std::min(per_batch, (budget - round * per_round + nA - 1) / nA);
  };

  auto cell_a = [&](const Vec3& w) -> int {  // VSF incident cell of w (A's frame), -1 if below
    double th, ph;
    AnglesFromDirection(w, &th, &ph);
    const int t = a_theta.Find(th), p = a_phi.Find(ph);
    return (t < 0 || p < 0) ? -1 : t * nap + p;
  };

  const size_t n_alpha = g.theta_out.bins();  // inclination bins over [0, 90] deg, as for the beam
  std::vector<double> cell_proj(nA);          // Omega_perp of each VSF incident cell
  for (int t = 0; t < nat; ++t)
    for (int p = 0; p < nap; ++p) {
      const double t0 = a_theta.edges()[t], t1 = a_theta.edges()[t + 1];
      cell_proj[static_cast<size_t>(t * nap + p)] =
          0.5 * (Sqr(std::sin(t1)) - Sqr(std::sin(t0))) * (a_phi.edges()[p + 1] - a_phi.edges()[p]);
    }

  auto work = [&](int task, uint64_t round) {
    VsfBatch out;
    Rng rng(job.seed, task_offset + static_cast<uint64_t>(task), round);
    std::vector<double> scratch(6 * K), absorbed(K), pr(K), pt(K);
    out.frac.Resize(n_alpha, K);
    const int ti = task / nap, pi = task % nap;
    const double v = cell_proj[static_cast<size_t>(task)];
    const double c0 = std::cos(a_theta.edges()[ti]), c1 = std::cos(a_theta.edges()[ti + 1]);
    const double p0 = a_phi.edges()[pi], p1 = a_phi.edges()[pi + 1];
    const uint64_t count = BatchPhotons(round);
    for (uint64_t p = 0; p < count; ++p) {
      out.photons++;
      // Uniform radiance over the cell: flux per direction ~ cos theta, so cos^2 theta is uniform.
      const double ct = std::sqrt(c1 * c1 + (c0 * c0 - c1 * c1) * rng.Uniform());
      const double ph = p0 + (p1 - p0) * rng.Uniform();
      const double st = std::sqrt(std::max(0.0, 1 - ct * ct));
      const Vec3 wi_a(st * std::cos(ph), st * std::sin(ph), ct);
      const Vec3 wi = frame_a.FromLocal(wi_a);
      const Vec3 n(1, 0, 0);
      const double F = FresnelDielectric(ct, n_h);
      Vec3 d;
      std::fill(absorbed.begin(), absorbed.end(), 0.0);
      std::fill(pr.begin(), pr.end(), 0.0);
      std::fill(pt.begin(), pt.end(), 0.0);
      // The light's transverse direction (world azimuth of wi): exits with cos(psi_B - psi_l) > 0
      // are on the lit half (reflected), the others transmitted, as for the beam.
      const double psi_l = std::atan2(wi.y, wi.x);
      const double ax = std::abs(wi_a.x);  // |cos alpha|, alpha folded to [0, 90] deg
      const size_t ab = std::min(n_alpha - 1, static_cast<size_t>(std::acos(std::min(1.0, ax)) / (0.5 * kPi) * n_alpha));
      if (ct > 0 && F < 1.0 && Refract(wi, n, n_h, &d)) {
      tracer.Trace(R, 0.0, Normalize(d), 1.0 - F, rng, scratch.data(), absorbed.data(), &out.counters,
                   [&](double psi, const Vec3& wo, const double* w, int) {
                     const bool lit = std::cos(psi - psi_l) > 0;
                     for (size_t b = 0; b < K; ++b) (lit ? pr : pt)[b] += w[b];
                     const Vec3 wob = SurfaceFrame(psi).ToLocal(wo);
                     uint32_t cells[4];
                     int counts[4];
                     int nc = 0;
                     const int images = fold ? 4 : 1;
                     for (int im = 0; im < images; ++im) {
                       const double sx = (im & 2) ? -1.0 : 1.0, sy = (im & 1) ? -1.0 : 1.0;
                       const int ca = cell_a(Vec3(sx * wi_a.x, sy * wi_a.y, wi_a.z));
                       const int m = a_psi.Find(sy > 0 ? psi : kTwoPi - psi);
                       const int ob = OutgoingBin(g, Vec3(sx * wob.x, sy * wob.y, wob.z));
                       if (ca < 0 || m < 0 || ob < 0) continue;
                       const uint32_t c = static_cast<uint32_t>(
                           (static_cast<size_t>(ca) * npsi + static_cast<size_t>(m)) * n_out + static_cast<size_t>(ob));
                       int k = 0;
                       while (k < nc && cells[k] != c) ++k;
                       if (k == nc) { cells[nc] = c; counts[nc] = 0; ++nc; }
                       counts[k]++;
                     }
                     for (int k = 0; k < nc; ++k) {
                       out.bins.push_back(cells[k]);
                       const double s = static_cast<double>(counts[k]) / images;
                       for (size_t b = 0; b < K; ++b) out.weights.push_back(s * w[b]);
                     }
                   });
      }
      // This photon's fractions (R + T + A = 1 by bookkeeping, as for the beam).
      out.frac.AddPhoton(ab, v, F, pr.data(), pt.data(), absorbed.data(), K);
    }
    return out;
  };

  VolumeRun run;
  std::vector<double> S1(entries, 0.0), S2(entries, 0.0);
  FracSums frac;
  frac.Resize(n_alpha, K);
  auto merge = [&](VsfBatch&& b) {
    frac.Add(b.frac);
    for (size_t r = 0; r < b.bins.size(); ++r) {
      double* s1 = &S1[static_cast<size_t>(b.bins[r]) * K];
      double* s2 = &S2[static_cast<size_t>(b.bins[r]) * K];
      const double* w = &b.weights[r * K];
      for (size_t k = 0; k < K; ++k) {
        s1[k] += w[k];
        s2[k] += w[k] * w[k];
      }
    }
    run.counters.Add(b.counters);
    run.photons += b.photons;
  };
  std::vector<double> proj(n_out);
  for (size_t to = 0; to < g.theta_out.bins(); ++to)
    for (size_t po = 0; po < g.phi_out.bins(); ++po)
      proj[to * g.phi_out.bins() + po] = ProjectedSolidAngle(g, to, po);

  // Error proxy between rounds: energy-weighted relative error of q itself.
  auto vsf_error = [&]() {
    const double N = static_cast<double>(run.photons) / static_cast<double>(nA);
    double num = 0, den = 0;
    for (size_t e = 0; e < nA * npsi; ++e)
      for (size_t ob = 0; ob < n_out; ++ob)
        for (size_t k = 0; k < K; ++k) {
          const size_t i = (e * n_out + ob) * K + k;
          if (S1[i] <= 0) continue;
          const double mean = S1[i] / N;
          const double var = std::max(0.0, S2[i] - S1[i] * S1[i] / N) / (N * (N - 1));
          num += var / mean;  // w (se/q)^2 with w = q / sum q (the 1/Omega_perp cancel per bin)
          den += mean;
        }
    return den > 0 ? std::sqrt(num / den) : 0.0;
  };

  for (uint64_t round = 0; round < rounds; ++round) {
    RunRound(job.threads, static_cast<int>(nA), round, work, merge);
    if (AfterRound(job, clock, run.photons, budget, vsf_error(), &run)) break;
  }

  // The source's loop: VSF -> f_vol at B, for every selected incident cell of the output grid.
  const double N = static_cast<double>(run.photons) / static_cast<double>(nA);
  run.value.assign(g.incident_bins() * n_out * K, 0.0);
  run.se.assign(run.value.size(), 0.0);
  const Frame frame_b = SurfaceFrame(0.0);
  const int s = std::max(1, job.loop_subsamples);
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti) {
    const double ct0 = std::cos(g.theta_in.edges()[ti]), ct1 = std::cos(g.theta_in.edges()[ti + 1]);
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
      const size_t ib = ti * g.phi_in.bins() + pi;
      if (!selected[ib]) continue;
      const double p0 = g.phi_in.edges()[pi], p1 = g.phi_in.edges()[pi + 1];
      std::map<uint32_t, double> coef;  // (cell_a * npsi + m) -> sum of cos theta_in weights
      for (int i = 0; i < s; ++i) {
        for (int j = 0; j < s; ++j) {
          const double ct = ct0 + (ct1 - ct0) * (i + 0.5) / s;  // uniform in solid angle
          const double ph = p0 + (p1 - p0) * (j + 0.5) / s;
          const double st = std::sqrt(std::max(0.0, 1 - ct * ct));
          const Vec3 wi = frame_b.FromLocal(Vec3(st * std::cos(ph), st * std::sin(ph), ct));
          for (int m = 0; m < npsi; ++m) {
            const double psi_a = -a_psi.centre(static_cast<size_t>(m));
            const Vec3 wi_a = SurfaceFrame(psi_a).ToLocal(wi);
            if (!(wi_a.z > 0)) continue;
            const int ca = cell_a(wi_a);
            if (ca < 0) continue;
            coef[static_cast<uint32_t>(ca * npsi + m)] += wi_a.z / (s * s);
          }
        }
      }
      for (size_t ob = 0; ob < n_out; ++ob) {
        if (!cells.empty() && !cells[ib * n_out + ob]) continue;  // effects.pairs
        for (size_t k = 0; k < K; ++k) {
          double f = 0, var = 0;
          for (const auto& [e, c] : coef) {
            const size_t i = (static_cast<size_t>(e) * n_out + ob) * K + k;
            if (S1[i] == 0) continue;
            f += c * S1[i] / N;
            var += c * c * std::max(0.0, S2[i] - S1[i] * S1[i] / N) / (N * (N - 1));
          }
          const size_t out_i = (ib * n_out + ob) * K + k;
          run.value[out_i] = f / proj[ob];
          run.se[out_i] = std::sqrt(var) / proj[ob];
        }
      }
    }
  }
  run.error = EnergyWeightedError(g, K, run.value, run.se, nullptr);

  // Fractions: weighted means, se by the delta method (FracSums).
  run.fractions = frac.Rows(model);
  return run;
}

}  // namespace weft::thread::internal
