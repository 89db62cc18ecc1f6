#include "core/medium/medium.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <thread>

#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft {
namespace {

std::atomic<long long> g_mie_calls{0};

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string AtBand(double v, double wl) { return Num(v) + " at " + Num(wl) + " nm"; }

// One node of the size quadrature: its radius, its share of the particles, and its Mie solution
// (the series coefficients are kept so that the phase tabulation evaluates new angles without
// solving the sphere again).
struct NodeOptics {
  double r = 0, w = 0, x = 0;
  double c_sca = 0, c_abs = 0, g = 0;  // um^2, um^2, 1
  std::shared_ptr<const mie::MieCoefficients> coef;
};

class MieCounter {
 public:
  explicit MieCounter(MediumStats* stats) : stats_(stats) {}
  void CountSolve() {
    ++stats_->mie_calls;
    g_mie_calls.fetch_add(1, std::memory_order_relaxed);
  }
  void CountAngles(long long n) { stats_->mie_angles += n; }

 private:
  MediumStats* stats_;
};

// The efficiencies of one population at one band over its size distribution.
// Log-normal: the trapezoid rule in t = ln r (where the weight is a Gaussian) on
// [mu - 6 s, t_max], t_max found at the base spacing s / 4 by walking up from the median until a
// node's share of the extinction falls below 1e-8 (at least 6 s above; the C ~ r^2 ... r^6
// weighting moves the extinction-weighted distribution up by 2 ... 6 s^2). Then the spacing is
// halved (reusing every node) until C_sca, C_abs and C_sca g change by less than `rel_tol`
// between levels: sharp Mie resonances (high index, e.g. TiO2) need ~100 nodes per s.
struct SizeQuadrature {
  std::vector<NodeOptics> nodes;  // the finest level, ordered by radius; weights sum to 1
  size_t phase_stride = 1;        // every phase_stride-th node suffices for the phase function
};

StatusOr<SizeQuadrature> SolveSizes(const ParticlePopulation& p, std::complex<double> m, double n_host,
                                    double wl_nm, double rel_tol, double phase_tol,
                                    const std::string& field, MieCounter* counter) {
  const double k0 = kTwoPi * n_host / (wl_nm * 1e-3);  // x = k0 r, r in um
  auto solve = [&](double r, double w, NodeOptics* out) -> Status {
    const double x = k0 * r;
    Status valid = mie::ValidateMieInput(m, x);
    if (!valid.ok()) {
      return InvalidArgument(field, "the Mie problem at " + Num(wl_nm) + " nm (m = " + Num(m.real()) +
                                        (m.imag() >= 0 ? "+" : "") + Num(m.imag()) + "i, x = " + Num(x) +
                                        ") is out of range: " + valid.message());
    }
    auto res = mie::ComputeCoefficients(m, x);
    counter->CountSolve();
    if (!res.ok()) return InvalidArgument(field, "Mie at " + Num(wl_nm) + " nm: " + res.status().message());
    const double area = kPi * r * r;
    const mie::MieResult q = res->result;
    *out = {r, w, x, q.qsca * area, q.qabs * area, q.g,
            std::make_shared<const mie::MieCoefficients>(std::move(*res))};
    return Status::Ok();
  };

  SizeQuadrature quad;
  if (p.size.kind == ParticleSize::Kind::kMonodisperse) {
    NodeOptics n;
    WEFT_RETURN_IF_ERROR(solve(p.size.radius_um, 1.0, &n));
    quad.nodes.push_back(std::move(n));
    return quad;
  }
  const double s = std::log(p.size.sigma_g), mu = std::log(p.size.median_radius_um);
  const double x_limit = 2e4 * (1 - 1e-12);
  auto weight = [s](double t) { return std::exp(-0.5 * Sqr(t / s)); };
  // Base level and range.
  const double h0 = s / 4;
  const int j_lo = -24;
  std::vector<NodeOptics> level;  // ordered by t
  double ext_sum = 0;
  for (int j = j_lo;; ++j) {
    const double t = j * h0;
    if (k0 * std::exp(mu + t) > x_limit) {
      // The Mie domain ends here: accept only if the geometric-optics tail (C ~ r^2) is negligible.
      const double tail = 0.5 * std::erfc((t - 2 * s * s) / (s * std::sqrt(2.0)));
      if (tail > 1e-7) {
        return InvalidArgument(field + ".log_normal", "sizes up to x = 2e4 (the Mie range) miss " + Num(tail) +
                                                          " of the extinction at " + Num(wl_nm) +
                                                          " nm: the distribution is too wide or too large");
      }
      break;
    }
    NodeOptics n;
    WEFT_RETURN_IF_ERROR(solve(std::exp(mu + t), weight(t), &n));
    const double ext = n.w * (n.c_sca + n.c_abs);
    ext_sum += ext;
    level.push_back(std::move(n));
    if (j >= 24 && ext <= 1e-8 * ext_sum) break;
    if (j > 4000) return Internal("log-normal range search did not end");
  }
  const double t0 = j_lo * h0;
  // Trapezoid sums (the end nodes carry ~exp(-18) of the peak weight: equal weights are fine).
  auto sums = [](const std::vector<NodeOptics>& v, double h, double out[4]) {
    out[0] = out[1] = out[2] = out[3] = 0;
    for (const auto& n : v) {
      out[0] += h * n.w;
      out[1] += h * n.w * n.c_sca;
      out[2] += h * n.w * n.c_abs;
      out[3] += h * n.w * n.c_sca * n.g;
    }
  };
  // The phase function needs less: its C_sca-weighted average at probe angles (forward peak
  // included) is tracked per level, and the first level where it changes by less than phase_tol
  // (relative, floored at 1 % of isotropic) is the one the tabulation uses.
  std::vector<double> probes;
  for (int i = 0; i <= 16; ++i) probes.push_back(std::cos(kPi * i / 16));
  for (double th : {0.003, 0.01, 0.03, 0.1}) probes.push_back(std::cos(th));
  auto probe_phase = [&](const std::vector<NodeOptics>& v, size_t stride, std::vector<double>* out) {
    out->assign(probes.size(), 0.0);
    double c = 0;
    for (size_t i = 0; i < v.size(); i += stride) {
      const double w = v[i].w * v[i].c_sca;
      if (w == 0) continue;
      c += w;
      v[i].coef->AddPhase(probes.data(), probes.size(), w, out->data());
    }
    if (c > 0) {
      for (double& x : *out) x /= c;
    }
  };
  std::vector<double> p_prev, p_cur;
  probe_phase(level, 1, &p_prev);
  int phase_level = -1;

  double h = h0, prev[4], cur[4];
  sums(level, h, prev);
  constexpr int kMaxLevel = 10;
  int lev = 1;
  for (;; ++lev) {
    if (lev > kMaxLevel) {
      return ResourceExhausted(field + ".log_normal: the size average at " + Num(wl_nm) +
                               " nm did not converge to " + Num(rel_tol) + " in " + std::to_string(kMaxLevel) +
                               " halvings");
    }
    // Insert the midpoints.
    std::vector<NodeOptics> next;
    next.reserve(2 * level.size());
    for (size_t i = 0; i < level.size(); ++i) {
      if (i > 0) {
        const double t = t0 + (2.0 * static_cast<double>(i) - 1.0) * (h / 2);
        NodeOptics n;
        WEFT_RETURN_IF_ERROR(solve(std::exp(mu + t), weight(t), &n));
        next.push_back(std::move(n));
      }
      next.push_back(std::move(level[i]));
    }
    level.swap(next);
    h /= 2;
    sums(level, h, cur);
    auto rel = [](double a, double b) { return b == 0 ? std::fabs(a) : std::fabs(a - b) / std::fabs(b); };
    const bool converged = rel(prev[1], cur[1]) <= rel_tol && (cur[2] == 0 || rel(prev[2], cur[2]) <= rel_tol) &&
                           (cur[1] == 0 || std::fabs(prev[3] / prev[1] - cur[3] / cur[1]) <= rel_tol);
    std::copy(cur, cur + 4, prev);
    if (phase_level < 0) {
      probe_phase(level, 1, &p_cur);
      double worst = 0;
      for (size_t j = 0; j < probes.size(); ++j) {
        worst = std::max(worst, std::fabs(p_cur[j] - p_prev[j]) / std::max(p_cur[j], 0.01 / kFourPi));
      }
      if (worst <= phase_tol && lev >= 2) phase_level = lev;
      p_prev.swap(p_cur);
    }
    if (converged && phase_level >= 0 && lev >= 2) break;
  }
  // Normalised weights w_j h / sum(w h).
  for (auto& n : level) n.w = n.w * h / cur[0];
  quad.phase_stride = size_t{1} << (lev - phase_level);
  quad.nodes = std::move(level);
  return quad;
}

Status CheckSpectrumValue(double v, double wl, const std::string& field, bool strictly_positive) {
  if (!std::isfinite(v) || (strictly_positive ? !(v > 0) : v < 0)) {
    return InvalidArgument(field, std::string("must be ") + (strictly_positive ? "> 0" : ">= 0") +
                                      " at every band, got " + AtBand(v, wl));
  }
  return Status::Ok();
}

}  // namespace

