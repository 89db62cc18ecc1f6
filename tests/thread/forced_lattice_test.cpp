// The forced exits' directions as a shifted rank-1 lattice (core/thread/forced_lattice.h): the
// generator is the maximin one (checked against a brute-force search and the densest packing), a
// collision's points are stratified in both coordinates and
// each point is uniform on its own, and the tracer with the lattice agrees with independent
// directions bin by bin and band by band within Monte Carlo error (independent seeds).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "core/base/rng.h"
#include "core/thread/forced_lattice.h"
#include "core/thread/tracer.h"
#include "tests/thread/thread_test_util.h"
#include "tests/thread/traced_bins.h"

namespace weft::thread {
namespace {

using testing::Binned;
using testing::HgBand;
using testing::TraceBinned;
using testing::TwoSidedZ;

TEST(ForcedLattice, GeneratorIsTheMaximinOne) {
  EXPECT_EQ(LatticeGenerator(1), 0u);
  EXPECT_EQ(LatticeGenerator(2), 1u);
  EXPECT_EQ(LatticeGenerator(64), 19u);  // the example's forced_exits
  for (int m = 2; m <= kMaxLatticePoints; ++m) {
    const uint32_t g = LatticeGenerator(m);
    ASSERT_GT(g, 0u) << m;
    EXPECT_EQ(std::gcd(static_cast<int>(g), m), 1) << m;
    const double d = LatticeMinDistance(m, g);
    for (int h = 1; h < m; ++h) {
      if (std::gcd(h, m) == 1) {
        EXPECT_LE(LatticeMinDistance(m, static_cast<uint32_t>(h)), d * (1 + 1e-12)) << m << " " << h;
      }
    }
    // Against the densest packing of m points on the unit torus (hexagonal: sqrt(2 / (sqrt 3 m)),
    // an upper bound): 0.54-0.98 of it here for m = 3..64 (small m with few generators lowest), and
    // far from the worst generator (g = 1: all points on the diagonal, sqrt 2 / m apart).
    const double hex = std::sqrt(2 / (std::sqrt(3.0) * m));
    EXPECT_LE(d, hex * (1 + 1e-12)) << m;
    if (m >= 3) {
      EXPECT_GT(d, 0.5 * hex) << m;
    }
    if (m >= 16) {
      EXPECT_GT(d, 2 * LatticeMinDistance(m, 1)) << m;
    }
  }
  EXPECT_GT(LatticeMinDistance(64, 19), 0.88 * std::sqrt(2 / (std::sqrt(3.0) * 64)));
  EXPECT_EQ(LatticeGenerator(0), 0u);
  EXPECT_EQ(LatticeGenerator(kMaxLatticePoints + 1), 0u);
}

TEST(ForcedLattice, PointsAreStratifiedAndEachIsUniform) {
  Rng rng(3, 0, 0);
  for (int m : {7, 16, 64}) {
    const uint32_t g = LatticeGenerator(m);
    // Every shift: one point in each 1/m stratum of u and of the azimuth.
    for (int rep = 0; rep < 200; ++rep) {
      const LatticeShift s{rng.Uniform(), static_cast<uint32_t>(rng.NextU64() >> 32)};
      std::vector<int> nu(m, 0), nphi(m, 0);
      for (int i = 0; i < m; ++i) {
        double u;
        uint32_t bits;
        LatticePoint(m, g, i, s, &u, &bits);
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
        // The strata relative to the shift: (u - U) mod 1 and (bits - V) mod 2^32.
        const double du = u - s.u < 0 ? u - s.u + 1 : u - s.u;
        nu[std::min(m - 1, static_cast<int>(du * m + 1e-9))]++;
        const uint64_t dv = static_cast<uint32_t>(bits - s.v);
        nphi[static_cast<int>((dv * static_cast<uint64_t>(m)) >> 32)]++;
      }
      for (int j = 0; j < m; ++j) {
        ASSERT_EQ(nu[j], 1) << m << " " << j;
        ASSERT_EQ(nphi[j], 1) << m << " " << j;
      }
    }
    // Each point alone is uniform: point 3's u and azimuth over many shifts, in 10 bins each
    // (chi^2 with 9 degrees of freedom below its 1e-4 quantile, 33.7).
    const int n = 20000;
    std::vector<double> cu(10, 0), cp(10, 0);
    for (int r = 0; r < n; ++r) {
      const LatticeShift s{rng.Uniform(), static_cast<uint32_t>(rng.NextU64() >> 32)};
      double u;
      uint32_t bits;
      LatticePoint(m, g, 3 % m, s, &u, &bits);
      cu[static_cast<int>(u * 10)]++;
      cp[static_cast<int>((static_cast<uint64_t>(bits) * 10) >> 32)]++;
    }
    double chi_u = 0, chi_p = 0;
    for (int j = 0; j < 10; ++j) {
      chi_u += Sqr(cu[j] - n / 10.0) / (n / 10.0);
      chi_p += Sqr(cp[j] - n / 10.0) / (n / 10.0);
    }
    EXPECT_LT(chi_u, 33.7) << m;
    EXPECT_LT(chi_p, 33.7) << m;
  }
}

TEST(ForcedLattice, AgreesWithIndependentDirections) {
  ThreadModel m;
  m.radius_um = 40;
  m.bands = {HgBand(450, 0.15, 0.03, 0.85), HgBand(550, 0.10, 0.01, 0.6), HgBand(650, 0.05, 0.001, 0.3)};
  auto lat = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  auto iid = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  ASSERT_TRUE(lat.ok() && iid.ok());
  iid->SetForcedLattice(false);
  ASSERT_TRUE(lat->forced_lattice());
  const int photons = 60000, forced = 16;
  // Independent seeds.
  const Binned a = TraceBinned(*lat, 11, photons, forced, 0.02);
  const Binned b = TraceBinned(*iid, 12, photons, forced, 0.02);
  const testing::ZSummary z = testing::Compare(a.mean, a.se, b.mean, b.se, 0.2);
  ASSERT_GT(z.n, 60) << z.ToString();
  EXPECT_LT(z.max_abs_z, TwoSidedZ(1e-3 / z.n)) << z.ToString();
  for (size_t k = 0; k < m.bands.size(); ++k) {
    const double s = std::hypot(a.total_se[k], b.total_se[k]);
    EXPECT_LT(s, 0.025 * b.total_mean[k]) << k;
    EXPECT_LT(std::abs(a.total_mean[k] - b.total_mean[k]), 3.5 * s)
        << "band " << k << ": " << a.total_mean[k] << " vs " << b.total_mean[k] << " +- " << s;
  }
  // Same work: the same collisions and the same expected number of directions and records.
  EXPECT_NEAR(static_cast<double>(a.counters.forced_directions) / photons,
              static_cast<double>(b.counters.forced_directions) / photons,
              0.03 * static_cast<double>(b.counters.forced_directions) / photons);
  // The mean relative variance of the well-filled bins, printed only: in these coarse bins and
  // totals the path's variance dominates and the lattice gains a few per cent (1.065 at this
  // seed); its gain on the cotton example's fine table is measured in bench/README.md.
  double va = 0, vb = 0;
  int n = 0;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    if (b.mean[i] <= 0 || b.se[i] > 0.2 * b.mean[i] || a.mean[i] <= 0) continue;
    va += Sqr(a.se[i] / a.mean[i]);
    vb += Sqr(b.se[i] / b.mean[i]);
    ++n;
  }
  ASSERT_GT(n, 60);
  for (size_t k = 0; k < m.bands.size(); ++k)
    std::printf("band %zu total: %.5f +- %.5f (lattice) vs %.5f +- %.5f\n", k, a.total_mean[k], a.total_se[k],
                b.total_mean[k], b.total_se[k]);
  std::printf("lattice vs independent forced directions (%d forced exits, %d photons): %s; mean relative variance "
              "%.4g vs %.4g (ratio %.3f) over %d bins; directions/photon %.1f vs %.1f\n",
              forced, photons, z.ToString().c_str(), va / n, vb / n, vb / va, n,
              static_cast<double>(a.counters.forced_directions) / photons,
              static_cast<double>(b.counters.forced_directions) / photons);
}

}  // namespace
}  // namespace weft::thread
