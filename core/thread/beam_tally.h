// The beam estimator's table of integer sums (core/thread/beam_estimator.cpp, docs/thread.md
// "Tallies"): how a photon's per-cell totals are added to it, and how its memory is obtained.
//
// AddFixedPoint: a cell's K band totals v >= 0 go into the table as s1 += trunc(v q1 + 0.5) and
// s2 += trunc(v v q2 + 0.5) (round half up in fixed point), 4 bands at a time (GCC vector
// extensions; an AVX2 build picked at load time on x86-64, the baseline SSE2 one otherwise). The
// truncation of y = v q + 0.5 in [0, 2^52) is exact in vector code: t = y + 2^52 is the integer
// rint(y) + 2^52 (the spacing of doubles there is 1), its bits minus those of 2^52 are rint(y),
// minus 1 where rint(y) > y: floor(y) = trunc(y). A group of 4 bands with a y outside [0, 2^52)
// (or NaN) is done band by band with static_cast, like the tail (n % 4 bands). So every band adds
// exactly the integers the scalar loop adds (tests/thread/beam_tally_test.cpp checks the builds
// against it), whatever the build or the CPU.
//
// ZeroedTable: the table's vectors (tens of MB, touched at random cells) are advised to use
// transparent huge pages (Linux madvise; elsewhere, and where the kernel declines, plain pages):
// one TLB entry per 2 MB instead of per 4 KB, and 512x fewer page faults when first touched.
// Contents are plain zeros either way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace weft::thread::internal {

// s1[i] += trunc(v[i] * q1 + 0.5), s2[i] += trunc(v[i] * v[i] * q2 + 0.5), i < n (see above).
void AddFixedPoint(long long* s1, long long* s2, const double* v, double q1, double q2, size_t n);

// The plain loop AddFixedPoint must equal (the reference of the tests).
inline void AddFixedPointScalar(long long* s1, long long* s2, const double* v, double q1, double q2,
                                size_t n) {
  for (size_t i = 0; i < n; ++i) {
    s1[i] += static_cast<long long>(v[i] * q1 + 0.5);
    s2[i] += static_cast<long long>(v[i] * v[i] * q2 + 0.5);
  }
}

// A record's per-band work, 4 bands per vector (the same dispatch): AddTwiceMax: a[k] += w[k] and
// b[k] += w[k] for k < n (a, b, w distinct), returns max w[k] (w >= 0 and not NaN: the max of such
// values is one value whatever the order they are compared in, so the scalar loop's); ScaleBands:
// dst[k] = s * w[k]. Every band gets the scalar loop's one IEEE operation.
double AddTwiceMax(const double* w, double* a, double* b, size_t n);
void ScaleBands(double* dst, const double* w, double s, size_t n);

using AddFixedPointFn = void (*)(long long*, long long*, const double*, double, double, size_t);
using AddTwiceMaxFn = double (*)(const double*, double*, double*, size_t);
using ScaleBandsFn = void (*)(double*, const double*, double, size_t);
struct TallyKernels {
  AddFixedPointFn add_fixed_point;
  AddTwiceMaxFn add_twice_max;
  ScaleBandsFn scale_bands;
};
// The baseline kernels and the AVX2 ones (nullptr when the CPU or the architecture has none).
const TallyKernels& PortableTallyKernels();
const TallyKernels* Avx2TallyKernels();

// Asks for transparent huge pages over [p, p + bytes) (the 2 MB pages inside it); no-op elsewhere.
void AdviseHugePages(void* p, size_t bytes);

// v = n zeros, in memory advised for huge pages before it is first touched (unless v already
// holds n elements' capacity, which is reused).
template <class T>
void ZeroedTable(std::vector<T>& v, size_t n) {
  if (v.capacity() < n) {
    std::vector<T>().swap(v);
    v.reserve(n);
    AdviseHugePages(v.data(), n * sizeof(T));
  }
  v.assign(n, T{});
}

// Prefetches the cache lines of [p, p + bytes) for writing (a table row about to be added to).
inline void PrefetchRow(const void* p, size_t bytes) {
  const char* c = static_cast<const char*>(p);
  const char* end = c + bytes;
  for (c = reinterpret_cast<const char*>(reinterpret_cast<uintptr_t>(c) & ~uintptr_t{63}); c < end; c += 64)
    __builtin_prefetch(c, 1, 3);
}

}  // namespace weft::thread::internal
