#include "core/thread/thread_job.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/base/math.h"
#include "core/optics/fresnel.h"
#include "core/optics/cook_torrance.h"
#include "core/optics/microfacet.h"
#include "core/thread/estimators.h"

namespace weft::thread {

const char* EstimatorName(Estimator e) { return e == Estimator::kBeam ? "beam" : "vsf"; }

Status ThreadJob::Validate() const {
  WEFT_RETURN_IF_ERROR(model.Validate());
  WEFT_RETURN_IF_ERROR(grid.Validate());
  if (!(std::abs(grid.theta_in.lo()) < 1e-12 && std::abs(grid.theta_in.hi() - kPi) < 1e-12))
    return InvalidArgument("output_grid", "thread tables need theta_in over [0, 180] degrees");
  if (!(std::abs(grid.theta_out.lo()) < 1e-12 && std::abs(grid.theta_out.hi() - 0.5 * kPi) < 1e-12))
    return InvalidArgument("output_grid", "thread tables need theta_out over [0, 90] degrees");
  if (accuracy.photons < 16) return InvalidArgument("accuracy.photons", "must be >= 16");
  if (!(accuracy.target_error >= 0 && std::isfinite(accuracy.target_error)))
    return InvalidArgument("accuracy.target_error", "must be >= 0 (0: off)");
  if (!(accuracy.time_budget_s >= 0 && std::isfinite(accuracy.time_budget_s)))
    return InvalidArgument("accuracy.time_budget_s", "must be >= 0 (0: off)");
  if (threads < 1 || threads > 256) return InvalidArgument("threads", "must be in [1, 256]");
  if (photons_per_batch < 16 || photons_per_batch > (1 << 20))
    return InvalidArgument("photons_per_batch", "must be in [16, 2^20]");
  if (strata < 1 || strata > 4096) return InvalidArgument("strata", "must be in [1, 4096]");
  if (fold_symmetries) {
    for (const BrdfAxis* a : {&grid.phi_in, &grid.phi_out}) {
      const size_t n = a->bins();
      bool ok = n % 2 == 0 && std::abs(a->lo()) < 1e-12;
      for (size_t i = 0; ok && i <= n; ++i) ok = std::abs(a->edges()[i] - kTwoPi * i / n) < 1e-9;
      if (!ok) return InvalidArgument("fold_symmetries", "needs phi axes of an even number of equal bins from 0");
    }
  }
  if (forced_exits < 0 || forced_exits > 64) return InvalidArgument("forced_exits", "must be in [0, 64]");
  if (hero_pilot < 0) return InvalidArgument("hero_pilot", "must be >= 0 (0: uniform hero bands)");
  if (!hero_weights.empty()) {
    if (hero_weights.size() != model.bands.size())
      return InvalidArgument("hero_weights", "needs one weight per band (or none)");
    for (double w : hero_weights)
      if (!(w > 0) || !std::isfinite(w)) return InvalidArgument("hero_weights", "must be > 0 and finite");
  }
  if (!(tally_roulette >= 0 && tally_roulette < 1))
    return InvalidArgument("tally_roulette", "must be in [0, 1) (0: off)");
  if (forced_exits > 0 && estimator != Estimator::kBeam)
    return InvalidArgument("forced_exits", "only the beam estimator supports forced exits");
  if (loop_subsamples < 1 || loop_subsamples > 16)
    return InvalidArgument("loop_subsamples", "must be in [1, 16]");
  if (grid.incident_bins() * grid.outgoing_bins() >= (1ull << 32))
    return InvalidArgument("output_grid", "too many cells");
  for (size_t i = 0; i < effects.incident_directions.size(); ++i) {
    const Vec3& w = effects.incident_directions[i];
    if (!IsFinite(w) || std::abs(Length(w) - 1) > 1e-6)
      return InvalidArgument("effects.incident_directions[" + std::to_string(i) + "]", "must be a unit vector");
    if (!effects.transmission && w.z < 0)
      return InvalidArgument("effects.incident_directions[" + std::to_string(i) + "]",
                             "is a transmission direction (theta > 90 degrees) but effects.transmission is false");
  }
  if (!effects.transmission) {
    bool edge = false;
    for (double e : grid.theta_in.edges()) edge = edge || std::abs(e - 0.5 * kPi) < 1e-12;
    if (!edge) return InvalidArgument("effects.transmission", "false needs a theta_in bin edge at 90 degrees");
  }
  for (size_t i = 0; i < effects.pairs.size(); ++i) {
    const std::string f = "effects.pairs[" + std::to_string(i) + "]";
    const Vec3 &wi = effects.pairs[i].wi, &wo = effects.pairs[i].wo;
    if (!IsFinite(wi) || std::abs(Length(wi) - 1) > 1e-6) return InvalidArgument(f + ".wi", "must be a unit vector");
    if (!IsFinite(wo) || std::abs(Length(wo) - 1) > 1e-6) return InvalidArgument(f + ".wo", "must be a unit vector");
    if (wo.z < 0) return InvalidArgument(f + ".wo", "must lie in B's upper hemisphere (theta <= 90 degrees)");
    if (!effects.transmission && wi.z < 0)
      return InvalidArgument(f + ".wi", "is a transmission direction (theta > 90 degrees) but effects.transmission is false");
  }
  if (effects.rgb) {
    if (effects.rgb->bands != model.bands.size() || effects.rgb->weights.size() != 3 * model.bands.size())
      return InvalidArgument("effects.rgb", "weights for " + std::to_string(effects.rgb->bands) +
                                                " bands, the model has " + std::to_string(model.bands.size()));
    for (double w : effects.rgb->weights)
      if (!std::isfinite(w)) return InvalidArgument("effects.rgb", "weights must be finite");
  }
  return Status::Ok();
}

size_t ThreadResult::Index(size_t ti, size_t pi, size_t to, size_t po, size_t band) const {
  return (((ti * grid.phi_in.bins() + pi) * grid.theta_out.bins() + to) * grid.phi_out.bins() + po) * bands() + band;
}

double ThreadResult::Value(size_t ti, size_t pi, size_t to, size_t po, size_t band) const {
  const size_t i = Index(ti, pi, to, po, band);
  return volume[i] + surface[i / bands()];
}

StatusOr<TabulatedBrdf> ThreadResult::ToTable(BrdfMetadata meta) const {
  meta.wavelengths_nm = wavelengths_nm;
  meta.convention = kThreadConvention;
  meta.value_units = "1/sr";
  meta.photons_per_incident_bin.assign(grid.incident_bins(), 0);
  for (size_t i = 0; i < grid.incident_bins(); ++i)
    if (incident_selected[i]) meta.photons_per_incident_bin[i] = photons_launched;
  meta.error_estimates["energy_weighted_rel_error_volume"] = volume_error;
  meta.error_estimates["energy_weighted_rel_error_total"] = total_error;
  std::vector<float> v(volume.size()), e(volume.size());
  for (size_t i = 0; i < volume.size(); ++i) {
    v[i] = static_cast<float>(volume[i] + surface[i / bands()]);
    e[i] = static_cast<float>(volume_se[i]);
  }
  return TabulatedBrdf::Create(grid, std::move(meta), std::move(v), std::move(e));
}

StatusOr<TabulatedBrdf> ThreadResult::ToRgbTable(BrdfMetadata meta) const {
  if (!rgb) return FailedPrecondition("the job asked for no RGB channels (effects.rgb)");
  meta.wavelengths_nm = {1, 2, 3};
  meta.convention = kThreadConvention;
  meta.value_units = "1/sr";
  meta.model_version += "; rgb_channels " + rgb->names[0] + "," + rgb->names[1] + "," + rgb->names[2] +
                        " at nominal wavelengths 1,2,3 nm";
  meta.photons_per_incident_bin.assign(grid.incident_bins(), 0);
  for (size_t i = 0; i < grid.incident_bins(); ++i)
    if (incident_selected[i]) meta.photons_per_incident_bin[i] = photons_launched;
  std::vector<float> v(rgb->volume.size()), e(rgb->volume.size());
  size_t clamped = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = static_cast<float>(rgb->volume[i] + rgb->surface[i]);
    if (v[i] < 0) {  // header comment: out of gamut or noise near 0
      v[i] = 0;
      ++clamped;
    }
    e[i] = static_cast<float>(rgb->volume_se[i]);
  }
  if (clamped) meta.model_version += "; " + std::to_string(clamped) + " negative channel values stored as 0";
  return TabulatedBrdf::Create(grid, std::move(meta), std::move(v), std::move(e));
}

