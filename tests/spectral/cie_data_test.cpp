// Checks on the transcribed CIE tables: shape, published check sums, spot values from a second
// publication of the same standard, and D65 against its own defining construction.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/spectral/cie_data.h"

namespace weft {
namespace {

TEST(Cie1931Observer, Has471RowsAt1nmFrom360To830) {
  const auto t = Cie1931Observer2Deg();
  ASSERT_EQ(t.size(), 471u);
  for (size_t i = 0; i < t.size(); ++i) {
    ASSERT_EQ(t[i].wavelength_nm, kCmfFirstNm + double(i)) << i;
    EXPECT_GE(t[i].xbar, 0.0);
    EXPECT_GE(t[i].ybar, 0.0);
    EXPECT_GE(t[i].zbar, 0.0);
  }
  EXPECT_EQ(t.back().wavelength_nm, kCmfLastNm);
}

// The check sums of the 1 nm table (sum over 360..830 nm) as published with the CIE/CVRL data set
// (recorded e.g. in coloria-dev/color-data observers/assert-checksums.py). A single mistyped digit
// in the 7-significant-figure values would move a sum by >= 1e-7.
TEST(Cie1931Observer, SumsMatchThePublishedCheckSums) {
  double sx = 0, sy = 0, sz = 0;
  for (const CmfRow& r : Cie1931Observer2Deg()) {
    sx += r.xbar;
    sy += r.ybar;
    sz += r.zbar;
  }
  EXPECT_NEAR(sx, 106.865469489595, 1e-9);
  EXPECT_NEAR(sy, 106.856917101172, 1e-9);
  EXPECT_NEAR(sz, 106.892251278636, 1e-9);
  // The functions are normalised so that the equal-energy spectrum has X = Y = Z. In the 1 nm
  // table the sums agree to 3.3e-4 relative (the 1931 normalisation was done on the 5 nm,
  // 380-780 nm table, and the values are rounded); anything beyond 5e-4 would be a defect.
  EXPECT_NEAR(sx / sy, 1.0, 5e-4);
  EXPECT_NEAR(sz / sy, 1.0, 5e-4);
}

TEST(Cie1931Observer, YbarPeaksAt555nmWithValueOne) {
  const auto t = Cie1931Observer2Deg();
  size_t imax = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i].ybar > t[imax].ybar) imax = i;
  }
  EXPECT_EQ(t[imax].wavelength_nm, 555.0);
  EXPECT_EQ(t[imax].ybar, 1.0);
  // The neighbours are strictly below: the peak is unique.
  EXPECT_LT(t[imax - 1].ybar, 1.0);
  EXPECT_LT(t[imax + 1].ybar, 1.0);
}

// Spot values from the 5 nm abridged table of CIE 015:2004 Table T.4 (= CIE 15.2-1986 Table 2.1).
TEST(Cie1931Observer, AgreesWithThe5nmAbridgedTable) {
  struct Ref { double wl, x, y, z; };
  const Ref refs[] = {
      {380, 0.001368, 0.000039, 0.006450}, {400, 0.014310, 0.000396, 0.067850},
      {450, 0.336200, 0.038000, 1.772110}, {500, 0.004900, 0.323000, 0.272000},
      {550, 0.433450, 0.994950, 0.008750}, {600, 1.062200, 0.631000, 0.000800},
      {650, 0.283500, 0.107000, 0.000000}, {700, 0.011359, 0.004102, 0.000000},
      {780, 0.000042, 0.000015, 0.000000},
  };
  const auto t = Cie1931Observer2Deg();
  for (const Ref& r : refs) {
    const CmfRow& row = t[size_t(r.wl - kCmfFirstNm)];
    // The abridged table has 6 decimals: agreement to half a unit of the 6th.
    EXPECT_NEAR(row.xbar, r.x, 5e-7 + 1e-12) << r.wl;
    EXPECT_NEAR(row.ybar, r.y, 5e-7 + 1e-12) << r.wl;
    EXPECT_NEAR(row.zbar, r.z, 5e-7 + 1e-12) << r.wl;
  }
}

// S0, S1, S2 of the CIE daylight basis at 10 nm, 300..830 nm (CIE 015:2004 Table T.2).
const double kS0[] = {0.04, 6, 29.6, 55.3, 57.3, 61.8, 61.5, 68.8, 63.4, 65.8, 94.8, 104.8, 105.9, 96.8,
                      113.9, 125.6, 125.5, 121.3, 121.3, 113.5, 113.1, 110.8, 106.5, 108.8, 105.3, 104.4,
                      100, 96, 95.1, 89.1, 90.5, 90.3, 88.4, 84, 85.1, 81.9, 82.6, 84.9, 81.3, 71.9,
                      74.3, 76.4, 63.3, 71.7, 77, 65.2, 47.7, 68.6, 65, 66, 61, 53.3, 58.9, 61.9};
