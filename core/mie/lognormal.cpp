// Log-normal polydisperse Mie averages by trapezoid-with-doubling in ln r (see lognormal.h).
#include "core/mie/lognormal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft::mie {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Per-node integrand values (without the Gaussian weight and the step).
struct Sums {
  double cext = 0, csca = 0, cabs = 0, cback = 0, csca_g = 0;
  std::vector<double> csca_p;
  explicit Sums(size_t n_mu) : csca_p(n_mu, 0.0) {}
  void Add(const Sums& o) {
    cext += o.cext;
    csca += o.csca;
    cabs += o.cabs;
    cback += o.cback;
    csca_g += o.csca_g;
    for (size_t i = 0; i < csca_p.size(); ++i) csca_p[i] += o.csca_p[i];
  }
};

// Adds weight * (cross-sections at radius r) to `s`.
Status AddNode(std::complex<double> m, double k_host, double r, double weight,
               const std::vector<double>& mus, Sums* s) {
  // Nodes are placed in t = ln r up to a top clipped at x = 2e4; exp and the node arithmetic can
  // round the end node an ulp or two above it, which is not a real excursion: keep it in range.
  double x = k_host * r;
  if (x > 2e4 && x < 2e4 * (1 + 1e-12)) x = 2e4;
  auto c = ComputeCoefficients(m, x);
  if (!c.ok()) return c.status();
  const double area = kPi * r * r * weight;
  const MieResult& q = c->result;
  s->cext += q.qext * area;
  s->csca += q.qsca * area;
  s->cabs += q.qabs * area;
  s->cback += q.qback * area;
  s->csca_g += q.qsca * q.g * area;
  c->AddPhase(mus.data(), mus.size(), q.qsca * area, s->csca_p.data());
  return Status::Ok();
}

// |a - b| relative to `scale` (0 when both are 0).
double RelChange(double a, double b, double scale) {
  if (a == b) return 0;
  return std::fabs(a - b) / std::max(std::fabs(scale), 1e-300);
}

}  // namespace

double LogNormal::Pdf(double r_um) const {
  if (!(r_um > 0) || !(geometric_sd > 1)) return 0;
  const double s = std::log(geometric_sd);
  const double t = std::log(r_um / median_radius_um) / s;
  return std::exp(-0.5 * t * t) / (r_um * s * std::sqrt(kTwoPi));
}

std::string LogNormal::ToString() const {
  return "LogNormal{median_radius_um=" + Num(median_radius_um) + ", geometric_sd=" + Num(geometric_sd) + "}";
}

std::string PolydisperseResult::ToString() const {
  return "PolydisperseResult{cext_um2=" + Num(cext_um2) + ", csca_um2=" + Num(csca_um2) +
         ", cabs_um2=" + Num(cabs_um2) + ", cback_um2=" + Num(cback_um2) + ", g=" + Num(g) +
         ", level=" + std::to_string(level) + ", evaluations=" + std::to_string(evaluations) +
         ", estimated_rel_error=" + Num(estimated_rel_error) +
         ", estimated_phase_error=" + Num(estimated_phase_error) + ", r=[" + Num(r_min_um) + ", " +
         Num(r_max_um) + "] um}";
}

