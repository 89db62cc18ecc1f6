#include "core/transport/exponential.h"

#include "core/base/check.h"

namespace weft::ziggurat_internal {
namespace {

// Layer edges for base edge r: every layer has area v = r e^{-r} + e^{-r} (the base rectangle plus
// the tail), x[i+1] = -log(e^{-x[i]} + v / x[i]). The right r makes the last layer end at x = 0,
// i.e. e^{-x[255]} + v / x[255] == 1. Returns that residual (positive: r too small).
double TopResidual(double r, double* x) {
  const double v = (r + 1.0) * std::exp(-r);
  x[1] = r;
  for (int i = 1; i < kLayers - 1; ++i) {
    const double next = std::exp(-x[i]) + v / x[i];
    if (next >= 1.0) return next - 1.0 + (kLayers - 1 - i);  // overshoot: r too small
    x[i + 1] = -std::log(next);
  }
  return std::exp(-x[kLayers - 1]) + v / x[kLayers - 1] - 1.0;
}

Tables Build() {
  Tables t{};
  // Bisection on r: the residual decreases with r.
  double lo = 5.0, hi = 10.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (TopResidual(mid, t.x) > 0) lo = mid; else hi = mid;
  }
  t.r = 0.5 * (lo + hi);
  TopResidual(t.r, t.x);
  const double v = (t.r + 1.0) * std::exp(-t.r);
  t.x[0] = v / std::exp(-t.r);
  t.x[kLayers] = 0.0;
  for (int i = 0; i <= kLayers; ++i) t.f[i] = std::exp(-t.x[i]);
  for (int i = 0; i < kLayers; ++i) t.ratio[i] = t.x[i + 1] / t.x[i];
  WEFT_CHECK(t.r > 7.6 && t.r < 7.8);  // Marsaglia & Tsang 2000 give r = 7.69711747013104972
  return t;
}

}  // namespace

const Tables& GetTables() {
  static const Tables tables = Build();
  return tables;
}

// The draw fell outside layer `layer`'s inner rectangle at abscissa x.
double SampleSlow(Rng& rng, int layer, double x) {
  const Tables& t = GetTables();
  for (;;) {
    if (layer == 0) {
      // Base layer beyond r: the exponential tail, memoryless.
      return t.r + SampleExponentialLog(rng);
    }
    // Wedge between the curve and the layer's rectangle: accept under the curve.
    const double y = t.f[layer] + rng.Uniform() * (t.f[layer + 1] - t.f[layer]);
    if (y < std::exp(-x)) return x;
    // Rejected: start over with a fresh layer.
    const uint64_t bits = rng.NextU64();
    layer = static_cast<int>(bits & 0xff);
    const double u = static_cast<double>(static_cast<int64_t>(bits >> 11)) * 0x1.0p-53;
    x = u * t.x[layer];
    if (u < t.ratio[layer]) return x;
  }
}

SlowDraw SampleSlowCopy(Rng rng, int layer, double x) {
  const double v = SampleSlow(rng, layer, x);
  return {v, rng};
}

}  // namespace weft::ziggurat_internal
