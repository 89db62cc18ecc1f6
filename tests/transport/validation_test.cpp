// Validation of the tracer against published values and independent analytic solutions.
// Every comparison: |ours - reference| <= 3 standard errors of ours + the reference's own
// rounding/uncertainty (stated next to each number). Fixed seeds.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/medium/phase.h"
#include "core/optics/fresnel.h"
#include "core/transport/cylinder.h"
#include "core/transport/slab_experiment.h"
#include "core/transport/tracer.h"
#include "tests/support/stats.h"
#include "tests/transport/references.h"

namespace weft {
namespace {

using transport_testing::HFunction;

SlabSpec Spec(double n, double mua, double mus, double g, double d, uint64_t photons) {
  SlabSpec s;
  s.n = n;
  s.mua = mua;
  s.mus = mus;
  s.g = g;
  s.thickness = d;
  s.photons = photons;
  s.threads = 2;
  return s;
}

// ---- Published slab values -------------------------------------------------------------------

TEST(SlabValidation, VanDeHulstSlabFromTheMcmlManual) {
  // Wang, Jacques & Zheng 1995 (MCML manual, Table 6.1), quoting van de Hulst 1980:
  // n = 1, mua = 10, mus = 90 /cm, g = 0.75, d = 0.02 cm: R_d = 0.09739, T_t = 0.66096
  // (5 decimals: rounding 5e-6).
  for (TransportMode mode : {TransportMode::kWeighted, TransportMode::kAnalog}) {
    SlabSpec s = Spec(1.0, 10, 90, 0.75, 0.02, 1000000);
    s.transport.mode = mode;
    const auto r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->Mean(r->tally.r_diffuse), 0.09739, 3 * r->StdErr(r->tally.r_diffuse) + 5e-6)
        << TransportModeName(mode);
    EXPECT_NEAR(r->Mean(r->tally.t_total), 0.66096, 3 * r->StdErr(r->tally.t_total) + 5e-6)
        << TransportModeName(mode);
  }
}

TEST(SlabValidation, GiovanelliSemiInfiniteWithMismatchedIndex) {
  // Semi-infinite, n = 1.5 (air above), mua = 10, mus = 90, g = 0: total reflectance (specular
  // 0.04 included) 0.2600, Giovanelli 1955 as quoted in Wang, Jacques & Zheng 1995 (MCML manual
  // Table 6.2; MCML itself gave 0.25907 +- 0.00170). Four decimals: rounding 5e-5.
  SlabSpec s = Spec(1.5, 10, 90, 0, INFINITY, 1000000);
  const auto r = RunSlab(s);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->Mean(r->tally.r_specular), 0.04, 1e-15);
  EXPECT_NEAR(r->Mean(r->tally.r_total), 0.2600, 3 * r->StdErr(r->tally.r_total) + 5e-5);
}

TEST(SlabValidation, PrahlAddingDoublingWithinItsStatedAccuracy) {
  // a = 0.5, b = 1 (mua = mus = 0.5, d = 1), g = 0.9, n = 1.4 in air, collimated normal incidence:
  // adding-doubling (Prahl, van Gemert & Welch 1993, Appl. Opt. 32:559) gives total reflection
  // UR1 = 0.03859 and total transmission UT1 = 0.54038 with 4 quadrature points (values of the
  // iadpython test suite, tests/test_ur1_uru.py, test_02). The paper states the method's
  // intrinsic error as < 3 % with four quadrature points; that is the reference uncertainty here.
  // A weak check by design: the diffuse-incidence values of the same case (URU = 0.06527) are
  // below the hemispherical Fresnel reflectance alone (0.0768), i.e. 4 points cannot resolve
  // grazing Fresnel terms; see docs/transport.md.
  SlabSpec s = Spec(1.4, 0.5, 0.5, 0.9, 1, 1000000);
  const auto r = RunSlab(s);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->Mean(r->tally.r_total), 0.03859,
              3 * r->StdErr(r->tally.r_total) + 0.03 * 0.03859);
  EXPECT_NEAR(r->Mean(r->tally.t_total), 0.54038,
              3 * r->StdErr(r->tally.t_total) + 0.03 * 0.54038);
}

