// The colour pipeline: spectrum -> XYZ (1 nm, spline-read bands), chromaticity, sRGB.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "core/spectral/colour.h"

namespace weft {
namespace {

std::vector<double> Flat(size_t n, double v) { return std::vector<double>(n, v); }

TEST(Colour, FlatSpectrumUnderEHasChromaticityOneThird) {
  const XyzIntegrator e(SpectralGrid(), Illuminant::kE);
  const Xyz xyz = e.Apply(Flat(33, 0.5));
  EXPECT_NEAR(xyz.Y, 0.5, 1e-15);
  const auto xy = XyzToChromaticity(xyz);
  ASSERT_TRUE(xy.has_value());
  // Within the table's normalisation/rounding (the CMF sums differ by <= 3.3e-4 relative).
  EXPECT_NEAR(xy->x, 1.0 / 3.0, 1e-4) << xy->ToString();
  EXPECT_NEAR(xy->y, 1.0 / 3.0, 1e-4) << xy->ToString();
}

TEST(Colour, PerfectWhiteHasYOneUnderEveryIlluminant) {
  for (Illuminant ill : {Illuminant::kE, Illuminant::kD65}) {
    const XyzIntegrator integ(SpectralGrid(), ill);
    EXPECT_NEAR(integ.white().Y, 1.0, 1e-14) << IlluminantName(ill);
    const Xyz direct = SpectrumToXyz(Spectrum(1.0), ill);
    EXPECT_NEAR(direct.Y, 1.0, 1e-14) << IlluminantName(ill);
    EXPECT_NEAR(direct.X, integ.white().X, 1e-14);
    EXPECT_NEAR(direct.Z, integ.white().Z, 1e-14);
  }
}

// CIE 015:2004 Table T.3: D65, 2-degree observer, x = 0.31272, y = 0.32903 (5 decimals).
TEST(Colour, D65WhiteHasThePublishedChromaticity) {
  const XyzIntegrator d65(SpectralGrid(), Illuminant::kD65);
  const auto xy = XyzToChromaticity(d65.white());
  ASSERT_TRUE(xy.has_value());
  EXPECT_NEAR(xy->x, 0.31272, 1e-5) << xy->ToString();
  EXPECT_NEAR(xy->y, 0.32903, 1e-5) << xy->ToString();
}

TEST(Colour, D65WhiteMapsToSrgbOne) {
  const XyzIntegrator d65(SpectralGrid(), Illuminant::kD65);
  const Rgb rgb = XyzToLinearSrgb(d65.white());
  std::printf("D65 white: %s -> linear sRGB %s\n", d65.white().ToString().c_str(), rgb.ToString().c_str());
  EXPECT_NEAR(rgb.r, 1.0, 1e-3);
  EXPECT_NEAR(rgb.g, 1.0, 1e-3);
  EXPECT_NEAR(rgb.b, 1.0, 1e-3);
  // With Bradford to sRGB's own white the rounding mismatch is removed.
  const Rgb adapted = XyzToLinearSrgb(d65.white(), d65.white(), Adaptation::kBradford);
  EXPECT_NEAR(adapted.r, 1.0, 1e-12);
  EXPECT_NEAR(adapted.g, 1.0, 1e-12);
  EXPECT_NEAR(adapted.b, 1.0, 1e-12);
  const Rgb enc = SrgbEncode(rgb);
  EXPECT_NEAR(enc.r, 1.0, 1e-3);
  EXPECT_NEAR(enc.b, 1.0, 1e-3);
}

TEST(Colour, WhiteUnderEIsPinkishWithoutAdaptationAndWhiteWithBradford) {
  const XyzIntegrator e(SpectralGrid(), Illuminant::kE);
  const Rgb raw = XyzToLinearSrgb(e.white(), e.white(), Adaptation::kNone);
  const Rgb plain = XyzToLinearSrgb(e.white());
  EXPECT_EQ(raw.r, plain.r);
  EXPECT_EQ(raw.g, plain.g);
  EXPECT_EQ(raw.b, plain.b);
  std::printf("E white: %s -> linear sRGB (no adaptation) %s\n", e.white().ToString().c_str(),
              raw.ToString().c_str());
  EXPECT_GT(raw.r, 1.1);  // E is redder and less blue than D65
  EXPECT_LT(raw.b, 0.95);
  const Rgb adapted = XyzToLinearSrgb(e.white(), e.white(), Adaptation::kBradford);
  EXPECT_NEAR(adapted.r, 1.0, 1e-12);
  EXPECT_NEAR(adapted.g, 1.0, 1e-12);
  EXPECT_NEAR(adapted.b, 1.0, 1e-12);
}

// The integrator's precomputed weights give the same XYZ as integrating the spline directly.
TEST(Colour, IntegratorWeightsMatchDirectSplineIntegration) {
  Rng rng(11);
  const SpectralGrid uniform;
  const SpectralGrid odd = *SpectralGrid::FromWavelengths({380, 395, 430, 431, 480, 560, 600, 690, 760});
  for (const SpectralGrid* grid : {&uniform, &odd}) {
    for (Illuminant ill : {Illuminant::kE, Illuminant::kD65}) {
      const XyzIntegrator integ(*grid, ill);
      std::vector<double> v;
      for (size_t i = 0; i < grid->size(); ++i) v.push_back(rng.Uniform());
      const Xyz a = integ.Apply(v);
      const Xyz b = SpectrumToXyz(*Spectrum::FromSamples(grid->wavelengths(), v), ill);
      EXPECT_NEAR(a.X, b.X, 1e-13);
      EXPECT_NEAR(a.Y, b.Y, 1e-13);
      EXPECT_NEAR(a.Z, b.Z, 1e-13);
      const StatusOr<Xyz> c = integ.ToXyz(v);
      ASSERT_TRUE(c.ok());
      EXPECT_EQ(c->Y, a.Y);
    }
  }
}

// A monochromatic-like narrow band at 555 nm on a fine grid: its XYZ follows the CMFs at 555 nm,
// so its chromaticity is the spectrum locus point there (CIE 015:2004 Table T.4 / CVRL:
// x = 0.5120501 / (0.5120501 + 1 + 0.005749999)).
TEST(Colour, NarrowBandLiesOnTheSpectrumLocus) {
  std::vector<double> wl, v;
  for (double w = 530.0; w <= 580.0; w += 1.0) {
    wl.push_back(w);
    v.push_back(w == 555.0 ? 1.0 : 0.0);
  }
  const Xyz xyz = XyzIntegrator(*SpectralGrid::FromWavelengths(wl), Illuminant::kE).Apply(v);
  const auto xy = XyzToChromaticity(xyz);
  ASSERT_TRUE(xy.has_value());
  const double sum = 0.5120501 + 1.0 + 0.005749999;
  EXPECT_NEAR(xy->x, 0.5120501 / sum, 1e-12);
  EXPECT_NEAR(xy->y, 1.0 / sum, 1e-12);
}

TEST(Colour, ToXyzNamesTheFieldOnBadInput) {
  const XyzIntegrator integ(SpectralGrid(), Illuminant::kD65);
  StatusOr<Xyz> r = integ.ToXyz(Flat(32, 0.5), "result.reflectance");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "result.reflectance: must have one value per band: got 32 for 33 bands");
  std::vector<double> v = Flat(33, 0.5);
  v[7] = std::nan("");
  r = integ.ToXyz(v, "result.reflectance");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "result.reflectance[7]: must be finite");
}

