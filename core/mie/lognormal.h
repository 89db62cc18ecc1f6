// Polydisperse Mie scattering: a log-normal number distribution of sphere radii.
//
// Distribution: ln r is normal with mean ln r_g (r_g = median radius) and standard deviation
// s = ln sigma_g (sigma_g = geometric standard deviation, >= 1; sigma_g = 1 is monodisperse).
// Number density per unit radius: n(r) = exp(-(ln r - ln r_g)^2 / (2 s^2)) / (r s sqrt(2 pi)).
//
// Outputs are number-weighted means over the distribution, per particle:
//   <C> = integral C(r) n(r) dr, C = Q(m, x(r)) pi r^2 in um^2, x(r) = 2 pi n_host r / lambda;
//   g and the phase function are weighted by the scattering cross-section:
//   g = <C_sca g> / <C_sca>,  p(mu) = <C_sca p(mu)> / <C_sca>  (still normalised over 4 pi sr),
// which is what a medium of these particles at number density N does: mu_s = N <C_sca>.
//
// Quadrature: the integral is taken in t = ln r, where the weight is a Gaussian, by the
// trapezoid rule with interval doubling (each level reuses the previous nodes) on
//   [ln r_g - K s, ln r_g + K s + 6 s^2]   (K = tail_sigmas, default 8),
// the 6 s^2 because C_sca ~ r^6 in the Rayleigh regime shifts the integrand's peak up by 6 s^2.
// The range is clipped to 1e-6 <= x <= 2e4 (the Mie domain); clipping the top is accepted only
// if the geometric-optics tail it drops (C ~ r^2, a Gaussian shifted by 2 s^2) is below 1e-3 of
// the tolerance. The trapezoid rule converges geometrically for this smooth, rapidly decaying
// integrand; levels double until the outputs change by less than their tolerance between two
// levels (after at least min_level): <C_ext>, <C_sca>, <C_abs> (relative to <C_ext>) and g by
// rel_tolerance; <C_back> and every p(mu) by phase_tolerance, relative to max(p(mu), 1/(4 pi))
// (resp. to <C_back>). Not converging by max_level is an error (RESOURCE_EXHAUSTED), never a
// silent answer.
//
// Known limit: for non-absorbing spheres (k = 0) with x above ~20 the integrand carries
// morphology-dependent resonances far narrower than any affordable grid (widths down to 1e-10
// in x). They hold almost no area, but a node that lands on one adds a spike, so there the
// trapezoid error decreases only like O(h), erratically, and the doubling estimate can be
// optimistic by a factor of a few; backscatter (p(-1), <C_back>) is the most affected, hence its
// looser default tolerance. Any absorption (k >~ 1e-4 at x ~ 100) widens the resonances and
// restores geometric convergence. See docs/mie.md.
//
// Units: radii in um, wavelength in nm (vacuum), cross-sections in um^2.
// Thread safety: pure functions.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft::mie {

struct LogNormal {
  double median_radius_um = 0;  // r_g > 0
  double geometric_sd = 1;      // sigma_g >= 1
  // n(r), per um; integrates to 1 over r > 0. For sigma_g = 1 (a delta) returns 0.
  double Pdf(double r_um) const;
  std::string ToString() const;
};

struct PolydisperseOptions {
  double rel_tolerance = 1e-5;    // cross-sections and g, in (0, 0.1]
  double phase_tolerance = 1e-3;  // p(mu) and <C_back>, in (0, 0.1]
  int min_level = 3;            // 8 * 2^level intervals
  int max_level = 14;           // 131072 intervals at most
  double tail_sigmas = 8;       // K above, in [4, 12]
};

struct PolydisperseResult {
  double cext_um2 = 0, csca_um2 = 0, cabs_um2 = 0;
  double cback_um2 = 0;  // <Q_back pi r^2>
  double g = 0;
  std::vector<double> phase;  // one per requested mu
  int level = 0;              // final doubling level
  int evaluations = 0;        // Mie evaluations
  double estimated_rel_error = 0;    // largest relative change of <C>, g at the last doubling
  double estimated_phase_error = 0;  // same for p(mu) (scaled as above) and <C_back>
  double r_min_um = 0, r_max_um = 0;  // the integration range in r
  std::string ToString() const;
};

// m: particle index relative to the host (k >= 0 absorbs); wavelength_nm in vacuum; n_host > 0
// real; mus in [-1, 1]. Errors name the argument ("dist.geometric_sd: must be >= 1, got 0.5").
StatusOr<PolydisperseResult> ComputeLogNormal(const LogNormal& dist, std::complex<double> m,
                                              double wavelength_nm, double n_host,
                                              const std::vector<double>& mus,
                                              const PolydisperseOptions& options = {});

}  // namespace weft::mie
