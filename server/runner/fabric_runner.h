// The fabric-job runner (MakeFabricJobRunner in job_runner.h) and the pieces `weft run` shares
// with it, so a fabric result computed in process and one computed by weftd are the same bytes.
//
// A fabric job (JobSpec.fabric) depends on the thread jobs of its yarns (one dependency per
// distinct thread spec; their cache keys are the thread runner's). Its tasks split the fabric
// table's incident cells (fabric::SplitIncidentCells, about RunnerOptions::photons_per_task rays
// each); task i is the fabric Monte Carlo over its cells with the cells' own random streams, its
// tally the cells' exact doubles; Finalize adds the tallies (any order gives the same bytes) and
// writes the Monte Carlo table (EXR) and summary.json. The averaging table and the figures are
// written by `weft run` only (docs/server.md).
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/fabric/fabric_job.h"
#include "server/runner/job_runner.h"
#include "weft/v1/job.pb.h"

namespace weft::server {

// A thread job's outputs (its EXR and summary.json, as weftd stores them) as a fabric yarn's
// input: the table from the EXR, R + T per inclination from the summary's fractions, the core
// thread job from `thread_spec`. The same function serves weftd (cached or computed thread
// results) and `weft run` (thread jobs run with RunJobInProcess).
StatusOr<fabric::ThreadInput> ThreadInputFromOutputs(const weft::v1::JobSpec& thread_spec, const JobOutputs& outputs);

// The EXR file of a table as bytes (through a private temporary file).
StatusOr<std::string> BrdfExrBytes(const TabulatedBrdf& table);

}  // namespace weft::server