// ---- Chandrasekhar's H-function: isotropic half-space, matched boundary ----------------------

TEST(HFunctionReference, SatisfiesItsMomentIdentityAndTheConservativeTable) {
  // Zeroth moment identity: alpha_0 = (2 / a) (1 - sqrt(1 - a)) (Chandrasekhar 1960, ch. V).
  for (double a : {0.5, 0.9, 0.99}) {
    const HFunction h(a);
    EXPECT_NEAR(h.Moment(0), 2 / a * (1 - std::sqrt(1 - a)), 1e-9) << a;
  }
  // Conservative case: H(1) = 2.9078 (Chandrasekhar 1960, Radiative Transfer, ch. V, the table
  // of H(mu) for isotropic conservative scattering; 4 decimals). The iteration converges slowly
  // at a = 1; a = 1 - 1e-10 changes H(1) by < 1e-4.
  const HFunction h1(1 - 1e-10, 200);
  EXPECT_NEAR(h1(1.0), 2.9078, 2e-4);
}

TEST(SlabValidation, IsotropicHalfSpaceMatchesChandrasekhar) {
  // Plane albedo for a beam at mu0: A(mu0) = 1 - sqrt(1 - a) H(mu0); for Lambertian incidence
  // (spherical albedo) 1 - 2 sqrt(1 - a) alpha_1 (Chandrasekhar 1960; van de Hulst 1980).
  // The reference is computed to ~1e-9 by references.h, so only our 3 sigma counts.
  for (double a : {0.9, 0.99}) {
    const HFunction h(a);
    for (double theta_deg : {0.0, 60.0}) {
      SlabSpec s = Spec(1.0, 1 - a, a, 0, INFINITY, 400000);
      s.theta = theta_deg * kPi / 180;
      const auto r = RunSlab(s);
      ASSERT_TRUE(r.ok());
      const double expect = 1 - std::sqrt(1 - a) * h(std::cos(s.theta));
      EXPECT_NEAR(r->Mean(r->tally.r_diffuse), expect, 3 * r->StdErr(r->tally.r_diffuse))
          << "a " << a << " theta " << theta_deg;
    }
    SlabSpec s = Spec(1.0, 1 - a, a, 0, INFINITY, 400000);
    s.incidence = Incidence::kDiffuse;
    const auto r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->Mean(r->tally.r_diffuse), 1 - 2 * std::sqrt(1 - a) * h.Moment(1),
                3 * r->StdErr(r->tally.r_diffuse))
        << "diffuse, a " << a;
  }
}

// ---- The cylinder ------------------------------------------------------------------------------

// Wraps the cylinder and counts calls from outside the fibre: a photon that escaped through the
// wall would be traced from outside.
struct CheckedCylinder {
  const CylinderGeometry& cyl;
  mutable int outside_calls = 0;
  double n_inside() const { return cyl.n_inside(); }
  BoundaryHit Exit(const Vec3& p, const Vec3& d) const {
    if (std::hypot(p.x, p.y) > cyl.radius() * (1 + 1e-12)) ++outside_calls;
    return cyl.Exit(p, d);
  }
  Vec3 Snap(const Vec3& p, const BoundaryHit& h) const { return cyl.Snap(p, h); }
  bool Contains(const Vec3& q) const { return cyl.Contains(q); }
};

struct ExitSink : NullSink {
  double exited = 0, absorbed = 0, discarded = 0, roulette = 0;
  Vec3 p, wo, d;
  bool bad_exit = false;
  double radius = 1;
  void OnExit(const Photon& ph, const Vec3& w, const BoundaryHit& hit) {
    exited += ph.w;
    p = ph.p;
    wo = w;
    d = ph.d;
    // Exits are on the wall, heading out on both sides of it.
    if (std::fabs(std::hypot(ph.p.x, ph.p.y) - radius) > 1e-12 * radius || Dot(w, hit.n) <= 0 ||
        Dot(ph.d, hit.n) < 0) {
      bad_exit = true;
    }
  }
  void OnAbsorb(const Photon&, double w) { absorbed += w; }
  void OnDiscard(const Photon& ph, Fate) { discarded += ph.w; }
  void OnRoulette(const Photon&, double delta) { roulette += delta; }
  // The photon's starting weight, by the tracer's bookkeeping identity.
  double Total() const { return exited + absorbed + discarded - roulette; }
};