double MeanRadiusCubed(const ParticleSize& size) {
  if (size.kind == ParticleSize::Kind::kMonodisperse) return size.radius_um * size.radius_um * size.radius_um;
  const double s = std::log(size.sigma_g);
  return std::pow(size.median_radius_um, 3) * std::exp(4.5 * s * s);
}

double NumberDensityFromVolumeFraction(const ParticleSize& size, double volume_fraction) {
  return volume_fraction / (4.0 / 3.0 * kPi * MeanRadiusCubed(size));
}

long long TotalMieCalls() { return g_mie_calls.load(std::memory_order_relaxed); }

double BandOptics::MeanFreePath() const {
  return sigma_t > 0 ? 1.0 / sigma_t : std::numeric_limits<double>::infinity();
}

std::string BandOptics::ToString() const {
  return "BandOptics(" + Num(wavelength_nm) + " nm, sigma_s=" + Num(sigma_s) + "/um, sigma_a=" +
         Num(sigma_a) + "/um, sigma_t=" + Num(sigma_t) + "/um, albedo=" + Num(albedo) + ", g=" + Num(g) +
         ", phase=" + (phase ? phase->ToString() : "null") + ")";
}

std::string MediumStats::ToString() const {
  return "MediumStats(mie_calls=" + std::to_string(mie_calls) + ", mie_angles=" + std::to_string(mie_angles) +
         ", phase_tables=" + std::to_string(phase_tables) + ")";
}