double EnergyWeightedError(const BrdfGrid& g, size_t K, const std::vector<double>& value,
                           const std::vector<double>& se, const std::vector<double>* extra) {
  const size_t n_in = g.incident_bins(), n_out = g.outgoing_bins();
  double num = 0, den = 0;
  for (size_t ib = 0; ib < n_in; ++ib) {
    for (size_t to = 0; to < g.theta_out.bins(); ++to) {
      for (size_t po = 0; po < g.phi_out.bins(); ++po) {
        const size_t ob = to * g.phi_out.bins() + po;
        const double proj = internal::ProjectedSolidAngle(g, to, po);
        const size_t c = ib * n_out + ob;
        for (size_t k = 0; k < K; ++k) {
          const double f = value[c * K + k] + (extra ? (*extra)[c] : 0.0);
          if (!(f > 0)) continue;
          const double s = se[c * K + k];
          num += proj * s * s / f;
          den += proj * f;
        }
      }
    }
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

std::vector<double> SurfaceTable(const BrdfGrid& g, const ThreadSurface& surface, int s) {
  const CookTorranceLobe lobe(MicrofacetDistribution(surface.model, surface.roughness, surface.roughness),
                             surface.index);
  const size_t n_out = g.outgoing_bins();
  std::vector<double> out(g.incident_bins() * n_out, 0.0);
  // Sub-directions of a cell, uniform in solid angle (midpoints in cos theta and phi).
  auto subdirs = [s](const BrdfAxis& th, const BrdfAxis& ph, size_t ti, size_t pi) {
    std::vector<Vec3> d;
    const double c0 = std::cos(th.edges()[ti]), c1 = std::cos(th.edges()[ti + 1]);
    for (int i = 0; i < s; ++i)
      for (int j = 0; j < s; ++j) {
        const double c = c0 + (c1 - c0) * (i + 0.5) / s;
        const double p = ph.edges()[pi] + (ph.edges()[pi + 1] - ph.edges()[pi]) * (j + 0.5) / s;
        const double st = std::sqrt(std::max(0.0, 1 - c * c));
        d.emplace_back(st * std::cos(p), st * std::sin(p), c);
      }
    return d;
  };
  std::vector<std::vector<Vec3>> wos(n_out);
  for (size_t to = 0; to < g.theta_out.bins(); ++to)
    for (size_t po = 0; po < g.phi_out.bins(); ++po)
      wos[to * g.phi_out.bins() + po] = subdirs(g.theta_out, g.phi_out, to, po);
  const double inv = 1.0 / (s * s * s * s);
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti) {
    if (g.theta_in.edges()[ti] >= 0.5 * kPi) continue;  // B faces away from the light
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
      const auto wis = subdirs(g.theta_in, g.phi_in, ti, pi);
      for (size_t ob = 0; ob < n_out; ++ob) {
        double acc = 0;
        for (const Vec3& wi : wis) {
          if (!(wi.z > 0)) continue;
          for (const Vec3& wo : wos[ob]) {
            if (!(wo.z > 0)) continue;
            acc += lobe.Eval(wo, wi) * wi.z;  // beam convention: f_CT cos theta_i
          }
        }
        out[(ti * g.phi_in.bins() + pi) * n_out + ob] = acc * inv;
      }
    }
  }
  return out;
}

