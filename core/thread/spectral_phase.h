// The phase functions of all bands on one common grid of mu = cos theta, so that one lookup gives
// every band's density at a sampled angle (what the spectral MIS weights need at each scattering).
//
// Each band's density is the piecewise-linear interpolant in mu of its source phase function at the
// common nodes, renormalised to 2 pi * integral = 1. Eval/EvalAll return exactly that interpolant and
// Sample inverts its exact (piecewise quadratic) CDF, so sampling and evaluation agree exactly; the
// re-tabulation error against the source (a few 1e-4 of g for Mie lobes of width >~ 1e-3 rad) is a
// property of the grid, reported by MaxMeanCosineError().
// Nodes: uniform in theta (n_uniform intervals) plus geometric refinement towards theta = 0 and pi
// down to 1e-5 rad (forward diffraction peaks).
// Thread safety: immutable after construction.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/base/status.h"
#include "core/medium/phase.h"

namespace weft::thread {

class SpectralPhaseTable {
 public:
  SpectralPhaseTable() = default;
  // One entry per band; a null entry (a band without scattering) gets the isotropic density.
  static StatusOr<SpectralPhaseTable> Build(
      const std::vector<std::shared_ptr<const PhaseFunction>>& phases, int n_uniform = 2048);

  size_t bands() const { return bands_; }
  size_t nodes() const { return mus_.size(); }
  // True when every band has the same density (the phase ratio of the MIS weights is then 1).
  bool identical() const { return identical_; }

  // Density (1/sr) of band b at mu in [-1, 1].
  double Eval(size_t b, double mu) const;
  // Densities of every band at mu, written to out[0..bands).
  void EvalAll(double mu, double* out) const;
  // mu distributed with density 2 pi Eval(b, .) from u in [0, 1).
  double Sample(size_t b, double u) const;
  double MeanCosine(size_t b) const { return g_[b]; }
  // max over bands of |g(table) - g(source)|.
  double MaxMeanCosineError() const { return g_error_; }

 private:
  size_t Interval(double mu) const;  // i with mus_[i] <= mu <= mus_[i+1]
  // Guide tables (index acceleration only: the searches return what a search of the whole array
  // would). mu_guide_[j] = first node index i with mus_[i+1] > -1 + j * 2 / kGuide (the interval
  // of mu = -1 + j * 2 / kGuide); cdf_guide_[b * (kGuide + 1) + j] likewise for band b's CDF at
  // u = j / kGuide.
  static constexpr size_t kGuide = 1024;
  std::vector<uint32_t> mu_guide_, cdf_guide_;
  size_t bands_ = 0;
  bool identical_ = true;
  std::vector<double> mus_;
  std::vector<double> values_;  // [node * bands + band], normalised
  std::vector<double> cdf_;     // [band * nodes + node]: P(cos theta <= mus_[node]), contiguous per band
  std::vector<double> g_;
  double g_error_ = 0;
};

}  // namespace weft::thread
