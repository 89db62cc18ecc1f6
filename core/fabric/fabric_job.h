// A fabric job, from thread results to the fabric BSDF table, its summary and figures: the one
// code path of `weft run FABRIC.json` and of weftd's fabric runner (docs/fabric.md, docs/server.md).
//
// Flow: the caller provides each yarn's thread result (ThreadInput: the thread table and R + T per
// inclination; weft run computes them in process, weftd takes them from its cache of thread jobs),
// BuildYarnOptics turns each into a ThreadSampler, RunFabricCells runs the fabric Monte Carlo over
// some or all incident cells (each cell has its own random stream, so the cells of a job can be
// split into tasks and merged with AddFabricCells, bit-identical to one run over all cells on any
// number of threads), and AssembleFabricOutputs builds the Monte Carlo table, the averaging table
// and summary.json; WriteFabricFigures draws validation.png and polar.png.
//
// The core type FabricJob is converted from weft.v1.FabricJobSpec by proto/convert/job_convert.h
// (core/ never sees protobuf). Thread safety: pure functions of their inputs; YarnOptics and
// FabricJob are immutable and may be shared between threads.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/base/status.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "core/thread/thread_job.h"
#include "core/weave/fabric.h"

namespace weft::fabric {

// Part of every fabric result's metadata and of weftd's fabric cache key: bump it when the fabric
// estimator's results change, so that no cached result of the old estimator is served.
inline constexpr char kFabricModelVersion[] = "weft 0.1.0 fabric 2 (entry-conditioned thread sampler)";

struct FabricJob {
  FabricGeometry geometry;        // built and validated
  BrdfGrid grid;                  // the fabric table's grid (BrdfGrid::FabricGrid)
  uint64_t rays_per_cell = 20000; // rays launched per incident cell, >= 16
  uint64_t seed = 1;
  int max_bounces = 256;          // thread scatterings per ray
  std::string spec_json;          // the job spec as JSON, for the outputs' metadata
};

// One yarn's thread result as a fabric job consumes it.
struct ThreadInput {
  TabulatedBrdf table;            // the thread BRDF (kThreadConvention), as written to its EXR
  // R + T per [inclination bin * bands + band] over the table's theta_in bins (ThreadAlbedo); empty:
  // the sampler keeps the table's own sums.
  std::vector<double> albedo;
  thread::ThreadJob job;          // the thread job behind it (model, grid)
  bool computed = false;          // true: computed for this fabric job; false: taken from a cache
  double seconds = 0;             // wall time of computing it (0 when cached)
};

// R + T of a thread result per sampler inclination bin (2 x alpha_bins over [0, 180], folded from
// the result's alpha_bins over [0, 90]) and band; empty if the result has no fractions or its
// theta_in axis is not 2 x alpha_bins bins. `reflected_plus_transmitted[a * bands + k]` per alpha
// bin a of the result.
std::vector<double> ThreadAlbedo(const std::vector<double>& reflected_plus_transmitted, int alpha_bins,
                                 size_t bands, size_t theta_in_bins);
std::vector<double> ThreadAlbedo(const thread::ThreadResult& r);

struct YarnOptics {
  ThreadInput input;
  ThreadSampler sampler;
};

// The yarn's thread sampler: R + T rescaled to input.albedo, the thread's surface reflection as its
// local part (ThreadSurfacePart: it leaves at the hit point), the rest transported.
StatusOr<std::shared_ptr<const YarnOptics>> BuildYarnOptics(ThreadInput input);

// The fabric Monte Carlo over `cells` (incident cell indices ti * n_phi_in + pi; empty: all) on
// `threads` threads; `cancel` (may be null) is polled between cells.
StatusOr<FabricMcResult> RunFabricCells(const FabricJob& job, const YarnOptics& warp, const YarnOptics& weft,
                                        const std::vector<int>& cells, int threads,
                                        const std::atomic<bool>* cancel = nullptr);

// An empty result of the job's grid and bands (no cell filled), to AddFabricCells into.
FabricMcResult EmptyFabricResult(const FabricJob& job, const std::vector<double>& wavelengths_nm);

// Copies the filled cells of `part` into `total` (same grid and bands; InvalidArgument otherwise,
// or if a cell is filled in both) and adds its counters. Adding the results of disjoint cell sets
// in any order gives the same bytes as one RunFabricCells over their union.
Status AddFabricCells(const FabricMcResult& part, FabricMcResult* total);

// The ordered incident-cell groups of a job split into tasks of about `rays_per_task` rays each
// (at least one cell per task). The split does not change the result (cells are independent).
std::vector<std::vector<int>> SplitIncidentCells(const FabricJob& job, uint64_t rays_per_task);

// A JSON member `"name": value` (value already JSON text).
using SummaryField = std::pair<std::string, std::string>;

struct FabricOutputs {
  FabricMcResult mc;
  TabulatedBrdf table;      // the Monte Carlo fabric BSDF (brdf.exr)
  TabulatedBrdf averaging;  // the averaging model (brdf-averaging.exr)
  std::string summary;      // summary.json (docs/fabric.md)
  double worst_band_error = 0;  // energy-weighted relative error of `table`, worst band
};

// Tables and summary of a finished Monte Carlo result. `header` members go after "convention"
// (weftd: model_version, cache_key), `run` members after "rays_per_cell" (weft run: threads,
// seconds, thread_jobs_computed; weftd: tasks). Deterministic given the inputs.
StatusOr<FabricOutputs> AssembleFabricOutputs(const FabricJob& job, const YarnOptics& warp, const YarnOptics& weft,
                                              FabricMcResult mc, const std::vector<SummaryField>& header,
                                              const std::vector<SummaryField>& run);

// validation.png (the source's figure: radiance factor / pi in the plane of incidence along the
// warp; Monte Carlo, averaging, classical) and polar.png (reflection and scattered transmission) in
// `dir`; returns the paths written.
StatusOr<std::vector<std::string>> WriteFabricFigures(const FabricOutputs& out, const YarnOptics& warp,
                                                      const std::string& dir);

}  // namespace weft::fabric
