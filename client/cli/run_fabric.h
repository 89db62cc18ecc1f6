// `weft run FABRIC_JOB.json --out DIR`: the fabric part of `weft run` (docs/fabric.md). cmd_run.cpp
// dispatches here for a fabric job (a bare FabricJobSpec with a top-level "geometry", or a JobSpec
// with "fabric"). The orchestration is core/fabric/fabric_job.h and server/runner/fabric_runner.h,
// the code path weftd runs too, so the result here equals weftd's bit for bit.
#pragma once

#include <string>

#include "client/cli/command.h"
#include "weft/v1/fabric.pb.h"

namespace weft::cli {

// Runs a fabric job and writes DIR/brdf.exr (Monte Carlo fabric BSDF), DIR/brdf-averaging.exr,
// DIR/summary.json, DIR/validation.png, DIR/polar.png. Flags read: out, threads, photons (thread
// photon budget), rays (fabric rays per incident cell). Returns an exit code of command.h.
int RunFabricJob(const Args& args, weft::v1::FabricJobSpec spec, const std::string& spec_path);

}  // namespace weft::cli