// A point of the wall hit by light travelling along `d` with signed impact parameter b (|b| < R)
// in the cross-section, and the outward normal there.
Vec3 WallPoint(double radius, const Vec3& d, double b) {
  const Vec3 dxy = Normalize(Vec3{d.x, d.y, 0});
  const Vec3 side = Cross(Vec3{0, 0, 1}, dxy);
  return side * b - dxy * std::sqrt(radius * radius - b * b);
}

TEST(CylinderValidation, ClearFibreMatchesExactRayOptics) {
  // sigma_s = 0: the light entering at impact parameter b bounces along equal chords. With R0 the
  // Fresnel reflectance at entry, T0 = 1 - R0, the internal reflectance R equal to R0 (Stokes),
  // and x = exp(-sigma_a L) for the chord length L, a photon leaves after k chords with
  // probability T0 x^k R^(k-1) T0; the rest is absorbed. Chi-square over the exit orders.
  const double radius = 1.0, n_in = 1.5, n_out = 1.0, sigma_a = 0.4;
  const CylinderGeometry cyl(radius, n_in, n_out);
  const TransportMedium medium{0.0, sigma_a, nullptr};
  TransportOptions opt;
  opt.mode = TransportMode::kAnalog;
  Rng rng(41);
  const int photons = 200000, kmax = 12;
  for (double vz : {0.0, 0.6}) {  // in the cross-section plane, and oblique
    for (double b : {0.0, 0.5, 0.95}) {
      const Vec3 d = Normalize(Vec3{0, -1, vz});
      const Vec3 p0 = WallPoint(radius, d, b);
      const Vec3 n = cyl.Normal(p0);
      // Independent geometry: Snell in 3-D and the chord of the refracted ray.
      const double cos_i = -Dot(d, n);
      const double r0 = FresnelDielectric(cos_i, n_in / n_out);
      Vec3 dt;
      ASSERT_TRUE(Refract(-d, n, n_in / n_out, &dt));
      const double chord = -2 * (p0.x * dt.x + p0.y * dt.y) / (dt.x * dt.x + dt.y * dt.y);
      const double x = std::exp(-sigma_a * chord);
      std::vector<double> expected(kmax + 3, 0), observed(kmax + 3, 0);
      expected[0] = r0;                  // specular at entry
      double tail = 0;
      for (int k = 1; k <= 200; ++k) {
        const double pk = (1 - r0) * std::pow(x, k) * std::pow(r0, k - 1) * (1 - r0);
        (k <= kmax ? expected[k] : tail) += pk;
      }
      expected[kmax + 1] = tail;
      double exits = 0;
      for (double& e : expected) exits += e;
      expected[kmax + 2] = 1 - exits;    // absorbed
      TransportCounters counters;
      const CheckedCylinder checked{cyl};
      for (int i = 0; i < photons; ++i) {
        Photon ph;
        ph.p = p0;
        ph.d = d;
        const EntryResult e = EnterThroughSurface(&ph, n, n_out, n_in, opt.mode, rng);
        if (!e.entered) {
          observed[0] += 1;
          continue;
        }
        ExitSink sink;
        sink.radius = radius;
        const uint64_t hits0 = counters.boundary_hits;
        TracePhoton(checked, medium, opt, &ph, rng, sink, &counters);
        ASSERT_FALSE(sink.bad_exit);
        const int k = static_cast<int>(counters.boundary_hits - hits0);
        if (sink.exited > 0) {
          observed[std::min(k, kmax + 1)] += 1;
          // The exit direction makes the entry angle with the normal (cylinder symmetry).
          ASSERT_NEAR(Dot(sink.wo, cyl.Normal(sink.p)), cos_i, 1e-9);
        } else {
          observed[kmax + 2] += 1;
        }
      }
      EXPECT_EQ(checked.outside_calls, 0);
      for (double& e : expected) e *= photons;
      const auto chi2 = testing::Chi2Test(observed, expected);
      EXPECT_GT(chi2.p_value, testing::SidakAlpha(1e-3, 6))
          << "vz " << vz << " b " << b << ": " << chi2.ToString();
    }
  }
}

