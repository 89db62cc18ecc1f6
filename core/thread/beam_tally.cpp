#include "core/thread/beam_tally.h"

#include <algorithm>
#include <cstring>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "core/thread/vec4.h"

namespace weft::thread::internal {
namespace {

using vec4::Const4;
using vec4::Load4;
using vec4::M4;
using vec4::Store4;
using vec4::V4;

constexpr Const4 kTwo52 = vec4::Constant4(4503599627370496.0), kHalf = vec4::Constant4(0.5),
                 kZero = vec4::Constant4(0.0);

[[gnu::always_inline]] inline M4 LoadM4(const long long* p) {
  M4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
[[gnu::always_inline]] inline void StoreM4(long long* p, const M4& v) {
  std::memcpy(p, &v, sizeof(v));
}
[[gnu::always_inline]] inline M4 BitsOf(const V4& x) {
  M4 m;
  std::memcpy(&m, &x, sizeof(m));
  return m;
}

// trunc(y) of 4 lanes, given that every lane is in [0, 2^52) (see the header).
[[gnu::always_inline]] inline M4 Trunc4(const V4& y, const V4& two52) {
  const V4 t = y + two52;
  const M4 r = BitsOf(t) - BitsOf(two52);  // rint(y)
  const V4 rd = t - two52;                 // rint(y) as a double (exact)
  return r + (rd > y);                     // the mask is -1 where rint(y) > y
}

#define WEFT_TALLY_KERNELS(TARGET, NAME)                                                           \
  TARGET void NAME##AddFixedKernel(long long* s1, long long* s2, const double* v, double q1,       \
                                  double q2, size_t n) {                                           \
    const size_t n4 = n & ~size_t{3};                                                              \
    const V4 two52 = kTwo52(), half = kHalf();                                                     \
    const V4 vq1 = vec4::Splat4(q1), vq2 = vec4::Splat4(q2);                                       \
    size_t i = 0;                                                                                  \
    for (; i < n4; i += 4) {                                                                       \
      const V4 x = Load4(v + i);                                                                   \
      const V4 y1 = x * vq1 + half, y2 = x * x * vq2 + half;                                       \
      const M4 ok = (y1 >= 0.0) & (y1 < two52) & (y2 >= 0.0) & (y2 < two52);                       \
      if ((ok[0] & ok[1] & ok[2] & ok[3]) == 0) {                                                  \
        AddFixedPointScalar(s1 + i, s2 + i, v + i, q1, q2, 4);                                     \
        continue;                                                                                  \
      }                                                                                            \
      StoreM4(s1 + i, LoadM4(s1 + i) + Trunc4(y1, two52));                                         \
      StoreM4(s2 + i, LoadM4(s2 + i) + Trunc4(y2, two52));                                         \
    }                                                                                              \
    AddFixedPointScalar(s1 + i, s2 + i, v + i, q1, q2, n - i);                                     \
  }                                                                                                \
  TARGET double NAME##AddTwiceMaxKernel(const double* w, double* a, double* b, size_t n) {         \
    const size_t n4 = n & ~size_t{3};                                                              \
    V4 m = kZero();                                                                                \
    size_t k = 0;                                                                                  \
    for (; k < n4; k += 4) {                                                                       \
      const V4 x = Load4(w + k);                                                                   \
      Store4(a + k, Load4(a + k) + x);                                                             \
      Store4(b + k, Load4(b + k) + x);                                                             \
      m = m < x ? x : m;                                                                           \
    }                                                                                              \
    double wmax = std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));                            \
    for (; k < n; ++k) {                                                                           \
      a[k] += w[k];                                                                                \
      b[k] += w[k];                                                                                \
      wmax = std::max(wmax, w[k]);                                                                 \
    }                                                                                              \
    return wmax;                                                                                   \
  }                                                                                                \
  TARGET void NAME##ScaleBandsKernel(double* dst, const double* w, double s, size_t n) {           \
    const size_t n4 = n & ~size_t{3};                                                              \
    const V4 vs = vec4::Splat4(s);                                                                 \
    size_t k = 0;                                                                                  \
    for (; k < n4; k += 4) Store4(dst + k, vs * Load4(w + k));                                     \
    for (; k < n; ++k) dst[k] = s * w[k];                                                          \
  }                                                                                                \
  const TallyKernels k##NAME##Kernels = {NAME##AddFixedKernel, NAME##AddTwiceMaxKernel,            \
                                         NAME##ScaleBandsKernel};

WEFT_TALLY_KERNELS(, Portable)
#if defined(__x86_64__)
WEFT_TALLY_KERNELS([[gnu::target("avx2")]], Avx2)
#endif
#undef WEFT_TALLY_KERNELS

// The CPU's best, picked once (a function-local static: safe whatever the order of static
// initialisation).
const TallyKernels& Best() {
  static const TallyKernels* const best = WEFT_VEC4_PICK(&kAvx2Kernels, &kPortableKernels);
  return *best;
}

}  // namespace

void AddFixedPoint(long long* s1, long long* s2, const double* v, double q1, double q2, size_t n) {
  Best().add_fixed_point(s1, s2, v, q1, q2, n);
}
double AddTwiceMax(const double* w, double* a, double* b, size_t n) {
  return Best().add_twice_max(w, a, b, n);
}
void ScaleBands(double* dst, const double* w, double s, size_t n) {
  Best().scale_bands(dst, w, s, n);
}

const TallyKernels& PortableTallyKernels() { return kPortableKernels; }
const TallyKernels* Avx2TallyKernels() { return WEFT_VEC4_PICK(&kAvx2Kernels, nullptr); }

void AdviseHugePages(void* p, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t lo = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t hi = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (p && hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // advice only
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace weft::thread::internal
