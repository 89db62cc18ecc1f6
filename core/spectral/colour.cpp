#include "core/spectral/colour.h"

#include <array>
#include <cmath>
#include <cstdio>

#include "core/base/check.h"
#include "core/base/math.h"

namespace weft {
namespace {

using Mat3 = std::array<std::array<double, 3>, 3>;

Mat3 Inverse(const Mat3& m) {
  // Adjugate over determinant; the matrices here are well conditioned (condition number < 10).
  const double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  const double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  const double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  WEFT_CHECK(det != 0.0);
  const double s = 1.0 / det;
  Mat3 inv;
  inv[0] = {c00 * s, (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * s, (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * s};
  inv[1] = {c01 * s, (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * s, (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * s};
  inv[2] = {c02 * s, (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * s, (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * s};
  return inv;
}

Xyz Mul(const Mat3& m, double a, double b, double c) {
  return {m[0][0] * a + m[0][1] * b + m[0][2] * c, m[1][0] * a + m[1][1] * b + m[1][2] * c,
          m[2][0] * a + m[2][1] * b + m[2][2] * c};
}

// IEC 61966-2-1:1999 section 5.2: linear sRGB -> XYZ (D65 white), 4 decimals as published.
constexpr Mat3 kSrgbToXyz = {{{0.4124, 0.3576, 0.1805}, {0.2126, 0.7152, 0.0722}, {0.0193, 0.1192, 0.9505}}};

const Mat3& XyzToSrgbMatrix() {
  static const Mat3 m = Inverse(kSrgbToXyz);
  return m;
}

// Bradford cone-response matrix (Lam 1985; ICC.1:2010 Annex E, eq. E.4).
constexpr Mat3 kBradford = {{{0.8951, 0.2664, -0.1614}, {-0.7502, 1.7135, 0.0367}, {0.0389, -0.0685, 1.0296}}};

const Mat3& BradfordInverse() {
  static const Mat3 m = Inverse(kBradford);
  return m;
}

// The per-wavelength XYZ weights S(l) xbar(l) etc. at the table's 1 nm wavelengths, and 1 / sum S ybar.
struct WeightedObserver {
  std::vector<double> wl, sx, sy, sz;
  double k = 0;
};

WeightedObserver Weighted(Illuminant illuminant) {
  WeightedObserver w;
  double sum_y = 0;
  for (const CmfRow& row : Cie1931Observer2Deg()) {
    const double s = IlluminantSpd(illuminant, row.wavelength_nm);
    w.wl.push_back(row.wavelength_nm);
    w.sx.push_back(s * row.xbar);
    w.sy.push_back(s * row.ybar);
    w.sz.push_back(s * row.zbar);
    sum_y += s * row.ybar;
  }
  w.k = 1.0 / sum_y;
  return w;
}

std::string Format3(const char* fmt, double a, double b, double c) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c);
  return buf;
}

double Encode1(double l) {
  const double a = std::fabs(l);
  const double v = a <= 0.0031308 ? 12.92 * a : 1.055 * std::pow(a, 1.0 / 2.4) - 0.055;
  return std::copysign(v, l);
}

double Decode1(double v) {
  const double a = std::fabs(v);
  const double l = a <= 0.04045 ? a / 12.92 : std::pow((a + 0.055) / 1.055, 2.4);
  return std::copysign(l, v);
}

}  // namespace

std::string Xyz::ToString() const { return Format3("XYZ(%.9g, %.9g, %.9g)", X, Y, Z); }
std::string Chromaticity::ToString() const {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "xy(%.9g, %.9g)", x, y);
  return buf;
}
std::string Rgb::ToString() const { return Format3("RGB(%.9g, %.9g, %.9g)", r, g, b); }

Xyz SpectrumToXyz(const Spectrum& reflectance, Illuminant illuminant) {
  const WeightedObserver w = Weighted(illuminant);
  Xyz xyz;
  for (size_t i = 0; i < w.wl.size(); ++i) {
    const double r = reflectance(w.wl[i]);
    xyz.X += r * w.sx[i];
    xyz.Y += r * w.sy[i];
    xyz.Z += r * w.sz[i];
  }
  return {xyz.X * w.k, xyz.Y * w.k, xyz.Z * w.k};
}

XyzIntegrator::XyzIntegrator(const SpectralGrid& grid, Illuminant illuminant)
    : grid_(grid), illuminant_(illuminant) {
  const WeightedObserver w = Weighted(illuminant);
  const size_t n = grid.size();
  wx_.assign(n, 0.0);
  wy_.assign(n, 0.0);
  wz_.assign(n, 0.0);
  // Band j's weight: the XYZ of the spline through the unit vector e_j.
  for (size_t j = 0; j < n; ++j) {
    std::vector<double> unit(n, 0.0);
    unit[j] = 1.0;
    StatusOr<Spectrum> basis = Spectrum::FromSamples(grid.wavelengths(), std::move(unit));
    WEFT_CHECK(basis.ok());  // a valid grid always gives a valid spline
    for (size_t i = 0; i < w.wl.size(); ++i) {
      const double phi = (*basis)(w.wl[i]);
      wx_[j] += phi * w.sx[i];
      wy_[j] += phi * w.sy[i];
      wz_[j] += phi * w.sz[i];
    }
    wx_[j] *= w.k;
    wy_[j] *= w.k;
    wz_[j] *= w.k;
  }
  white_ = Apply(std::vector<double>(n, 1.0));
}

StatusOr<Xyz> XyzIntegrator::ToXyz(std::span<const double> values, const std::string& field) const {
  if (values.size() != grid_.size()) {
    return InvalidArgument(field, "must have one value per band: got " + std::to_string(values.size()) +
                                      " for " + std::to_string(grid_.size()) + " bands");
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return InvalidArgument(field + "[" + std::to_string(i) + "]", "must be finite");
    }
  }
  return Apply(values);
}

Xyz XyzIntegrator::Apply(std::span<const double> values) const {
  WEFT_DCHECK(values.size() == grid_.size());
  Xyz xyz;
  for (size_t j = 0; j < values.size(); ++j) {
    xyz.X += wx_[j] * values[j];
    xyz.Y += wy_[j] * values[j];
    xyz.Z += wz_[j] * values[j];
  }
  return xyz;
}

std::optional<Chromaticity> XyzToChromaticity(const Xyz& xyz) {
  const double sum = xyz.X + xyz.Y + xyz.Z;
  if (!(sum > 0.0) || !std::isfinite(sum)) return std::nullopt;
  return Chromaticity{xyz.X / sum, xyz.Y / sum};
}

Xyz ChromaticityToXyz(const Chromaticity& xy, double Y) {
  WEFT_DCHECK(xy.y > 0.0);
  return {xy.x * Y / xy.y, Y, (1.0 - xy.x - xy.y) * Y / xy.y};
}

Xyz SrgbWhite() { return Mul(kSrgbToXyz, 1.0, 1.0, 1.0); }

Rgb XyzToLinearSrgb(const Xyz& xyz) {
  const Xyz v = Mul(XyzToSrgbMatrix(), xyz.X, xyz.Y, xyz.Z);
  return {v.X, v.Y, v.Z};
}

Xyz LinearSrgbToXyz(const Rgb& rgb) { return Mul(kSrgbToXyz, rgb.r, rgb.g, rgb.b); }

Rgb XyzToLinearSrgb(const Xyz& xyz, const Xyz& scene_white, Adaptation adaptation) {
  if (adaptation == Adaptation::kNone) return XyzToLinearSrgb(xyz);
  return XyzToLinearSrgb(BradfordAdapt(xyz, scene_white, SrgbWhite()));
}

Xyz BradfordAdapt(const Xyz& xyz, const Xyz& from_white, const Xyz& to_white) {
  // Cone-like responses of the colour and both whites; scale each by to/from; back to XYZ.
  const Xyz c = Mul(kBradford, xyz.X, xyz.Y, xyz.Z);
  const Xyz s = Mul(kBradford, from_white.X, from_white.Y, from_white.Z);
  const Xyz d = Mul(kBradford, to_white.X, to_white.Y, to_white.Z);
  return Mul(BradfordInverse(), c.X * d.X / s.X, c.Y * d.Y / s.Y, c.Z * d.Z / s.Z);
}

double SrgbEncode(double linear) { return Encode1(linear); }
double SrgbDecode(double encoded) { return Decode1(encoded); }
Rgb SrgbEncode(const Rgb& linear) { return {Encode1(linear.r), Encode1(linear.g), Encode1(linear.b)}; }
Rgb SrgbDecode(const Rgb& encoded) { return {Decode1(encoded.r), Decode1(encoded.g), Decode1(encoded.b)}; }

Rgb ClampUnit(const Rgb& rgb) {
  return {Clamp(rgb.r, 0.0, 1.0), Clamp(rgb.g, 0.0, 1.0), Clamp(rgb.b, 0.0, 1.0)};
}

}  // namespace weft