TEST(CylinderValidation, NonAbsorbingFibreReturnsAllLightForManyDirections) {
  // sigma_a = 0, strong forward scattering, index 1.557 (cotton) in air. For directions from
  // normal to grazing and nearly along the axis, every photon must leave through the wall, on the
  // wall, heading out; none lost, none at the step cap, none ever traced from outside.
  const double radius = 10.0;
  const CylinderGeometry cyl(radius, 1.557, 1.0);
  const HenyeyGreensteinPhase hg(0.8);
  const TransportMedium medium{0.5, 0.0, &hg};
  Rng rng(42);
  for (TransportMode mode : {TransportMode::kAnalog, TransportMode::kWeighted}) {
    TransportOptions opt;
    opt.mode = mode;
    for (double vz : {0.0, 0.5, 3.0, 1e6}) {
      for (double b : {0.0, 0.7 * radius, (1 - 1e-9) * radius}) {
        const Vec3 d = Normalize(Vec3{0, -1, vz});
        const Vec3 p0 = WallPoint(radius, d, b);
        const Vec3 n = cyl.Normal(p0);
        const CheckedCylinder checked{cyl};
        TransportCounters counters;
        double total = 0;
        bool bad = false;
        const int photons = 2000;
        for (int i = 0; i < photons; ++i) {
          Photon ph;
          ph.p = p0;
          ph.d = d;
          const EntryResult e = EnterThroughSurface(&ph, n, 1.0, 1.557, mode, rng);
          total += e.reflected;
          if (!e.entered) continue;
          ExitSink sink;
          sink.radius = radius;
          TracePhoton(checked, medium, opt, &ph, rng, sink, &counters);
          total += sink.Total();  // roulette nets out: grazing entries start below its threshold
          bad |= sink.bad_exit || sink.absorbed != 0 || sink.discarded != 0;
        }
        EXPECT_FALSE(bad) << "vz " << vz << " b " << b;
        EXPECT_EQ(counters.lost + counters.step_cap_hits, 0u) << counters.ToString();
        EXPECT_EQ(checked.outside_calls, 0);
        EXPECT_NEAR(total / photons, 1.0, 1e-12) << TransportModeName(mode);
      }
    }
  }
}

TEST(CylinderValidation, ThickFibreApproachesTheSemiInfiniteSlab) {
  // Radius 1000 mean free paths, isotropic, albedo 0.9, matched index, beam along the normal at
  // the top: reflectance -> the half-space value 1 - sqrt(1 - a) H(1) (curvature corrections are
  // O(mfp / R) = 1e-3 relative, below the 3 sigma of 3e5 photons, ~2.6e-3).
  const double a = 0.9, radius = 1000.0;
  const CylinderGeometry cyl(radius, 1.0, 1.0);
  const IsotropicPhase iso;
  const TransportMedium medium{a, 1 - a, &iso};
  TransportOptions opt;
  Rng rng(43);
  const int photons = 300000;
  Moments reflected;
  TransportCounters counters;
  for (int i = 0; i < photons; ++i) {
    Photon ph;
    ph.p = {0, radius, 0};
    ph.d = {0, -1, 0};
    ExitSink sink;
    sink.radius = radius;
    TracePhoton(cyl, medium, opt, &ph, rng, sink, &counters);
    reflected.Add(sink.exited);
  }
  const HFunction h(a);
  EXPECT_NEAR(reflected.Mean(photons), 1 - std::sqrt(1 - a) * h(1.0),
              3 * reflected.StdErr(photons));
}

}  // namespace
}  // namespace weft
