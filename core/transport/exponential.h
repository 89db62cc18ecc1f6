// Exact sampling of the unit exponential distribution, density e^{-x} on [0, inf).
//
// SampleExponential uses a 256-layer ziggurat (Marsaglia & Tsang 2000, "The ziggurat method for
// generating random variables", J. Stat. Softw. 5(8)); its tables are computed here at start-up,
// not transcribed. It is a rejection sampler, so it is exact up to double rounding: about 99 % of
// draws cost one 64-bit random number, a multiply and a compare, no logarithm. The tail beyond the
// base layer (x > r = 7.697) uses the memoryless property: r + (a fresh -log U).
//
// SampleExponentialLog is the plain inversion -log(U), U in (0, 1]; used as the reference in tests
// and by the MCML-style peer in the benchmark.
//
// Thread safety: the tables are immutable after static initialisation; both functions only touch
// the Rng passed in (one per batch, see core/base/rng.h).
#pragma once

#include <cmath>
#include <cstdint>

#include "core/base/rng.h"

namespace weft {

namespace ziggurat_internal {
inline constexpr int kLayers = 256;
struct Tables {
  double x[kLayers + 1];      // layer edges: x[0] virtual base width, x[1] = r, ..., x[256] = 0
  double f[kLayers + 1];      // e^{-x[i]}
  double ratio[kLayers];      // x[i+1] / x[i]: u below this is inside the rectangle, accepted
  double r;                   // right edge of the base rectangle
};
const Tables& GetTables();
double SampleSlow(Rng& rng, int layer, double x);
// The same, on a copy of the generator returned with the draw: the caller's Rng never has its
// address passed out of line, so the compiler can keep its state in registers in hot loops.
struct SlowDraw {
  double x;
  Rng rng;
};
SlowDraw SampleSlowCopy(Rng rng, int layer, double x);
}  // namespace ziggurat_internal

// The tables; fetch once and pass to SampleExponential in hot loops (saves a call per draw).
inline const ziggurat_internal::Tables& ExponentialTables() {
  return ziggurat_internal::GetTables();
}

// One draw of Exp(1). Mean 1, variance 1.
inline double SampleExponential(Rng& rng, const ziggurat_internal::Tables& t) {
  const uint64_t bits = rng.NextU64();
  const int layer = static_cast<int>(bits & 0xff);
  // The top 53 bits (disjoint from the layer's 8); int64 -> double is one instruction.
  const double u = static_cast<double>(static_cast<int64_t>(bits >> 11)) * 0x1.0p-53;
  if (u < t.ratio[layer]) return u * t.x[layer];
  const ziggurat_internal::SlowDraw slow = ziggurat_internal::SampleSlowCopy(rng, layer, u * t.x[layer]);
  rng = slow.rng;
  return slow.x;
}
inline double SampleExponential(Rng& rng) { return SampleExponential(rng, ExponentialTables()); }

// One draw of Exp(1) by inversion.
inline double SampleExponentialLog(Rng& rng) { return -std::log(rng.UniformOpenZero()); }

}  // namespace weft
