// Per-band array kernels of the thread engine's walk (tracer.h): the K band weights are updated
// per segment, per collision and per forced exit, and those loops (with an exp per band) are most
// of the tracing time. Here they run 4 bands at a time (GCC vector extensions; on x86-64 an AVX2
// build of the kernels is picked at load time, the baseline SSE2 one otherwise).
//
// The exp is written here (not glibc's, which is a scalar call per band): Cody-Waite reduction
// x = n ln2 + r, |r| <= ln2 / 2 (ln2 split in a high part with trailing zeros, so n * hi is exact,
// and a low part), exp(r) by its Taylor polynomial of degree 13 in Horner form (truncation
// < 5e-18 relative), times 2^n applied as two factors 2^(n1) 2^(n2) (so the result is right down
// into the subnormals and overflows to +inf exactly where exp does). Accuracy: <= 2 ulp against
// std::exp over the whole double range (tests/thread/band_math_test.cpp: in practice <= 1 ulp);
// exp(-inf) = 0, exp(+inf) = +inf, exp(NaN) = NaN.
//
// Determinism: every lane does the same IEEE operations in the same order (no FMA: AVX2 does not
// imply it and the build has -ffp-contract=off), the sums are formed in 4 fixed lanes combined as
// (l0 + l1) + (l2 + l3) in both builds, and the tail of an array (n % 4 bands) goes through the
// same vector code on a padded copy. So results are bit-identical between the two builds, machines
// that pick different ones, and any number of threads.
// Thread safety: pure functions on the caller's arrays.
#pragma once

#include <cstddef>

namespace weft::thread {

// out[i] = exp(x[i]), i < n (out may be x).
void ExpArray(const double* x, double* out, size_t n);

// r[i] = r[i] * (exp(c[i] * s) * f[i]); returns the sum of the new r[i] (four lanes, see above).
double MulExpSum(double* r, const double* c, double s, const double* f, size_t n);

// acc[i] += a[i] * q[i] * r[i] * scale.
void AddProducts(double* acc, const double* a, const double* q, const double* r, double scale,
                 size_t n);

struct SumMax {
  double sum = 0;  // sum of the ratios
  double max = 0;  // max over i of a[i] * ratio[i]
};

// Collision: r[i] = r[i] * ((v0[i] * (1 - t) + v1[i] * t) * inv_h) (the phase-function ratio at
// the sampled angle, the density linearly interpolated between two table rows), then
// a[i] = a[i] * alb[i]. Returns the sum of the new r and max a[i] r[i].
SumMax CollisionUpdate(double* r, double* a, const double* alb, const double* v0, const double* v1,
                       double t, double inv_h, size_t n);

// Forced exit: rf[i] = r[i] * (v0[i] * (1 - t) + v1[i] * t) * inv_h (left to right). Returns the
// sum of rf and max a[i] rf[i] (the record's largest band weight before the exit segment).
SumMax ForcedRatios(const double* r, const double* a, const double* v0, const double* v1, double t,
                    double inv_h, double* rf, size_t n);

// Forced exit: w[i] = a[i] * rf[i] * exp(c[i] * s) * scale (left to right).
void ExpWeights(const double* a, const double* rf, const double* c, double s, double scale,
                double* w, size_t n);

// A bound on ForcedRatios' max / sum over every direction (tracer.h, the forced-exit roulette):
// with rf_i = r_i rho_i(mu), rho_i = p_i / p_h, and lo_ij <= p_j(mu) / p_i(mu) for all mu,
//   max_i(a_i rf_i) / sum_j rf_j = max_i a_i r_i / sum_j r_j p_j / p_i <= max_i a_i r_i / sum_j r_j lo_ij
// (the hero cancels). To cost O(n G) instead of O(n^2), the bands are taken in G groups of gs
// consecutive ones (the last may be shorter) and lo_ij (j != i) replaced by its least over j's
// group, grp[g n + i] = min_{j in group g} lo_ij (SpectralPhaseTable::GroupRatioMin), which only
// lowers the denominators (a looser, still valid bound); band i itself keeps its exact ratio 1:
// the denominator is r_i + sum_g grp[g n + i] (S_g - [i in g] r_i), S_g = the group's sum of r,
// computed as (sum_g grp[g n + i] S_g - own[i] r_i) + r_i with own[i] = grp[(i / gs) n + i].
// r, a, grp >= 0; G = ceil(n / gs) <= 64. Denominators are floored at 1e-300 (only a band with
// r_i < 1e-300 can have one below). Returned as computed (callers add a margin for rounding).
double ForcedRatioBound(const double* r, const double* a, const double* grp, const double* own,
                        size_t gs, size_t n);

// The kernels of one instruction set (the functions above call the CPU's best, picked at load).
struct BandKernels {
  void (*exp_array)(const double*, double*, size_t);
  double (*mul_exp_sum)(double*, const double*, double, const double*, size_t);
  void (*add_products)(double*, const double*, const double*, const double*, double, size_t);
  SumMax (*collision_update)(double*, double*, const double*, const double*, const double*, double,
                             double, size_t);
  SumMax (*forced_ratios)(const double*, const double*, const double*, const double*, double, double,
                          double*, size_t);
  void (*exp_weights)(const double*, const double*, const double*, double, double, double*, size_t);
  double (*forced_ratio_bound)(const double*, const double*, const double*, const double*, size_t,
                               size_t);
};

namespace internal {
// For the test that both give the same bits: the baseline kernels, and the AVX2 ones (nullptr
// when the CPU or the architecture has none).
const BandKernels& PortableBandKernels();
const BandKernels* Avx2BandKernels();
}  // namespace internal

}  // namespace weft::thread