namespace internal {

double ProjectedSolidAngle(const BrdfGrid& g, size_t to, size_t po) {
  const double t0 = g.theta_out.edges()[to], t1 = g.theta_out.edges()[to + 1];
  const double dp = g.phi_out.edges()[po + 1] - g.phi_out.edges()[po];
  return 0.5 * (Sqr(std::sin(t1)) - Sqr(std::sin(t0))) * dp;
}

double IncidentSolidAngle(const BrdfGrid& g, size_t ti, size_t pi) {
  const double t0 = g.theta_in.edges()[ti], t1 = g.theta_in.edges()[ti + 1];
  const double dp = g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi];
  return (std::cos(t0) - std::cos(t1)) * dp;
}

int IncidentBin(const BrdfGrid& g, const Vec3& w) {
  double th, ph;
  AnglesFromDirection(w, &th, &ph);
  const int t = g.theta_in.Find(th), p = g.phi_in.Find(ph);
  return (t < 0 || p < 0) ? -1 : t * static_cast<int>(g.phi_in.bins()) + p;
}

int OutgoingBin(const BrdfGrid& g, const Vec3& w) {
  double th, ph;
  AnglesFromDirection(w, &th, &ph);
  const int t = g.theta_out.Find(th), p = g.phi_out.Find(ph);
  return (t < 0 || p < 0) ? -1 : t * static_cast<int>(g.phi_out.bins()) + p;
}

