// core/accuracy/cost_model: fits on synthetic data with known constants, predictions, and the ETA
// of a running job.
#include "core/accuracy/cost_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/base/rng.h"

namespace weft::accuracy {
namespace {

TEST(FitLine, RecoversAnExactLine) {
  auto f = FitLine({1, 2, 3, 4}, {3.5, 5.5, 7.5, 9.5});
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_NEAR(f->slope, 2.0, 1e-12);
  EXPECT_NEAR(f->intercept, 1.5, 1e-12);
}

TEST(FitLine, RejectsTooFewOrEqualX) {
  EXPECT_FALSE(FitLine({1}, {2}).ok());
  EXPECT_FALSE(FitLine({2, 2, 2}, {1, 2, 3}).ok());
  EXPECT_FALSE(FitLine({1, 2}, {1}).ok());
  auto bad = FitLine({1, NAN}, {1, 2});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("samples"), std::string::npos);
}

TEST(FitPowerLaw, RecoversConstantAndExponent) {
  std::vector<double> x, y;
  for (double v : {10.0, 100.0, 1e3, 1e4}) {
    x.push_back(v);
    y.push_back(0.7 * std::pow(v, -0.5));
  }
  auto p = FitPowerLaw(x, y);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->exponent, -0.5, 1e-12);
  EXPECT_NEAR(p->constant, 0.7, 1e-12);
}

// A real Monte Carlo error with a known constant: the relative standard error of the mean of N
// exponential(1) variables is 1/sqrt(N) (mean 1, standard deviation 1), so C = 1. The relative
// error of the sample standard deviation from N draws is sqrt((kurtosis - 1) / (4 N)) = sqrt(2 / N)
// for the exponential (kurtosis 9); the fit is dominated by the largest N, so 4 of those at
// N = 1e5 bound it.
TEST(FitInverseSqrt, RecoversTheConstantOfAMonteCarloError) {
  Rng rng(12345, 0, 0);
  double s = 0, s2 = 0;
  std::vector<double> n, err;
  uint64_t next = 1000;
  for (uint64_t i = 1; i <= 100000; ++i) {
    const double x = -std::log(1 - rng.Uniform());
    s += x;
    s2 += x * x;
    if (i == next) {
      const double mean = s / i, var = (s2 / i - mean * mean) * i / (i - 1);
      n.push_back(static_cast<double>(i));
      err.push_back(std::sqrt(var / i) / mean);
      next *= 2;
      if (next > 100000) next = 100000;
    }
  }
  ASSERT_GE(n.size(), 6u);
  auto c = FitInverseSqrt(n, err);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(*c, 1.0, 4 * std::sqrt(2.0 / 1e5) + 4 * (1.0 / std::sqrt(1e5))) << "C = " << *c;
  auto p = FitPowerLaw(n, err);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->exponent, -0.5, 0.05) << p->ToString();
}

TEST(FitInverseSqrt, IgnoresUnknownErrorsAndNeedsOne) {
  auto c = FitInverseSqrt({100, 400, 0}, {0.1, 0.05, 0.3});
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(*c, 1.0, 1e-12);
  EXPECT_FALSE(FitInverseSqrt({100}, {0}).ok());
}

// Samples of a synthetic run: time = a + b N + noise, error = C / sqrt(N) (1 + noise).
std::vector<RunSample> SyntheticRun(double a, double b, double c, double noise, uint64_t seed) {
  Rng rng(seed, 0, 0);
  std::vector<RunSample> out;
  for (int k = 1; k <= 20; ++k) {
    const double n = 4096.0 * k;
    const double t = a + b * n + noise * a * (rng.Uniform() - 0.5);
    out.push_back({n, t, c / std::sqrt(n) * (1 + noise * (rng.Uniform() - 0.5))});
  }
  return out;
}

TEST(FitCostModel, RecoversKnownConstants) {
  const auto s = SyntheticRun(/*a=*/0.4, /*b=*/2e-5, /*C=*/3.0, /*noise=*/0.02, 7);
  auto m = FitCostModel(s, 2);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->threads, 2);
  EXPECT_NEAR(m->error_constant, 3.0, 3.0 * 0.01);  // noise +-1 %, averaged
  EXPECT_NEAR(m->seconds_per_photon, 2e-5, 2e-5 * 0.01);
  EXPECT_NEAR(m->setup_s, 0.4, 0.4 * 0.05);
  EXPECT_NEAR(m->ErrorAt(1e6), 3.0e-3, 3.0e-5);
  EXPECT_NEAR(m->fitted_exponent, -0.5, 0.05);
  EXPECT_FALSE(m->PreAsymptotic());
  // An error that falls as N^-0.25 is flagged.
  std::vector<RunSample> slow = s;
  for (RunSample& x : slow) x.error = 3.0 * std::pow(x.photons, -0.25);
  auto ms = FitCostModel(slow, 2);
  ASSERT_TRUE(ms.ok());
  EXPECT_NEAR(ms->fitted_exponent, -0.25, 1e-9);
  EXPECT_TRUE(ms->PreAsymptotic());
  // Along the fitted slope: 3 N^-0.25 = 0.05 at N = (3 / 0.05)^4; the 1/sqrt(N) model's C comes
  // from the later samples and asks for fewer.
  EXPECT_NEAR(ms->PhotonsUpperFor(0.05) / std::pow(3.0 / 0.05, 4), 1.0, 1e-6);
  EXPECT_LT(ms->PhotonsFor(0.05), ms->PhotonsUpperFor(0.05));
  EXPECT_EQ(m->PhotonsUpperFor(0.05), m->PhotonsFor(0.05));  // in the 1/sqrt(N) regime: the same
}

