// The per-direction work of a batch of forced exits before their first roulette stage (tracer.h,
// "Forced-exit roulette"), in structure-of-arrays form, 4 directions per vector.
//
// For the up to 16 directions of a batch (the hero's phase samples mu and the azimuths (c, s) of a
// collision at q with incoming direction d; or the azimuths' 32 bits, turned into (c, s) here as
// AzimuthFromBits does, direction.h): the direction RotateInFrame(FrameAround(d), mu, c, s)
// (direction.h; the frame built once per collision), its wall distance DistanceToWall (cylinder.h,
// the same cancellation-free roots), the incidence cosine of ThreadWall::ExitDistanceAndCosine, the
// test for surely total internal reflection, the exponent x = -sigma_t,min t of the first bound and
// exp(x) by band_math's ExpArray (<= 2 ulp of std::exp). Every lane does the scalar code's IEEE
// operations in the same order (no FMA, -ffp-contract=off; sqrt and division are correctly
// rounded), so the directions, distances and tests are the scalar ones bit for bit, on AVX2 and on
// the baseline SSE2 build alike (picked at load time as in band_math.cpp; forced_batch_test.cpp
// checks both against the scalar functions). Only e differs from std::exp (by <= 2 ulp): the
// tracer uses it to decide the roulette where the decision is clear by a wide margin, and the
// exact value where it is not and wherever a value is kept (SurvivesExp below), so the roulette's
// decisions and the results stay those of std::exp.
//
// Thread safety: pure functions on the caller's arrays.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/base/rng.h"
#include "core/transport/direction.h"

namespace weft::thread {

inline constexpr int kForcedBatch = 16;

struct ForcedBatch {
  // In: the phase samples and azimuths of directions 0..n-1 (the kernel pads the rest of the last
  // group of 4 with harmless values): (pc, ps) = (cos, sin), or their bits (see the kernel).
  alignas(32) double mu[kForcedBatch], pc[kForcedBatch], ps[kForcedBatch];
  uint32_t bits[kForcedBatch];
  // Out: the directions, wall distances t (+inf parallel to the axis), x = -sigma_min t, e ~ exp(x)
  // and ok = all bits set when t is finite and the incidence is not surely beyond the critical
  // angle (cos^2 >= tir_cos2), else 0.
  alignas(32) double dx[kForcedBatch], dy[kForcedBatch], dz[kForcedBatch];
  alignas(32) double t[kForcedBatch], x[kForcedBatch], e[kForcedBatch];
  alignas(32) int64_t ok[kForcedBatch];
};

// The wall: a cylinder of radius R about z; the collision at (qx, qy) inside it.
struct ForcedBatchWall {
  double qx, qy, radius, tir_cos2, neg_sigma_min;
};

// Fills b's outputs for directions 0..n-1 (n <= kForcedBatch), see the file comment. With az
// (AzimuthTables()) the azimuths come from b->bits, and b->pc, b->ps are set to AzimuthFromBits's
// values (the same bits); with az = nullptr from b->pc, b->ps.
void ForcedBatchGeometry(const RotationFrame& f, const ForcedBatchWall& w, int n,
                         const direction_internal::AzimuthTable* az, ForcedBatch* b);

// One stage of the forced-exit roulette chain (tracer.h): a bound below the limit so far survives
// with probability bound / *lim and lowers the limit to it (a bound that is not below, NaN
// included, passes untouched and draws nothing). false: dropped.
inline bool RouletteSurvives(Rng& rng, double bound, double* lim) {
  if (!(bound < *lim)) return true;
  if (!(bound > 0) || rng.Uniform() * *lim >= bound) return false;
  *lim = bound;
  return true;
}

// RouletteSurvives(rng, c * std::exp(x), lim) (the same decision, draws and *lim), given e within a
// relative 1e-15 of std::exp(x) (ForcedBatch::e): where c e is farther than a relative kMargin =
// 1e-12 from the values it is compared with (the limit, then the draw times the limit), the
// decision is that of the exact bound and std::exp is not called; otherwise, and for every
// survivor, the exact bound is computed and used. Values near the underflow (e or c e below
// 1e-290, where relative errors are not bounded) and non-finite ones take the exact path. On true
// *exp_x = std::exp(x) (the bound is c * *exp_x, bit for bit; the next stages reuse both).
inline bool SurvivesExp(Rng& rng, double c, double x, double e, double* lim, double* exp_x) {
  constexpr double kMargin = 1e-12;
  const double approx = c * e;
  if (e >= 1e-290 && approx >= 1e-290 && approx < HUGE_VAL) {
    if (approx >= *lim * (1 + kMargin)) {  // surely not below the limit: no draw
      *exp_x = std::exp(x);
      return true;
    }
    if (approx <= *lim * (1 - kMargin)) {  // surely below (and > 0): draw
      const double v = rng.Uniform() * *lim;
      if (v >= approx * (1 + kMargin)) return false;
      *exp_x = std::exp(x);
      const double exact = c * *exp_x;
      if (v >= exact) return false;
      *lim = exact;
      return true;
    }
  }
  *exp_x = std::exp(x);
  return RouletteSurvives(rng, c * *exp_x, lim);
}

namespace internal {
// For the test that both give the same bits: the baseline kernel, and the AVX2 one (nullptr when
// the CPU or the architecture has none).
using ForcedBatchKernel = void (*)(const RotationFrame&, const ForcedBatchWall&, int,
                                   const direction_internal::AzimuthTable*, ForcedBatch*);
ForcedBatchKernel PortableForcedBatchKernel();
ForcedBatchKernel Avx2ForcedBatchKernel();
}  // namespace internal

}  // namespace weft::thread
