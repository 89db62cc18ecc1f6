// Energy bookkeeping and the clear thread against exact ray optics.
#include <cmath>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::HgBand;
using testing::OneBandModel;

ThreadJob BeamJob(ThreadModel m, uint64_t photons) {
  ThreadJob job;
  job.model = std::move(m);
  job.grid = BrdfGrid::ThreadGrid(6, 12);
  job.effects.surface = false;
  job.accuracy.photons = photons;
  job.seed = 11;
  job.photons_per_batch = 1024;
  return job;
}

TEST(ThreadEnergy, NonAbsorbingOneBandReturnsEverythingPerPhoton) {
  // Albedo 1, one band: every photon's weight stays 1 and it leaves (no roulette), so R + T = 1
  // holds per photon, hence exactly for every inclination.
  auto r = RunThreadJob(BeamJob(OneBandModel(50, 0.1, 0.0, 0.7), 40000));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->fractions.size(), 6u);
  for (const FractionRow& f : r->fractions) {
    ASSERT_GT(f.photons, 100u);
    EXPECT_NEAR(f.reflected + f.transmitted, 1.0, 1e-12) << f.alpha_lo_deg;
    EXPECT_NEAR(f.absorbed_tallied, 0.0, 1e-15);
  }
  EXPECT_EQ(r->counters.roulette_kills, 0u);
  EXPECT_EQ(r->counters.step_limit, 0u);
}

TEST(ThreadEnergy, NonAbsorbingSharedBandsWithinError) {
  // Three bands with different sigma_s and g, one shared path per photon (spectral MIS): per
  // photon R + T != 1, but the expectation is 1 in every band. 4-sigma test per (alpha, band).
  ThreadModel m;
  m.radius_um = 40;
  m.bands = {HgBand(450, 0.2, 0, 0.8), HgBand(550, 0.1, 0, 0.5), HgBand(650, 0.03, 0, 0.0)};
  auto r = RunThreadJob(BeamJob(m, 60000));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (const FractionRow& f : r->fractions) {
    ASSERT_GT(f.absorbed_se, 0.0);
    EXPECT_LT(std::abs(1.0 - f.reflected - f.transmitted), 4 * f.absorbed_se)
        << f.alpha_lo_deg << " deg, " << f.wavelength_nm << " nm: R=" << f.reflected << " T=" << f.transmitted;
  }
}

TEST(ThreadEnergy, NonAbsorbingWithForcedExitsWithinError) {
  // Forced exits replace the walk's direct exits by expected values: R + T = 1 only on average.
  ThreadModel m;
  m.radius_um = 40;
  m.bands = {HgBand(450, 0.2, 0, 0.8), HgBand(650, 0.05, 0, 0.2)};
  ThreadJob job = BeamJob(m, 30000);
  job.forced_exits = 2;
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (const FractionRow& f : r->fractions) {
    ASSERT_GT(f.absorbed_se, 0.0);
    EXPECT_LT(std::abs(1.0 - f.reflected - f.transmitted), 4 * f.absorbed_se)
        << f.alpha_lo_deg << " deg, " << f.wavelength_nm << " nm: R=" << f.reflected << " T=" << f.transmitted;
  }
}

TEST(ThreadEnergy, AbsorbedByBookkeepingMatchesTallyWithinError) {
  // A = 1 - R - T (bookkeeping) against the absorption tallied at collisions: two estimators of
  // the same quantity; 4 sigma of the (conservatively) combined error.
  ThreadModel m;
  m.radius_um = 40;
  m.bands = {HgBand(450, 0.1, 0.03, 0.6), HgBand(650, 0.05, 0.002, 0.3)};
  auto r = RunThreadJob(BeamJob(m, 60000));
  ASSERT_TRUE(r.ok());
  for (const FractionRow& f : r->fractions) {
    EXPECT_NEAR(f.reflected + f.transmitted + f.absorbed, 1.0, 1e-12);
    const double s = std::hypot(f.absorbed_se, f.absorbed_tallied_se);
    EXPECT_LT(std::abs(f.absorbed - f.absorbed_tallied), 4 * s) << f.alpha_lo_deg << " " << f.wavelength_nm;
    EXPECT_GT(f.absorbed, 0.01);
  }
}

// ---- the VSF estimator's fractions (docs/thread.md, "R, T, A per incident direction") ----