bool AfterRound(const ThreadJob& job, RunClock& clock, uint64_t done, uint64_t budget, double error,
                VolumeRun* run) {
  const double el = clock.Elapsed();
  const uint64_t all_done = clock.photons_before + done;
  if (job.progress) {
    ThreadProgress p;
    p.photons_done = all_done;
    p.photons_budget = clock.photons_total;
    p.error = error;
    p.elapsed_s = el;
    const double rate = all_done > 0 ? el / static_cast<double>(all_done) : 0.0;
    p.eta_s = rate * static_cast<double>(clock.photons_total > all_done ? clock.photons_total - all_done : 0);
    if (job.accuracy.target_error > 0 && error > 0) {
      // error ~ 1/sqrt(photons): photons needed = done (error / target)^2.
      const double need = static_cast<double>(done) * Sqr(error / job.accuracy.target_error);
      p.eta_s = std::min(p.eta_s, std::max(0.0, (need - static_cast<double>(done)) * rate));
    }
    job.progress(p);
  }
  if (job.cancel && job.cancel->load()) {
    run->cancelled = true;
    return true;
  }
  if (done >= budget) return true;
  if (job.accuracy.target_error > 0 && error > 0 && error <= job.accuracy.target_error) {
    run->stopped_by_target = true;
    return true;
  }
  if (job.accuracy.time_budget_s > 0 && el >= job.accuracy.time_budget_s) {
    run->stopped_by_time = true;
    return true;
  }
  return false;
}

}  // namespace internal

