#include "core/medium/phase.h"

#include <cstdio>

namespace weft {

// Inverting the HG CDF gives mu = (1 + g^2 - s^2) / (2g) with s = (1 - g^2) / (1 - g + 2 g u),
// which cancels catastrophically as g -> 0. Multiplying out removes the division by g:
//   mu = (2 (1 + g^2) u (1 - g + g u) - (1 - g)^2) / (1 - g + 2 g u)^2,
// exact for every |g| < 1 (g = 0 gives 2u - 1), with no special case.
double HenyeyGreensteinPhase::SampleCosTheta(double u) const {
  const double g = g_;
  const double t = 1.0 - g + 2.0 * g * u;
  const double num = 2.0 * (1.0 + g * g) * u * (1.0 - g + g * u) - (1.0 - g) * (1.0 - g);
  return Clamp(num / (t * t), -1.0, 1.0);
}

std::string HenyeyGreensteinPhase::ToString() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "HenyeyGreensteinPhase(g=%.17g)", g_);
  return buf;
}

}  // namespace weft
