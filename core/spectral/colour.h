// The colour pipeline: a spectrum on a SpectralGrid -> CIE XYZ -> chromaticity xy, linear sRGB,
// encoded sRGB, with the illuminant always stated.
//
// Spectrum -> XYZ (CIE 015:2018 section 7):
//   X = k sum_l R(l) S(l) xbar(l),  Y = k sum_l R(l) S(l) ybar(l),  Z = k sum_l R(l) S(l) zbar(l),
//   k = 1 / sum_l S(l) ybar(l),
// summed at 1 nm over 360..830 nm with the CIE 1931 2-degree observer (cie_data.h). R is the
// reflectance or radiance factor (dimensionless, 1 = perfect white reflecting diffuser), S the
// illuminant's relative SPD. With this k a perfect white reflector (R = 1) has Y = 1 exactly.
// R between the band centres of the grid is read with the natural cubic spline of Spectrum (not a
// band-wise Riemann sum), and held constant beyond the grid's first and last band (for the default
// 390..710 nm grid: 360..390 nm takes the 390 nm value, 710..830 nm the 710 nm value; together
// these carry 0.03 % of Y under E).
//
// XYZ -> sRGB (IEC 61966-2-1:1999, section 5): sRGB's primaries are ITU-R BT.709 and its white is
// D65. The defining matrix here is the standard's linear-sRGB -> XYZ matrix (4 decimals):
//     X   0.4124 0.3576 0.1805   R
//     Y = 0.2126 0.7152 0.0722 * G        (white: R = G = B = 1 -> XYZ (0.9505, 1, 1.0890))
//     Z   0.0193 0.1192 0.9505   B
// and XYZ -> linear sRGB is its exact inverse computed in double, so the two directions round-trip
// to ~1e-15. (The inverse the standard prints, 3.2406 -1.5372 -0.4986 / ..., is this inverse
// rounded to 4 decimals; tested.) Linear sRGB is not clipped: out-of-gamut colours give values
// below 0 or above 1; clip for display with ClampUnit.
//
// Illuminant and white: XYZ is relative to the illuminant the spectrum was integrated under.
//  - D65: the scene white is sRGB's white; a perfect reflector maps to linear sRGB (1, 1, 1)
//    within 2e-4 (the table-computed D65 white (0.95047, 1, 1.08883) against the matrix's rounded
//    white (0.9505, 1, 1.0890)). No adaptation is needed.
//  - E: without adaptation (Adaptation::kNone) colours are shown as they would appear under D65
//    viewing of E-lit XYZ: a perfect white reflector is then pinkish, about (1.20, 0.95, 0.91).
//    With Adaptation::kBradford the XYZ is first adapted from the scene white to sRGB's white by
//    the linearised Bradford transform (Lam 1985; the form in ICC.1:2010 Annex E), so the white
//    reflector maps to (1, 1, 1) exactly; this is what a viewer adapted to the scene sees.
//    Bradford can be asked for under D65 too (it then removes the 2e-4 rounding mismatch).
//
// Encoded sRGB (IEC 61966-2-1 eq. for V'): V = 12.92 L for L <= 0.0031308, else
// 1.055 L^(1/2.4) - 0.055; decoding: L = V / 12.92 for V <= 0.04045, else ((V + 0.055)/1.055)^2.4.
// Negative values are mirrored (sign(L) f(|L|)) so out-of-gamut colours survive a round trip; values
// above 1 continue the power law. The standard's two thresholds disagree by 3e-8 in V (the curve is
// discontinuous there), so round trips are exact to ~1e-15 except for L within 1e-8 of 0.0031308,
// where the error is below 3e-9.
//
// Thread safety: all functions are pure; XyzIntegrator is an immutable value, safe to share.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/spectral/cie_data.h"
#include "core/spectral/spectrum.h"

namespace weft {

// CIE 1931 tristimulus values, normalised so the perfect white reflector has Y = 1.
struct Xyz {
  double X = 0, Y = 0, Z = 0;
  std::string ToString() const;
};

// CIE 1931 chromaticity coordinates x = X / (X + Y + Z), y = Y / (X + Y + Z).
struct Chromaticity {
  double x = 0, y = 0;
  std::string ToString() const;
};

// sRGB triple: linear (proportional to light) or encoded (the display curve), as the function
// producing it says.
struct Rgb {
  double r = 0, g = 0, b = 0;
  std::string ToString() const;
};

enum class Adaptation {
  kNone,      // XYZ used as is
  kBradford,  // adapt from the scene white to sRGB's D65 white first (linearised Bradford)
};

// XYZ of a spectrum read with its own spline (see the header note), under `illuminant`.
Xyz SpectrumToXyz(const Spectrum& reflectance, Illuminant illuminant);

// The linear map from band values on a grid to XYZ, precomputed once per (grid, illuminant): the
// spline is linear in its samples, so XYZ = W * values with W the 3 x N matrix of the integrated
// spline basis. Gives the same XYZ as SpectrumToXyz(Spectrum::FromSamples(grid, values)) to
// round-off, at O(N) cost per spectrum.
class XyzIntegrator {
 public:
  XyzIntegrator(const SpectralGrid& grid, Illuminant illuminant);

  const SpectralGrid& grid() const { return grid_; }
  Illuminant illuminant() const { return illuminant_; }
  // XYZ of the perfect white reflector (all values 1): Y = 1.
  const Xyz& white() const { return white_; }

  // Validates one finite value per band (`field` names the input in errors), then as Apply.
  StatusOr<Xyz> ToXyz(std::span<const double> values, const std::string& field = "values") const;
  // Unchecked version for hot loops. REQUIRES: values.size() == grid().size() (debug-checked).
  Xyz Apply(std::span<const double> values) const;

 private:
  SpectralGrid grid_;
  Illuminant illuminant_;
  std::vector<double> wx_, wy_, wz_;  // per-band weights, including the normalisation k
  Xyz white_;
};

// Chromaticity of `xyz`; nullopt when X + Y + Z is not positive and finite (black has none).
std::optional<Chromaticity> XyzToChromaticity(const Xyz& xyz);
// XYZ with luminance Y from chromaticity (x, y); REQUIRES y > 0.
Xyz ChromaticityToXyz(const Chromaticity& xy, double Y = 1.0);

// sRGB's reference white, the row sums of the defining matrix: (0.9505, 1, 1.0890).
Xyz SrgbWhite();
// Linear sRGB <-> XYZ with the IEC 61966-2-1 matrix (no adaptation; see the header note).
Rgb XyzToLinearSrgb(const Xyz& xyz);
Xyz LinearSrgbToXyz(const Rgb& rgb);
// XYZ relative to `scene_white` -> linear sRGB, adapting the white first if asked.
Rgb XyzToLinearSrgb(const Xyz& xyz, const Xyz& scene_white, Adaptation adaptation);

// Linearised Bradford chromatic adaptation from `from_white` to `to_white` (both with Y > 0).
Xyz BradfordAdapt(const Xyz& xyz, const Xyz& from_white, const Xyz& to_white);

// The sRGB transfer curve (see the header note), per channel.
double SrgbEncode(double linear);
double SrgbDecode(double encoded);
Rgb SrgbEncode(const Rgb& linear);
Rgb SrgbDecode(const Rgb& encoded);
// Each channel clipped to [0, 1] (for display; loses out-of-gamut information).
Rgb ClampUnit(const Rgb& rgb);

}  // namespace weft
