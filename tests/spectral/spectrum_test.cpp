// SpectralGrid validation and the natural cubic spline of Spectrum.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "core/spectral/spectrum.h"

namespace weft {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SpectralGrid, DefaultIs33BandsFrom390To710In10nmSteps) {
  const SpectralGrid grid;
  ASSERT_EQ(grid.size(), 33u);
  for (size_t i = 0; i < grid.size(); ++i) EXPECT_EQ(grid[i], 390.0 + 10.0 * double(i)) << i;
  EXPECT_EQ(grid.wavelengths().back(), 710.0);
}

TEST(SpectralGrid, AcceptsAnyStrictlyIncreasingListInRange) {
  StatusOr<SpectralGrid> g = SpectralGrid::FromWavelengths({300, 455.5, 456, 1000});
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  EXPECT_EQ(g->size(), 4u);
  EXPECT_EQ((*g)[1], 455.5);
  EXPECT_TRUE(SpectralGrid::FromWavelengths({550}).ok());
}

void ExpectInvalid(const StatusOr<SpectralGrid>& g, const std::string& message_start) {
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(g.status().message().rfind(message_start, 0), 0u) << g.status().ToString();
}

TEST(SpectralGrid, ErrorsNameTheFieldAndTheOffendingEntry) {
  ExpectInvalid(SpectralGrid::FromWavelengths({}), "wavelengths_nm: ");
  ExpectInvalid(SpectralGrid::FromWavelengths({400, kNaN}), "wavelengths_nm[1]: must be finite");
  ExpectInvalid(SpectralGrid::FromWavelengths({400, 500, 500}),
                "wavelengths_nm[2]: wavelengths must be strictly increasing");
  ExpectInvalid(SpectralGrid::FromWavelengths({400, 390}), "wavelengths_nm[1]: wavelengths must be strictly");
  ExpectInvalid(SpectralGrid::FromWavelengths({299.9, 400}), "wavelengths_nm[0]: must be in [300, 1000] nm");
  ExpectInvalid(SpectralGrid::FromWavelengths({400, 1000.5}), "wavelengths_nm[1]: must be in [300, 1000]");
  ExpectInvalid(SpectralGrid::FromWavelengths({400, std::numeric_limits<double>::infinity()}),
                "wavelengths_nm[1]: must be finite");
  ExpectInvalid(SpectralGrid::FromWavelengths({}, "job.spectral_grid.wavelengths_nm"),
                "job.spectral_grid.wavelengths_nm: ");
  ExpectInvalid(SpectralGrid::FromWavelengths({500, 400}, "job.grid"), "job.grid[1]: ");
}

TEST(Spectrum, ErrorsNameTheField) {
  StatusOr<Spectrum> s = Spectrum::FromSamples({400, 500}, {1.0}, "medium.host_absorption");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message().rfind("medium.host_absorption.values: must have one value per", 0), 0u)
      << s.status().ToString();
  s = Spectrum::FromSamples({}, {});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message().rfind("spectrum.wavelengths_nm: ", 0), 0u) << s.status().ToString();
  s = Spectrum::FromSamples({400, 500}, {1.0, kNaN});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message().rfind("spectrum.values[1]: must be finite", 0), 0u) << s.status().ToString();
  s = Spectrum::FromSamples({500, 400}, {1.0, 2.0});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message().rfind("spectrum.wavelengths_nm[1]: wavelengths must be strictly", 0), 0u)
      << s.status().ToString();
}

TEST(Spectrum, ConstantAndSingleSampleAreConstantEverywhere) {
  const Spectrum c(0.25);
  for (double w : {200.0, 390.0, 555.5, 2000.0}) EXPECT_EQ(c(w), 0.25);
  StatusOr<Spectrum> one = Spectrum::FromSamples({600}, {0.7});
  ASSERT_TRUE(one.ok());
  for (double w : {300.0, 600.0, 900.0}) EXPECT_EQ((*one)(w), 0.7);
  EXPECT_TRUE(std::isnan(c(kNaN)));
}

// Non-uniform nodes and random values: the spline passes through every sample exactly, and is
// held at the end values beyond the ends.
TEST(Spectrum, InterpolatesTheSamplesExactlyAndIsConstantBeyondTheEnds) {
  Rng rng(7);
  std::vector<double> wl, v;
  double w = 380.0;
  for (int i = 0; i < 25; ++i) {
    wl.push_back(w);
    v.push_back(rng.Uniform());
    w += 2.0 + 20.0 * rng.Uniform();
  }
  StatusOr<Spectrum> s = Spectrum::FromSamples(wl, v);
  ASSERT_TRUE(s.ok());
  for (size_t i = 0; i < wl.size(); ++i) EXPECT_NEAR((*s)(wl[i]), v[i], 1e-15) << i;
  EXPECT_EQ((*s)(wl.front() - 50.0), v.front());
  EXPECT_EQ((*s)(wl.back() + 50.0), v.back());
  const std::vector<double> sampled = s->Sample(*SpectralGrid::FromWavelengths(wl));
  for (size_t i = 0; i < wl.size(); ++i) EXPECT_NEAR(sampled[i], v[i], 1e-15) << i;
}

// A natural spline through samples of a linear function is that line (the second derivatives are
// all zero), on any node set. (It does not reproduce quadratics or cubics: its end conditions force
// s'' = 0 there.)
TEST(Spectrum, ReproducesLinearFunctionsExactly) {
  const std::vector<double> wl = {390, 397, 420, 421, 460, 530, 611, 700, 710};
  std::vector<double> v;
  for (double w : wl) v.push_back(0.3 - 0.0021 * (w - 500.0));
  StatusOr<Spectrum> s = Spectrum::FromSamples(wl, v);
  ASSERT_TRUE(s.ok());
  for (double w = 390.0; w <= 710.0; w += 0.7) EXPECT_NEAR((*s)(w), 0.3 - 0.0021 * (w - 500.0), 1e-13) << w;
}

