#include "core/thread/forced_batch.h"

#include <algorithm>

#include "core/base/math.h"
#include "core/thread/band_math.h"
#include "core/thread/vec4.h"

namespace weft::thread {
namespace {

using namespace vec4;  // the batch kernels' vector type and helpers

constexpr vec4::Const4 kZero = vec4::Constant4(0.0), kOne = vec4::Constant4(1.0),
                      kInf = vec4::Constant4(HUGE_VAL);
// AzimuthFromBits's constants (direction.h): the same expressions, so the same values.
constexpr vec4::Const4 kAzScale = vec4::Constant4(kTwoPi * 0x1.0p-32), kS3 = vec4::Constant4(-1.0 / 6),
                      kS5 = vec4::Constant4(1.0 / 120), kS7 = vec4::Constant4(-1.0 / 5040),
                      kC2 = vec4::Constant4(-0.5), kC4 = vec4::Constant4(1.0 / 24),
                      kC6 = vec4::Constant4(-1.0 / 720);
constexpr int kAzShift = 32 - direction_internal::kAzimuthSectorBits;

// (cos, sin) of the azimuths of lanes i..i+3 from their offsets r from the sector centres and the
// centres' (c0, s0): AzimuthFromBits's operations (direction.h), lane by lane.
[[gnu::always_inline]] inline void AzimuthLanes(const double* r, const double* c0, const double* s0,
                                                V4* pc, V4* ps) {
  const V4 th = Load4(r) * kAzScale();
  const V4 t2 = th * th;
  const V4 sn = th + th * t2 * (kS3() + t2 * (kS5() + t2 * kS7()));
  const V4 cs = kOne() + t2 * (kC2() + t2 * (kC4() + t2 * kC6()));
  const V4 vc0 = Load4(c0), vs0 = Load4(s0);
  *pc = vc0 * cs - vs0 * sn;
  *ps = vs0 * cs + vc0 * sn;
}

// The kernel (forced_batch.h), compiled for the baseline and for AVX2. The comments give the
// scalar expression each line reproduces (direction.h's RotateInFrame, cylinder.h's
// DistanceToWall and ThreadWall::ExitDistanceAndCosine, tracer.h's tests).
#define WEFT_FORCED_BATCH_KERNEL(TARGET, NAME, SQRT)                                               \
  TARGET void NAME##ForcedBatchGeometry(const RotationFrame& f, const ForcedBatchWall& w, int n,  \
                                        const direction_internal::AzimuthTable* az,                \
                                        ForcedBatch* b) {                                          \
    const int n4 = (n + 3) & ~3;                                                                   \
    for (int i = n; i < n4; ++i) {                                                                 \
      b->mu[i] = 0.0;                                                                              \
      b->pc[i] = 1.0;                                                                              \
      b->ps[i] = 0.0;                                                                              \
    }                                                                                              \
    if (az != nullptr) {                                                                           \
      /* AzimuthFromBits: the sector's centre from the table, the offset r (exact), then the */    \
      /* polynomials and the angle sum in vectors */                                              \
      alignas(32) double r[kForcedBatch], c0[kForcedBatch], s0[kForcedBatch];                      \
      for (int i = 0; i < n; ++i) {                                                                \
        const uint32_t k = b->bits[i], j = k >> kAzShift;                                          \
        r[i] = static_cast<double>(static_cast<int32_t>(k & ((1u << kAzShift) - 1u))) -            \
               (static_cast<double>(1u << (kAzShift - 1)) - 0.5);                                  \
        c0[i] = az->c[j];                                                                          \
        s0[i] = az->s[j];                                                                          \
      }                                                                                            \
      for (int i = n; i < n4; ++i) r[i] = 0.0, c0[i] = 1.0, s0[i] = 0.0;                           \
      for (int i = 0; i < n4; i += 4) {                                                            \
        V4 pc, ps;                                                                                 \
        AzimuthLanes(r + i, c0 + i, s0 + i, &pc, &ps);                                             \
        vec4::Store4(b->pc + i, pc);                                                               \
        vec4::Store4(b->ps + i, ps);                                                               \
      }                                                                                            \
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

}  // namespace

namespace internal {
ForcedBatchKernel PortableForcedBatchKernel() { return &PortableForcedBatchGeometry; }
ForcedBatchKernel Avx2ForcedBatchKernel() { return WEFT_VEC4_PICK(&Avx2ForcedBatchGeometry, nullptr); }
}  // namespace internal

void ForcedBatchGeometry(const RotationFrame& f, const ForcedBatchWall& w, int n,
                         const direction_internal::AzimuthTable* az, ForcedBatch* b) {
  static const internal::ForcedBatchKernel best =
      WEFT_VEC4_PICK(&Avx2ForcedBatchGeometry, &PortableForcedBatchGeometry);
  best(f, w, n, az, b);
}

}  // namespace weft::thread
