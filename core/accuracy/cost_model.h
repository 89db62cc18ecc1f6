// What accuracy costs in time (issue 7, docs/accuracy.md): the cost model of a Monte Carlo job,
//     error(N) = C / sqrt(N)          (N photons; C from a pilot run or from the running job)
//     time(N)  = a + b N              (a: set-up seconds; b: seconds per photon on `threads` threads)
// its least-squares fits, its predictions (photons and wall time for a target error, on W workers)
// and the ETA of a running job derived from the same model (EtaSeconds).
//
// "error" is the energy-weighted relative error of the volume part (docs/thread.md), as a fraction
// (0.02 = 2 %). Times are wall-clock seconds. Thread safety: value types and pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft::accuracy {

// One observation of a run: photons traced so far, wall seconds since the run started, and the
// error estimate at that point (0: unknown).
struct RunSample {
  double photons = 0;
  double seconds = 0;
  double error = 0;
  std::string ToString() const;
};

// y = intercept + slope x, ordinary least squares.
struct LineFit {
  double intercept = 0, slope = 0;
  int points = 0;
  std::string ToString() const;
};
// REQUIRES xs.size() == ys.size(). At least two distinct x (else InvalidArgument "samples").
StatusOr<LineFit> FitLine(const std::vector<double>& xs, const std::vector<double>& ys);

// y = constant x^exponent, least squares of log y on log x (points with x, y > 0).
struct PowerFit {
  double constant = 0, exponent = 0;
  int points = 0;
  std::string ToString() const;
};
StatusOr<PowerFit> FitPowerLaw(const std::vector<double>& xs, const std::vector<double>& ys);

// The C of y = C / sqrt(x): the mean of the per-point constants y_i sqrt(x_i), each weighted by x_i
// (an error estimate at x photons or seconds is itself known better the larger x is, and the later
// points of one run contain the earlier ones): C = sum x_i y_i sqrt(x_i) / sum x_i. Uses the points
// with x, y > 0; none: InvalidArgument("samples").
StatusOr<double> FitInverseSqrt(const std::vector<double>& xs, const std::vector<double>& ys);

inline constexpr double kPreAsymptoticSlope = -0.4;

struct CostModel {
  double error_constant = 0;      // C, error = C / sqrt(photons)
  double setup_s = 0;             // a, seconds of the run before its first photon
  double seconds_per_photon = 0;  // b, on `threads` threads
  int threads = 1;                // threads the time model was measured on
  // Diagnostic: log-log slope of the error over the fitted samples (-0.5 once the error estimate
  // follows 1/sqrt(N); 0: unknown). Shallower than kPreAsymptoticSlope: the estimate is not yet in
  // that regime (few photons per cell; docs/accuracy.md) and PhotonsFor is a lower bound.
  double fitted_exponent = 0;
  double fitted_constant = 0;  // error = fitted_constant N^fitted_exponent over the same samples
  bool PreAsymptotic() const;
  // Photons for a target along the fitted slope when PreAsymptotic() (the error keeps falling as
  // slowly as in the pilot: an upper estimate, since the slope steepens towards -0.5); else
  // PhotonsFor(target).
  double PhotonsUpperFor(double target_error) const;

  // Photons for a target error: (C / target)^2, at least 1.
  double PhotonsFor(double target_error) const;
  double ErrorAt(double photons) const;
  // Wall seconds of `photons` on `workers` workers: a + b threads N / workers, i.e. assuming the
  // per-photon cost scales linearly with the workers (the engine has no locks in the walk; 1.98x
  // measured from 1 to 2 threads on an idle machine, bench/README.md). photons_per_task > 0 models
  // the service's tasks (each a run of its own on one worker): ceil(ceil(N / task) / workers)
  // rounds, each costing a + b threads task.
  double SecondsFor(double photons, int workers, double photons_per_task = 0) const;
  std::string ToString() const;
};

// Fits a CostModel to the samples of one run on `threads` threads: C by FitInverseSqrt over the
// samples with an error (the later half of them, where the estimate has settled), a and b by
// FitLine over all samples (a clamped to >= 0); fitted_exponent by FitPowerLaw over the same
// later half. Needs >= 2 samples with distinct photon counts and
// >= 1 with an error > 0; else InvalidArgument("pilot", why).
StatusOr<CostModel> FitCostModel(const std::vector<RunSample>& samples, int threads);

// What a target costs: the prediction of a model.
struct Prediction {
  double target_error = 0;
  double photons = 0;
  double seconds = 0;
  double photons_upper = 0, seconds_upper = 0;  // PhotonsUpperFor (= photons, seconds in the 1/sqrt(N) regime)
  int workers = 1;
  std::string ToString() const;
};
Prediction Predict(const CostModel& model, double target_error, int workers, double photons_per_task = 0);

// The ETA of a running job from the same model, fitted to its own state: b = elapsed / done
// (seconds per photon at the running rate), C = error sqrt(done). Photons left:
//   budget jobs: budget - done;
//   with a target error (> 0) and a known error: min(budget, (C / target)^2) - done;
//   with a time budget (> 0): the ETA is at most time_budget - elapsed.
// Returns 0 when done, or when nothing is known yet (done == 0).
struct EtaInput {
  uint64_t photons_done = 0, photons_budget = 0;
  double elapsed_s = 0;
  double error = 0;          // current error estimate, 0: unknown
  // Photons behind `error` (0: photons_done). The service knows the error of finished tasks only.
  uint64_t error_photons = 0;
  double target_error = 0;   // 0: off
  double time_budget_s = 0;  // 0: off
};
double EtaSeconds(const EtaInput& in);

}  // namespace weft::accuracy
