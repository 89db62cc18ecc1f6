// Response curves of a three-channel (RGB) renderer, and the band weights that turn values sampled
// at the bands of a SpectralGrid into the three channel values (issue 7: "the three of an RGB
// renderer with their response curves").
//
// Model. A channel j is the curve-weighted integral of the spectrum f(l) under an illuminant S(l):
//     C_j = N_j integral c_j(l) S(l) f(l) dl.
// f is known only at the band centres l_0 < ... < l_{K-1}; between them it is read piecewise
// linearly, and held constant beyond the first and last band (as the colour pipeline does,
// colour.h). So f(l) = sum_k f_k h_k(l) with h_k the "hat" of band k (1 at l_k, 0 at its
// neighbours; the end hats are 1 beyond the ends), and C_j = sum_k W_jk f_k with
//     W_jk = N_j integral c_j(l) S(l) h_k(l) dl.
// The hats are local: W_jk = 0 whenever c_j vanishes on (l_{k-1}, l_{k+1}). A job needs only the
// bands with some W_jk != 0 (RgbBandWeights::NeededBands): the others are never simulated.
// (A cubic-spline reading, as XyzIntegrator uses, would give every band a weight.)
//
// Curves: piecewise linear through their samples and 0 outside [first, last] sample (a sensor
// responds to nothing outside its table). S: illuminant E (1) or D65 (cie_data.h, itself linear
// between its 5 nm rows). Every factor is linear between the merged knots (curve samples, band
// centres, D65 rows), so each piece of the integrand is a cubic and Simpson's rule on every piece
// is exact: the weights are the exact integrals of this model, not a quadrature approximation.
//
// Normalisation N_j:
//  - user curves (kWhite): N_j = 1 / integral c_j S, so a flat spectrum f = 1 gives C_j = 1 in
//    every channel (sum_k W_jk = 1);
//  - standard sets (kLuminance): N = 1 / integral ybar S for all three, the CIE's k (CIE
//    015:2018 section 7), so C = (X, Y, Z) or linear sRGB exactly as colour.h defines them, with
//    the spectrum read linearly instead of by spline.
// Standard sets, from the CIE 1931 2-degree observer (cie_data.h; CIE 015:2018, 1 nm table,
// 360-830 nm, linear between rows):
//  - kCieXyz: c = (xbar, ybar, zbar); channels "X", "Y", "Z".
//  - kLinearSrgb: c = M^-1 (xbar, ybar, zbar), M the IEC 61966-2-1:1999 linear-sRGB -> XYZ matrix
//    (colour.h); channels "r", "g", "b". These curves have negative lobes (any real RGB from
//    colour matching does); under D65 a perfect white reflector gives (1, 1, 1) within 2e-4 (the
//    matrix's rounded white, see colour.h).
//
// Units: wavelengths nm; curves dimensionless (any scale: N_j removes it for user curves).
// Thread safety: values and pure functions.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/spectral/cie_data.h"
#include "core/spectral/spectrum.h"

namespace weft {

// A response curve: samples read piecewise linearly, 0 outside [front, back] of wavelengths_nm.
struct ResponseCurve {
  std::vector<double> wavelengths_nm;  // strictly increasing, >= 2 samples
  std::vector<double> values;          // same length, finite
  double operator()(double wavelength_nm) const;
};

// Checks the sample lists; `field` names the curve in errors ("effects.rgb.red").
Status ValidateResponseCurve(const ResponseCurve& curve, const std::string& field);

enum class StandardResponse { kLinearSrgb, kCieXyz };
enum class ResponseNormalisation { kWhite, kLuminance };

struct RgbResponse {
  std::array<std::string, 3> names{"r", "g", "b"};
  std::array<ResponseCurve, 3> curves;
  Illuminant illuminant = Illuminant::kE;
  ResponseNormalisation normalisation = ResponseNormalisation::kWhite;
};

// The standard set under `illuminant` (see the header note), normalisation kLuminance.
RgbResponse StandardRgbResponse(StandardResponse standard, Illuminant illuminant);
const char* StandardResponseName(StandardResponse standard);  // "LINEAR_SRGB", "CIE_XYZ"

// W of a response on a grid: C_j = sum_k weights[j * bands + k] f_k.
struct RgbBandWeights {
  std::array<std::string, 3> names;
  size_t bands = 0;             // bands of the grid the weights were computed on
  std::vector<double> weights;  // [channel * bands + band]
  double operator()(size_t channel, size_t band) const { return weights[channel * bands + band]; }
  // Bands with a non-zero weight in some channel, increasing.
  std::vector<size_t> NeededBands() const;
  // The same weights restricted to `bands` (indices into this grid), in that order.
  RgbBandWeights Restricted(const std::vector<size_t>& bands) const;
};

// Validates the curves (fields "<field>.red", ".green", ".blue") and integrates. Error (kWhite): a
// curve whose integral c S is not positive (it cannot be white-normalised).
StatusOr<RgbBandWeights> ComputeRgbBandWeights(const SpectralGrid& grid, const RgbResponse& response,
                                               const std::string& field = "rgb");

}  // namespace weft
