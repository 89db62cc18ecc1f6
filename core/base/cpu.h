// What the CPU the process runs on can do, for the kernels that pick an instruction set at run
// time (core/thread/vec4.h's WEFT_VEC4_PICK; core/transport/slab_experiment.cpp).
//
// Thread safety: pure (the CPU does not change while the process runs).
#pragma once

namespace weft {

// True when the CPU runs AVX2 (x86-64; false elsewhere).
inline bool CpuHasAvx2() {
#if defined(__x86_64__)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

}  // namespace weft
