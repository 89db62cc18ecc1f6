// A scattering medium (the inside of a thread) and its per-band optics.
//
// A MediumDescription is what a user writes: a host (real refractive index, absorption spectrum
// of the dye) with particle populations in it (wax, minerals, air bubbles, TiO2 delustrant), or a
// "direct" medium that gives sigma_s, sigma_a and a Henyey-Greenstein g per wavelength.
// ComputeMediumOptics turns it into what the transport needs, per band of a SpectralGrid:
// sigma_s, sigma_a, sigma_t (1/um), albedo, g and a phase function to sample.
//
// Physics (docs/medium.md): for each population at vacuum wavelength lambda, the relative index
// is m = (n_p + i k_p) / n_h and the size parameter x = 2 pi n_h r / lambda; Mie theory
// (core/mie) gives Q_sca, Q_abs and p(mu). Then
//   sigma_s = sum_pop N <Q_sca pi r^2>,  sigma_a = mu_a_host + sum_pop N <Q_abs pi r^2>,
// <.> the average over the size distribution (independent scattering: valid for dilute media,
// volume fractions up to ~0.1). The band's phase function is the sigma_s-weighted mixture of the
// populations' size-averaged Mie phase functions, tabulated (TabulatedPhase). Volume fraction
// f_v = N <4/3 pi r^3>, with <r^3> = r_med^3 exp(4.5 ln^2 sigma_g) for a log-normal.
// A direct medium: sigma_s and g from its spectra; sigma_a = its sigma_a + mu_a_host; phase HG.
//
// Units: lengths um, coefficients 1/um, number density 1/um^3, wavelengths nm (vacuum).
// Errors name the input by its JSON path under `field` (default "medium"), e.g.
// "medium.particles[0].radius_um: must be > 0, got -1".
// Thread safety: descriptions and results are values; BandOptics::phase is immutable and may be
// shared by any number of threads. ComputeMediumOptics is reentrant and may run its bands on
// several threads (MediumComputeOptions::threads) with identical results.
#pragma once

#include <complex>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/medium/phase.h"
#include "core/medium/tabulated_phase.h"
#include "core/spectral/spectrum.h"

namespace weft {

inline constexpr double kDefaultHostIndex = 1.557;  // mean of cotton fibres (method.md)

struct ParticleSize {
  enum class Kind { kMonodisperse, kLogNormal };
  Kind kind = Kind::kMonodisperse;
  double radius_um = 0;         // monodisperse radius, > 0
  double median_radius_um = 0;  // log-normal: median radius of the number distribution, > 0
  double sigma_g = 0;           // log-normal: geometric standard deviation, in (1, 4]
};

struct Concentration {
  enum class Kind { kNumberDensity, kVolumeFraction };
  Kind kind = Kind::kNumberDensity;
  double value = 0;  // number density in 1/um^3 (> 0), or volume fraction in (0, 0.74]
};

struct ParticlePopulation {
  std::string name;           // optional, for messages and the CLI's table
  Spectrum n{1.5};            // real part of the particle's (absolute) index; > 0 at every band
  Spectrum k{0.0};            // imaginary part, >= 0 at every band (absorbs)
  ParticleSize size;
  Concentration concentration;
};

struct DirectOptics {
  Spectrum sigma_s_per_um{0.0};  // >= 0 at every band
  Spectrum sigma_a_per_um{0.0};  // >= 0 at every band; mu_a_host is added to it
  Spectrum g{0.0};               // HG asymmetry, in (-1, 1) at every band
};

struct MediumDescription {
  double host_index = kDefaultHostIndex;  // real, in [1, 4]
  Spectrum host_absorption_per_um{0.0};   // mu_a of the host (dye), 1/um, >= 0 at every band
  std::vector<ParticlePopulation> particles;
  std::optional<DirectOptics> direct;     // exclusive with particles
};

// Per-band numbers of one population (for reporting).
struct PopulationBand {
  double sigma_s = 0, sigma_a = 0, g = 0;   // 1/um, 1/um, 1
  double number_density_per_um3 = 0;
  std::complex<double> relative_index;      // m = (n_p + i k_p) / n_h
  double size_parameter = 0;                // x at the (median) radius
};

struct BandOptics {
  size_t band_index = 0;       // index into MediumOptics::grid
  double wavelength_nm = 0;
  double sigma_s = 0, sigma_a = 0, sigma_t = 0;  // 1/um
  double albedo = 0;           // sigma_s / sigma_t; 0 when sigma_t = 0
  double g = 0;                // mean cosine of `phase` (what the transport samples)
  std::shared_ptr<const PhaseFunction> phase;  // never null; isotropic when sigma_s = 0
  std::vector<PopulationBand> populations;     // one per particle population (empty if direct)
  // 1 / sigma_t in um; +inf for a clear medium.
  double MeanFreePath() const;
  std::string ToString() const;
};

struct MediumStats {
  long long mie_calls = 0;    // spheres solved by the Mie series (one per size node and band)
  long long mie_angles = 0;   // (size node, angle) pairs at which a Mie phase function was evaluated
  int phase_tables = 0;       // tabulated phase functions built (one per population and band)
  std::string ToString() const;
};

struct MediumOptics {
  SpectralGrid grid;
  std::vector<BandOptics> bands;  // the computed bands, in the order requested
  MediumStats stats;
};

struct MediumComputeOptions {
  // Indices into the grid of the bands to compute; empty: all. Only these bands' Mie problems are
  // solved (a 3-band job solves 3 bands' worth). Duplicates and out-of-range indices are errors.
  std::vector<size_t> bands;
  TabulationOptions tabulation;
  // Log-normal quadrature: the spacing in ln r is halved until C_sca, C_abs and g change by less
  // than this between levels (docs/medium.md); in [1e-10, 1e-2].
  double lognormal_rel_tolerance = 1e-6;
  std::string field = "medium";  // JSON path prefix used in error messages
  // Worker threads for the bands (each band is independent); the result is identical for any
  // count. In [1, 256].
  int threads = 1;
};

// Checks everything that does not depend on the wavelength grid.
Status ValidateMedium(const MediumDescription& medium, const std::string& field = "medium");

StatusOr<MediumOptics> ComputeMediumOptics(const MediumDescription& medium, const SpectralGrid& grid,
                                           const MediumComputeOptions& options = {});

// N = f_v / <4/3 pi r^3> for a population's size (1/um^3).
double NumberDensityFromVolumeFraction(const ParticleSize& size, double volume_fraction);
// <r^3> of the number distribution (um^3).
double MeanRadiusCubed(const ParticleSize& size);

// Total Mie solver calls made by ComputeMediumOptics in this process (all threads); for tests
// and job accounting (issue 7: "a 3-band job computes only 3 bands' Mie tables").
long long TotalMieCalls();

}  // namespace weft
