// Mie theory for a homogeneous sphere in a non-absorbing host.
//
// Conventions (stated once, used everywhere):
//  - m = n + i k is the particle's index relative to the host (n_particle / n_host); k >= 0 absorbs
//    (time dependence exp(-i omega t), Bohren & Huffman's convention). Codes written for
//    exp(+i omega t) (Wiscombe's MIEV0) use m = n - i k; their S1, S2 are the complex conjugates
//    of ours, their efficiencies and g are the same.
//  - x = 2 pi n_host r / lambda_vacuum is the size parameter in the host.
//  - Efficiencies Q are cross-sections over the geometric cross-section pi r^2.
//  - S1, S2 are Bohren & Huffman's amplitude functions at scattering angle theta (mu = cos theta).
//  - The phase function p(mu) is unpolarised and normalised over the sphere:
//    integral of p over 4 pi steradians = 1, i.e. 2 pi * integral_{-1}^{1} p(mu) dmu = 1.
//    p(mu) = (|S1|^2 + |S2|^2) / (2 pi x^2 Q_sca)   (derivation in docs/mie.md).
//  - Q_back is the radar backscattering efficiency (1/x^2) |sum (2n+1)(-1)^n (a_n - b_n)|^2
//    = 4 |S1(pi)|^2 / x^2 (Bohren & Huffman 1983, eq. 4.82).
//
// Algorithms (details and reasons in docs/mie.md and mie.cpp): Wiscombe's (1980) term count,
// extended until a term is below 1e-16 of the first-order sum. Where Wiscombe's stability
// criterion holds (tightened for double precision: 1 <= Re m <= 10, Im m <= 10, x >= 1,
// |m - 1| >= 0.1, Im(m) x < 0.4 (3.9 - 10.8 Re m + 13.78 Re m^2)) every recurrence runs upward in
// one pass (D_n(mx) from cot(mx), psi_n, chi_n). Elsewhere D_n(mx) by downward recurrence
// started with Lentz's (1976) continued fraction at the top order; psi_n(x) upward where n <= x and by the
// stable ratio psi_n = psi_{n-1} / (D_n(x) + n/x) where n > x (no small-x cancellation); chi_n
// upward; Q_abs from the Wronskian form Re a_n - |a_n|^2 = -Im(D_n(mx)/m) / |denominator|^2, so
// Q_abs is exactly 0 for k = 0 and keeps its relative accuracy for small k; Q_ext = Q_sca + Q_abs.
//
// Accuracy: about 1e-12 relative over the validated range, except that near m = 1 the relative
// error of Q_sca, S1, S2 grows like 1e-16 / |m - 1| (about 1e-10 at |m - 1| = 1e-6); m = 1
// exactly gives exactly zero efficiencies and amplitudes (the phase function and g are then the
// m -> 1 limit, evaluated at |m - 1| = 1e-8).
// Thread safety: all functions are pure.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft::mie {

struct MieResult {
  double qext = 0, qsca = 0, qabs = 0, qback = 0;
  double g = 0;         // asymmetry parameter <cos theta>
  int terms = 0;        // number of series terms used
  std::string ToString() const;
};

struct Amplitudes {
  std::complex<double> s1, s2;
};

// Validated input ranges: 1e-8 <= x <= 2e4 (finite), n > 0, k >= 0 finite, |m| >= 1e-3,
// |m| x <= 2e7. Accuracy is tested over 1e-6 <= x <= 2e4, 0.5 <= n <= 10, 0 <= k <= 10.
// Errors name the argument: "x: must be > 0, got -1".
Status ValidateMieInput(std::complex<double> m, double x);

StatusOr<MieResult> Compute(std::complex<double> m, double x);

// S1, S2 at each mu in `mus` (each in [-1, 1]), plus the efficiencies.
struct MieAngular {
  MieResult result;
  std::vector<Amplitudes> amplitudes;  // one per mu
  std::vector<double> phase;           // p(mu), normalised as stated above, one per mu
};
StatusOr<MieAngular> ComputeAngular(std::complex<double> m, double x, const std::vector<double>& mus);

// Parses "1.55+0.01i", "1.55-0i", "1.33" (k = 0), "1.5+1e-3i". Errors say what is malformed.
StatusOr<std::complex<double>> ParseComplexIndex(const std::string& text);

// --- Lower level (additive): the series coefficients, for callers that evaluate many angles. ---

// The Mie coefficients a_n, b_n (n = 1..terms, stored at index n - 1) and the efficiencies.
// A value type; evaluating it is const and thread-safe.
struct MieCoefficients {
  std::vector<std::complex<double>> a, b;
  MieResult result;
  double x = 0;
  // Normally 1. For m = 1 exactly (or Q_sca underflowing) the efficiencies and amplitudes are 0
  // and a, b hold the m -> 1 limit shape used only by Phase(); then this is 0.
  double amplitude_scale = 1;

  // S1, S2 at mu in [-1, 1].
  Amplitudes AmplitudesAt(double mu) const;
  // p(mu) normalised over 4 pi sr (see above).
  double Phase(double mu) const;
  // Adds weight * p(mus[i]) to values[i], i < count: the same p as Phase (to rounding), for a
  // batch of angles at a fraction of the cost of calling Phase per angle (mie_angular.cpp).
  void AddPhase(const double* mus, size_t count, double weight, double* values) const;
};
StatusOr<MieCoefficients> ComputeCoefficients(std::complex<double> m, double x);

// values[i] += sum_k weights[k] parts[k]->Phase(mus[i]) for i < count (to rounding; the parts in
// order), e.g. a size-averaged phase function. The angular functions pi_n, tau_n are computed
// once per block of angles for all parts (mie_angular.cpp). Thread-safe.
void AddPhaseMixture(const std::vector<const MieCoefficients*>& parts, const std::vector<double>& weights,
                     const double* mus, size_t count, double* values);

// Wiscombe's (1980) term count N_stop(x) (before the extension described above).
int WiscombeTerms(double x);

}  // namespace weft::mie
