#include "core/accuracy/pilot.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace weft::accuracy {

Status PilotOptions::Validate() const {
  if (!(seconds > 0 && seconds <= 3600)) return InvalidArgument("pilot_seconds", "must be in (0, 3600]");
  if (max_photons < 64) return InvalidArgument("pilot_photons", "must be >= 64");
  if (threads < 1 || threads > 256) return InvalidArgument("threads", "must be in [1, 256]");
  return Status::Ok();
}

StatusOr<PilotResult> RunPilot(thread::ThreadJob job, const PilotOptions& options) {
  WEFT_RETURN_IF_ERROR(options.Validate());
  if (job.effects.volume == thread::VolumeEffect::kNone)
    return InvalidArgument("effects.volume", "a surface-only job traces no photons: nothing to estimate");
  if (job.spectral != thread::SpectralMode::kShared && job.model.bands.size() > 1)
    return InvalidArgument("spectral_sampling", "estimates are for SHARED spectral sampling only");
  job.accuracy.photons = options.max_photons;
  job.accuracy.target_error = 0;
  job.accuracy.time_budget_s = 0;  // the pilot's own clock below: at least kPilotMinRounds rounds
  job.threads = options.threads;
  job.photons_per_batch = std::min(job.photons_per_batch, kPilotPhotonsPerBatch);
  PilotResult out;
  const std::atomic<bool>* user_cancel = job.cancel;
  std::atomic<bool> stop{false};
  job.cancel = &stop;
  auto user_progress = job.progress;
  job.progress = [&](const thread::ThreadProgress& p) {
    out.samples.push_back({static_cast<double>(p.photons_done), p.elapsed_s, p.error});
    out.photons = p.photons_done;
    out.seconds = p.elapsed_s;
    out.error = p.error;
    if (user_progress) user_progress(p);
    const bool enough = static_cast<int>(out.samples.size()) >= kPilotMinRounds && p.elapsed_s >= options.seconds;
    if (enough || (user_cancel && user_cancel->load())) stop.store(true);
  };
  auto r = thread::RunThreadJob(job);
  if (!r.ok()) {
    // Stopped by the pilot's clock: the rounds' samples are the pilot's result.
    if (r.status().code() != StatusCode::kCancelled || (user_cancel && user_cancel->load())) return r.status();
  } else {
    out.photons = r->photons_launched;
    out.seconds = r->seconds;
    out.error = r->volume_error;
    out.samples.push_back({static_cast<double>(r->photons_launched), r->seconds, r->volume_error});
  }
  auto m = FitCostModel(out.samples, options.threads);
  if (!m.ok())
    return FailedPrecondition(m.status().message() + " (" + std::to_string(out.photons) + " photons in " +
                                        std::to_string(out.seconds) + " s: give the pilot more time or photons)");
  out.model = *m;
  return out;
}

}  // namespace weft::accuracy
