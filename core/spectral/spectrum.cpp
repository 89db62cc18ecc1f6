#include "core/spectral/spectrum.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace weft {
namespace {

constexpr double kMinWavelengthNm = 300.0;
constexpr double kMaxWavelengthNm = 1000.0;

std::string Indexed(const std::string& field, size_t i) {
  return field + "[" + std::to_string(i) + "]";
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

// Non-empty, finite, strictly increasing.
Status ValidateAbscissae(const std::vector<double>& wl, const std::string& field) {
  if (wl.empty()) return InvalidArgument(field, "must hold at least one wavelength, got none");
  for (size_t i = 0; i < wl.size(); ++i) {
    if (!std::isfinite(wl[i])) return InvalidArgument(Indexed(field, i), "must be finite, got " + Num(wl[i]));
    if (i > 0 && !(wl[i] > wl[i - 1])) {
      return InvalidArgument(Indexed(field, i), "wavelengths must be strictly increasing, got " +
                                                    Num(wl[i]) + " after " + Num(wl[i - 1]));
    }
  }
  return Status::Ok();
}

// Second derivatives of the natural cubic spline through (x, y): m[0] = m[n-1] = 0 and C2
// continuity at the interior nodes, solved as a tridiagonal system (Thomas algorithm; the system
// is strictly diagonally dominant, so no pivoting is needed).
std::vector<double> NaturalSplineSecondDerivatives(const std::vector<double>& x,
                                                   const std::vector<double>& y) {
  const size_t n = x.size();
  std::vector<double> m(n, 0.0);
  if (n < 3) return m;
  const size_t k = n - 2;  // unknowns m[1..n-2]
  std::vector<double> diag(k), upper(k), rhs(k);
  for (size_t j = 0; j < k; ++j) {
    const size_t i = j + 1;
    const double h0 = x[i] - x[i - 1], h1 = x[i + 1] - x[i];
    diag[j] = (h0 + h1) / 3.0;
    upper[j] = h1 / 6.0;  // also the sub-diagonal of row j+1 (symmetric system)
    rhs[j] = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
  }
  // Forward elimination.
  for (size_t j = 1; j < k; ++j) {
    const double w = upper[j - 1] / diag[j - 1];
    diag[j] -= w * upper[j - 1];
    rhs[j] -= w * rhs[j - 1];
  }
  // Back substitution.
  m[k] = rhs[k - 1] / diag[k - 1];
  for (size_t j = k - 1; j-- > 0;) m[j + 1] = (rhs[j] - upper[j] * m[j + 2]) / diag[j];
  return m;
}

}  // namespace

SpectralGrid::SpectralGrid() {
  for (int i = 0; i < 33; ++i) wavelengths_.push_back(390.0 + 10.0 * i);
}

StatusOr<SpectralGrid> SpectralGrid::FromWavelengths(std::vector<double> wavelengths_nm,
                                                     const std::string& field) {
  WEFT_RETURN_IF_ERROR(ValidateAbscissae(wavelengths_nm, field));
  for (size_t i = 0; i < wavelengths_nm.size(); ++i) {
    const double w = wavelengths_nm[i];
    if (w < kMinWavelengthNm || w > kMaxWavelengthNm) {
      return InvalidArgument(Indexed(field, i), "must be in [300, 1000] nm, got " + Num(w));
    }
  }
  SpectralGrid grid;
  grid.wavelengths_ = std::move(wavelengths_nm);
  return grid;
}

Spectrum::Spectrum(double value) : wl_{0.0}, v_{value}, m2_{0.0} {}

StatusOr<Spectrum> Spectrum::FromSamples(std::vector<double> wavelengths_nm, std::vector<double> values,
                                         const std::string& field) {
  const std::string wl_field = field + ".wavelengths_nm", v_field = field + ".values";
  if (values.size() != wavelengths_nm.size()) {
    return InvalidArgument(v_field, "must have one value per wavelength: got " +
                                        std::to_string(values.size()) + " values for " +
                                        std::to_string(wavelengths_nm.size()) + " wavelengths");
  }
  WEFT_RETURN_IF_ERROR(ValidateAbscissae(wavelengths_nm, wl_field));
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return InvalidArgument(Indexed(v_field, i), "must be finite, got " + Num(values[i]));
  }
  Spectrum s;
  s.m2_ = NaturalSplineSecondDerivatives(wavelengths_nm, values);
  s.wl_ = std::move(wavelengths_nm);
  s.v_ = std::move(values);
  return s;
}

double Spectrum::operator()(double wavelength_nm) const {
  if (std::isnan(wavelength_nm)) return std::numeric_limits<double>::quiet_NaN();
  const size_t n = wl_.size();
  if (n == 1 || wavelength_nm <= wl_.front()) return v_.front();
  if (wavelength_nm >= wl_.back()) return v_.back();
  // Interval [wl_[i], wl_[i+1]] holding the wavelength.
  const size_t i = size_t(std::upper_bound(wl_.begin(), wl_.end(), wavelength_nm) - wl_.begin()) - 1;
  const double h = wl_[i + 1] - wl_[i];
  const double b = (wavelength_nm - wl_[i]) / h, a = 1.0 - b;
  return a * v_[i] + b * v_[i + 1] + ((a * a * a - a) * m2_[i] + (b * b * b - b) * m2_[i + 1]) * h * h / 6.0;
}

std::vector<double> Spectrum::Sample(const SpectralGrid& grid) const {
  std::vector<double> out;
  out.reserve(grid.size());
  for (double w : grid.wavelengths()) out.push_back((*this)(w));
  return out;
}

}  // namespace weft