const double kS1[] = {0.02, 4.5, 22.4, 42, 40.6, 41.6, 38, 42.4, 38.5, 35, 43.4, 46.3, 43.9, 37.1, 36.7,
                      35.9, 32.6, 27.9, 24.3, 20.1, 16.2, 13.2, 8.6, 6.1, 4.2, 1.9, 0, -1.6, -3.5, -3.5,
                      -5.8, -7.2, -8.6, -9.5, -10.9, -10.7, -12, -14, -13.6, -12, -13.3, -12.9, -10.6,
                      -11.6, -12.2, -10.2, -7.8, -11.2, -10.4, -10.6, -9.7, -8.3, -9.3, -9.8};
const double kS2[] = {0, 2, 4, 8.5, 7.8, 6.7, 5.3, 6.1, 3, 1.2, -1.1, -0.5, -0.7, -1.2, -2.6, -2.9, -2.8,
                      -2.6, -2.6, -1.8, -1.5, -1.3, -1.2, -1, -0.5, -0.3, 0, 0.2, 0.5, 2.1, 3.2, 4.1,
                      4.7, 5.1, 6.7, 7.3, 8.6, 9.8, 10.2, 8.3, 9.6, 8.5, 7, 7.6, 8, 6.7, 5.2, 7.4, 6.8,
                      7, 6.4, 5.5, 6.1, 6.5};

// D65 by the construction of CIE 015:2004 (Table T.1 note 5): CCT 6500 K * 1.4388/1.4380, the
// daylight locus x_D(T), y_D(x_D), then M1, M2 rounded to 3 decimals, S = S0 + M1 S1 + M2 S2 every
// 10 nm, and linear interpolation for the 5 nm values in between. An independent check of the
// transcribed D65 table.
TEST(CieD65, MatchesItsDefiningDaylightConstruction) {
  const double t = 6500.0 * 1.4388 / 1.4380;
  const double xd = -4.6070e9 / (t * t * t) + 2.9678e6 / (t * t) + 0.09911e3 / t + 0.244063;
  const double yd = -3.0 * xd * xd + 2.870 * xd - 0.275;
  const double m = 0.0241 + 0.2562 * xd - 0.7341 * yd;
  const double m1 = std::round((-1.3515 - 1.7703 * xd + 5.9114 * yd) / m * 1000.0) / 1000.0;
  const double m2 = std::round((0.0300 - 31.4424 * xd + 30.0717 * yd) / m * 1000.0) / 1000.0;
  EXPECT_EQ(m1, -0.295);
  EXPECT_EQ(m2, -0.689);
  const auto d65 = CieD65Table();
  ASSERT_EQ(d65.size(), 107u);
  ASSERT_EQ(std::size(kS0), 54u);
  // The table is given to 3 decimals (4 significant figures below 10): half a unit of the 3rd.
  const double kTol = 5e-4 + 1e-9;
  for (size_t i = 0; i < 54; ++i) {
    EXPECT_EQ(d65[2 * i].wavelength_nm, 300.0 + 10.0 * double(i));
    EXPECT_NEAR(d65[2 * i].value, kS0[i] + m1 * kS1[i] + m2 * kS2[i], kTol) << d65[2 * i].wavelength_nm;
  }
  for (size_t i = 0; i + 1 < 54; ++i) {
    EXPECT_NEAR(d65[2 * i + 1].value, 0.5 * (d65[2 * i].value + d65[2 * i + 2].value), kTol)
        << d65[2 * i + 1].wavelength_nm;
  }
  EXPECT_EQ(d65[52].wavelength_nm, 560.0);
  EXPECT_EQ(d65[52].value, 100.0);
}

TEST(CieD65, InterpolatesLinearlyBetweenRowsAndIsZeroOutsideTheTable) {
  const auto d65 = CieD65Table();
  for (const SpdRow& r : d65) EXPECT_EQ(CieD65(r.wavelength_nm), r.value) << r.wavelength_nm;
  EXPECT_NEAR(CieD65(302.0), 0.6 * d65[0].value + 0.4 * d65[1].value, 1e-12);
  EXPECT_NEAR(CieD65(557.5), 0.5 * (d65[51].value + d65[52].value), 1e-12);
  EXPECT_EQ(CieD65(299.9), 0.0);
  EXPECT_EQ(CieD65(830.1), 0.0);
  EXPECT_EQ(CieD65(std::nan("")), 0.0);
}

TEST(Illuminant, ParsesNamesAndNamesTheFieldOnError) {
  EXPECT_EQ(*ParseIlluminant("E"), Illuminant::kE);
  EXPECT_EQ(*ParseIlluminant("d65"), Illuminant::kD65);
  StatusOr<Illuminant> bad = ParseIlluminant("F2", "render.illuminant");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message(), "render.illuminant: must be \"E\" or \"D65\", got \"F2\"");
  EXPECT_STREQ(IlluminantName(Illuminant::kD65), "D65");
  EXPECT_STREQ(IlluminantName(Illuminant::kE), "E");
  EXPECT_EQ(IlluminantSpd(Illuminant::kE, 432.1), 1.0);
  EXPECT_EQ(IlluminantSpd(Illuminant::kD65, 560.0), 100.0);
}

}  // namespace
}  // namespace weft
