#include "core/spectral/response.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/spectral/colour.h"

namespace weft {
namespace {

constexpr const char* kCurveFields[3] = {"red", "green", "blue"};

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

// Rows of the XYZ -> linear sRGB matrix of colour.h (IEC 61966-2-1), read off the pipeline itself:
// column c is the image of the c-th unit XYZ vector.
std::array<std::array<double, 3>, 3> XyzToSrgbRows() {
  std::array<std::array<double, 3>, 3> m{};
  const Xyz unit[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int c = 0; c < 3; ++c) {
    const Rgb rgb = XyzToLinearSrgb(unit[c]);
    m[0][c] = rgb.r;
    m[1][c] = rgb.g;
    m[2][c] = rgb.b;
  }
  return m;
}

// The hats of the bracketing bands at wavelength l: (band, weight) pairs, at most two.
int Hats(const std::vector<double>& c, double l, size_t* k, double* h) {
  const size_t K = c.size();
  if (K == 1 || l <= c.front()) { k[0] = 0; h[0] = 1; return 1; }
  if (l >= c.back()) { k[0] = K - 1; h[0] = 1; return 1; }
  const size_t hi = static_cast<size_t>(std::upper_bound(c.begin(), c.end(), l) - c.begin());
  const size_t lo = hi - 1;
  const double t = (l - c[lo]) / (c[hi] - c[lo]);
  k[0] = lo; h[0] = 1 - t;
  k[1] = hi; h[1] = t;
  return 2;
}

// integral over the curve's support of c S h_k for every band k (exact: Simpson on the pieces
// between merged knots, where every factor is linear).
std::vector<double> Integrals(const std::vector<double>& centres, const ResponseCurve& curve, Illuminant ill) {
  const double a = curve.wavelengths_nm.front(), b = curve.wavelengths_nm.back();
  std::vector<double> knots = curve.wavelengths_nm;
  for (double l : centres)
    if (l > a && l < b) knots.push_back(l);
  if (ill == Illuminant::kD65)
    for (const SpdRow& r : CieD65Table())
      if (r.wavelength_nm > a && r.wavelength_nm < b) knots.push_back(r.wavelength_nm);
  std::sort(knots.begin(), knots.end());
  knots.erase(std::unique(knots.begin(), knots.end()), knots.end());
  std::vector<double> out(centres.size(), 0.0);
  auto add = [&](double l, double wgt) {
    const double cs = curve(l) * IlluminantSpd(ill, l);
    if (cs == 0) return;
    size_t k[2];
    double h[2];
    const int n = Hats(centres, l, k, h);
    for (int i = 0; i < n; ++i) out[k[i]] += wgt * cs * h[i];
  };
  for (size_t i = 0; i + 1 < knots.size(); ++i) {
    const double l0 = knots[i], l1 = knots[i + 1], d = (l1 - l0) / 6.0;
    add(l0, d);
    add(0.5 * (l0 + l1), 4 * d);
    add(l1, d);
  }
  return out;
}

ResponseCurve CmfCurve(const std::array<double, 3>& coef) {
  ResponseCurve c;
  for (const CmfRow& r : Cie1931Observer2Deg()) {
    c.wavelengths_nm.push_back(r.wavelength_nm);
    c.values.push_back(coef[0] * r.xbar + coef[1] * r.ybar + coef[2] * r.zbar);
  }
  return c;
}

}  // namespace

double ResponseCurve::operator()(double l) const {
  if (wavelengths_nm.empty() || !(l >= wavelengths_nm.front() && l <= wavelengths_nm.back())) return 0.0;
  const size_t hi = static_cast<size_t>(std::upper_bound(wavelengths_nm.begin(), wavelengths_nm.end(), l) -
                                        wavelengths_nm.begin());
  if (hi >= wavelengths_nm.size()) return values.back();
  const size_t lo = hi - 1;
  const double t = (l - wavelengths_nm[lo]) / (wavelengths_nm[hi] - wavelengths_nm[lo]);
  return values[lo] + t * (values[hi] - values[lo]);
}

Status ValidateResponseCurve(const ResponseCurve& c, const std::string& field) {
  if (c.wavelengths_nm.size() < 2)
    return InvalidArgument(field + ".wavelengths_nm", "needs at least 2 samples, got " +
                                                          std::to_string(c.wavelengths_nm.size()));
  if (c.values.size() != c.wavelengths_nm.size())
    return InvalidArgument(field + ".values", "must have one value per wavelength (" +
                                                  std::to_string(c.wavelengths_nm.size()) + "), got " +
                                                  std::to_string(c.values.size()));
  for (size_t i = 0; i < c.wavelengths_nm.size(); ++i) {
    const std::string wf = field + ".wavelengths_nm[" + std::to_string(i) + "]";
    const double l = c.wavelengths_nm[i];
    if (!(std::isfinite(l) && l >= 300 && l <= 1000)) return InvalidArgument(wf, "must be in [300, 1000] nm, got " + Num(l));
    if (i > 0 && !(l > c.wavelengths_nm[i - 1]))
      return InvalidArgument(wf, "must be strictly increasing, got " + Num(l) + " after " + Num(c.wavelengths_nm[i - 1]));
    if (!std::isfinite(c.values[i]))
      return InvalidArgument(field + ".values[" + std::to_string(i) + "]", "must be finite");
  }
  return Status::Ok();
}

const char* StandardResponseName(StandardResponse s) {
  return s == StandardResponse::kLinearSrgb ? "LINEAR_SRGB" : "CIE_XYZ";
}

RgbResponse StandardRgbResponse(StandardResponse standard, Illuminant illuminant) {
  RgbResponse r;
  r.illuminant = illuminant;
  r.normalisation = ResponseNormalisation::kLuminance;
  if (standard == StandardResponse::kCieXyz) {
    r.names = {"X", "Y", "Z"};
    r.curves = {CmfCurve({1, 0, 0}), CmfCurve({0, 1, 0}), CmfCurve({0, 0, 1})};
  } else {
    r.names = {"r", "g", "b"};
    const auto m = XyzToSrgbRows();
    r.curves = {CmfCurve(m[0]), CmfCurve(m[1]), CmfCurve(m[2])};
  }
  return r;
}

std::vector<size_t> RgbBandWeights::NeededBands() const {
  std::vector<size_t> out;
  for (size_t k = 0; k < bands; ++k)
    if (weights[k] != 0 || weights[bands + k] != 0 || weights[2 * bands + k] != 0) out.push_back(k);
  return out;
}

RgbBandWeights RgbBandWeights::Restricted(const std::vector<size_t>& sel) const {
  RgbBandWeights r;
  r.names = names;
  r.bands = sel.size();
  r.weights.assign(3 * sel.size(), 0.0);
  for (size_t j = 0; j < 3; ++j)
    for (size_t i = 0; i < sel.size(); ++i) r.weights[j * sel.size() + i] = weights[j * bands + sel[i]];
  return r;
}

StatusOr<RgbBandWeights> ComputeRgbBandWeights(const SpectralGrid& grid, const RgbResponse& response,
                                               const std::string& field) {
  for (int j = 0; j < 3; ++j)
    WEFT_RETURN_IF_ERROR(ValidateResponseCurve(response.curves[j], field + "." + kCurveFields[j]));
  const std::vector<double>& centres = grid.wavelengths();
  const size_t K = centres.size();
  RgbBandWeights w;
  w.names = response.names;
  w.bands = K;
  w.weights.assign(3 * K, 0.0);
  double lum = 0;
  if (response.normalisation == ResponseNormalisation::kLuminance) {
    for (double v : Integrals(centres, CmfCurve({0, 1, 0}), response.illuminant)) lum += v;
  }
  for (int j = 0; j < 3; ++j) {
    const std::vector<double> in = Integrals(centres, response.curves[j], response.illuminant);
    double total = 0;
    for (double v : in) total += v;
    double norm = lum;
    if (response.normalisation == ResponseNormalisation::kWhite) {
      if (!(total > 0))
        return InvalidArgument(field + "." + kCurveFields[j],
                               "its integral under the illuminant must be > 0 to normalise the channel, got " +
                                   Num(total));
      norm = total;
    }
    for (size_t k = 0; k < K; ++k) w.weights[j * K + k] = in[k] / norm;
  }
  return w;
}

}  // namespace weft
