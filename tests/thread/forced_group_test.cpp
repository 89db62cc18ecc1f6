// The forced exits' group bound (tracer.h, "Forced-exit roulette"): with the lattice, groups of
// ThreadTracer::kForcedGroup consecutive lattice points share a stratum of the phase sample u,
// hence a band of polar cosines mu about the incoming direction, and no direction of that cone
// band reaches the wall sooner than ThreadWall::MinDistanceInCone; the group is rouletted on the
// bound that distance gives before any of its directions is sampled. Tested: each piece is a true
// bound (the u ranges of LatticeGroupURanges hold every point's u, PhaseBandOfU's mu band every
// sample of those u, MinDistanceInCone every wall distance of the band's directions, including
// points on the wall, at the axis and directions along the axis), the bound is tight where it
// should be (along the outward radius it is the distance to the wall), and the tracer with the
// group bound agrees with the tracer without it bin by bin and band by band within Monte Carlo
// error while sampling fewer directions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/thread/cylinder.h"
#include "core/thread/forced_lattice.h"
#include "core/thread/tracer.h"
#include "core/transport/direction.h"
#include "tests/thread/thread_test_util.h"
#include "tests/thread/traced_bins.h"

namespace weft::thread {
namespace {

using testing::Binned;
using testing::HgBand;
using testing::TraceBinned;
using testing::TwoSidedZ;

// A unit direction at polar cosine mu and azimuth phi about the unit vector d.
Vec3 AboutAxis(const Vec3& d, double mu, double phi) {
  return RotateDirection(d, mu, std::cos(phi), std::sin(phi));
}

TEST(ForcedGroupBound, MinDistanceInConeIsBelowEveryWallDistanceOfTheBand) {
  const double R = 100;
  const ThreadWall wall(R, 1.557);
  Rng rng(21, 0, 0);
  int tight = 0;
  for (int i = 0; i < 200000; ++i) {
    // Points anywhere inside, a quarter within rounding of the wall, some at the axis.
    const double rad = i % 97 == 0 ? 0.0
                       : i % 4 == 0 ? R * (1 - std::exp(-30 * rng.Uniform()))
                                    : R * std::sqrt(rng.Uniform());
    const double ang = kTwoPi * rng.Uniform();
    const Vec3 q(rad * std::cos(ang), rad * std::sin(ang), 0);
    // d anywhere, some along the axis; a band [lo, hi] of polar cosines about d (some narrow,
    // some reaching +-1).
    const double z = i % 53 == 0 ? 1.0 : 2 * rng.Uniform() - 1, ph = kTwoPi * rng.Uniform();
    const double sz = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3 d(sz * std::cos(ph), sz * std::sin(ph), z);
    double lo = 2 * rng.Uniform() - 1, hi = i % 3 == 0 ? std::min(1.0, lo + 0.05 * rng.Uniform()) : 2 * rng.Uniform() - 1;
    if (lo > hi) std::swap(lo, hi);
    if (i % 11 == 0) hi = 1.0;
    const double tmin = wall.MinDistanceInCone(q, d, lo, hi);
    ASSERT_GE(tmin, wall.MinDistanceToWall(q));
    // Directions of the band, its ends included, at random azimuths and at the azimuth nearest
    // the outward radius (where the wall is nearest).
    for (int k = 0; k < 8; ++k) {
      const double mu = k == 0 ? lo : k == 1 ? hi : lo + (hi - lo) * rng.Uniform();
      const Vec3 w = AboutAxis(d, mu, kTwoPi * rng.Uniform());
      ASSERT_LE(tmin, wall.Exit(q, w).t) << rad << " " << z << " [" << lo << ", " << hi << "] " << mu;
    }
    if (rad > 0) {
      // The band's direction closest to the outward radius n: in the plane of d and n.
      const Vec3 n(q.x / rad, q.y / rad, 0);
      const double dn = Dot(d, n);
      const double mu = std::clamp(dn, lo, hi);
      const Vec3 perp = n - d * dn;
      if (Length(perp) > 1e-6) {
        const Vec3 e = Normalize(perp);
        const Vec3 w = Normalize(d * mu + e * std::sqrt(std::max(0.0, 1 - mu * mu)));
        ASSERT_LE(tmin, wall.Exit(q, w).t);
        tight += wall.Exit(q, w).t <= tmin * (1 + 1e-6) + 1e-9 * R;
      }
    }
  }
  // Along the outward radius the bound is the distance to the wall itself, whatever the band
  // around it.
  for (double rad : {0.0, 10.0, 99.0, 100.0}) {
    const Vec3 q(rad, 0, 0);
    const Vec3 d(1, 0, 0);
    EXPECT_NEAR(wall.MinDistanceInCone(q, d, 0.9, 1.0), R - rad, 1e-9 * R) << rad;
  }
  // Pointing away from the nearest wall point in a narrow cone: at least the half chord.
  const Vec3 q(90, 0, 0);
  EXPECT_GE(wall.MinDistanceInCone(q, Vec3(-1, 0, 0), 0.99, 1.0), std::sqrt(100.0 * 100 - 90 * 90) * (1 - 1e-6));
  // The bound is attained on a good share of the tests (it is the plane's distance there).
  EXPECT_GT(tight, 1000);
}

TEST(ForcedGroupBound, LatticeGroupRangesHoldEveryPointsU) {
  Rng rng(22, 0, 0);
  for (int M : {7, 48, 64}) {
    const LatticeOffsets& o = LatticeOffsetsFor(M);
    for (int trial = 0; trial < 2000; ++trial) {
      LatticeShift s{trial == 0 ? 0.0 : trial == 1 ? std::nextafter(1.0, 0.0) : rng.Uniform(),
                     static_cast<uint32_t>(rng.NextU64() >> 32)};
      for (int m = 0; m < M; m += 4) {
        const int n = std::min(1 + static_cast<int>(rng.UniformInt(16)), M - m);
        double ab[4];
        const int ranges = LatticeGroupURanges(o, m, n, s, ab);
        ASSERT_TRUE(ranges == 1 || ranges == 2);
        for (int r = 0; r < ranges; ++r) {
          ASSERT_LE(0.0, ab[2 * r]);
          ASSERT_LE(ab[2 * r], ab[2 * r + 1]);
          ASSERT_LE(ab[2 * r + 1], 1.0);
        }
        for (int i = m; i < m + n; ++i) {
          double u;
          uint32_t bits;
          LatticePointAt(o, i, s, &u, &bits);
          bool in = false;
          for (int r = 0; r < ranges; ++r) in = in || (u >= ab[2 * r] && u <= ab[2 * r + 1]);
          ASSERT_TRUE(in) << M << " " << m << " " << n << " " << i << " u " << u;
        }
      }
    }
  }
}

TEST(ForcedGroupBound, PhaseBandOfUHoldsEverySample) {
  ThreadModel m;
  m.radius_um = 40;
  // Strongly forward, mildly forward, isotropic-like and backward bands.
  m.bands = {HgBand(450, 0.15, 0.03, 0.95), HgBand(550, 0.10, 0.01, 0.6), HgBand(600, 0.1, 0.0, 0.0),
             HgBand(650, 0.05, 0.001, -0.5)};
  auto tr = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  ASSERT_TRUE(tr.ok());
  const SpectralPhaseTable& ph = tr->phase_table();
  Rng rng(23, 0, 0);
  for (size_t b = 0; b < m.bands.size(); ++b) {
    double width = 0;
    for (int trial = 0; trial < 20000; ++trial) {
      double a = rng.Uniform(), c = std::min(1.0, a + 0.3 * rng.Uniform());
      if (trial % 50 == 0) a = 0.0;
      if (trial % 70 == 0) c = 1.0;
      double lo, hi;
      tr->PhaseBandOfU(b, a, c, &lo, &hi);
      ASSERT_LE(lo, hi);
      width += hi - lo;
      double us[20];
      for (int k = 0; k < 16; ++k) us[k] = a + (c - a) * rng.Uniform();
      us[16] = a;
      us[17] = c < 1.0 ? c : std::nextafter(1.0, 0.0);
      us[18] = std::nextafter(a, 1.0) <= c ? std::nextafter(a, 1.0) : a;
      us[19] = std::nextafter(us[17], 0.0) >= a ? std::nextafter(us[17], 0.0) : a;
      double mu[20];
      uint32_t lo_idx[20];
      ph.SampleBatch(b, us, 20, mu, lo_idx);
      for (int k = 0; k < 20; ++k) {
        ASSERT_GE(mu[k], lo) << b << " u " << us[k] << " in [" << a << ", " << c << "]";
        ASSERT_LE(mu[k], hi) << b << " u " << us[k] << " in [" << a << ", " << c << "]";
        ASSERT_EQ(mu[k], ph.Sample(b, us[k]));
      }
    }
    // Not vacuous: the bands are narrower than [-1, 1] on average.
    EXPECT_LT(width / 20000, 1.5) << b;
  }
}

TEST(ForcedGroupBound, AgreesWithoutTheGroupBoundAndSamplesFewerDirections) {
  ThreadModel m;
  m.radius_um = 40;
  m.bands = {HgBand(450, 0.15, 0.03, 0.85), HgBand(550, 0.10, 0.01, 0.6), HgBand(650, 0.05, 0.001, 0.3)};
  auto on = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  auto off = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  ASSERT_TRUE(on.ok() && off.ok());
  off->SetForcedGroupBound(false);
  const int photons = 60000, forced = 16;
  // Independent seeds.
  const Binned a = TraceBinned(*on, 31, photons, forced, 0.02);
  const Binned b = TraceBinned(*off, 32, photons, forced, 0.02);
  const testing::ZSummary z = testing::Compare(a.mean, a.se, b.mean, b.se, 0.2);
  ASSERT_GT(z.n, 60) << z.ToString();
  EXPECT_LT(z.max_abs_z, TwoSidedZ(1e-3 / z.n)) << z.ToString();
  for (size_t k = 0; k < m.bands.size(); ++k) {
    const double s = std::hypot(a.total_se[k], b.total_se[k]);
    EXPECT_LT(s, 0.025 * b.total_mean[k]) << k;
    EXPECT_LT(std::abs(a.total_mean[k] - b.total_mean[k]), 3.5 * s)
        << "band " << k << ": " << a.total_mean[k] << " vs " << b.total_mean[k] << " +- " << s;
  }
  // The group bound drops directions before they are sampled; the records it keeps are as many.
  const double dir_on = static_cast<double>(a.counters.forced_directions) / photons;
  const double dir_off = static_cast<double>(b.counters.forced_directions) / photons;
  EXPECT_LT(dir_on, 0.9 * dir_off) << dir_on << " vs " << dir_off;
  EXPECT_NEAR(a.records_per_photon, b.records_per_photon, 0.03 * b.records_per_photon);
  std::printf("group bound on vs off: %s (Bonferroni bound %.2f); directions/photon %.1f vs %.1f, "
              "records/photon %.2f vs %.2f\n",
              z.ToString().c_str(), TwoSidedZ(1e-3 / z.n), dir_on, dir_off, a.records_per_photon,
              b.records_per_photon);
}

}  // namespace
}  // namespace weft::thread
