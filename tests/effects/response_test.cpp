// RGB response curves -> band weights (core/spectral/response.h): locality (only the bands under a
// curve get a weight), exactness of the integrals, the standard sets against the colour pipeline.
#include <cmath>

#include <gtest/gtest.h>

#include "core/spectral/colour.h"
#include "core/spectral/response.h"

namespace weft {
namespace {

ResponseCurve Tent(double lo, double peak, double hi) { return {{lo, peak, hi}, {0.0, 1.0, 0.0}}; }

RgbResponse NarrowCurves() {
  RgbResponse r;
  r.curves = {Tent(590, 620, 650), Tent(500, 530, 560), Tent(430, 455, 480)};
  return r;
}

TEST(ResponseWeights, OnlyTheBandsUnderTheCurvesGetWeights) {
  auto w = ComputeRgbBandWeights(SpectralGrid(), NarrowCurves());
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  // Hats of 10 nm: band l gets a weight iff a curve is non-zero on (l - 10, l + 10).
  std::vector<size_t> want;
  const SpectralGrid grid;
  for (size_t k = 0; k < grid.size(); ++k) {
    const double l = grid[k];
    const bool r = l > 590 - 10 + 1e-9 && l < 650 + 10 - 1e-9;
    const bool g = l > 500 - 10 + 1e-9 && l < 560 + 10 - 1e-9;
    const bool b = l > 430 - 10 + 1e-9 && l < 480 + 10 - 1e-9;
    if (r || g || b) want.push_back(k);
  }
  EXPECT_EQ(w->NeededBands(), want);
  EXPECT_EQ(want.size(), 7u + 7u + 6u);  // 590..650, 500..560, 430..480
  // White normalisation: a flat spectrum gives 1 in each channel.
  for (size_t j = 0; j < 3; ++j) {
    double s = 0;
    for (size_t k = 0; k < w->bands; ++k) s += (*w)(j, k);
    EXPECT_NEAR(s, 1.0, 1e-14);
  }
  // Restricted to the needed bands the sums are unchanged.
  const RgbBandWeights r = w->Restricted(w->NeededBands());
  for (size_t j = 0; j < 3; ++j) {
    double s = 0;
    for (size_t k = 0; k < r.bands; ++k) s += r(j, k);
    EXPECT_NEAR(s, 1.0, 1e-14);
  }
}

// The weights are the exact integrals of the model (piecewise-linear spectrum through the band
// values, piecewise-linear curve, D65 linear between its rows): compare with a brute-force
// midpoint rule at 0.001 nm (its error ~ h^2 |g''| (b - a) / 24, far below 1e-8 here).
TEST(ResponseWeights, AreTheExactIntegralsOfTheModel) {
  auto grid = SpectralGrid::FromWavelengths({420, 455, 470, 510, 540, 600, 640});
  ASSERT_TRUE(grid.ok());
  RgbResponse resp;
  resp.curves = {ResponseCurve{{400, 430, 500, 610, 700}, {0.1, 0.7, 0.2, 1.0, 0.05}}, Tent(450, 480, 520),
                 ResponseCurve{{380, 650}, {1.0, 0.5}}};
  resp.illuminant = Illuminant::kD65;
  auto w = ComputeRgbBandWeights(*grid, resp);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  const std::vector<double> f = {0.3, 0.9, 0.1, 0.5, 0.7, 0.2, 0.6};  // band values
  auto spectrum = [&](double l) {  // piecewise linear, constant beyond the ends
    const auto& c = grid->wavelengths();
    if (l <= c.front()) return f.front();
    if (l >= c.back()) return f.back();
    size_t i = 0;
    while (c[i + 1] < l) ++i;
    const double t = (l - c[i]) / (c[i + 1] - c[i]);
    return f[i] + t * (f[i + 1] - f[i]);
  };
  for (size_t j = 0; j < 3; ++j) {
    const ResponseCurve& c = resp.curves[j];
    double num = 0, den = 0;
    const double h = 0.001;
    for (double l = c.wavelengths_nm.front() + 0.5 * h; l < c.wavelengths_nm.back(); l += h) {
      const double cs = c(l) * CieD65(l);
      num += cs * spectrum(l) * h;
      den += cs * h;
    }
    double ours = 0;
    for (size_t k = 0; k < f.size(); ++k) ours += (*w)(j, k) * f[k];
    EXPECT_NEAR(ours, num / den, 1e-8) << j;
  }
}

// White (a flat spectrum) under D65 against the colour pipeline (colour.h), which sums the CMF
// table at 1 nm where we integrate the product of the linearly read CMF and D65 exactly. Per 1 nm
// piece the exact integral of a product of two linear functions differs from the trapezoid by
// dc dS / 6, and the trapezoid from the 1 nm sum by half the end values: the bound below. Both
// normalise by their own integral of ybar S, so Y = 1 in both and X, Z differ by at most
// (eX + X eY) / sum(S ybar). Linear sRGB is M^-1 XYZ in both (tested exactly).
TEST(ResponseWeights, WhiteMatchesTheColourPipelineWithinTheQuadratureDifference) {
  for (Illuminant ill : {Illuminant::kD65, Illuminant::kE}) {
    auto xyz = ComputeRgbBandWeights(SpectralGrid(), StandardRgbResponse(StandardResponse::kCieXyz, ill));
    auto rgb = ComputeRgbBandWeights(SpectralGrid(), StandardRgbResponse(StandardResponse::kLinearSrgb, ill));
    ASSERT_TRUE(xyz.ok() && rgb.ok());
    EXPECT_EQ(rgb->NeededBands().size(), 33u);  // sRGB curves are non-zero everywhere 360-830 nm
    double sx[3] = {0, 0, 0}, sr[3] = {0, 0, 0};
    for (size_t j = 0; j < 3; ++j)
      for (size_t k = 0; k < xyz->bands; ++k) {
        sx[j] += (*xyz)(j, k);
        sr[j] += (*rgb)(j, k);
      }
    // Bounds of |integral - 1 nm sum| for S xbar, S ybar, S zbar.
    const auto rows = Cie1931Observer2Deg();
    double e[3] = {0, 0, 0}, sum_y = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      const double S = IlluminantSpd(ill, rows[i].wavelength_nm);
      const double c[3] = {rows[i].xbar, rows[i].ybar, rows[i].zbar};
      sum_y += S * c[1];
      if (i == 0 || i + 1 == rows.size())
        for (int j = 0; j < 3; ++j) e[j] += 0.5 * S * c[j];
      if (i + 1 < rows.size()) {
        const double dS = IlluminantSpd(ill, rows[i + 1].wavelength_nm) - S;
        const double dc[3] = {rows[i + 1].xbar - c[0], rows[i + 1].ybar - c[1], rows[i + 1].zbar - c[2]};
        for (int j = 0; j < 3; ++j) e[j] += std::abs(dc[j] * dS) / 6;
      }
    }
    const Xyz white = SpectrumToXyz(Spectrum(1.0), ill);
    EXPECT_NEAR(sx[1], 1.0, 1e-12);
    EXPECT_NEAR(sx[0], white.X, (e[0] + white.X * e[1]) / sum_y);
    EXPECT_NEAR(sx[2], white.Z, (e[2] + white.Z * e[1]) / sum_y);
    const Rgb want = XyzToLinearSrgb(Xyz{sx[0], sx[1], sx[2]});
    EXPECT_NEAR(sr[0], want.r, 1e-12);
    EXPECT_NEAR(sr[1], want.g, 1e-12);
    EXPECT_NEAR(sr[2], want.b, 1e-12);
    if (ill == Illuminant::kD65)  // D65 white -> (1, 1, 1) within the matrix's rounding (colour.h)
      for (double v : sr) EXPECT_NEAR(v, 1.0, 3e-4);
  }
}

// CIE XYZ of a smooth spectrum on a 5 nm grid against XyzIntegrator (cubic-spline reading). The two
// readings differ by the interpolation error only: linear interpolation is off by at most
// h^2/8 max|f''| = 25/8 * 0.3/1600 = 5.9e-4 for f = 0.5 + 0.3 sin(l / 40), and X, Y, Z are
// normalised averages of f (weights summing to <= 1.1), so |dX| < 1.1 * 5.9e-4; plus the 1 nm
// sum vs exact integral difference of the CMF reading (the test above bounds it; ~1e-5), 1e-4.
TEST(ResponseWeights, CieXyzAgreesWithTheColourPipelineWithinTheInterpolationError) {
  std::vector<double> wl;
  for (double l = 360; l <= 830 + 1e-9; l += 5) wl.push_back(l);
  auto grid = SpectralGrid::FromWavelengths(wl);
  ASSERT_TRUE(grid.ok());
  std::vector<double> f;
  for (double l : wl) f.push_back(0.5 + 0.3 * std::sin(l / 40));
  for (Illuminant ill : {Illuminant::kE, Illuminant::kD65}) {
    auto w = ComputeRgbBandWeights(*grid, StandardRgbResponse(StandardResponse::kCieXyz, ill));
    ASSERT_TRUE(w.ok());
    const Xyz ref = XyzIntegrator(*grid, ill).Apply(f);
    double c[3] = {0, 0, 0};
    for (size_t j = 0; j < 3; ++j)
      for (size_t k = 0; k < f.size(); ++k) c[j] += (*w)(j, k) * f[k];
    const double tol = 1.1 * 25.0 / 8 * 0.3 / 1600 + 1e-4;
    EXPECT_NEAR(c[0], ref.X, tol);
    EXPECT_NEAR(c[1], ref.Y, tol);
    EXPECT_NEAR(c[2], ref.Z, tol);
  }
}

TEST(ResponseWeights, ErrorsNameTheCurve) {
  RgbResponse r = NarrowCurves();
  r.curves[1].values.pop_back();
  auto w = ComputeRgbBandWeights(SpectralGrid(), r, "effects.rgb");
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().message().rfind("effects.rgb.green.values:", 0), 0u) << w.status().message();
  r = NarrowCurves();
  r.curves[2].values = {0, 0, 0};
  w = ComputeRgbBandWeights(SpectralGrid(), r, "effects.rgb");
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().message().rfind("effects.rgb.blue:", 0), 0u) << w.status().message();
  r = NarrowCurves();
  r.curves[0].wavelengths_nm = {600, 590, 650};
  w = ComputeRgbBandWeights(SpectralGrid(), r, "effects.rgb");
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.status().message().rfind("effects.rgb.red.wavelengths_nm[1]:", 0), 0u) << w.status().message();
}

}  // namespace
}  // namespace weft