StatusOr<PolydisperseResult> ComputeLogNormal(const LogNormal& dist, std::complex<double> m,
                                              double wavelength_nm, double n_host,
                                              const std::vector<double>& mus,
                                              const PolydisperseOptions& options) {
  // Validate where the input enters.
  if (!std::isfinite(dist.median_radius_um) || !(dist.median_radius_um > 0)) {
    return InvalidArgument("dist.median_radius_um", "must be finite and > 0, got " + Num(dist.median_radius_um));
  }
  if (!std::isfinite(dist.geometric_sd) || !(dist.geometric_sd >= 1)) {
    return InvalidArgument("dist.geometric_sd", "must be finite and >= 1, got " + Num(dist.geometric_sd));
  }
  if (!std::isfinite(wavelength_nm) || !(wavelength_nm > 0)) {
    return InvalidArgument("wavelength_nm", "must be finite and > 0, got " + Num(wavelength_nm));
  }
  if (!std::isfinite(n_host) || !(n_host > 0)) {
    return InvalidArgument("n_host", "must be finite and > 0, got " + Num(n_host));
  }
  for (size_t i = 0; i < mus.size(); ++i) {
    if (!(mus[i] >= -1 && mus[i] <= 1)) {
      return InvalidArgument("mus[" + std::to_string(i) + "]", "must be in [-1, 1], got " + Num(mus[i]));
    }
  }
  if (!(options.rel_tolerance > 0 && options.rel_tolerance <= 0.1)) {
    return InvalidArgument("options.rel_tolerance", "must be in (0, 0.1], got " + Num(options.rel_tolerance));
  }
  if (!(options.phase_tolerance > 0 && options.phase_tolerance <= 0.1)) {
    return InvalidArgument("options.phase_tolerance", "must be in (0, 0.1], got " + Num(options.phase_tolerance));
  }
  if (options.min_level < 0 || options.max_level > 20 || options.min_level > options.max_level) {
    return InvalidArgument("options.max_level", "need 0 <= min_level <= max_level <= 20");
  }
  if (!(options.tail_sigmas >= 4 && options.tail_sigmas <= 12)) {
    return InvalidArgument("options.tail_sigmas", "must be in [4, 12], got " + Num(options.tail_sigmas));
  }
  // A non-scattering particle (m = 1): zero cross-sections, the shape of the m -> 1 limit.
  const bool no_particle = (m == std::complex<double>(1.0, 0.0));
  const std::complex<double> m_eval = no_particle ? std::complex<double>(1.0 + 1e-8, 0.0) : m;
  WEFT_RETURN_IF_ERROR(ValidateMieInput(m_eval, 1.0));  // index checks; x is checked per node

  const double k_host = kTwoPi * n_host / (wavelength_nm * 1e-3);  // 1/um
  const size_t n_mu = mus.size();
  PolydisperseResult out;
  out.phase.assign(n_mu, 0.0);

  auto finish = [&](const Sums& s, double scale) {
    out.cext_um2 = s.cext * scale;
    out.csca_um2 = s.csca * scale;
    out.cabs_um2 = s.cabs * scale;
    out.cback_um2 = s.cback * scale;
    out.g = s.csca > 0 ? s.csca_g / s.csca : 0;
    for (size_t i = 0; i < n_mu; ++i) out.phase[i] = s.csca > 0 ? s.csca_p[i] / s.csca : 1.0 / kFourPi;
    if (no_particle) out.cext_um2 = out.csca_um2 = out.cabs_um2 = out.cback_um2 = 0;
  };

  const double t_med = std::log(dist.median_radius_um);
  const double s = std::log(dist.geometric_sd);
  if (s == 0) {  // monodisperse
    Sums sums(n_mu);
    WEFT_RETURN_IF_ERROR(AddNode(m_eval, k_host, dist.median_radius_um, 1.0, mus, &sums));
    finish(sums, 1.0);
    out.evaluations = 1;
    out.r_min_um = out.r_max_um = dist.median_radius_um;
    return out;
  }

  // Integration range in t = ln r, clipped to the Mie domain.
  double t_lo = t_med - options.tail_sigmas * s;
  double t_hi = t_med + options.tail_sigmas * s + 6 * s * s;
  const double t_x_min = std::log(1e-6 / k_host), t_x_max = std::log(2e4 / k_host);
  t_lo = std::max(t_lo, t_x_min);
  if (t_hi > t_x_max) {
    // Dropped geometric tail: fraction of <r^2> beyond t_x_max (r^2 n(r) is a Gaussian in t
    // centred at t_med + 2 s^2).
    const double z = (t_x_max - (t_med + 2 * s * s)) / s;
    const double dropped = 0.5 * std::erfc(z / std::sqrt(2.0));
    if (dropped > 1e-3 * options.rel_tolerance) {
      return InvalidArgument("dist", "the distribution reaches size parameters above 2e4 (radius " +
                                         Num(std::exp(t_x_max)) + " um at this wavelength); " +
                                         "a fraction " + Num(dropped) + " of the cross-section would be lost");
    }
    t_hi = t_x_max;
  }
  if (!(t_hi > t_lo)) {
    return InvalidArgument("dist.median_radius_um", "the distribution lies outside 1e-6 <= x <= 2e4");
  }
  out.r_min_um = std::exp(t_lo);
  out.r_max_um = std::exp(t_hi);

  const double norm = 1.0 / (s * std::sqrt(kTwoPi));
  auto gauss = [&](double t) {
    const double u = (t - t_med) / s;
    return norm * std::exp(-0.5 * u * u);
  };
  const double span = t_hi - t_lo;
  // Level 0: 8 intervals, nodes t_lo + j h, j = 0..8.
  int intervals = 8;
  Sums total(n_mu);
  for (int j = 0; j <= intervals; ++j) {
    const double t = t_lo + span * j / intervals;
    const double w = (j == 0 || j == intervals ? 0.5 : 1.0) * gauss(t);
    WEFT_RETURN_IF_ERROR(AddNode(m_eval, k_host, std::exp(t), w, mus, &total));
    ++out.evaluations;
  }
  PolydisperseResult prev;
  bool have_prev = false;
  for (int level = 0;; ++level) {
    finish(total, span / intervals);
    out.level = level;
    if (have_prev) {
      // Changes in units of each output's tolerance: <= 1 everywhere means converged.
      double change = 0;
      change = std::max(change, RelChange(out.cext_um2, prev.cext_um2, out.cext_um2));
      change = std::max(change, RelChange(out.csca_um2, prev.csca_um2, out.csca_um2));
      change = std::max(change, RelChange(out.cabs_um2, prev.cabs_um2, out.cext_um2));
      change = std::max(change, RelChange(out.g, prev.g, 1.0));
      double phase_change = RelChange(out.cback_um2, prev.cback_um2, out.cback_um2);
      for (size_t i = 0; i < n_mu; ++i) {
        phase_change = std::max(phase_change, RelChange(out.phase[i], prev.phase[i],
                                                        std::max(out.phase[i], 1.0 / kFourPi)));
      }
      out.estimated_rel_error = change;
      out.estimated_phase_error = phase_change;
      if (level >= options.min_level && change <= options.rel_tolerance &&
          phase_change <= options.phase_tolerance) {
        return out;
      }
    }
    if (level == options.max_level) {
      return ResourceExhausted("lognormal quadrature did not converge to " + Num(options.rel_tolerance) +
                               " by level " + std::to_string(level) + " (" + out.ToString() + ")");
    }
    prev = out;
    have_prev = true;
    // Double: add the midpoints of the current intervals.
    for (int j = 0; j < intervals; ++j) {
      const double t = t_lo + span * (2 * j + 1) / (2.0 * intervals);
      WEFT_RETURN_IF_ERROR(AddNode(m_eval, k_host, std::exp(t), gauss(t), mus, &total));
      ++out.evaluations;
    }
    intervals *= 2;
  }
}

}  // namespace weft::mie
