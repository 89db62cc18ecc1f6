#include "tests/optics/chi2_sphere.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/base/math.h"
#include "core/base/rng.h"

namespace weft::testing {
namespace {

// 4-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz & Stegun 25.4.29).
constexpr double kGlNode[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                               0.8611363115940526};
constexpr double kGlWeight[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                 0.3478548451374538};

Vec3 Direction(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

}  // namespace

std::string SphereChi2Outcome::ToString() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s; declined %lld samples; pdf integrates to %.6f",
                chi2.ToString().c_str(), static_cast<long long>(declined), pdf_integral);
  return buf;
}

SphereChi2Outcome RunSphereChi2(const DirectionSampler& sample, const DirectionPdf& pdf,
                                const SphereChi2Options& o) {
  const int cells = o.theta_res * o.phi_res;
  std::vector<double> observed(cells + 1, 0.0), expected(cells + 1, 0.0);
  const double dtheta = kPi / o.theta_res, dphi = kTwoPi / o.phi_res;

  // Histogram.
  Rng rng(o.seed, 0, 0);
  SphereChi2Outcome out;
  for (int i = 0; i < o.samples; ++i) {
    const Point2 u{rng.Uniform(), rng.Uniform()};
    const std::optional<Vec3> w = sample(u);
    if (!w) {
      observed[cells] += 1;
      ++out.declined;
      continue;
    }
    const double theta = SafeAcos(Clamp(w->z, -1.0, 1.0));
    const double phi = AzimuthOf(w->x, w->y);
    const int it = std::min(o.theta_res - 1, static_cast<int>(theta / dtheta));
    const int ip = std::min(o.phi_res - 1, static_cast<int>(phi / dphi));
    observed[it * o.phi_res + ip] += 1;
  }

  // Expected counts: Gauss-Legendre over each cell of pdf(theta, phi) sin theta.
  double total = 0;
  for (int it = 0; it < o.theta_res; ++it) {
    for (int ip = 0; ip < o.phi_res; ++ip) {
      double integral = 0;
      for (int a = 0; a < 4; ++a) {
        const double theta = (it + 0.5 + 0.5 * kGlNode[a]) * dtheta;
        for (int b = 0; b < 4; ++b) {
          const double phi = (ip + 0.5 + 0.5 * kGlNode[b]) * dphi;
          integral += kGlWeight[a] * kGlWeight[b] * pdf(Direction(theta, phi)) * std::sin(theta);
        }
      }
      integral *= 0.25 * dtheta * dphi;
      expected[it * o.phi_res + ip] = integral * o.samples;
      total += integral;
    }
  }
  out.pdf_integral = total;
  expected[cells] = std::fmax(0.0, 1.0 - total) * o.samples;
  out.chi2 = Chi2Test(observed, expected);
  return out;
}

}  // namespace weft::testing
