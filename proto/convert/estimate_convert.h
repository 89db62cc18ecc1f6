// core/accuracy's pilot and prediction -> weft.v1.EstimateResponse: one filler for `weft estimate`
// (local) and weftd's Estimate RPC.
#pragma once

#include <cstdint>

#include "core/accuracy/cost_model.h"
#include "core/accuracy/pilot.h"
#include "weft/v1/service.pb.h"

namespace weft::convert {

// `prepare_s` (medium optics, seconds) is added to the predicted times; `photons_per_task` 0 leaves
// that field unset (the local estimate has no tasks).
weft::v1::EstimateResponse EstimateToProto(const accuracy::PilotResult& pilot, const accuracy::Prediction& p,
                                           double target, int workers, double prepare_s,
                                           uint64_t photons_per_task);

}  // namespace weft::convert
