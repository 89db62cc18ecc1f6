// Spectral grids and sampled spectra.
//
// A SpectralGrid is the list of band centres (nm) a job simulates; default 390-710 nm in 10 nm steps
// (33 bands, the grid the source measured on). Any strictly increasing list in [300, 1000] nm is
// allowed. A Spectrum is a function of wavelength given by samples, read with a natural cubic spline
// between them and held constant beyond the ends (one sample: constant).
// Thread safety: immutable values.
#pragma once

#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft {

class SpectralGrid {
 public:
  // The default 33-band grid.
  SpectralGrid();
  // Validates: non-empty, finite, strictly increasing, each in [300, 1000] nm. `field` names the
  // input in errors (e.g. "spectral_grid.wavelengths_nm").
  static StatusOr<SpectralGrid> FromWavelengths(std::vector<double> wavelengths_nm,
                                                const std::string& field = "wavelengths_nm");
  const std::vector<double>& wavelengths() const { return wavelengths_; }
  size_t size() const { return wavelengths_.size(); }
  double operator[](size_t i) const { return wavelengths_[i]; }

 private:
  std::vector<double> wavelengths_;
};

class Spectrum {
 public:
  // A constant spectrum.
  explicit Spectrum(double value = 0.0);
  // Validates: equal lengths, at least one sample, finite values, strictly increasing wavelengths.
  static StatusOr<Spectrum> FromSamples(std::vector<double> wavelengths_nm, std::vector<double> values,
                                        const std::string& field = "spectrum");
  double operator()(double wavelength_nm) const;
  // The spectrum at each band centre of `grid`.
  std::vector<double> Sample(const SpectralGrid& grid) const;

 private:
  std::vector<double> wl_, v_, m2_;  // samples and the spline's second derivatives
};

}  // namespace weft
