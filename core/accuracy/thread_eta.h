// The ETA of a running thread job from core/accuracy's model (cost_model.h EtaSeconds): what
// `weft run` prints in its progress lines (docs/accuracy.md). Thread safety: a pure function.
#pragma once

#include "core/thread/thread_job.h"

namespace weft::accuracy {

// Seconds left for a job with `accuracy` at progress `p`: budget jobs, photons left at the running
// rate; target-error jobs, the photons that reach the target from error ~ C / sqrt(N) with C from
// the current error (capped by the budget); a time budget caps the result. 0 when nothing is known.
double ThreadJobEta(const thread::ThreadProgress& p, const thread::ThreadAccuracy& accuracy);

}  // namespace weft::accuracy
