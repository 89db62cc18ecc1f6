// The interleaved pair driver of the walk: two independent photon histories stepped alternately
// in one loop, each by the one walk step of walk.h (WalkStep), so that one photon's dependency
// chains (divisions, square root, the random generator) and its hard-to-predict branches (does
// the free path leave the medium?) overlap with the other photon's work. The physics and the
// arithmetic of each photon are exactly Walk's: only the order in which the two histories' steps
// run is interleaved, and each lane draws from its own generator.
//
// A Lane is a type with these members (inlined; see SlabLane in slab_experiment.cpp). StepLane
// is also the scalar step of the 4-lane slab walk (walk_x4.h), which `weft slab` runs.
//   Path path;          the walk's path (walk.h) of the lane's current photon
//   Vec3& pos(), dir(); its position and direction (the walk updates them in place)
//   int64_t steps;      steps of the current photon so far (Start sets it to 0)
//   bool Start(Rng&);   begins the lane's next photon; false when the lane has none left
//   void Finish();      the current photon ended (path.End / Exit / a false Collide): tally it
// Each lane has its own generator (WalkPair's rng_a, rng_b; only that lane's photons draw from
// it) and traces its photons in its own fixed order, so the result is a deterministic function
// of the two generators' states, whatever the timing. The generators are locals of WalkPair
// (copied back at the end), not lane members, so the compiler can keep them in registers.
// Thread safety: touches only its arguments.
#pragma once

#include <cstdint>

#include "core/transport/geometry.h"
#include "core/transport/photon.h"
#include "core/transport/walk.h"

namespace weft {

// One step of the lane's current photon (Walk's step cap included); when the photon ends, the
// lane's next one starts. Returns false when the lane has no photon left.
template <TransportGeometry G, class Lane>
[[gnu::always_inline]] inline bool StepLane(const G& geom, Lane& lane, Rng& rng,
                                            int64_t max_steps) {
  if (lane.steps < max_steps) {
    if (WalkStep(geom, lane.path, lane.pos(), lane.dir(), rng)) {
      ++lane.steps;
      return true;
    }
  } else {
    lane.path.End(Fate::kStepCap);
  }
  lane.Finish();
  return lane.Start(rng);
}

// Runs every photon of both lanes: alternately one step of a and one of b while both have
// photons, then the rest of the other alone.
template <TransportGeometry G, class Lane>
void WalkPair(const G& geom, Lane& a, Rng& rng_a, Lane& b, Rng& rng_b, int64_t max_steps) {
  Rng ra = rng_a, rb = rng_b;
  bool live_a = a.Start(ra), live_b = b.Start(rb);
  while (live_a && live_b) {
    live_a = StepLane(geom, a, ra, max_steps);
    live_b = StepLane(geom, b, rb, max_steps);
  }
  while (live_a) live_a = StepLane(geom, a, ra, max_steps);
  while (live_b) live_b = StepLane(geom, b, rb, max_steps);
  rng_a = ra;
  rng_b = rb;
}

}  // namespace weft
