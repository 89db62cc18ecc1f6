// The pilot run behind `weft estimate` and the Estimate RPC (docs/accuracy.md): a short run of the
// thread job itself, whose progress rounds give (photons, seconds, error) samples, fitted to the
// CostModel (cost_model.h) and turned into a prediction of photons and wall time for a target error.
//
// The pilot uses the job's model, grid, effects, estimator and seed but its own accuracy (a photon
// cap, and a time budget it checks itself after at least kPilotMinRounds rounds) and smaller
// batches (at most kPilotPhotonsPerBatch photons per random stream) so that a few seconds hold
// several rounds. The error per photon does not depend on the batch size; the time per photon
// includes the per-round bookkeeping, which smaller rounds pay more often (the prediction errs on
// the slow side; bench/accuracy_vs_time measures by how much).
// Thread safety: RunPilot is re-entrant (it calls RunThreadJob).
#pragma once

#include <cstdint>
#include <vector>

#include "core/accuracy/cost_model.h"
#include "core/base/status.h"
#include "core/thread/thread_job.h"

namespace weft::accuracy {

inline constexpr int kPilotPhotonsPerBatch = 256;
inline constexpr int kPilotMinRounds = 4;  // the pilot runs at least this many rounds

struct PilotOptions {
  double seconds = 5;                  // wall-time budget of the pilot, in (0, 3600]
  uint64_t max_photons = 1ull << 22;   // photon cap of the pilot, >= 64
  int threads = 1;                     // threads of the pilot run, in [1, 256]
  Status Validate() const;
};

struct PilotResult {
  CostModel model;                 // fitted on `threads` threads
  std::vector<RunSample> samples;  // one per round, then the final result
  uint64_t photons = 0;            // photons the pilot traced
  double seconds = 0;              // its wall time (RunThreadJob)
  double error = 0;                // its final volume error
};

// REQUIRES a valid job (RunThreadJob's checks apply) with the volume part on and SHARED spectral
// sampling (else InvalidArgument naming the field: the model counts photons of one shared walk).
// FailedPrecondition if the rounds do not allow a fit (give the pilot more time or photons); the
// job's cancel flag (if any) is honoured (Cancelled).
StatusOr<PilotResult> RunPilot(thread::ThreadJob job, const PilotOptions& options);

}  // namespace weft::accuracy