Status ValidateMedium(const MediumDescription& medium, const std::string& field) {
  if (!std::isfinite(medium.host_index) || medium.host_index < 1.0 || medium.host_index > 4.0) {
    return InvalidArgument(field + ".host_index", "must be in [1, 4], got " + Num(medium.host_index));
  }
  if (medium.direct && !medium.particles.empty()) {
    return InvalidArgument(field + ".direct", "a direct medium cannot also have particles (got " +
                                                  std::to_string(medium.particles.size()) + ")");
  }
  for (size_t i = 0; i < medium.particles.size(); ++i) {
    const ParticlePopulation& p = medium.particles[i];
    const std::string f = field + ".particles[" + std::to_string(i) + "]";
    const ParticleSize& s = p.size;
    if (s.kind == ParticleSize::Kind::kMonodisperse) {
      if (!std::isfinite(s.radius_um) || !(s.radius_um > 0)) {
        return InvalidArgument(f + ".radius_um", "must be > 0, got " + Num(s.radius_um));
      }
    } else {
      if (!std::isfinite(s.median_radius_um) || !(s.median_radius_um > 0)) {
        return InvalidArgument(f + ".log_normal.median_radius_um", "must be > 0, got " + Num(s.median_radius_um));
      }
      if (!std::isfinite(s.sigma_g) || !(s.sigma_g > 1.0) || s.sigma_g > 4.0) {
        return InvalidArgument(f + ".log_normal.sigma_g",
                               "must be in (1, 4] (1 is monodisperse: use radius_um), got " + Num(s.sigma_g));
      }
    }
    const Concentration& c = p.concentration;
    if (c.kind == Concentration::Kind::kNumberDensity) {
      if (!std::isfinite(c.value) || !(c.value > 0)) {
        return InvalidArgument(f + ".number_density_per_um3", "must be > 0, got " + Num(c.value));
      }
    } else if (!std::isfinite(c.value) || !(c.value > 0) || c.value > 0.74) {
      return InvalidArgument(f + ".volume_fraction", "must be in (0, 0.74], got " + Num(c.value));
    }
  }
  return Status::Ok();
}