TEST(FitCostModel, ExplainsWhatIsMissing) {
  auto one = FitCostModel({{4096, 1.0, 0.1}}, 1);
  ASSERT_FALSE(one.ok());
  EXPECT_NE(one.status().message().find("pilot"), std::string::npos) << one.status().message();
  auto no_error = FitCostModel({{4096, 1.0, 0}, {8192, 2.0, 0}}, 1);
  ASSERT_FALSE(no_error.ok());
  EXPECT_NE(no_error.status().message().find("no error estimate"), std::string::npos);
  EXPECT_FALSE(FitCostModel({{4096, 1.0, 0.1}, {8192, 2.0, 0.07}}, 0).ok());
}

TEST(CostModel, PhotonsAndSecondsForATarget) {
  CostModel m;
  m.error_constant = 2.0;
  m.setup_s = 1.0;
  m.seconds_per_photon = 1e-4;  // measured on 2 threads
  m.threads = 2;
  EXPECT_NEAR(m.PhotonsFor(0.02), 10000.0, 1e-6);
  EXPECT_NEAR(m.PhotonsFor(0.01), 40000.0, 1e-6);
  EXPECT_EQ(m.PhotonsFor(0), 0.0);
  EXPECT_NEAR(m.SecondsFor(10000, 2), 1.0 + 1.0, 1e-9);  // same threads as measured
  EXPECT_NEAR(m.SecondsFor(10000, 4), 1.0 + 0.5, 1e-9);  // linear scaling with the workers
  EXPECT_NEAR(m.SecondsFor(10000, 1), 1.0 + 2.0, 1e-9);
  // Service tasks of 3000 photons on 2 workers: 4 tasks -> 2 rounds of one task (a run) each.
  EXPECT_NEAR(m.SecondsFor(10000, 2, 3000), 2 * (1.0 + 2e-4 * 3000), 1e-9);
  // Fewer photons than a task: one partial task.
  EXPECT_NEAR(m.SecondsFor(1000, 2, 3000), 1.0 + 2e-4 * 1000, 1e-9);
  const Prediction p = Predict(m, 0.01, 4);
  EXPECT_NEAR(p.photons, 40000.0, 1e-6);
  EXPECT_NEAR(p.seconds, 1.0 + 2e-4 * 40000 / 4, 1e-9);
  EXPECT_EQ(p.workers, 4);
}

TEST(EtaSeconds, BudgetJobsUseTheRunningRate) {
  EtaInput in;
  in.photons_done = 5000;
  in.photons_budget = 20000;
  in.elapsed_s = 10;
  EXPECT_NEAR(EtaSeconds(in), 30.0, 1e-9);
  in.photons_done = 20000;
  EXPECT_EQ(EtaSeconds(in), 0.0);
  in.photons_done = 0;
  EXPECT_EQ(EtaSeconds(in), 0.0);  // nothing known yet
}

TEST(EtaSeconds, TargetJobsUseTheErrorModel) {
  EtaInput in;
  in.photons_done = 1000;
  in.photons_budget = 1000000;
  in.elapsed_s = 2;
  in.error = 0.1;
  in.target_error = 0.05;
  // C = 0.1 sqrt(1000): 4000 photons reach 5 %, 3000 more at 2 ms each.
  EXPECT_NEAR(EtaSeconds(in), 6.0, 1e-9);
  // The error known for fewer photons than traced (the service: finished tasks only).
  in.error_photons = 250;  // C = 0.1 sqrt(250): 1000 photons reach 5 %: done.
  EXPECT_EQ(EtaSeconds(in), 0.0);
  in.error_photons = 0;
  // The budget still caps: 2000 photons at most.
  in.photons_budget = 2000;
  EXPECT_NEAR(EtaSeconds(in), 2.0, 1e-9);
  // Target already met.
  in.photons_budget = 1000000;
  in.error = 0.04;
  EXPECT_EQ(EtaSeconds(in), 0.0);
  // Unknown error: the budget.
  in.error = 0;
  in.photons_budget = 3000;
  EXPECT_NEAR(EtaSeconds(in), 4.0, 1e-9);
}

TEST(EtaSeconds, TimeBudgetCaps) {
  EtaInput in;
  in.photons_done = 1000;
  in.photons_budget = 100000;
  in.elapsed_s = 5;
  in.time_budget_s = 8;
  EXPECT_NEAR(EtaSeconds(in), 3.0, 1e-9);
  in.elapsed_s = 9;
  EXPECT_EQ(EtaSeconds(in), 0.0);
}

}  // namespace
}  // namespace weft::accuracy
