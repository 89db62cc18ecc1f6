// Statistical helpers for tests: a chi-square goodness-of-fit test with pooling of thin cells,
// and the regularised incomplete gamma function behind its p-value.
#pragma once

#include <string>
#include <vector>

namespace weft::testing {

struct Chi2Result {
  double statistic = 0;
  int dof = 0;           // degrees of freedom after pooling
  double p_value = 1;    // P(chi2_dof >= statistic)
  std::string ToString() const;
};

// observed[i] are counts, expected[i] the expected counts under the pdf (same total, up to the
// pdf's integration error). Cells whose expected count is below `min_expected` are pooled together
// (in order) until the pool reaches it, as in pbrt-v4's Chi2Test. Cells with expected == 0 and
// observed > 0 make the test fail with p = 0 (a sample where the pdf says none can be).
Chi2Result Chi2Test(const std::vector<double>& observed, const std::vector<double>& expected,
                    double min_expected = 5.0);

// Regularised upper incomplete gamma Q(a, x) = Gamma(a, x) / Gamma(a).
double GammaQ(double a, double x);

// Sidak-corrected significance level for one of `n` tests at family level alpha.
double SidakAlpha(double alpha, int n);

}  // namespace weft::testing
