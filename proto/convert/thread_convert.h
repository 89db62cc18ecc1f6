// weft.v1.JobSpec (proto/weft/v1/job.proto, thread.proto) -> core thread::ThreadJob, with
// validation that names each field by its JSON path ("thread.radius_um: must be > 0, got -1").
// The proto's "unset" meanings (10-degree grid, 1e6 photons, roughness 0.3, ...) are applied here.
// Only the bands the job asks for (effects.band_wavelengths_nm, or the bands effects.rgb's curves
// need) get Mie tables; ConvertedThreadJob::optics.stats counts them.
// Thread safety: pure functions.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/medium/medium.h"
#include "core/spectral/response.h"
#include "core/thread/thread_job.h"
#include "weft/v1/job.pb.h"

namespace weft::convert {

// Parses a job file (Protobuf JSON mapping of JobSpec; unknown fields are errors).
StatusOr<weft::v1::JobSpec> ParseJobSpecJson(const std::string& json);

struct ConvertedThreadJob {
  thread::ThreadJob job;
  MediumOptics optics;  // per-band optics of the computed bands (for reports)
};

// Builds the core job (model with per-band medium optics, grid, effects, accuracy, seed, estimator).
// threads/progress/cancel are the caller's to set afterwards.
StatusOr<ConvertedThreadJob> ThreadJobFromProto(const weft::v1::JobSpec& spec);

// The band weights of effects.rgb on `grid` (core/spectral/response.h); errors name `field`'s
// members ("effects.rgb.green: required ...").
StatusOr<RgbBandWeights> RgbWeightsFromProto(const weft::v1::RgbResponse& msg, const SpectralGrid& grid,
                                             const std::string& field);

// The output grid of a resolution in degrees (validated: divides 90).
StatusOr<BrdfGrid> ThreadGridFromResolution(double resolution_deg, const std::string& field);

}  // namespace weft::convert