// The channels C_j = sum_k W_jk f_k per cell (ThreadResult::Rgb).
ThreadResult::Rgb RgbChannels(const RgbBandWeights& w, SpectralMode mode, const ThreadResult& r) {
  ThreadResult::Rgb out;
  out.names = w.names;
  const size_t K = r.bands(), cells = r.surface.size();
  out.volume.assign(cells * 3, 0.0);
  out.volume_se.assign(cells * 3, 0.0);
  out.surface.assign(cells * 3, 0.0);
  for (size_t j = 0; j < 3; ++j) {
    double wsum = 0;
    for (size_t k = 0; k < K; ++k) wsum += w(j, k);
    for (size_t c = 0; c < cells; ++c) {
      double v = 0, e = 0;
      for (size_t k = 0; k < K; ++k) {
        const double wk = w(j, k), se = r.volume_se[c * K + k];
        v += wk * r.volume[c * K + k];
        e += mode == SpectralMode::kShared ? std::abs(wk) * se : wk * wk * se * se;
      }
      out.volume[c * 3 + j] = v;
      out.volume_se[c * 3 + j] = mode == SpectralMode::kShared ? e : std::sqrt(e);
      out.surface[c * 3 + j] = wsum * r.surface[c];  // the surface part is the same in every band
    }
  }
  // Fractions per inclination bin, channel-weighted like the table.
  auto combine = [&](double acc, double wk, double se) {
    return acc + (mode == SpectralMode::kShared ? std::abs(wk) * se : wk * wk * se * se);
  };
  auto finish = [&](double e) { return mode == SpectralMode::kShared ? e : std::sqrt(e); };
  for (size_t a = 0; a < static_cast<size_t>(r.alpha_bins) && !r.fractions.empty(); ++a) {
    for (size_t j = 0; j < 3; ++j) {
      FractionRow f;
      const FractionRow& f0 = r.fractions[a * K];
      f.alpha_lo_deg = f0.alpha_lo_deg;
      f.alpha_hi_deg = f0.alpha_hi_deg;
      f.photons = f0.photons;
      for (size_t k = 0; k < K; ++k) {
        const FractionRow& b = r.fractions[a * K + k];
        const double wk = w(j, k);
        f.reflected += wk * b.reflected;
        f.reflected_specular += wk * b.reflected_specular;
        f.transmitted += wk * b.transmitted;
        f.absorbed += wk * b.absorbed;
        f.absorbed_tallied += wk * b.absorbed_tallied;
        f.reflected_se = combine(f.reflected_se, wk, b.reflected_se);
        f.transmitted_se = combine(f.transmitted_se, wk, b.transmitted_se);
        f.absorbed_se = combine(f.absorbed_se, wk, b.absorbed_se);
        f.absorbed_tallied_se = combine(f.absorbed_tallied_se, wk, b.absorbed_tallied_se);
        f.reflected_specular_se = combine(f.reflected_specular_se, wk, b.reflected_specular_se);
      }
      f.reflected_se = finish(f.reflected_se);
      f.transmitted_se = finish(f.transmitted_se);
      f.absorbed_se = finish(f.absorbed_se);
      f.absorbed_tallied_se = finish(f.absorbed_tallied_se);
      f.reflected_specular_se = finish(f.reflected_specular_se);
      out.fractions.push_back(f);
    }
  }
  return out;
}

namespace {

// The hero weights of a kBeam / kShared job (ThreadJob::hero_weights, docs/thread.md "Hero
// selection"): a pilot run of the same job over every cell of the grid (whatever cells the job
// selects, so that a job restricted to some effects or cells gets the same weights and the same
// bits in its cells as the full job; same forced exits and roulette, uniform heroes, its own
// random streams) of min(hero_pilot, photons / 16) photons; e_k = its outgoing energy in band k as
// the error metric weights it (sum over the cells of f Omega_perp), pi_k = (1 - kHeroMix) / K +
// kHeroMix e_k / sum e. Empty (uniform) when the pilot would be below 256 photons or found no
// exit. Deterministic: a function of the job alone (any number of threads).
constexpr double kHeroMix = 0.75;
constexpr uint64_t kPilotTaskOffset = 1ull << 40;  // disjoint from every run's task ids

StatusOr<std::vector<double>> PilotHeroWeights(const ThreadJob& job) {
  const uint64_t n = std::min<uint64_t>(static_cast<uint64_t>(job.hero_pilot), job.accuracy.photons / 16);
  if (n < 256) return std::vector<double>{};
  ThreadJob pj = job;
  pj.accuracy = ThreadAccuracy{};
  pj.accuracy.photons = n;
  pj.progress = nullptr;
  pj.on_beam_round = nullptr;
  pj.beam_resume = nullptr;
  internal::RunClock clock;
  clock.photons_total = n;
  const std::vector<uint8_t> rows(job.grid.incident_bins(), 1), cells;  // every cell
  auto r = internal::RunBeam(pj, job.model, rows, cells, kPilotTaskOffset, clock, nullptr, nullptr);
  if (!r.ok()) return r.status();
  if (r->cancelled) return Cancelled("thread job cancelled");
  const BrdfGrid& g = job.grid;
  const size_t K = job.model.bands.size(), n_in = g.incident_bins(), n_out = g.outgoing_bins();
  std::vector<double> e(K, 0.0);
  for (size_t ib = 0; ib < n_in; ++ib)
    for (size_t to = 0; to < g.theta_out.bins(); ++to)
      for (size_t po = 0; po < g.phi_out.bins(); ++po) {
        const double proj = internal::ProjectedSolidAngle(g, to, po);
        const size_t c = ib * n_out + to * g.phi_out.bins() + po;
        for (size_t k = 0; k < K; ++k) e[k] += proj * r->value[c * K + k];
      }
  double sum = 0;
  for (double x : e) sum += x;
  if (!(sum > 0) || !std::isfinite(sum)) return std::vector<double>{};
  std::vector<double> pi(K);
  for (size_t k = 0; k < K; ++k)
    pi[k] = (1.0 - kHeroMix) / static_cast<double>(K) + kHeroMix * std::max(0.0, e[k]) / sum;
  return pi;
}

}  // namespace

