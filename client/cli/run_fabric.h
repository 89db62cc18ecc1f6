// `weft run FABRIC_JOB.json --out DIR`: the fabric part of `weft run` (owner: fabric; docs/fabric.md).
// cmd_run.cpp dispatches here when the job file has a top-level "geometry" member.
#pragma once

#include <string>

#include "client/cli/command.h"

namespace weft::cli {

// Runs a fabric job (weft.v1.FabricJobSpec JSON text) and writes DIR/brdf.exr (Monte Carlo fabric
// BSDF), DIR/brdf-averaging.exr, DIR/summary.json, DIR/validation.png, DIR/polar.png. Flags read:
// out, threads, photons (thread photon budget), rays (fabric rays per incident cell). Returns an
// exit code of command.h.
int RunFabricJob(const Args& args, const std::string& json, const std::string& spec_path);

}  // namespace weft::cli
