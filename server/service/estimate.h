// The Estimate RPC's behaviour (proto/weft/v1/service.proto, docs/accuracy.md): prepare the job,
// run a pilot of it on one thread (core/accuracy/pilot.h), and predict the photons and wall time
// that reach the target error on `workers` workers running tasks of `photons_per_task` photons.
// Transport-free (weft::Status); the gRPC service maps it. Thread safety: re-entrant; it uses one
// core for about pilot_seconds on the calling thread.
#pragma once

#include <cstdint>

#include "core/base/status.h"
#include "weft/v1/service.pb.h"

namespace weft::server {

// InvalidArgument naming the field: "target_error" (in (0, 1]), "pilot_seconds" (in [0, 60]),
// "spec..." (as SubmitJob would); FailedPrecondition if the pilot could not fit a model.
StatusOr<weft::v1::EstimateResponse> EstimateJob(const weft::v1::EstimateRequest& request, int workers,
                                                 uint64_t photons_per_task);

}  // namespace weft::server