// One band: everything ComputeMediumOptics reports for grid[b]. Reentrant; `stats` is the caller's.
static StatusOr<BandOptics> ComputeBand(const MediumDescription& medium, const SpectralGrid& grid,
                                        size_t b, const MediumComputeOptions& options,
                                        MediumStats* stats) {
  const std::string& field = options.field;
  MieCounter counter(stats);
  const double nh = medium.host_index;
  const double wl = grid[b];
  BandOptics band;
  band.band_index = b;
  band.wavelength_nm = wl;
  const double mua_host = medium.host_absorption_per_um(wl);
  WEFT_RETURN_IF_ERROR(CheckSpectrumValue(mua_host, wl, field + ".host_absorption_per_um", false));

  if (medium.direct) {
    const DirectOptics& d = *medium.direct;
    const double ss = d.sigma_s_per_um(wl), sa = d.sigma_a_per_um(wl), g = d.g(wl);
    WEFT_RETURN_IF_ERROR(CheckSpectrumValue(ss, wl, field + ".direct.sigma_s_per_um", false));
    WEFT_RETURN_IF_ERROR(CheckSpectrumValue(sa, wl, field + ".direct.sigma_a_per_um", false));
    if (!std::isfinite(g) || !(g > -1.0 && g < 1.0)) {
      return InvalidArgument(field + ".direct.g", "must be in (-1, 1) at every band, got " + AtBand(g, wl));
    }
    band.sigma_s = ss;
    band.sigma_a = sa + mua_host;
    band.phase = std::make_shared<HenyeyGreensteinPhase>(g);
  } else {
    band.sigma_a = mua_host;
    std::vector<TabulatedPhase> tables;
    std::vector<double> table_weights;
    for (size_t i = 0; i < medium.particles.size(); ++i) {
      const ParticlePopulation& p = medium.particles[i];
      const std::string f = field + ".particles[" + std::to_string(i) + "]";
      const double np = p.n(wl), kp = p.k(wl);
      WEFT_RETURN_IF_ERROR(CheckSpectrumValue(np, wl, f + ".n", true));
      WEFT_RETURN_IF_ERROR(CheckSpectrumValue(kp, wl, f + ".k", false));
      const std::complex<double> m(np / nh, kp / nh);
      auto quad = SolveSizes(p, m, nh, wl, options.lognormal_rel_tolerance,
                             options.tabulation.tolerance, f, &counter);
      if (!quad.ok()) return quad.status();
      const std::vector<NodeOptics>* nodes = &quad->nodes;
      double c_sca = 0, c_abs = 0, g_num = 0, x_num = 0;
      for (const auto& n : *nodes) {
        c_sca += n.w * n.c_sca;
        c_abs += n.w * n.c_abs;
        g_num += n.w * n.c_sca * n.g;
        x_num += n.w * n.c_sca * n.x;
      }
      const double number = p.concentration.kind == Concentration::Kind::kNumberDensity
                                ? p.concentration.value
                                : NumberDensityFromVolumeFraction(p.size, p.concentration.value);
      PopulationBand pb;
      pb.number_density_per_um3 = number;
      pb.relative_index = m;
      pb.size_parameter = kTwoPi * nh *
                          (p.size.kind == ParticleSize::Kind::kMonodisperse ? p.size.radius_um
                                                                             : p.size.median_radius_um) /
                          (wl * 1e-3);
      pb.sigma_s = number * c_sca;
      pb.sigma_a = number * c_abs;
      pb.g = c_sca > 0 ? g_num / c_sca : 0.0;
      band.sigma_s += pb.sigma_s;
      band.sigma_a += pb.sigma_a;
      band.populations.push_back(pb);
      if (!(pb.sigma_s > 0)) continue;  // m = 1: no scattering, no phase function

      // The size-averaged Mie phase function, weighted by each node's C_sca, on the nodes of the
      // level where it converged.
      std::vector<const mie::MieCoefficients*> scat;
      std::vector<double> scat_weights;
      double c_sca_phase = 0;
      for (size_t j = 0; j < nodes->size(); j += quad->phase_stride) {
        const NodeOptics& n = (*nodes)[j];
        if (n.w * n.c_sca > 1e-9 * c_sca) {
          scat.push_back(n.coef.get());
          scat_weights.push_back(n.w * n.c_sca);
          c_sca_phase += n.w * n.c_sca;
        }
      }
      for (double& w : scat_weights) w /= c_sca_phase;
      auto source = [&](const std::vector<double>& mus, std::vector<double>* values) -> Status {
        values->assign(mus.size(), 0.0);
        counter.CountAngles(static_cast<long long>(scat.size() * mus.size()));
        mie::AddPhaseMixture(scat, scat_weights, mus.data(), mus.size(), values->data());
        return Status::Ok();
      };
      TabulationOptions topt = options.tabulation;
      // Resolve the lobes (angular spacing ~ pi / x) from the start, at the scattering-weighted
      // mean x (size averaging smooths the lobes of the other sizes; refinement adds the rest).
      const double x_eff = x_num / c_sca;
      topt.initial_intervals = std::max(topt.initial_intervals,
                                        static_cast<int>(std::min(8.0 * x_eff, topt.max_nodes / 4.0)));
      auto table = TabulatedPhase::FromFunction(source, topt);
      if (!table.ok()) {
        return Status(table.status().code(),
                      f + ": phase function at " + Num(wl) + " nm: " + table.status().message());
      }
      ++stats->phase_tables;
      tables.push_back(std::move(*table));
      table_weights.push_back(pb.sigma_s);
    }
    if (tables.size() == 1) {
      band.phase = std::make_shared<TabulatedPhase>(std::move(tables[0]));
    } else if (tables.size() > 1) {
      std::vector<const TabulatedPhase*> ptrs;
      for (const auto& t : tables) ptrs.push_back(&t);
      auto mixed = TabulatedPhase::Mix(ptrs, table_weights);
      if (!mixed.ok()) return mixed.status();
      band.phase = std::make_shared<TabulatedPhase>(std::move(*mixed));
    } else {
      band.phase = std::make_shared<IsotropicPhase>();
    }
  }
  band.sigma_t = band.sigma_s + band.sigma_a;
  band.albedo = band.sigma_t > 0 ? band.sigma_s / band.sigma_t : 0.0;
  band.g = band.sigma_s > 0 ? band.phase->MeanCosine() : 0.0;
  return band;
}

