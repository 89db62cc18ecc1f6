// Per-photon moments: every tallied quantity keeps the sum and the sum of squares of its
// per-photon contributions, so its mean carries a standard error.
// Value type; merge in a fixed order for bit-identical results (runner.h does).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

namespace weft {

struct Moments {
  double sum = 0, sum_sq = 0;

  void Add(double x) {
    sum += x;
    sum_sq += x * x;
  }
  void Merge(const Moments& o) {
    sum += o.sum;
    sum_sq += o.sum_sq;
  }
  // Mean per photon over n photons (photons contributing 0 included).
  double Mean(uint64_t n) const { return n ? sum / static_cast<double>(n) : 0.0; }
  // Standard error of Mean: sqrt(sample variance / n).
  double StdErr(uint64_t n) const {
    if (n < 2) return 0.0;
    const double dn = static_cast<double>(n);
    const double m = sum / dn;
    const double var = std::fmax(0.0, (sum_sq / dn - m * m) * dn / (dn - 1.0));
    return std::sqrt(var / dn);
  }
  std::string ToString(uint64_t n) const;
};

}  // namespace weft
