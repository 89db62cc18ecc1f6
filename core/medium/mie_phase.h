// Tabulated Mie phase functions, for callers that want a phase function without a whole medium:
// one sphere (m, x), or the scattering-weighted mean over a log-normal size distribution.
// The tables are TabulatedPhase (exact sampling of the piecewise-linear density; see
// tabulated_phase.h), refined until the integral and g match the Mie source to
// options.tolerance. Conventions as in core/mie/mie.h: m = n + i k relative to the host, k >= 0
// absorbs; x = 2 pi n_host r / lambda.
// Thread safety: pure functions.
#pragma once

#include <complex>

#include "core/base/status.h"
#include "core/medium/tabulated_phase.h"

namespace weft {

// One sphere. The start grid has max(initial_intervals, 8 x) intervals so that every lobe is seen.
StatusOr<TabulatedPhase> TabulateMiePhase(std::complex<double> m, double x,
                                          const TabulationOptions& options = {},
                                          TabulationReport* report = nullptr);

// Log-normal radii (median_radius_um, sigma_g in (1, 4]) at vacuum wavelength_nm in a host of
// real index n_host: the size average of core/medium/medium.h (interval doubling to
// rel_tolerance), then tabulated.
StatusOr<TabulatedPhase> TabulateLogNormalMiePhase(std::complex<double> m, double median_radius_um,
                                                   double sigma_g, double wavelength_nm, double n_host,
                                                   const TabulationOptions& options = {},
                                                   double rel_tolerance = 1e-6);

}  // namespace weft