StatusOr<ThreadResult> RunThreadJob(const ThreadJob& job) {
  WEFT_RETURN_IF_ERROR(job.Validate());
  internal::RunClock clock;
  ThreadResult res;
  res.grid = job.grid;
  const size_t K = job.model.bands.size();
  for (const ThreadBand& b : job.model.bands) res.wavelengths_nm.push_back(b.wavelength_nm);
  const size_t n_in = job.grid.incident_bins(), n_out = job.grid.outgoing_bins();

  // Selection (docs/effects.md): incident bins (rows) and cells.
  const ThreadEffects& fx = job.effects;
  const bool all_rows = fx.incident_directions.empty() && fx.pairs.empty();
  res.incident_selected.assign(n_in, all_rows ? 1 : 0);
  std::vector<uint8_t> full_row(n_in, all_rows ? 1 : 0);
  for (const Vec3& w : fx.incident_directions) {
    const int ib = internal::IncidentBin(job.grid, w);
    if (ib >= 0) res.incident_selected[static_cast<size_t>(ib)] = full_row[static_cast<size_t>(ib)] = 1;
  }
  std::vector<uint8_t> cells;  // empty: every cell of the selected rows
  if (!fx.pairs.empty()) {
    cells.assign(n_in * n_out, 0);
    for (size_t ib = 0; ib < n_in; ++ib)
      if (full_row[ib]) std::fill(cells.begin() + ib * n_out, cells.begin() + (ib + 1) * n_out, 1);
    for (const ThreadEffects::Pair& p : fx.pairs) {
      const int ib = internal::IncidentBin(job.grid, p.wi), ob = internal::OutgoingBin(job.grid, p.wo);
      if (ib < 0 || ob < 0) continue;
      res.incident_selected[static_cast<size_t>(ib)] = 1;
      cells[static_cast<size_t>(ib) * n_out + static_cast<size_t>(ob)] = 1;
    }
  }
  if (!fx.transmission) {  // rows with theta_in > 90 degrees (Validate: an edge at 90)
    for (size_t ti = 0; ti < job.grid.theta_in.bins(); ++ti) {
      if (job.grid.theta_in.edges()[ti] < 0.5 * kPi - 1e-12) continue;
      for (size_t pi = 0; pi < job.grid.phi_in.bins(); ++pi) {
        const size_t ib = ti * job.grid.phi_in.bins() + pi;
        res.incident_selected[ib] = 0;
        if (!cells.empty()) std::fill(cells.begin() + ib * n_out, cells.begin() + (ib + 1) * n_out, 0);
      }
    }
  }
  res.cell_selected.assign(n_in * n_out, 0);
  for (size_t c = 0; c < n_in * n_out; ++c)
    res.cell_selected[c] = cells.empty() ? res.incident_selected[c / n_out] : cells[c];

  // Surface part (deterministic: no photons).
  res.surface.assign(n_in * n_out, 0.0);
  if (job.effects.surface) res.surface = SurfaceTable(job.grid, job.model.surface, 2);
  for (size_t c = 0; c < n_in * n_out; ++c)
    if (!res.cell_selected[c]) res.surface[c] = 0.0;

  res.volume.assign(n_in * n_out * K, 0.0);
  res.volume_se.assign(res.volume.size(), 0.0);
  res.alpha_bins = static_cast<int>(job.grid.theta_out.bins());
  if (job.effects.volume != VolumeEffect::kNone) {
    // Checkpoint hooks (beam_resume, on_beam_round): kBeam over all bands at once only.
    const bool hooks = job.spectral == SpectralMode::kShared || K == 1;
    std::optional<ThreadJob> piloted;  // the job with the pilot's hero weights
    auto run_part = [&](const ThreadModel& m, uint64_t task_offset) {
      return job.estimator == Estimator::kBeam
                 ? internal::RunBeam(piloted ? *piloted : job, m, res.incident_selected, cells, task_offset, clock,
                                     hooks ? job.beam_resume : nullptr, hooks ? &job.on_beam_round : nullptr)
                 : internal::RunVsf(job, m, res.incident_selected, cells, task_offset, clock);
    };
    std::vector<std::pair<size_t, internal::VolumeRun>> parts;  // (first band, run)
    if (job.spectral == SpectralMode::kShared || K == 1) {
      clock.photons_total = job.accuracy.photons;
      if (job.estimator == Estimator::kBeam && K > 1 && job.hero_weights.empty()) {
        auto pi = PilotHeroWeights(job);
        if (!pi.ok()) return pi.status();
        if (!pi->empty()) {
          piloted = job;
          piloted->hero_weights = std::move(pi).value();
        }
      }
      if (job.estimator == Estimator::kBeam && K > 1)
        res.hero_weights = piloted ? piloted->hero_weights : job.hero_weights;
      auto r = run_part(job.model, 0);
      if (!r.ok()) return r.status();
      parts.emplace_back(0, std::move(r).value());
    } else {
      clock.photons_total = job.accuracy.photons * K;
      for (size_t b = 0; b < K; ++b) {
        ThreadModel m = job.model;
        m.bands = {job.model.bands[b]};
        auto r = run_part(m, (b + 1) * 1'000'000ull);  // disjoint task ids per band
        if (!r.ok()) return r.status();
        clock.photons_before += r->photons;
        parts.emplace_back(b, std::move(r).value());
        if (parts.back().second.cancelled) break;
      }
    }
    res.fractions.assign(res.alpha_bins * K, FractionRow{});  // both estimators
    const size_t n_cross2 = 4 * static_cast<size_t>(res.alpha_bins) * res.alpha_bins;
    if (job.estimator == Estimator::kBeam) {
      res.cross_section.assign(n_cross2 * K, 0.0);
      res.cross_section_se.assign(n_cross2 * K, 0.0);
    }
    for (auto& [b0, run] : parts) {
      const size_t Kp = run.value.size() / (n_in * n_out);
      for (size_t c = 0; c < n_in * n_out; ++c)
        for (size_t k = 0; k < Kp; ++k) {
          res.volume[c * K + b0 + k] = run.value[c * Kp + k];
          res.volume_se[c * K + b0 + k] = run.se[c * Kp + k];
        }
      for (size_t a = 0; a < static_cast<size_t>(res.alpha_bins) && !run.fractions.empty(); ++a)
        for (size_t k = 0; k < Kp; ++k) res.fractions[a * K + b0 + k] = run.fractions[a * Kp + k];
      for (size_t c = 0; c < n_cross2 && !run.cross.empty(); ++c)
        for (size_t k = 0; k < Kp; ++k) {
          res.cross_section[c * K + b0 + k] = run.cross[c * Kp + k];
          res.cross_section_se[c * K + b0 + k] = run.cross_se[c * Kp + k];
        }
      res.counters.Add(run.counters);
      if (!run.cell_tallies.empty()) {
        res.cell_tallies.resize(run.cell_tallies.size(), 0);
        for (size_t c = 0; c < run.cell_tallies.size(); ++c) res.cell_tallies[c] += run.cell_tallies[c];
      }
      res.photons_launched += run.photons;
      res.stopped_by_target = res.stopped_by_target || run.stopped_by_target;
      res.stopped_by_time = res.stopped_by_time || run.stopped_by_time;
      if (run.cancelled) return Cancelled("thread job cancelled");
    }
  }
  if (fx.rgb) res.rgb = RgbChannels(*fx.rgb, job.spectral, res);
  res.volume_error = EnergyWeightedError(job.grid, K, res.volume, res.volume_se, nullptr);
  res.total_error = EnergyWeightedError(job.grid, K, res.volume, res.volume_se, &res.surface);
  res.seconds = clock.Elapsed();
  return res;
}

}  // namespace weft::thread