ThreadJob VsfJob(ThreadModel m, uint64_t photons) {
  ThreadJob job = BeamJob(std::move(m), photons);
  job.estimator = Estimator::kVsf;
  job.photons_per_batch = 256;
  return job;
}

TEST(ThreadEnergy, VsfNonAbsorbingOneBandReturnsEverything) {
  // Albedo 1, one band, no roulette: each photon's R + T is 1, so every weighted mean is 1.
  auto r = RunThreadJob(VsfJob(OneBandModel(50, 0.1, 0.0, 0.7), 40000));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->fractions.size(), 6u);
  for (const FractionRow& f : r->fractions) {
    ASSERT_GT(f.photons, 100u) << f.alpha_lo_deg;
    EXPECT_NEAR(f.reflected + f.transmitted, 1.0, 1e-12) << f.alpha_lo_deg;
    EXPECT_GT(f.reflected_se, 0.0);
    EXPECT_GT(f.transmitted, 0.2);
    EXPECT_NEAR(f.absorbed_tallied, 0.0, 1e-15);
  }
  EXPECT_EQ(r->counters.roulette_kills, 0u);
}

TEST(ThreadEnergy, VsfAbsorbingBookkeepingAndAgainstBeam) {
  // R + T + A = 1 exactly; A against the tallied absorption; and R, T, A against the beam
  // estimator's (independent photons) within 4 sigma.
  ThreadModel m;
  m.radius_um = 40;
  m.bands = {HgBand(450, 0.1, 0.03, 0.6), HgBand(650, 0.05, 0.002, 0.3)};
  auto vsf = RunThreadJob(VsfJob(m, 72000));
  ASSERT_TRUE(vsf.ok()) << vsf.status().ToString();
  auto beam = RunThreadJob(BeamJob(m, 60000));
  ASSERT_TRUE(beam.ok()) << beam.status().ToString();
  ASSERT_EQ(vsf->fractions.size(), beam->fractions.size());
  for (size_t i = 0; i < vsf->fractions.size(); ++i) {
    const FractionRow &f = vsf->fractions[i], &b = beam->fractions[i];
    EXPECT_NEAR(f.reflected + f.transmitted + f.absorbed, 1.0, 1e-12);
    EXPECT_GT(f.absorbed, 0.01);
    EXPECT_LT(std::abs(f.absorbed - f.absorbed_tallied), 4 * std::hypot(f.absorbed_se, f.absorbed_tallied_se))
        << f.alpha_lo_deg << " " << f.wavelength_nm;
    EXPECT_LT(std::abs(f.reflected - b.reflected), 4 * std::hypot(f.reflected_se, b.reflected_se))
        << f.alpha_lo_deg << " " << f.wavelength_nm << ": vsf " << f.reflected << " beam " << b.reflected;
    EXPECT_LT(std::abs(f.transmitted - b.transmitted), 4 * std::hypot(f.transmitted_se, b.transmitted_se))
        << f.alpha_lo_deg << " " << f.wavelength_nm << ": vsf " << f.transmitted << " beam " << b.transmitted;
    EXPECT_LT(std::abs(f.absorbed - b.absorbed), 4 * std::hypot(f.absorbed_se, b.absorbed_se))
        << f.alpha_lo_deg << " " << f.wavelength_nm;
    // The entry's Fresnel reflection, a function of (alpha, b) sampled by both estimators: within
    // 4 sigma (was a fixed 0.01, below one standard error in the grazing bin: ~450 photons there).
    ASSERT_GT(f.reflected_specular_se, 0.0);
    ASSERT_GT(b.reflected_specular_se, 0.0);
    EXPECT_LT(std::abs(f.reflected_specular - b.reflected_specular),
              4 * std::hypot(f.reflected_specular_se, b.reflected_specular_se))
        << f.alpha_lo_deg;
  }
}

// ---- clear thread vs exact ray optics (independent of the tracer) ----

// Unpolarised Fresnel reflectance, light from the medium of index n1 into n2 (Born & Wolf 1.5.3).
double Fresnel(double cos_i, double n1, double n2) {
  const double sin_t = n1 / n2 * std::sqrt(std::max(0.0, 1 - cos_i * cos_i));
  if (sin_t >= 1) return 1;
  const double cos_t = std::sqrt(1 - sin_t * sin_t);
  const double rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
  const double rp = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t);
  return 0.5 * (rs * rs + rp * rp);
}

