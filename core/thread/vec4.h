// Four doubles per vector (GCC vector extensions) for the thread engine's batch kernels
// (forced_batch.cpp, spectral_phase.cpp's SampleBatch), with the lane-wise sqrt the extensions lack.
// Each kernel is compiled twice, for the baseline x86-64 (SSE2: a vector is two registers) and for
// AVX2, and the CPU's best is picked at load time (as band_math.cpp does); every lane does the same
// IEEE operations as the scalar code (no FMA: -ffp-contract=off; sqrt and division correctly
// rounded), so both builds give the scalar bits. Include only in .cpp files (it silences -Wpsabi:
// the 32-byte type is only passed between always-inlined helpers, no ABI crossing).
// Thread safety: pure functions.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/base/cpu.h"

#pragma GCC diagnostic ignored "-Wpsabi"

namespace weft::thread::vec4 {

typedef double V4 __attribute__((vector_size(32)));
typedef int64_t M4 __attribute__((vector_size(32)));  // comparison results: all bits set or 0

[[gnu::always_inline]] inline V4 Load4(const double* p) {
  V4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
[[gnu::always_inline]] inline void Store4(double* p, const V4& v) { std::memcpy(p, &v, sizeof(v)); }
[[gnu::always_inline]] inline void Store4(int64_t* p, const M4& v) { std::memcpy(p, &v, sizeof(v)); }
[[gnu::always_inline]] inline V4 Splat4(double x) { return V4{x, x, x, x}; }
// A constant vector, loaded from memory: valgrind 3.19 cannot run some of the register moves GCC
// uses to build vector constants in registers (band_math.cpp has the same workaround).
struct alignas(32) Const4 {
  double v[4];
  [[gnu::always_inline]] V4 operator()() const { return Load4(v); }
};
[[gnu::always_inline]] constexpr Const4 Constant4(double x) { return {{x, x, x, x}}; }

// Lane-wise sqrt (correctly rounded, as std::sqrt): one AVX instruction, or two SSE2 ones.
#if defined(__x86_64__)
[[gnu::target("avx2"), gnu::always_inline]] inline V4 SqrtAvx2(V4 x) {
  __m256d m;
  std::memcpy(&m, &x, sizeof(m));
  m = _mm256_sqrt_pd(m);
  std::memcpy(&x, &m, sizeof(m));
  return x;
}
[[gnu::always_inline]] inline V4 SqrtSse2(V4 x) {
  __m128d m[2];
  std::memcpy(m, &x, sizeof(m));
  m[0] = _mm_sqrt_pd(m[0]);
  m[1] = _mm_sqrt_pd(m[1]);
  std::memcpy(&x, m, sizeof(m));
  return x;
}
#else
[[gnu::always_inline]] inline V4 SqrtSse2(V4 x) {
  for (int i = 0; i < 4; ++i) x[i] = std::sqrt(x[i]);
  return x;
}
#endif

}  // namespace weft::thread::vec4

// The AVX2 build of a kernel when the CPU has it, else `portable` (on other architectures the AVX2
// builds do not exist, and the macro does not name them).
#if defined(__x86_64__)
#define WEFT_VEC4_PICK(avx2, portable) (::weft::CpuHasAvx2() ? (avx2) : (portable))
#else
#define WEFT_VEC4_PICK(avx2, portable) (portable)
#endif
