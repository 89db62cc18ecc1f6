// Mie theory for a homogeneous sphere in a non-absorbing host.
//
// Conventions (stated once, used everywhere):
//  - m = n + i k is the particle's index relative to the host (n_particle / n_host); k >= 0 absorbs
//    (time dependence exp(-i omega t), Bohren & Huffman's convention).
//  - x = 2 pi n_host r / lambda_vacuum is the size parameter in the host.
//  - Efficiencies Q are cross-sections over the geometric cross-section pi r^2.
//  - S1, S2 are Bohren & Huffman's amplitude functions at scattering angle theta (mu = cos theta).
//  - The phase function p(mu) is unpolarised and normalised over the sphere:
//    integral of p over 4 pi steradians = 1, i.e. 2 pi * integral_{-1}^{1} p(mu) dmu = 1.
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

// Validated input ranges: 0 < x <= 2e4 (finite), n > 0, k >= 0 finite, |m| x <= 2e7.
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

}  // namespace weft::mie