// Exact fractions for one ray of a clear (non-scattering) cylinder: specular reflection at entry,
// then a sequence of equal chords (the internal angle of incidence is the refraction angle at every
// hit, by the circle's symmetry), each hit leaking (1 - F2) and each chord attenuating by
// exp(-mu l). The exit point advances by the chord's central angle pi - 2 beta each time.
struct RayFractions {
  double spec = 0, lit = 0, far = 0;
};
RayFractions ClearRay(double alpha, double b, double R, double n, double mu) {
  RayFractions out;
  const double sa = std::sin(alpha);
  const double x0 = std::sqrt(std::max(0.0, R * R - b * b));
  const double cos_i = sa * x0 / R;  // wi = (sin a, 0, cos a), normal (x0, b, 0) / R
  if (cos_i <= 0) { out.spec = 1; return out; }
  out.spec = Fresnel(cos_i, 1.0, n);
  const double sin_t = std::sqrt(1 - cos_i * cos_i) / n, cos_t = std::sqrt(1 - sin_t * sin_t);
  // Refracted direction: d = -wi / n + normal (cos_i / n - cos_t).
  const double k = cos_i / n - cos_t;
  const double dx = -sa / n + k * x0 / R, dy = k * b / R;
  const double st2 = dx * dx + dy * dy;
  const double cos_beta = cos_t / std::sqrt(st2);             // transverse incidence at the wall
  const double chord = 2 * R * cos_t / st2;                   // 3-D chord length
  const double advance = kPi - 2 * std::acos(std::min(1.0, cos_beta));
  const double sign = (x0 * dy - b * dx) >= 0 ? 1.0 : -1.0;
  const double F2 = Fresnel(cos_t, n, 1.0);
  double w = (1 - out.spec), psi = std::atan2(b, x0);
  const double att = std::exp(-mu * chord);
  for (int j = 0; j < 100000 && w > 1e-16; ++j) {
    w *= att;
    psi += sign * advance;
    const double leak = w * (1 - F2);
    if (std::cos(psi) > 0) out.lit += leak; else out.far += leak;
    w *= F2;
  }
  return out;
}

TEST(ThreadClear, MatchesExactRayOpticsWithAbsorption) {
  const double R = 30, n = 1.557, mu = 0.01;  // mu R = 0.3
  auto r = RunThreadJob(BeamJob(OneBandModel(R, 0.0, mu, 0.0, n), 300000));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->counters.max_order, 0);
  for (const FractionRow& f : r->fractions) {
    // Expected over the bin: alpha with density ~ sin^2 (both alpha and pi - alpha fold here; the
    // fractions are symmetric), impact parameter uniform; midpoint quadrature.
    auto expected = [&](int na, int nb, double* R_exp, double* T_exp) {
      double wsum = 0;
      *R_exp = *T_exp = 0;
      for (int i = 0; i < na; ++i) {
        const double a = (f.alpha_lo_deg + (f.alpha_hi_deg - f.alpha_lo_deg) * (i + 0.5) / na) * kPi / 180;
        const double w = std::sin(a) * std::sin(a);
        for (int j = 0; j < nb; ++j) {
          const RayFractions rf = ClearRay(a, R * (-1 + (j + 0.5) * 2.0 / nb), R, n, mu);
          *R_exp += w * (rf.spec + rf.lit);
          *T_exp += w * rf.far;
          wsum += w;
        }
      }
      *R_exp /= wsum;
      *T_exp /= wsum;
    };
    double R_exp, T_exp, R_half, T_half;
    expected(48, 1600, &R_exp, &T_exp);
    expected(24, 800, &R_half, &T_half);
    // Quadrature allowance: twice the change on halving the step (midpoint rule, smooth bins).
    const double qR = 2 * std::abs(R_exp - R_half) + 1e-9, qT = 2 * std::abs(T_exp - T_half) + 1e-9;
    EXPECT_LT(std::abs(f.reflected - R_exp), 4 * f.reflected_se + qR)
        << f.alpha_lo_deg << " deg: R=" << f.reflected << " +- " << f.reflected_se << " exact " << R_exp;
    EXPECT_LT(std::abs(f.transmitted - T_exp), 4 * f.transmitted_se + qT)
        << f.alpha_lo_deg << " deg: T=" << f.transmitted << " +- " << f.transmitted_se << " exact " << T_exp;
  }
}

}  // namespace
}  // namespace weft::thread