TEST(Colour, ChromaticityOfBlackIsUndefinedAndXyRoundTrips) {
  EXPECT_FALSE(XyzToChromaticity(Xyz{0, 0, 0}).has_value());
  EXPECT_FALSE(XyzToChromaticity(Xyz{-1, 0.5, 0.2}).has_value());
  const Xyz xyz{0.3, 0.4, 0.5};
  const Xyz back = ChromaticityToXyz(*XyzToChromaticity(xyz), 0.4);
  EXPECT_NEAR(back.X, 0.3, 1e-15);
  EXPECT_NEAR(back.Z, 0.5, 1e-15);
}

// IEC 61966-2-1 Table 1 / ITU-R BT.709: primaries R (0.64, 0.33), G (0.30, 0.60), B (0.15, 0.06),
// white D65 (0.3127, 0.3290). The 4-decimal matrix reproduces them to ~1e-4.
TEST(Srgb, MatrixHasTheBt709PrimariesAndD65White) {
  struct P { Rgb rgb; double x, y; };
  const P ps[] = {{{1, 0, 0}, 0.64, 0.33}, {{0, 1, 0}, 0.30, 0.60}, {{0, 0, 1}, 0.15, 0.06}, {{1, 1, 1}, 0.3127, 0.3290}};
  for (const P& p : ps) {
    const auto xy = XyzToChromaticity(LinearSrgbToXyz(p.rgb));
    ASSERT_TRUE(xy.has_value());
    EXPECT_NEAR(xy->x, p.x, 1.5e-4) << p.rgb.ToString();
    EXPECT_NEAR(xy->y, p.y, 1.5e-4) << p.rgb.ToString();
  }
  const Xyz w = SrgbWhite();
  EXPECT_NEAR(w.X, 0.9505, 1e-15);
  EXPECT_NEAR(w.Y, 1.0, 1e-15);
  EXPECT_NEAR(w.Z, 1.0890, 1e-15);
}

