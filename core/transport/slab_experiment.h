// The slab validation experiment behind `weft slab`: a broad beam (collimated at polar angle
// theta, or Lambertian) falls on a slab from above; where does its power go?
//
// Units: unit-free (coefficients in 1/length, thickness in the same length). Angles in radians.
// Quantities (fractions of the incident power, per photon means with standard errors):
//   r_specular     specular reflection at the top surface on entry (Fresnel)
//   r_diffuse      everything else leaving through the top (scattered light, and unscattered
//                  light returned by internal reflection at the bottom; MCML's R_d)
//   t_unscattered  leaving through the bottom without scattering (Beer-Lambert part)
//   t_diffuse      leaving through the bottom after scattering
//   absorbed       absorbed in the slab
//   discarded      rare: step cap or lost photons (reported; 0 in healthy runs), and photons
//                  stopped by max_scatterings (by request)
//   roulette       the net weight Russian roulette added (E = 0; weighted mode)
//   r_total        r_specular + r_diffuse, t_total = t_unscattered + t_diffuse (own moments, so
//                  their standard errors include the correlation of the parts)
// Identity per photon: r_specular + r_diffuse + t_unscattered + t_diffuse + absorbed + discarded
// - roulette = 1 (exact up to rounding), so R + T + A = 1 holds by bookkeeping.
// Thread safety: RunSlab and RunSlabBatch are pure functions of their arguments (RunSlab runs
// spec.threads workers itself); call them from any thread.
#pragma once

#include <cstdint>
#include <string>

#include "core/base/status.h"
#include "core/base/rng.h"
#include "core/transport/options.h"
#include "core/transport/photon.h"
#include "core/transport/tally.h"

namespace weft {

enum class Incidence : uint8_t { kCollimated, kDiffuse };

struct SlabSpec {
  double n = 1.0, n_above = 1.0, n_below = 1.0;
  double mua = 0, mus = 0, g = 0;            // 1/length; HG phase function with asymmetry g
  double thickness = 1.0;                    // > 0, or +inf for a semi-infinite medium
  double theta = 0;                          // collimated incidence polar angle, radians [0, pi/2)
  Incidence incidence = Incidence::kCollimated;
  uint64_t photons = 100000;
  uint64_t seed = 1;
  int threads = 1;
  uint64_t batch_size = 1 << 14;
  TransportOptions transport;

  Status Validate() const;  // field names as the CLI flags
};

struct SlabTally {
  Moments r_specular, r_diffuse, t_unscattered, t_diffuse, absorbed, discarded, roulette;
  Moments r_total, t_total;  // filled by DeriveTotals (RunSlab calls it), not by RunSlabBatch
  double r_cross = 0;        // sum over photons of r_specular * r_diffuse
  TransportCounters counters;
  void Merge(const SlabTally& o);
  // r_total and t_total from the parts (exact: a history has at most one exit).
  void DeriveTotals();
};

struct SlabResult {
  SlabTally tally;
  uint64_t photons = 0;
  double seconds = 0;  // wall time of the run
  double Mean(const Moments& m) const { return m.Mean(photons); }
  double StdErr(const Moments& m) const { return m.StdErr(photons); }
  double EventsPerSecond() const {
    return seconds > 0 ? static_cast<double>(tally.counters.events) / seconds : 0.0;
  }
  std::string ToJson() const;
  std::string ToString() const;  // a readable table
};

StatusOr<SlabResult> RunSlab(const SlabSpec& spec);

// Runs `count` photons of the experiment into *tally with rng (one batch); exposed for benchmarks.
// The 4-lane walk (walk_x4.h), AVX2 where the CPU has it: the same bits either way.
void RunSlabBatch(const SlabSpec& spec, uint64_t count, Rng& rng, SlabTally* tally);

namespace slab_internal {
// For tests: RunSlabBatch with the instruction set forced (kAvx2 falls back to kPortable on a
// CPU without AVX2; HasAvx2 says whether it does).
enum class Isa : uint8_t { kBest, kPortable, kAvx2 };
void RunSlabBatchIsa(const SlabSpec& spec, uint64_t count, Rng& rng, SlabTally* tally, Isa isa);
bool HasAvx2();
}  // namespace slab_internal

}  // namespace weft
