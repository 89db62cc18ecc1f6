// A tabulated phase function with exact importance sampling.
//
// The density IS the interpolant: p(mu) is piecewise linear in mu = cos theta between the table's
// nodes (mu_0 = -1 < mu_1 < ... < mu_n = 1), normalised so that 2 pi * integral_{-1}^{1} p dmu = 1.
// Eval returns that interpolant, SampleCosTheta inverts its exact (piecewise quadratic) CDF, and
// Cdf is the forward map, so Pdf == Eval and sampling are exact for the table; how well the table
// matches its source is a property of the tabulation, reported by TabulationReport.
//
// Building from a function (a Mie phase function, a size-averaged one, HG, ...) refines the grid
// adaptively: the start grid is uniform in theta (which already crowds nodes near mu = +-1) plus
// geometric spacing in theta towards theta = 0 and theta = pi, down to `min_theta`; then every
// interval whose Simpson-minus-trapezoid estimate of its contribution to the integral is too large
// is split at its midpoint, until the estimated error of the integral (and hence of g) is below
// `tolerance`. This copes with forward peaks up to g = 0.999 and Mie diffraction peaks of width
// ~1/x.
//
// Units: mu dimensionless in [-1, 1]; Eval in 1/sr.
// Thread safety: immutable after construction; share freely (the medium hands out
// shared_ptr<const PhaseFunction>).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/medium/phase.h"

namespace weft {

struct TabulationOptions {
  // Target bound on the estimated error of the source's integral over the sphere, relative to
  // that integral; the error of g is bounded by the same number. Range (0, 0.1].
  double tolerance = 1e-4;
  // Intervals of the uniform-in-theta start grid; >= 16. Mie callers use ~8 x to resolve lobes.
  int initial_intervals = 256;
  // Smallest polar angle (radians) of the geometric start nodes near theta = 0 and pi; (0, 1e-2].
  double min_theta = 1e-7;
  // The table may not grow beyond this many nodes; exceeding it is RESOURCE_EXHAUSTED.
  int max_nodes = 1 << 18;
};

struct TabulationReport {
  int nodes = 0;
  int passes = 0;              // refinement passes
  long long evaluations = 0;   // source evaluations (mu values requested from the source)
  int batches = 0;             // calls of the batch function
  double source_integral = 0;  // 2 pi * integral of the source's interpolant before normalisation
  double estimated_error = 0;  // final estimated relative error of that integral
  std::string ToString() const;
};

// Evaluates a phase function (any positive scale: the table is normalised) at each mu of `mus`,
// writing `values` (same length). Batched so that a Mie source computes all angles of a
// refinement pass in one call. Values must be finite and >= 0.
using PhaseBatchFunction =
    std::function<Status(const std::vector<double>& mus, std::vector<double>* values)>;

class TabulatedPhase final : public PhaseFunction {
 public:
  // From nodes and values: mus strictly increasing from exactly -1 to exactly 1 (>= 2 nodes),
  // values finite, >= 0, not all 0. `field` names the input in errors.
  static StatusOr<TabulatedPhase> FromSamples(std::vector<double> mus, std::vector<double> values,
                                              const std::string& field = "phase");
  // Adaptive tabulation of `source` (see the file comment).
  static StatusOr<TabulatedPhase> FromFunction(const PhaseBatchFunction& source,
                                               const TabulationOptions& options = {},
                                               TabulationReport* report = nullptr);
  // Convenience for a scalar function.
  static StatusOr<TabulatedPhase> FromScalarFunction(const std::function<double(double)>& source,
                                                     const TabulationOptions& options = {},
                                                     TabulationReport* report = nullptr);

  // The mixture sum_i w_i p_i (weights >= 0, normalised here). Exact: a sum of piecewise-linear
  // functions is piecewise linear on the union of their nodes, so the result is again a table.
  static StatusOr<TabulatedPhase> Mix(const std::vector<const TabulatedPhase*>& components,
                                      const std::vector<double>& weights);

  // Returns 0 outside [-1, 1] (and for NaN), the same as what SampleCosTheta can never return.
  double Eval(double mu) const override;
  // Exact inverse of Cdf: u in [0, 1) -> mu in [-1, 1].
  double SampleCosTheta(double u) const override;
  // Exact for the interpolant (computed in 1 - mu so that g near 1 keeps its digits).
  double MeanCosine() const override { return g_; }
  std::string ToString() const override;

  // P(cos theta <= mu), exact for the interpolant; 0 below -1, 1 above 1.
  double Cdf(double mu) const;
  size_t size() const { return mus_.size(); }
  const std::vector<double>& mus() const { return mus_; }
  const std::vector<double>& values() const { return values_; }  // 1/sr, normalised

 private:
  TabulatedPhase() = default;
  void Finish();  // normalise, build the CDF and g
  std::vector<double> mus_, values_;
  std::vector<double> cdf_;  // cdf_[i] = P(cos theta <= mus_[i]); cdf_.front() = 0, back() = 1
  // guide_[k]: the interval holding u = k / (guide_.size() - 1), so that sampling starts next to
  // its interval instead of bisecting the whole CDF (Chen & Asau 1974 guide table).
  std::vector<unsigned> guide_;
  double g_ = 0;
};

}  // namespace weft