// The XYZ -> sRGB matrix printed in IEC 61966-2-1 is the inverse rounded to 4 decimals.
TEST(Srgb, InverseMatrixAgreesWithThePublishedOne) {
  const double published[3][3] = {{3.2406, -1.5372, -0.4986}, {-0.9689, 1.8758, 0.0415}, {0.0557, -0.2040, 1.0570}};
  const Xyz unit[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int c = 0; c < 3; ++c) {
    const Rgb col = XyzToLinearSrgb(unit[c]);
    EXPECT_NEAR(col.r, published[0][c], 1e-4) << c;
    EXPECT_NEAR(col.g, published[1][c], 1e-4) << c;
    EXPECT_NEAR(col.b, published[2][c], 1e-4) << c;
  }
}

TEST(Srgb, XyzRoundTripsTo1e12) {
  Rng rng(3);
  for (int i = 0; i < 10000; ++i) {
    const Xyz xyz{3 * rng.Uniform() - 1, 3 * rng.Uniform() - 1, 3 * rng.Uniform() - 1};
    const Xyz back = LinearSrgbToXyz(XyzToLinearSrgb(xyz));
    ASSERT_NEAR(back.X, xyz.X, 1e-12) << xyz.ToString();
    ASSERT_NEAR(back.Y, xyz.Y, 1e-12) << xyz.ToString();
    ASSERT_NEAR(back.Z, xyz.Z, 1e-12) << xyz.ToString();
    const Rgb rgb{xyz.X, xyz.Y, xyz.Z};
    const Rgb rgb_back = XyzToLinearSrgb(LinearSrgbToXyz(rgb));
    ASSERT_NEAR(rgb_back.r, rgb.r, 1e-12);
    ASSERT_NEAR(rgb_back.g, rgb.g, 1e-12);
    ASSERT_NEAR(rgb_back.b, rgb.b, 1e-12);
  }
}

TEST(Srgb, TransferCurveKnownValues) {
  EXPECT_EQ(SrgbEncode(0.0), 0.0);
  EXPECT_NEAR(SrgbEncode(1.0), 1.0, 1e-15);
  EXPECT_NEAR(SrgbEncode(0.0031308), 12.92 * 0.0031308, 1e-17);
  EXPECT_NEAR(SrgbEncode(0.5), 1.055 * std::pow(0.5, 1 / 2.4) - 0.055, 1e-15);
  EXPECT_NEAR(SrgbEncode(0.5), 0.735356983, 1e-9);
  EXPECT_NEAR(SrgbDecode(0.5), 0.214041140, 1e-9);
  EXPECT_NEAR(SrgbDecode(0.04045), 0.04045 / 12.92, 1e-17);
  EXPECT_EQ(SrgbEncode(-0.25), -SrgbEncode(0.25));
  EXPECT_EQ(SrgbDecode(-0.75), -SrgbDecode(0.75));
}

// Encode <-> decode over [-2, 2]: exact to 1e-12 everywhere except within 1e-8 of the standard's
// break point L = 0.0031308, where its two thresholds disagree (see colour.h); there < 3e-9.
TEST(Srgb, TransferCurveRoundTrips) {
  const double kBreak = 0.0031308;
  for (int i = -200000; i <= 200000; ++i) {
    const double l = 2.0 * i / 200000.0 + 1e-7 * std::sin(double(i));
    const bool near_break = std::fabs(std::fabs(l) - kBreak) < 1e-8;
    const double back = SrgbDecode(SrgbEncode(l));
    ASSERT_NEAR(back, l, near_break ? 3e-9 : 1e-12 * std::max(1.0, std::fabs(l))) << l;
    const double v = l;  // also as an encoded value
    const double v_back = SrgbEncode(SrgbDecode(v));
    const bool v_near_break = std::fabs(std::fabs(v) - 12.92 * kBreak) < 1e-7;
    ASSERT_NEAR(v_back, v, v_near_break ? 3e-8 : 1e-12 * std::max(1.0, std::fabs(v))) << v;
  }
  // Dense sampling right across the break.
  for (int i = -1000; i <= 1000; ++i) {
    const double l = kBreak + i * 1e-11;
    ASSERT_NEAR(SrgbDecode(SrgbEncode(l)), l, 3e-9) << l;
  }
  const Rgb c{0.2, -0.01, 1.3};
  const Rgb back = SrgbDecode(SrgbEncode(c));
  EXPECT_NEAR(back.r, c.r, 1e-15);
  EXPECT_NEAR(back.g, c.g, 1e-15);
  EXPECT_NEAR(back.b, c.b, 1e-14);
}

