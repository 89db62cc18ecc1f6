// Long random walks (label slow): albedo 0.99999 in media of optical size 1e4 and more, where a
// photon makes up to ~1e5-1e6 collisions. Such walks must end (Russian roulette: weighted slab
// transport below weight 1e-4, the thread tracer below 5 % of the entry weight; then the step cap
// as a counted safety net) and must end without bias: the reflectance must match the exact
// half-space answer for isotropic scattering, Chandrasekhar's
//     R(mu0) = 1 - H(mu0) sqrt(1 - omega)
// (plane albedo of a semi-infinite atmosphere; Chandrasekhar 1960, "Radiative Transfer", ch. IV
// eq. (51) and ch. V), with H computed here, independently of the engine, from its integral
// equation. Also a photon in a guided fibre mode, which only the event cap can end.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/thread/thread_job.h"
#include "core/thread/tracer.h"
#include "core/transport/slab_experiment.h"
#include "tests/stability/stability_util.h"

namespace weft::stability {
namespace {

// Chandrasekhar's H function for isotropic scattering with single-scattering albedo omega, from
// the form 1/H(mu) = sqrt(1 - omega) + (omega/2) integral_0^1 mu' H(mu') / (mu + mu') dmu'
// (Chandrasekhar 1960, ch. V, eq. (12)), which converges quickly by iteration even for omega -> 1;
// Gauss-Legendre quadrature on [0, 1].
class HFunction {
 public:
  HFunction(double omega, int n = 128) : omega_(omega) {
    // Gauss-Legendre nodes on [-1, 1] by Newton on P_n, mapped to [0, 1].
    for (int i = 0; i < n; ++i) {
      double x = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (x * p1 - p0) / (x * x - 1);
        const double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-16) break;
      }
      mu_.push_back(0.5 * (1 + x));
      w_.push_back(1.0 / ((1 - x * x) * dp * dp));  // = 2 / ((1 - x^2) P'^2) mapped by 1/2
    }
    // The plain iteration of this form oscillates for omega -> 1; averaging old and new values
    // (damping 1/2) converges in ~50 iterations.
    h_.assign(n, 1.0);
    for (int it = 0; it < 1000; ++it) {
      double change = 0;
      std::vector<double> next(n);
      for (int i = 0; i < n; ++i) {
        next[i] = Eval(mu_[i]);
        change = std::max(change, std::abs(next[i] - h_[i]));
      }
      for (int i = 0; i < n; ++i) h_[i] = 0.5 * (h_[i] + next[i]);
      if (change < 1e-14) break;
    }
  }
  double Eval(double mu) const {
    double s = 0;
    for (size_t j = 0; j < mu_.size(); ++j) s += w_[j] * mu_[j] * h_[j] / (mu + mu_[j]);
    return 1.0 / (std::sqrt(1 - omega_) + 0.5 * omega_ * s);
  }
  // integral_0^1 H dmu.
  double Moment0() const {
    double s = 0;
    for (size_t j = 0; j < mu_.size(); ++j) s += w_[j] * h_[j];
    return s;
  }
  double PlaneAlbedo(double mu0) const { return 1 - Eval(mu0) * std::sqrt(1 - omega_); }

 private:
  double omega_;
  std::vector<double> mu_, w_, h_;
};

TEST(LongWalk, HFunctionMatchesChandrasekhar) {
  // Conservative scattering: H(1) = 2.9078 (Chandrasekhar 1960, ch. V, table of H for omega = 1);
  // zeroth moment integral H dmu = (2/omega)(1 - sqrt(1 - omega)) (ibid., ch. V, eq. (9)).
  const HFunction h1(1.0);
  EXPECT_NEAR(h1.Eval(1.0), 2.9078, 1e-4);
  EXPECT_NEAR(h1.Eval(0.0), 1.0, 1e-12);
  for (double omega : {1.0, 0.99999, 0.9}) {
    const HFunction h(omega);
    EXPECT_NEAR(h.Moment0(), 2 / omega * (1 - std::sqrt(1 - omega)), 1e-6) << omega;
  }
}

