// Job files and fabric jobs: weft.v1.JobSpec with either kind (job.proto's oneof), and
// weft.v1.FabricJobSpec -> the core fabric::FabricJob (core/fabric/fabric_job.h) with the thread
// jobs of its yarns. Errors name the field by its JSON path within the message given
// ("geometry.warp.thread_ref: ..."); callers add their own prefix ("spec.fabric."). Thread safety:
// pure functions.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/fabric/fabric_job.h"
#include "weft/v1/fabric.pb.h"
#include "weft/v1/job.pb.h"

namespace weft::convert {

// A job file of either kind: a JobSpec ({"thread": ...} or {"fabric": ...}), or a bare
// FabricJobSpec (a top-level "geometry", the form of examples/fabric-*.json), which is returned
// wrapped as JobSpec.fabric. Unknown fields are errors.
StatusOr<weft::v1::JobSpec> ParseAnyJobSpecJson(const std::string& json);

// A JobSpec of the fabric kind must leave the thread-job fields (3..10) unset: InvalidArgument
// naming the first that is set ("output_grid: not used by a fabric job; set fabric.output_grid").
Status ValidateFabricJobSpecFields(const weft::v1::JobSpec& spec);

struct ConvertedFabricJob {
  fabric::FabricJob job;
  // The thread jobs of the warp (0) and weft (1) yarns (ThreadJobSpecForYarn), validated.
  weft::v1::JobSpec yarn_thread_spec[2];
};

// Validates everything (geometry, grids, rays, both yarns' thread specs) before anything runs.
// spec_json of the result is the FabricJobSpec in JSON (proto field names).
StatusOr<ConvertedFabricJob> FabricJobFromProto(const weft::v1::FabricJobSpec& spec);

}  // namespace weft::convert
