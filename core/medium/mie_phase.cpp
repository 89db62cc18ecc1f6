#include "core/medium/mie_phase.h"

#include <algorithm>

#include "core/medium/medium.h"
#include "core/mie/mie.h"

namespace weft {

StatusOr<TabulatedPhase> TabulateMiePhase(std::complex<double> m, double x, const TabulationOptions& options,
                                          TabulationReport* report) {
  WEFT_RETURN_IF_ERROR(mie::ValidateMieInput(m, x));
  auto coef = mie::ComputeCoefficients(m, x);
  if (!coef.ok()) return coef.status();
  TabulationOptions o = options;
  o.initial_intervals = std::max(o.initial_intervals, static_cast<int>(std::min(8.0 * x, o.max_nodes / 4.0)));
  const mie::MieCoefficients& c = *coef;
  return TabulatedPhase::FromFunction(
      [&c](const std::vector<double>& mus, std::vector<double>* values) {
        values->resize(mus.size());
        for (size_t i = 0; i < mus.size(); ++i) (*values)[i] = c.Phase(mus[i]);
        return Status::Ok();
      },
      o, report);
}

StatusOr<TabulatedPhase> TabulateLogNormalMiePhase(std::complex<double> m, double median_radius_um,
                                                   double sigma_g, double wavelength_nm, double n_host,
                                                   const TabulationOptions& options, double rel_tolerance) {
  MediumDescription d;
  d.host_index = n_host;
  ParticlePopulation p;
  p.n = Spectrum(m.real() * n_host);
  p.k = Spectrum(m.imag() * n_host);
  p.size.kind = ParticleSize::Kind::kLogNormal;
  p.size.median_radius_um = median_radius_um;
  p.size.sigma_g = sigma_g;
  p.concentration = {Concentration::Kind::kNumberDensity, 1.0};
  d.particles.push_back(p);
  auto grid = SpectralGrid::FromWavelengths({wavelength_nm}, "wavelength_nm");
  if (!grid.ok()) return grid.status();
  MediumComputeOptions o;
  o.tabulation = options;
  o.lognormal_rel_tolerance = rel_tolerance;
  o.field = "lognormal";
  auto optics = ComputeMediumOptics(d, *grid, o);
  if (!optics.ok()) return optics.status();
  const auto* table = dynamic_cast<const TabulatedPhase*>(optics->bands[0].phase.get());
  if (!table) return FailedPrecondition("these particles do not scatter (m = 1): there is no phase function");
  return *table;
}

}  // namespace weft
