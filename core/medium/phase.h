// Phase functions of a scattering medium. A phase function p(cos theta) is a density over the
// sphere of scattered directions (integral over 4 pi sr = 1), theta measured from the propagation
// direction (cos theta = 1: forward). Sampling draws cos theta; the azimuth is uniform and is the
// caller's (transport) business.
//
// Sample / Eval / Pdf agree exactly: Pdf(mu) == Eval(mu) (the density is exact, not an estimate),
// and SampleCosTheta inverts the CDF of that density.
// Thread safety: immutable after construction; share freely between threads.
#pragma once

#include <cmath>
#include <string>

#include "core/base/math.h"

namespace weft {

class PhaseFunction {
 public:
  virtual ~PhaseFunction() = default;
  // Density per steradian at cos theta = mu.
  virtual double Eval(double mu) const = 0;
  double Pdf(double mu) const { return Eval(mu); }
  // cos theta distributed with density 2 pi Eval(mu) on [-1, 1], from u uniform in [0, 1).
  virtual double SampleCosTheta(double u) const = 0;
  // <cos theta>.
  virtual double MeanCosine() const = 0;
  virtual std::string ToString() const = 0;
};

class IsotropicPhase final : public PhaseFunction {
 public:
  double Eval(double) const override { return 1.0 / kFourPi; }
  double SampleCosTheta(double u) const override { return 1.0 - 2.0 * u; }
  double MeanCosine() const override { return 0.0; }
  std::string ToString() const override { return "IsotropicPhase"; }
};

// Henyey-Greenstein, |g| < 1.
class HenyeyGreensteinPhase final : public PhaseFunction {
 public:
  explicit HenyeyGreensteinPhase(double g) : g_(g) {}
  double g() const { return g_; }
  double Eval(double mu) const override {
    const double denom = 1.0 + g_ * g_ - 2.0 * g_ * mu;
    return (1.0 - g_ * g_) / (kFourPi * denom * std::sqrt(denom));
  }
  // Inverse CDF written so that it does not cancel for |g| -> 1 or g -> 0.
  double SampleCosTheta(double u) const override;
  double MeanCosine() const override { return g_; }
  std::string ToString() const override;

 private:
  double g_;
};

}  // namespace weft
