// The photon tracer's records: the photon state, what happens to it, and the counters.
//
// Units: lengths in the geometry's length unit (um in core; the slab tool is unit-free),
// directions are unit vectors in the geometry's world frame (see slab.h, cylinder.h).
// All types are values; ToString() prints the full state for test failures.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/base/vec3.h"

namespace weft {

struct Photon {
  Vec3 p;              // position (inside the medium or on its boundary)
  Vec3 d;              // unit direction of travel
  double w = 1.0;      // statistical weight (1 in analog mode, until roulette / Fresnel splits)
  int n_scatter = 0;   // scattering events so far
  std::string ToString() const;
};

// Why a photon's history ended.
enum class Fate : uint8_t {
  kExited,         // refracted out through the boundary; weight tallied by the sink's OnExit
  kAbsorbed,       // analog mode: absorbed at an interaction
  kRouletteKilled, // weighted mode: lost Russian roulette (unbiased, see tracer.h)
  kScatterCap,     // would have scattered more than TransportOptions::max_scatterings (by request)
  kStepCap,        // rare: hit TransportOptions::max_steps; counted and reported
  kLost,           // rare: no boundary ahead and no interaction possible (ray along the axis of a
                   // clear cylinder, or into a clear semi-infinite slab); counted and reported
};
const char* FateName(Fate fate);

// Event counters, summed over photons. Mergeable in any order (integers only).
struct TransportCounters {
  static constexpr int kOrderBins = 32;  // scattering orders 0..30, and >= 31 in the last bin
  uint64_t photons = 0;
  uint64_t events = 0;                // interactions (absorption or scattering sites)
  uint64_t scatterings = 0;
  uint64_t boundary_hits = 0;         // every arrival at the boundary from inside
  uint64_t internal_reflections = 0;  // of those, Fresnel or total internal reflections
  uint64_t roulette_kills = 0, roulette_survivals = 0;
  uint64_t step_cap_hits = 0;         // rare event: reported, never silent
  uint64_t lost = 0;                  // rare event: reported, never silent
  uint64_t scatter_cap_stops = 0;
  int max_order = 0;                  // largest scattering count of any photon
  std::array<uint64_t, kOrderBins> order_histogram{};  // photons by final scattering count

  void CountEnd(int n_scatter) {
    ++photons;
    order_histogram[n_scatter < kOrderBins - 1 ? n_scatter : kOrderBins - 1]++;
    if (n_scatter > max_order) max_order = n_scatter;
  }
  void Merge(const TransportCounters& o);
  std::string ToString() const;
};

}  // namespace weft
