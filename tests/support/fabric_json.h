// A small fabric job as JSON for the service tests (tests/e2e fabric tests, tests/cli): plain weave,
// one 3-band thread "t" (tests/support/thread_json.h, radius 100 um) for the warp, 30-degree grids.
// `weft_ref` names the weft's thread (a name other than "t" makes a spec with an unknown thread
// reference); `seed` < 0 leaves it unset.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>

#include "tests/support/thread_json.h"

namespace weft::testing {

inline std::string SmallFabricJobJson(uint64_t thread_photons, uint64_t rays_per_cell, int64_t seed = -1,
                                      const std::string& weft_ref = "t") {
  std::ostringstream s;
  s << R"({
    "description": "e2e fabric",
    "geometry": {
      "weave": {"preset": "plain"},
      "warp": {"radius_um": 100, "count_per_cm": 20, "thread_ref": "t"},
      "weft": {"radius_um": 100, "count_per_cm": 20, "thread_ref": ")"
    << weft_ref << R"("}
    },
    "threads": {"t": )" << SmallThreadJson(100) << R"(},
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]},
    "thread_grid": {"resolution_deg": 30},
    "output_grid": {"resolution_deg": 30},
    "thread_accuracy": {"photons": )"
    << thread_photons << R"(},
    "rays_per_cell": )" << rays_per_cell;
  if (seed >= 0) s << R"(,
    "seed": )" << seed;
  s << "\n}\n";
  return s.str();
}

}  // namespace weft::testing