TEST(LongWalk, SemiInfiniteSlabAlbedo099999MatchesHFunction) {
  // Weighted transport: a photon's weight falls by 1e-5 per collision, so roulette (weight < 1e-4)
  // starts only after ~9e5 collisions: walks are long but end. 3 standard errors.
  const double omega = 0.99999;
  const HFunction h(omega);
  for (double theta_deg : {0.0, 60.0}) {
    SlabSpec s;
    s.mus = omega;
    s.mua = 1 - omega;
    s.g = 0;
    s.thickness = INFINITY;
    s.theta = theta_deg * kPi / 180;
    s.photons = 40000;
    s.seed = 3;
    s.threads = 2;
    s.batch_size = 2000;
    auto r = RunSlab(s);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const double R = r->Mean(r->tally.r_total), se = r->StdErr(r->tally.r_total);
    const double expect = h.PlaneAlbedo(std::cos(s.theta));
    std::printf("slab omega=%.5f theta=%g: R = %.6f +- %.6f, exact %.6f, A = %.6f; %s\n", omega, theta_deg, R, se,
                expect, r->Mean(r->tally.absorbed), r->tally.counters.ToString().c_str());
    EXPECT_LT(std::abs(R - expect), 3 * se) << theta_deg;
    EXPECT_EQ(r->tally.counters.step_cap_hits, 0u);
    EXPECT_EQ(r->tally.counters.lost, 0u);
    // Bookkeeping: R + T + A + discarded - roulette = 1 per photon.
    const double sum = R + r->Mean(r->tally.t_total) + r->Mean(r->tally.absorbed) + r->Mean(r->tally.discarded) -
                       r->Mean(r->tally.roulette);
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
}

// Expected absorbed fraction of the thread's alpha bin [lo, hi] in the half-space limit: a point
// at impact parameter b (uniform) sees the beam at mu0 = sin(alpha) sqrt(1 - b^2); the beam
// estimator's rows weight alpha by sin^2 alpha within the bin (thread_job.h, beam_estimator.cpp).
double HalfSpaceAbsorbed(const HFunction& h, double omega, double lo, double hi) {
  const int na = 200, nb = 2000;
  double num = 0, den = 0;
  for (int i = 0; i < na; ++i) {
    const double a = lo + (hi - lo) * (i + 0.5) / na;
    double s = 0;
    for (int j = 0; j < nb; ++j) {
      const double b = (j + 0.5) / nb;
      s += h.Eval(std::sin(a) * std::sqrt(1 - b * b));
    }
    const double wgt = Sqr(std::sin(a));
    num += wgt * std::sqrt(1 - omega) * s / nb;
    den += wgt;
  }
  return num / den;
}

TEST(LongWalk, ThreadOfOpticalRadius1e4Albedo099999) {
  // Index-matched (n = 1) thread of radius 1e4 mean free paths, isotropic scattering: locally a
  // half-space, since the diffusion length L = 1/sqrt(3 (1 - omega)) = 183 mean free paths is
  // far below R. The curvature changes A by O(L / R) = 1.8 %, so the allowance is 3 standard
  // errors plus 3 % of A (stated before running, not fitted).
  const double omega = 0.99999, R = 1e4;
  thread::ThreadJob job = SmallJob(R, omega, 1 - omega, 0.0, 1.0, 40000);
  job.model.surface.index = 1.0;
  job.threads = 2;
  job.strata = 16;
  job.photons_per_batch = 625;
  auto r = thread::RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ExpectSaneResult(*r, "long walk");
  EXPECT_EQ(r->counters.step_limit, 0u) << r->counters.ToString();
  const HFunction h(omega);
  for (const thread::FractionRow& f : r->fractions) {
    if (f.photons < 2000) continue;
    const double expect =
        HalfSpaceAbsorbed(h, omega, f.alpha_lo_deg * kPi / 180, f.alpha_hi_deg * kPi / 180);
    std::printf("thread R=1e4 omega=%.5f alpha [%g, %g]: photons %llu A = %.6f +- %.6f (tallied %.6f +- %.6f), "
                "half-space %.6f\n",
                omega, f.alpha_lo_deg, f.alpha_hi_deg, static_cast<unsigned long long>(f.photons), f.absorbed,
                f.absorbed_se, f.absorbed_tallied, f.absorbed_tallied_se, expect);
    EXPECT_LT(std::abs(f.absorbed - expect), 3 * f.absorbed_se + 0.03 * expect) << f.alpha_lo_deg;
    EXPECT_LT(std::abs(f.absorbed - f.absorbed_tallied), 4 * std::hypot(f.absorbed_se, f.absorbed_tallied_se));
  }
  std::printf("%s\n", r->counters.ToString().c_str());
  // Same bits on 1 and 2 threads (a smaller budget: the long walks make this case the costly one).
  job.accuracy.photons = 2000;
  RunOnOneAndTwoThreads(job, "long walk, 2000 photons");
}

TEST(LongWalk, GuidedPhotonEndsAtTheEventCap) {
  // A ray 1e-6 rad off the axis in a clear fibre meets the wall at 90 - 6e-5 degrees: totally
  // reflected for ever (an optical fibre's guided mode). Physically it never leaves; the tracer
  // must end it at kMaxEvents, count it (step_limit) and report no exit. Such a photon cannot come
  // from outside (refraction in gives angles below the critical one), only from a direct call like
  // this one or from scattering, after which the next collision ends the guiding.
  thread::ThreadModel m;
  m.radius_um = 10;
  m.bands = {Band(550, 0.0, 0.0, 0.0)};
  auto tracer = thread::ThreadTracer::Create(m, thread::VolumeOrder::kMultiple);
  ASSERT_TRUE(tracer.ok());
  std::vector<double> scratch(4), absorbed(1, 0.0);
  thread::TraceCounters c;
  Rng rng(1, 2, 4);
  int exits = 0;
  tracer->Trace(10, 0, Normalize(Vec3(-1e-6, 0, 1)), 1.0, rng, scratch.data(), absorbed.data(), &c,
                [&](double, const Vec3&, const double*, int) { ++exits; });
  EXPECT_EQ(exits, 0);
  EXPECT_EQ(c.step_limit, 1u);
  EXPECT_EQ(c.wall_hits, thread::ThreadTracer::kMaxEvents);
}

}  // namespace
}  // namespace weft::stability
