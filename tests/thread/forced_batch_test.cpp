// The forced exits' batched per-direction work (core/thread/forced_batch.h) gives the scalar code's
// bits: the rotation in a precomputed frame (direction.h) against RotateDirection, the tabulated
// lattice offsets (forced_lattice.h) against LatticePoint, the vector kernel (AVX2 and baseline,
// azimuths given or from their bits) against AzimuthFromBits, RotateDirection,
// ThreadWall::ExitDistanceAndCosine and the tracer's tests for random and
// edge cases (axial and near-axial directions, grazing ones, points on the wall and at the centre),
// and SurvivesExp against RouletteSurvives on the exact bound, including bounds within a few ulp of
// the limit and of the draw.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/base/vec3.h"
#include "core/medium/phase.h"
#include "core/thread/band_math.h"
#include "core/thread/cylinder.h"
#include "core/thread/forced_batch.h"
#include "core/thread/forced_lattice.h"
#include "core/thread/spectral_phase.h"
#include "core/transport/direction.h"

namespace weft::thread {
namespace {

uint64_t BitsOf(double x) {
  uint64_t b;
  std::memcpy(&b, &x, sizeof(b));
  return b;
}

// Unit directions: random ones plus the poles, near-poles and the xy plane.
std::vector<Vec3> TestDirections(Rng& rng, int n_random) {
  std::vector<Vec3> ds = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}, Normalize(Vec3(1e-12, 0, 1)),
                          Normalize(Vec3(0, -3e-9, -1)), Normalize(Vec3(1, 1, 1e-14)), {0.6, 0.8, 0.0},
                          {0.6, 0.8, -0.0}};
  for (int i = 0; i < n_random; ++i) {
    const double z = 2 * rng.Uniform() - 1;
    const CosSin phi = SampleAzimuth(rng);
    const double s = std::sqrt(1 - z * z);
    ds.push_back({s * phi.c, s * phi.s, z});
  }
  return ds;
}

TEST(ForcedBatch, RotationInAPrecomputedFrameIsRotateDirection) {
  Rng rng(11);
  const double mus[] = {1.0, -1.0, 0.0, 1.0 - 0x1p-52, -1.0 + 0x1p-52, 0.3};
  for (const Vec3& d : TestDirections(rng, 2000)) {
    const RotationFrame f = FrameAround(d);
    for (int j = 0; j < 20; ++j) {
      const double mu = j < 6 ? mus[j] : 2 * rng.Uniform() - 1;
      const CosSin phi = SampleAzimuth(rng);
      const Vec3 a = RotateInFrame(f, mu, phi.c, phi.s), b = RotateDirection(d, mu, phi.c, phi.s);
      ASSERT_EQ(BitsOf(a.x), BitsOf(b.x));
      ASSERT_EQ(BitsOf(a.y), BitsOf(b.y));
      ASSERT_EQ(BitsOf(a.z), BitsOf(b.z));
    }
  }
}

TEST(ForcedBatch, TabulatedLatticeOffsetsAreLatticePoint) {
  Rng rng(12);
  for (int m = 1; m <= kMaxLatticePoints; ++m) {
    const LatticeOffsets& o = LatticeOffsetsFor(m);
    const uint32_t g = LatticeGenerator(m);
    for (int rep = 0; rep < 20; ++rep) {
      LatticeShift s{rep == 0 ? 0.0 : rng.Uniform(), rep == 1 ? 0xffffffffu : static_cast<uint32_t>(rng.NextU64())};
      if (rep == 2) s.u = 1.0 - 0x1p-53;
      for (int i = 0; i < m; ++i) {
        double u0, u1;
        uint32_t b0, b1;
        LatticePoint(m, g, i, s, &u0, &b0);
        LatticePointAt(o, i, s, &u1, &b1);
        ASSERT_EQ(BitsOf(u0), BitsOf(u1)) << m << " " << i;
        ASSERT_EQ(b0, b1) << m << " " << i;
      }
    }
  }
}

// The scalar path the kernel replaces (tracer.h before the batch): RotateDirection, then
// ThreadWall::ExitDistanceAndCosine and the tests on its results.
struct Scalar {
  Vec3 fd;
  double t, x;
  bool ok;
};
Scalar ScalarPath(const ThreadWall& wall, const Vec3& q, const Vec3& d, double mu, CosSin phi,
                  double tir_cos2, double sigma_min) {
  Scalar s;
  s.fd = RotateDirection(d, mu, phi.c, phi.s);
  double cos_inc;
  s.t = wall.ExitDistanceAndCosine(q, s.fd, &cos_inc);
  s.ok = std::isfinite(s.t) && !(cos_inc * cos_inc < tir_cos2);
  s.x = -sigma_min * s.t;
  return s;
}

