// Three levels of checks (after pbrt-v4's util/check.h):
//  WEFT_CHECK(cond)   always on; aborts with the location. For broken invariants only, never for
//                     bad input (input errors are Status values).
//  WEFT_DCHECK(cond)  debug builds only.
//  RareEvents         events that are legal but should be rare (a photon that hit the step limit,
//                     a NaN weight discarded): counted and reported, never aborting a long job.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#define WEFT_CHECK(cond)                                                              \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                   \
    }                                                                                 \
  } while (0)

#ifdef NDEBUG
#define WEFT_DCHECK(cond) \
  do {                    \
  } while (0)
#else
#define WEFT_DCHECK(cond) WEFT_CHECK(cond)
#endif
