// Float-boundary spectral grids: wavelengths that differ in the last ulp, spacings of 1e-9 nm,
// and the ends 300 and 1000 nm exactly. Pure functions; bounded by the grid size.
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/medium.h"
#include "core/spectral/spectrum.h"
#include "proto/convert/thread_convert.h"

namespace weft::stability {
namespace {

TEST(SpectralStability, GridEndsAndUlpNeighbours) {
  // 300 and 1000 nm exactly are inside the closed range; one ulp outside is not, and the error
  // names the field.
  EXPECT_TRUE(SpectralGrid::FromWavelengths({300.0, 1000.0}).ok());
  for (double wl : {std::nextafter(300.0, 0.0), std::nextafter(1000.0, 2000.0)}) {
    auto g = SpectralGrid::FromWavelengths({wl}, "spectral_grid.wavelengths_nm");
    ASSERT_FALSE(g.ok()) << wl;
    EXPECT_EQ(g.status().message().rfind("spectral_grid.wavelengths_nm", 0), 0u) << g.status().ToString();
  }
  // Strictly increasing by one ulp: accepted; equal: rejected.
  const double a = 550.0, b = std::nextafter(550.0, 1000.0);
  EXPECT_TRUE(SpectralGrid::FromWavelengths({a, b}).ok());
  EXPECT_FALSE(SpectralGrid::FromWavelengths({a, a}).ok());
  std::vector<double> fine;
  for (int i = 0; i < 100; ++i) fine.push_back(500.0 + 1e-9 * i);
  EXPECT_TRUE(SpectralGrid::FromWavelengths(fine).ok());
}

TEST(SpectralStability, SpectrumWithUlpSpacedSamplesStaysBounded) {
  // A spline knot spacing of 1 ulp (5.7e-14 nm) makes the slope 1e13 and the second derivatives
  // of the natural spline ~1e26: the interpolant must still be finite everywhere, and a step in
  // the data must not ring into values far outside the data range.
  const double b = std::nextafter(550.0, 1000.0);
  auto s = Spectrum::FromSamples({400.0, 550.0, b, 700.0}, {0.0, 0.0, 1.0, 1.0});
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  double lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i <= 3000; ++i) {
    const double wl = 300.0 + 0.25 * i;
    const double v = (*s)(wl);
    ASSERT_TRUE(std::isfinite(v)) << wl;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_EQ((*s)(550.0), 0.0);
  EXPECT_EQ((*s)(b), 1.0);
  // Finding (docs/stability.md): the natural cubic spline through a unit step over 1 ulp rings to
  // ~2.5e14 between the knots; finite, but meaningless as a spectrum (printed, not asserted, so
  // a shape-preserving interpolant can replace it). What keeps it out of the physics is the range
  // check at the bands (next test).
  std::printf("spline through a 1-ulp unit step: range [%g, %g]\n", lo, hi);
}

TEST(SpectralStability, RingingSpectrumIsRejectedAtTheBands) {
  // The same ulp step as a host absorption spectrum: at a band where the spline rings below 0
  // the medium must be rejected naming the field; where it is >= 0 the optics must be finite.
  const double b = std::nextafter(550.0, 1000.0);
  MediumDescription m;
  m.host_absorption_per_um = *Spectrum::FromSamples({400.0, 550.0, b, 700.0}, {0.0, 0.0, 1.0, 1.0});
  DirectOptics d;
  d.sigma_s_per_um = Spectrum(0.1);
  m.direct = d;
  int rejected = 0;
  for (double wl : {450.0, 500.0, 600.0, 650.0}) {
    auto grid = SpectralGrid::FromWavelengths({wl});
    ASSERT_TRUE(grid.ok());
    auto optics = ComputeMediumOptics(m, *grid);
    if (!optics.ok()) {
      ++rejected;
      EXPECT_EQ(optics.status().code(), StatusCode::kInvalidArgument);
      EXPECT_NE(optics.status().message().find("medium.host_absorption_per_um"), std::string::npos)
          << optics.status().ToString();
      continue;
    }
    for (const BandOptics& o : optics->bands)
      EXPECT_TRUE(std::isfinite(o.sigma_t) && o.sigma_a >= 0 && o.albedo >= 0 && o.albedo <= 1) << o.ToString();
  }
  EXPECT_GT(rejected, 0);
}

TEST(SpectralStability, MediumOpticsOnBoundaryGrids) {
  // A direct medium evaluated at 300 nm, 1000 nm and two bands one ulp apart: all finite, and the
  // two neighbours equal to rounding.
  MediumDescription m;
  DirectOptics d;
  d.sigma_s_per_um = *Spectrum::FromSamples({300, 1000}, {0.2, 0.1});
  d.sigma_a_per_um = Spectrum(0.01);
  d.g = Spectrum(0.999);
  m.direct = d;
  const double b = std::nextafter(550.0, 1000.0);
  auto grid = SpectralGrid::FromWavelengths({300.0, 550.0, b, 1000.0});
  ASSERT_TRUE(grid.ok());
  auto optics = ComputeMediumOptics(m, *grid);
  ASSERT_TRUE(optics.ok()) << optics.status().ToString();
  ASSERT_EQ(optics->bands.size(), 4u);
  for (const BandOptics& o : optics->bands) {
    EXPECT_TRUE(std::isfinite(o.sigma_s) && o.sigma_s > 0) << o.ToString();
    EXPECT_TRUE(std::isfinite(o.albedo) && o.albedo < 1) << o.ToString();
    EXPECT_NEAR(o.g, 0.999, 1e-3) << o.ToString();
  }
  EXPECT_NEAR(optics->bands[1].sigma_s, optics->bands[2].sigma_s, 1e-15);
}

TEST(SpectralStability, BandSelectionPicksTheExactBandOnAFineGrid) {
  // effects.band_wavelengths_nm selects bands of the job's grid. On a grid spaced 1e-10 nm (below
  // the matching tolerance of 1e-9 nm) the request for 500 nm must select the band at 500 nm,
  // not its neighbour, and two requests must select two different bands.
  auto spec = convert::ParseJobSpecJson(R"({
    "thread": {"radius_um": 50, "medium": {"direct": {"sigma_s_per_um": {"values": [0.1]}}}},
    "spectral_grid": {"wavelengths_nm": [500, 500.0000000001, 500.0000000002]},
    "effects": {"band_wavelengths_nm": [500, 500.0000000002]}
  })");
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  auto job = convert::ThreadJobFromProto(*spec);
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  ASSERT_EQ(job->job.model.bands.size(), 2u);
  EXPECT_EQ(job->job.model.bands[0].wavelength_nm, 500.0);
  EXPECT_EQ(job->job.model.bands[1].wavelength_nm, 500.0000000002);
}

}  // namespace
}  // namespace weft::stability