void CheckKernel(internal::ForcedBatchKernel kernel, const char* name, bool from_bits) {
  SCOPED_TRACE(name);
  SCOPED_TRACE(from_bits ? "azimuths from bits" : "azimuths given");
  const auto& az = AzimuthTables();
  Rng rng(13);
  const double radius = 7.5, n_in = 1.557, sigma_min = 0.37;
  const ThreadWall wall(radius, n_in);
  const double eta = 1.0 / n_in, tir = (1.0 - eta * eta) * (1.0 - 1e-9);
  const ForcedBatchWall fw0{0, 0, radius, tir, -sigma_min};
  std::vector<Vec3> points = {{0, 0, 0}, {radius, 0, 0}, {0, -radius, 1}, {radius * 0.6, radius * 0.8, 0},
                              {radius * (1 - 1e-15), 0, 0}, {1e-300, 0, 0}};
  for (int i = 0; i < 300; ++i) {
    const double r = radius * std::sqrt(rng.Uniform()), a = kTwoPi * rng.Uniform();
    points.push_back({r * std::cos(a), r * std::sin(a), 0});
  }
  const std::vector<Vec3> dirs = TestDirections(rng, 60);
  int compared = 0, axial = 0, tir_dropped = 0;
  for (const Vec3& q : points) {
    // Grazing: the incoming direction tangent to the circle through q, and the same tilted.
    std::vector<Vec3> ds = dirs;
    const double r = std::sqrt(q.x * q.x + q.y * q.y);
    if (r > 0) {
      ds.push_back({-q.y / r, q.x / r, 0});
      ds.push_back(Normalize(Vec3(-q.y / r, q.x / r, 1e-3)));
    }
    for (const Vec3& d : ds) {
      const RotationFrame f = FrameAround(d);
      ForcedBatchWall fw = fw0;
      fw.qx = q.x;
      fw.qy = q.y;
      for (int n : {16, 13, 1}) {
        ForcedBatch b;
        CosSin phis[kForcedBatch];
        for (int i = 0; i < n; ++i) {
          // Lanes 0 and 1: mu = +-1 (the direction d itself: axial, grazing, ...), lane 2 almost.
          b.mu[i] = i == 0 ? 1.0 : i == 1 ? -1.0 : i == 2 ? 1.0 - 0x1p-52 : 2 * rng.Uniform() - 1;
          if (from_bits) {
            // Every sector, both ends of it, and random bits.
            const uint32_t k = i == 3 ? 0u : i == 4 ? 0xffffffffu : i == 5 ? (1u << 25) - 1 : i == 6 ? 1u << 25
                                                                                         : static_cast<uint32_t>(rng.NextU64());
            b.bits[i] = k;
            phis[i] = AzimuthFromBits(k, az);
          } else {
            phis[i] = SampleAzimuth(rng);
            b.pc[i] = phis[i].c;
            b.ps[i] = phis[i].s;
          }
        }
        kernel(f, fw, n, from_bits ? &az : nullptr, &b);
        for (int i = 0; i < n; ++i) {
          ASSERT_EQ(BitsOf(b.pc[i]), BitsOf(phis[i].c));
          ASSERT_EQ(BitsOf(b.ps[i]), BitsOf(phis[i].s));
          const Scalar s = ScalarPath(wall, q, d, b.mu[i], phis[i], tir, sigma_min);
          ASSERT_EQ(BitsOf(b.dx[i]), BitsOf(s.fd.x));
          ASSERT_EQ(BitsOf(b.dy[i]), BitsOf(s.fd.y));
          ASSERT_EQ(BitsOf(b.dz[i]), BitsOf(s.fd.z));
          ASSERT_EQ(BitsOf(b.t[i]), BitsOf(s.t)) << q.x << " " << q.y << " " << d.x << " " << d.y << " " << d.z;
          ASSERT_EQ(b.ok[i] != 0, s.ok);
          if (b.ok[i]) {
            ASSERT_EQ(b.ok[i], int64_t{-1});
          }
          if (!s.ok) {
            (std::isfinite(s.t) ? tir_dropped : axial)++;
            continue;
          }
          ASSERT_EQ(BitsOf(b.x[i]), BitsOf(s.x));
          const double ex = std::exp(s.x);
          ASSERT_LE(std::abs(b.e[i] - ex), 4e-16 * ex) << s.x;  // <= 2 ulp
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 100000);
  EXPECT_GT(axial, 100);        // d = +-z with mu = +-1: parallel to the axis, t = +inf
  EXPECT_GT(tir_dropped, 10000);
}

TEST(ForcedBatch, KernelsGiveTheScalarBits) {
  for (bool from_bits : {false, true}) {
    CheckKernel(internal::PortableForcedBatchKernel(), "portable", from_bits);
    if (internal::Avx2ForcedBatchKernel() != nullptr) {
      CheckKernel(internal::Avx2ForcedBatchKernel(), "avx2", from_bits);
    } else {
      GTEST_LOG_(INFO) << "no AVX2 on this CPU: only the baseline kernel checked";
    }
    // The dispatched one.
    CheckKernel(&ForcedBatchGeometry, "dispatched", from_bits);
  }
}

// SurvivesExp against RouletteSurvives on c std::exp(x): the same result, limit, bound and draws
// (the two generators stay in step), with e perturbed by up to +-2 ulp as ForcedBatch::e may be.
void ExpectSameDecision(Rng& rng, double c, double x, double e, double lim0) {
  Rng r1 = rng, r2 = rng;
  double lim1 = lim0, lim2 = lim0, exp_x = -1;
  const bool a = SurvivesExp(r1, c, x, e, &lim1, &exp_x);
  const double exact = c * std::exp(x);
  const bool b = RouletteSurvives(r2, exact, &lim2);
  ASSERT_EQ(a, b) << c << " " << x << " " << lim0;
  ASSERT_EQ(BitsOf(lim1), BitsOf(lim2));
  if (a) {
    ASSERT_EQ(BitsOf(exp_x), BitsOf(std::exp(x)));
    ASSERT_EQ(BitsOf(c * exp_x), BitsOf(exact));
  }
  ASSERT_EQ(r1.NextU64(), r2.NextU64());
  rng.NextU64();
}

double Ulps(double v, int k) {
  for (; k > 0; --k) v = std::nextafter(v, HUGE_VAL);
  for (; k < 0; ++k) v = std::nextafter(v, -HUGE_VAL);
  return v;
}

TEST(ForcedBatch, SurvivesExpDecidesAsTheExactBound) {
  Rng rng(14);
  const double tau = 0.01;
  for (int it = 0; it < 200000; ++it) {
    const double c = std::exp(8 * rng.Uniform() - 6);
    const double x = -40 * rng.Uniform();
    const double e = Ulps(std::exp(x), static_cast<int>(rng.UniformInt(5)) - 2);
    const double lim = it % 3 == 0 ? tau : tau * rng.Uniform();
    ExpectSameDecision(rng, c, x, e, lim);
  }
  // Bounds within a few ulp of the limit (x with c e^x = lim up to rounding), and within a few
  // ulp of the draw times the limit (the roulette's next Uniform read ahead). Their parameters
  // come from a second generator, so that rng only makes the roulettes' draws.
  Rng aux(15);
  for (int it = 0; it < 40000; ++it) {
    const double lim = it % 2 ? tau : tau * (0.1 + aux.Uniform());
    const double c = 0.5 + aux.Uniform();
    Rng ahead = rng;
    const double target = it % 2 ? ahead.Uniform() * lim : lim;
    const double x = Ulps(std::log(target / c), static_cast<int>(aux.UniformInt(9)) - 4);
    ExpectSameDecision(rng, c, x, Ulps(std::exp(x), static_cast<int>(aux.UniformInt(5)) - 2), lim);
  }
  // Special values: zero and tiny bounds, underflowed e, NaN and infinite c.
  for (double c : {0.0, 1e-300, 1.0, HUGE_VAL, std::nan("")}) {
    for (double x : {0.0, -700.0, -745.0, -800.0, -HUGE_VAL}) {
      ExpectSameDecision(rng, c, x, std::exp(x), tau);
      ExpectSameDecision(rng, c, x, std::exp(x), tau * 1e-300);
    }
  }
}

TEST(ForcedBatch, CheapCollisionBoundIsAboveForcedRatioBound) {
  // The tracer's O(1) bound on B0's factor (ThreadTracer::Path::CheapBoundFactor):
  // ForcedRatioBound(r, a, ...) <= max_k a_k r_k / (m sum_k r_k) with m = MinRatio(), for phase
  // tables of 3, 16 and 40 bands (group sizes 1 and 4) and random weights; m is the least of
  // every RatioMin entry. Before the 1e-6 margin the tracer adds, the bound must already hold
  // to within rounding (1e-12 here).
  Rng rng(16);
  for (size_t K : {3u, 16u, 40u}) {
    std::vector<std::shared_ptr<const PhaseFunction>> phases;
    for (size_t k = 0; k < K; ++k) phases.push_back(std::make_shared<HenyeyGreensteinPhase>(0.5 + 0.45 * k / K));
    auto t = SpectralPhaseTable::Build(phases, 256);
    ASSERT_TRUE(t.ok());
    const double m = t->MinRatio();
    ASSERT_GT(m, 0.0);
    for (size_t h = 0; h < K; ++h)
      for (size_t k = 0; k < K; ++k) ASSERT_LE(m, t->RatioMin(h)[k]);
    std::vector<double> r(K), a(K);
    for (int trial = 0; trial < 2000; ++trial) {
      double sum = 0, mx = 0;
      for (size_t k = 0; k < K; ++k) {
        r[k] = std::exp(20 * rng.Uniform() - 10);
        a[k] = trial % 5 == 0 ? 1.0 : std::exp(6 * rng.Uniform() - 3);
        sum += r[k];
        mx = std::max(mx, a[k] * r[k]);
      }
      const double exact = ForcedRatioBound(r.data(), a.data(), t->GroupRatioMin(), t->OwnGroupRatioMin(),
                                            t->RatioGroupSize(), K);
      ASSERT_LE(exact, mx / (m * sum) * (1 + 1e-12)) << K << " " << trial;
    }
  }
}

}  // namespace
}  // namespace weft::thread
