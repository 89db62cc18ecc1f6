// A small two-band beam job with forced exits for the beam tally's tests (exit_bins_test.cpp,
// beam_tally_test.cpp): radius 40 um, a 3 x 8 (theta x phi) grid, batches of 256 photons in 8
// strata (2,048 photons a round), 4 forced exits per collision.
#pragma once

#include <cstdint>

#include "core/thread/thread_job.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread::testing {

inline ThreadJob SmallForcedBeamJob(uint64_t photons) {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.1, 0.01, 0.6), HgBand(650, 0.05, 0.001, 0.3)};
  job.grid = BrdfGrid::ThreadGrid(3, 8);
  job.accuracy.photons = photons;
  job.photons_per_batch = 256;
  job.strata = 8;
  job.forced_exits = 4;
  return job;
}

}  // namespace weft::thread::testing