TEST(Srgb, ClampUnitClipsEachChannel) {
  const Rgb c = ClampUnit(Rgb{-0.1, 0.4, 1.7});
  EXPECT_EQ(c.r, 0.0);
  EXPECT_EQ(c.g, 0.4);
  EXPECT_EQ(c.b, 1.0);
}

// Linearised Bradford, D65 -> D50: the published matrix (B. Lindbloom, "Chromatic Adaptation",
// brucelindbloom.com, Bradford D65 -> D50 with D65 = (0.95047, 1, 1.08883), D50 = (0.96422, 1,
// 0.82521)), 7 decimals.
TEST(Bradford, MatchesThePublishedD65ToD50Matrix) {
  const Xyz d65{0.95047, 1.0, 1.08883}, d50{0.96422, 1.0, 0.82521};
  const double published[3][3] = {{1.0478112, 0.0228866, -0.0501270},
                                  {0.0295424, 0.9904844, -0.0170491},
                                  {-0.0092345, 0.0150436, 0.7521316}};
  const Xyz unit[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int c = 0; c < 3; ++c) {
    const Xyz col = BradfordAdapt(unit[c], d65, d50);
    EXPECT_NEAR(col.X, published[0][c], 1e-6) << c;
    EXPECT_NEAR(col.Y, published[1][c], 1e-6) << c;
    EXPECT_NEAR(col.Z, published[2][c], 1e-6) << c;
  }
  const Xyz w = BradfordAdapt(d65, d65, d50);
  EXPECT_NEAR(w.X, d50.X, 1e-14);
  EXPECT_NEAR(w.Y, d50.Y, 1e-14);
  EXPECT_NEAR(w.Z, d50.Z, 1e-14);
  const Xyz same = BradfordAdapt(Xyz{0.2, 0.3, 0.4}, d65, d65);
  EXPECT_NEAR(same.X, 0.2, 1e-15);
  EXPECT_NEAR(same.Z, 0.4, 1e-15);
}

// Colour error of the band reading on the 33-band grid for a smooth red-ish reflectance: XYZ with
// the spline-read bands against the exact 1 nm integral of the true spectrum, and against reading
// the bands as 10-nm boxes (a Riemann sum). Measured values are printed; the bound is on the spline.
double RedCloth(double w) { return 0.05 + 0.55 / (1.0 + std::exp(-(w - 600.0) / 12.0)); }

TEST(Colour, SplineReadingOfBandsIsCloseToTheTrueSpectrum) {
  const SpectralGrid grid;
  std::vector<double> v;
  for (double w : grid.wavelengths()) v.push_back(RedCloth(w));
  for (Illuminant ill : {Illuminant::kE, Illuminant::kD65}) {
    // Exact: the true spectrum at 1 nm (held constant beyond 390..710, as the band reading is).
    Xyz exact;
    double norm = 0, box_x = 0, box_y = 0, box_z = 0;
    for (const CmfRow& row : Cie1931Observer2Deg()) {
      const double s = IlluminantSpd(ill, row.wavelength_nm);
      const double wl = std::clamp(row.wavelength_nm, 390.0, 710.0);
      const double r = RedCloth(wl);
      exact.X += r * s * row.xbar;
      exact.Y += r * s * row.ybar;
      exact.Z += r * s * row.zbar;
      norm += s * row.ybar;
      // Box reading: the nearest band's value.
      const size_t band = size_t(std::lround(std::clamp((row.wavelength_nm - 390.0) / 10.0, 0.0, 32.0)));
      box_x += v[band] * s * row.xbar;
      box_y += v[band] * s * row.ybar;
      box_z += v[band] * s * row.zbar;
    }
    exact = {exact.X / norm, exact.Y / norm, exact.Z / norm};
    const Xyz box{box_x / norm, box_y / norm, box_z / norm};
    const Xyz spline = XyzIntegrator(grid, ill).Apply(v);
    auto err = [&](const Xyz& a) {
      return std::max({std::fabs(a.X - exact.X), std::fabs(a.Y - exact.Y), std::fabs(a.Z - exact.Z)});
    };
    std::printf("%s: exact %s; max |dXYZ| spline %.3g, 10-nm boxes %.3g\n", IlluminantName(ill),
                exact.ToString().c_str(), err(spline), err(box));
    EXPECT_LT(err(spline), 1.5e-6) << IlluminantName(ill);  // measured 6.3e-7 (E), 4.1e-7 (D65)
    EXPECT_LT(err(spline), 0.25 * err(box)) << IlluminantName(ill);
  }
}

}  // namespace
}  // namespace weft