// The defining properties of the natural cubic spline, checked with finite differences (errors
// O(h) = 1e-3 relative to the size of s'' ~ 1e-3/nm^2): s'' vanishes at both ends and is continuous
// at the interior nodes, as is s'.
TEST(Spectrum, IsC2WithZeroSecondDerivativeAtTheEnds) {
  const std::vector<double> wl = {400, 410, 425, 440, 470, 480, 500};
  const std::vector<double> v = {0.1, 0.5, 0.2, 0.9, 0.4, 0.45, 0.05};
  StatusOr<Spectrum> s = Spectrum::FromSamples(wl, v);
  ASSERT_TRUE(s.ok());
  const double h = 1e-3;
  auto d2_right = [&](double x) { return ((*s)(x + 2 * h) - 2 * (*s)(x + h) + (*s)(x)) / (h * h); };
  auto d2_left = [&](double x) { return ((*s)(x) - 2 * (*s)(x - h) + (*s)(x - 2 * h)) / (h * h); };
  auto d1_right = [&](double x) { return ((*s)(x + h) - (*s)(x)) / h; };
  auto d1_left = [&](double x) { return ((*s)(x) - (*s)(x - h)) / h; };
  EXPECT_NEAR(d2_right(wl.front()), 0.0, 1e-4);
  EXPECT_NEAR(d2_left(wl.back()), 0.0, 1e-4);
  double max_d2 = 0;
  for (size_t i = 1; i + 1 < wl.size(); ++i) {
    EXPECT_NEAR(d2_left(wl[i]), d2_right(wl[i]), 2e-4) << "node " << wl[i];
    EXPECT_NEAR(d1_left(wl[i]), d1_right(wl[i]), 1e-4) << "node " << wl[i];
    max_d2 = std::max(max_d2, std::fabs(d2_right(wl[i])));
  }
  EXPECT_GT(max_d2, 1e-3);  // the spline does bend here: the checks above are not vacuous
}

// A smooth reflectance-like spectrum (a broad Gaussian band on a slope) sampled on the 33-band grid,
// read back at 1 nm over 390..710 nm: the spline against linear interpolation. Measured (this
// test prints them): max |error| spline 5.1e-5, linear 6.6e-3; RMS spline 1.3e-5, linear 1.8e-3.
// The bounds below are those numbers rounded up, so a regression in the spline shows.
double Smooth(double w) { return 0.2 + 0.0004 * (w - 390.0) + 0.5 * std::exp(-0.5 * std::pow((w - 600.0) / 30.0, 2)); }

TEST(Spectrum, SplineIsMoreAccurateThanLinearOnThe33BandGrid) {
  const SpectralGrid grid;
  std::vector<double> v;
  for (double w : grid.wavelengths()) v.push_back(Smooth(w));
  StatusOr<Spectrum> s = Spectrum::FromSamples(grid.wavelengths(), v);
  ASSERT_TRUE(s.ok());
  double max_spline = 0, max_linear = 0, ss_spline = 0, ss_linear = 0;
  int n = 0;
  for (int w = 390; w <= 710; ++w) {
    const size_t i = std::min<size_t>(size_t((w - 390) / 10), grid.size() - 2);
    const double f = (w - grid[i]) / 10.0;
    const double linear = (1 - f) * v[i] + f * v[i + 1];
    const double es = (*s)(w) - Smooth(w), el = linear - Smooth(w);
    max_spline = std::max(max_spline, std::fabs(es));
    max_linear = std::max(max_linear, std::fabs(el));
    ss_spline += es * es;
    ss_linear += el * el;
    ++n;
  }
  const double rms_spline = std::sqrt(ss_spline / n), rms_linear = std::sqrt(ss_linear / n);
  std::printf("33-band grid, smooth spectrum: max|err| spline %.3g linear %.3g; rms spline %.3g linear %.3g\n",
              max_spline, max_linear, rms_spline, rms_linear);
  EXPECT_LT(max_spline, 6e-5);
  EXPECT_LT(rms_spline, 1.5e-5);
  EXPECT_LT(max_spline, 0.02 * max_linear);
  EXPECT_LT(rms_spline, 0.02 * rms_linear);
}

// In the interior (away from the natural end conditions) the spline error of a smooth function
// falls as h^4: halving the spacing divides it by ~16.
TEST(Spectrum, InteriorErrorConvergesAtFourthOrder) {
  auto interior_max_error = [](double step) {
    std::vector<double> wl, v;
    for (double w = 390.0; w <= 710.0 + 1e-9; w += step) {
      wl.push_back(w);
      v.push_back(Smooth(w));
    }
    StatusOr<Spectrum> s = Spectrum::FromSamples(wl, v);
    double e = 0;
    for (double w = 500.0; w <= 650.0; w += 0.25) e = std::max(e, std::fabs((*s)(w) - Smooth(w)));
    return e;
  };
  const double e10 = interior_max_error(10.0), e5 = interior_max_error(5.0), e25 = interior_max_error(2.5);
  std::printf("interior max error: h=10 %.3g, h=5 %.3g, h=2.5 %.3g\n", e10, e5, e25);
  EXPECT_NEAR(e10 / e5, 16.0, 3.0) << e10 << " " << e5;
  EXPECT_NEAR(e5 / e25, 16.0, 3.0) << e5 << " " << e25;
}

}  // namespace
}  // namespace weft
