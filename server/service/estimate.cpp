#include "server/service/estimate.h"

#include <chrono>
#include <cmath>

#include "core/accuracy/pilot.h"
#include "proto/convert/estimate_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft::server {

StatusOr<weft::v1::EstimateResponse> EstimateJob(const weft::v1::EstimateRequest& req, int workers,
                                                 uint64_t photons_per_task) {
  const double target = req.target_error();
  if (!(target > 0 && target <= 1))
    return InvalidArgument("target_error", "must be in (0, 1] (a fraction: 0.02 = 2 %), got " + std::to_string(target));
  if (!(req.pilot_seconds() >= 0 && req.pilot_seconds() <= 60))
    return InvalidArgument("pilot_seconds", "must be in (0, 60] (0: 5)");
  if (!req.has_spec()) return InvalidArgument("spec", "required");
  const auto t0 = std::chrono::steady_clock::now();
  auto conv = convert::ThreadJobFromProto(req.spec());
  if (!conv.ok()) {
    const Status& s = conv.status();
    return s.code() == StatusCode::kInvalidArgument ? Status(s.code(), "spec." + s.message()) : s;
  }
  const double prepare_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  accuracy::PilotOptions po;
  po.seconds = req.pilot_seconds() > 0 ? req.pilot_seconds() : 5.0;
  po.threads = 1;  // a task runs on one worker
  auto pilot = accuracy::RunPilot(conv->job, po);
  if (!pilot.ok()) {
    const Status& s = pilot.status();
    return s.code() == StatusCode::kInvalidArgument ? Status(s.code(), "spec." + s.message()) : s;
  }
  const int w = workers > 0 ? workers : 1;
  const accuracy::Prediction p =
      accuracy::Predict(pilot->model, target, w, static_cast<double>(photons_per_task));
  return convert::EstimateToProto(*pilot, p, target, w, prepare_s, photons_per_task);
}

}  // namespace weft::server
