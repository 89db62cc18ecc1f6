#include "core/thread/forced_batch.h"

#include <algorithm>

#include "core/thread/band_math.h"
#include "core/thread/vec4.h"

namespace weft::thread {
namespace {

using vec4::Load4;
using vec4::M4;
using vec4::Splat4;
using vec4::SqrtSse2;
using vec4::V4;
#if defined(__x86_64__)
using vec4::SqrtAvx2;
#endif

constexpr vec4::Const4 kZero = vec4::Constant4(0.0), kOne = vec4::Constant4(1.0),
                      kInf = vec4::Constant4(HUGE_VAL);

// The kernel (forced_batch.h), compiled for the baseline and for AVX2. The comments give the
// scalar expression each line reproduces (direction.h's RotateInFrame, cylinder.h's
// DistanceToWall and ThreadWall::ExitDistanceAndCosine, tracer.h's tests).
#define WEFT_FORCED_BATCH_KERNEL(TARGET, NAME, SQRT)                                               \
  TARGET void NAME##ForcedBatchGeometry(const RotationFrame& f, const ForcedBatchWall& w, int n,  \
                                        ForcedBatch* b) {                                          \
    const int n4 = (n + 3) & ~3;                                                                   \
    for (int i = n; i < n4; ++i) {                                                                 \
      b->mu[i] = 0.0;                                                                              \
      b->pc[i] = 1.0;                                                                              \
      b->ps[i] = 0.0;                                                                              \
    }                                                                                              \
    /* DistanceToWall's c = min(|q|^2 - R^2, 0), and -c. */                                        \
    const double c = std::min(w.qx * w.qx + w.qy * w.qy - w.radius * w.radius, 0.0);               \
    const V4 zero = kZero(), one = kOne(), inf = kInf();                                          \
    const V4 vc = Splat4(c), vnc = Splat4(-c), qx = Splat4(w.qx), qy = Splat4(w.qy);               \
    const V4 rad = Splat4(w.radius), tir = Splat4(w.tir_cos2), nsig = Splat4(w.neg_sigma_min);     \
    const V4 sx = Splat4(f.s.x), sy = Splat4(f.s.y), sz = Splat4(f.s.z);                           \
    const V4 tx = Splat4(f.t.x), ty = Splat4(f.t.y), tz = Splat4(f.t.z);                           \
    const V4 ddx = Splat4(f.d.x), ddy = Splat4(f.d.y), ddz = Splat4(f.d.z);                        \
    for (int i = 0; i < n4; i += 4) {                                                              \
      const V4 mu = Load4(b->mu + i), pc = Load4(b->pc + i), ps = Load4(b->ps + i);                \
      /* sin_theta = SafeSqrt(1 - mu mu); cs, ss; d = s cs + t ss + d mu (left to right) */        \
      V4 v = one - mu * mu;                                                                        \
      v = v > zero ? v : zero;                                                                     \
      const V4 st = SQRT(v);                                                                       \
      const V4 cs = st * pc, ss = st * ps;                                                         \
      const V4 dx = sx * cs + tx * ss + ddx * mu;                                                  \
      const V4 dy = sy * cs + ty * ss + ddy * mu;                                                  \
      const V4 dz = sz * cs + tz * ss + ddz * mu;                                                  \
      /* DistanceToWall: both roots cancellation-free; +inf when a = 0 */                          \
      const V4 a = dx * dx + dy * dy;                                                              \
      const V4 h = qx * dx + qy * dy;                                                              \
      const V4 s = SQRT(h * h - a * vc);                                                           \
      V4 t = h <= zero ? (s - h) / a : vnc / (h + s);                                              \
      t = a > zero ? t : inf;                                                                      \
      /* ExitDistanceAndCosine's cosine (its |.| does not matter squared), the TIR test */         \
      const V4 hx = qx + t * dx, hy = qy + t * dy;                                                 \
      const V4 ci = (hx * dx + hy * dy) / rad;                                                     \
      const M4 ok = (t < inf) & (t > -inf) & ~(ci * ci < tir);                                     \
      const V4 x = nsig * t;                                                                       \
      vec4::Store4(b->dx + i, dx);                                                                 \
      vec4::Store4(b->dy + i, dy);                                                                 \
      vec4::Store4(b->dz + i, dz);                                                                 \
      vec4::Store4(b->t + i, t);                                                                   \
      vec4::Store4(b->x + i, x);                                                                   \
      vec4::Store4(b->ok + i, ok);                                                                 \
    }                                                                                              \
    ExpArray(b->x, b->e, static_cast<size_t>(n4));                                                 \
  }

WEFT_FORCED_BATCH_KERNEL(, Portable, SqrtSse2)
#if defined(__x86_64__)
WEFT_FORCED_BATCH_KERNEL([[gnu::target("avx2")]], Avx2, SqrtAvx2)
#endif
#undef WEFT_FORCED_BATCH_KERNEL

internal::ForcedBatchKernel Pick() {
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return &Avx2ForcedBatchGeometry;
#endif
  return &PortableForcedBatchGeometry;
}

}  // namespace

namespace internal {
ForcedBatchKernel PortableForcedBatchKernel() { return &PortableForcedBatchGeometry; }
ForcedBatchKernel Avx2ForcedBatchKernel() {
#if defined(__x86_64__)
  return __builtin_cpu_supports("avx2") ? &Avx2ForcedBatchGeometry : nullptr;
#else
  return nullptr;
#endif
}
}  // namespace internal

void ForcedBatchGeometry(const RotationFrame& f, const ForcedBatchWall& w, int n, ForcedBatch* b) {
  static const internal::ForcedBatchKernel best = Pick();
  best(f, w, n, b);
}

}  // namespace weft::thread