StatusOr<MediumOptics> ComputeMediumOptics(const MediumDescription& medium, const SpectralGrid& grid,
                                           const MediumComputeOptions& options) {
  const std::string& field = options.field;
  WEFT_RETURN_IF_ERROR(ValidateMedium(medium, field));
  if (options.threads < 1 || options.threads > 256) {
    return InvalidArgument("threads", "must be in [1, 256], got " + std::to_string(options.threads));
  }
  if (!(options.lognormal_rel_tolerance >= 1e-10 && options.lognormal_rel_tolerance <= 1e-2)) {
    return InvalidArgument("lognormal_rel_tolerance",
                           "must be in [1e-10, 1e-2], got " + Num(options.lognormal_rel_tolerance));
  }
  std::vector<size_t> bands = options.bands;
  if (bands.empty()) {
    for (size_t b = 0; b < grid.size(); ++b) bands.push_back(b);
  }
  {
    std::vector<char> seen(grid.size(), 0);
    for (size_t b : bands) {
      if (b >= grid.size()) {
        return InvalidArgument("bands", "index " + std::to_string(b) + " is outside the grid of " +
                                            std::to_string(grid.size()) + " bands");
      }
      if (seen[b]) return InvalidArgument("bands", "index " + std::to_string(b) + " is listed twice");
      seen[b] = 1;
    }
  }

  MediumOptics out;
  out.grid = grid;
  // Bands are independent: workers take the next band index from a shared counter and write only
  // their own slot, so the result (and the first error, in band order) does not depend on the
  // number of threads.
  std::vector<std::optional<StatusOr<BandOptics>>> results(bands.size());
  std::vector<MediumStats> stats(bands.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next.fetch_add(1); i < bands.size(); i = next.fetch_add(1)) {
      results[i].emplace(ComputeBand(medium, grid, bands[i], options, &stats[i]));
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(bands.size())));
  if (threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  for (size_t i = 0; i < bands.size(); ++i) {
    if (!results[i]->ok()) return results[i]->status();
    out.bands.push_back(std::move(**results[i]));
    out.stats.mie_calls += stats[i].mie_calls;
    out.stats.mie_angles += stats[i].mie_angles;
    out.stats.phase_tables += stats[i].phase_tables;
  }
  return out;
}

}  // namespace weft
