// The fabric BSDF from thread tables: the source's two algorithms (method.md, "Fabric BRDF from
// thread BRDFs"; docs/fabric.md).
//
// Output frame and convention (kFabricConvention): z = fabric normal (up, the face), x along the
// warp, y along the weft. wi over the upper hemisphere, wo over the whole sphere (theta_o > pi/2:
// transmission). Stored quantity: the ordinary BSDF f(wi, wo) = dL_o / (L_i |cos theta_i| d wi) [1/sr],
// so f |cos theta_o| integrated over a hemisphere is the reflectance / transmittance. Values are
// flux-weighted averages over the grid's cells: both directions weighted by |cos theta| d omega
// (projected solid angle) over their cell,
//     f(cell_i, cell_o) = integral_i integral_o f |cos theta_i| |cos theta_o| / (Omega_perp,i Omega_perp,o),
// which is symmetric under swapping the cells, so reciprocity holds cell by cell (a solid-angle
// average over wi would not be: cos theta varies strongly inside coarse cells). The averaging model
// evaluates at cell centres.
//
// Thread safety: pure functions of their inputs; RunFabricMonteCarlo uses options.threads worker
// threads internally, and its result does not depend on that number.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/fabric/thread_sampler.h"
#include "core/scene/tile_scene.h"

namespace weft::fabric {

// Algorithm 1, averaging: f = 1/2 [f_warp(wi_w, wo_w) + f_weft(wi_f, wo_f)], each thread table
// evaluated (multilinear) at the top of its thread, B with normal = fabric z: warp frame = fabric
// frame; weft frame x = fabric y, y = -fabric x, z = fabric z. Thread tables are beam-normalised, so
// the ordinary BRDF is f_beam / cos theta_i. Reflection only: the lower hemisphere is 0. Ignores:
// shadowing and masking by neighbouring yarns, the gaps (the cloth is taken as fully covered), light
// through the gaps and through the threads (transmission), bounces between yarns, the crimp (the top
// point's normal is taken as the fabric normal) and the variation of f over the circumference.
// Standard errors propagate the thread tables' (cell of each lookup, in quadrature).
// REQUIRES: both tables in kThreadConvention with the same bands.
StatusOr<TabulatedBrdf> AverageFabricBrdf(const TabulatedBrdf& warp, const TabulatedBrdf& weft,
                                          const BrdfGrid& fabric_grid, BrdfMetadata metadata);

struct FabricMcOptions {
  uint64_t photons_per_cell = 20000;  // rays launched per incident cell, >= 2
  uint64_t seed = 1;
  int threads = 1;                    // worker threads, >= 1
  int max_bounces = 256;              // thread scatterings per ray; beyond: counted as lost (absorbed)
  double roulette_threshold = 0.05;   // Russian roulette below this largest band weight (0: off)
  // Exit splitting: at every thread scattering, this many exits are drawn for the same hit; each
  // one that escapes is tallied with 1/exit_splits of its weight, and the ray continues from the
  // first if it hits a yarn. Unbiased for any value; >= 1 (1: one exit per scattering).
  // bench/README.md ("fabric") has the measured error and time per value.
  int exit_splits = 1;
  // Incident cells to fill (ti * n_phi_in + pi), empty: all. Others stay 0.
  std::vector<int> incident_cells;
  const std::atomic<bool>* cancel = nullptr;  // polled between incident cells
};

// With exit_splits > 1: escaped_top/bottom and lost_wrap_limit count every split exit;
// absorbed and roulette_kills the continuing exit only.
struct FabricMcCounters {
  uint64_t rays = 0, hits = 0, escaped_top = 0, escaped_bottom = 0, absorbed = 0, roulette_kills = 0;
  uint64_t lost_bounce_limit = 0, lost_wrap_limit = 0, inside_hits = 0, max_bounces = 0;
  std::string ToString() const;
};

// R, T, A (= 1 - R - T) of one incident cell and band, with standard errors (per-ray sample errors).
struct FabricFractions {
  double reflected = 0, reflected_se = 0, transmitted = 0, transmitted_se = 0, absorbed = 0, absorbed_se = 0;
};

struct FabricMcResult {
  BrdfGrid grid;
  std::vector<double> wavelengths_nm;
  std::vector<double> value, se;                 // TabulatedBrdf layout, all rays
  // The part of `value` from rays that crossed the cloth through the gaps without scattering (the
  // direct transmission, a delta at -wi spread over its cell), same layout; and its fraction per
  // incident cell (band independent).
  std::vector<double> direct_value;
  std::vector<double> direct_fraction;
  std::vector<FabricFractions> fractions;        // [incident cell * bands + band]
  std::vector<uint8_t> incident_filled;          // per incident cell
  FabricMcCounters counters;
  uint64_t rays_per_cell = 0;
  double seconds = 0;
  size_t bands() const { return wavelengths_nm.size(); }
  // include_direct = false leaves the direct transmission out (for plots of the diffuse lobes).
  StatusOr<TabulatedBrdf> ToTable(BrdfMetadata base, bool include_direct = true) const;
};

// Algorithm 2, Monte Carlo over the 3-D weave (docs/fabric.md). For every incident cell, rays with wi
// uniform in projected solid angle over the cell start at uniformly random points above the tile and travel
// along -wi through the periodic tile (TileScene::Trace wraps them sideways). At a yarn hit the
// yarn's ThreadSampler draws an exit point on the local cylinder and an exit direction, with per-band
// weight factors; the ray continues from there. A ray that leaves through the top is reflected, the
// bottom transmitted (unscattered rays through the gaps included); Russian roulette and the bounce
// limit end the rest. Estimate: f(cell_i, cell_o) = sum of weights leaving in cell_o /
// (N Omega_perp(cell_o)), Omega_perp the exact projected solid angle |cos theta| d omega of the cell.
// Random stream per incident cell (Rng(seed, cell, 0)), so the result is bit-identical for any
// number of threads. REQUIRES: samplers with wavelengths.size() bands; the grid's incident axis
// within the upper hemisphere and its outgoing theta axis exactly [0, pi].
StatusOr<FabricMcResult> RunFabricMonteCarlo(const TileScene& scene, const ThreadSampler& warp,
                                             const ThreadSampler& weft, const BrdfGrid& grid,
                                             const std::vector<double>& wavelengths_nm,
                                             const FabricMcOptions& options);

// Exact projected solid angle of a theta-phi cell: |integral cos theta d omega|, split at pi/2.
double ProjectedSolidAngle(double t0, double t1, double dphi);

}  // namespace weft::fabric
