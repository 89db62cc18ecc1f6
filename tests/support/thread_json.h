// A small thread job as JSON for the service tests (tests/client, tests/cli, tests/e2e,
// tests/server): 3 bands, 30-degree grid, a waxy medium with a little absorption; photons and seed
// as given. As JSON (for the CLI) and parsed into a JobSpec (for the RPC tests). Its thread object
// also serves the small fabric job (tests/support/fabric_json.h).
#pragma once

#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "proto/convert/thread_convert.h"
#include "weft/v1/service.pb.h"

namespace weft::testing {

// The thread object: radius, medium (host 1.557 absorbing in the blue, 3 % wax droplets), surface.
inline std::string SmallThreadJson(int radius_um) {
  return R"({
      "radius_um": )" + std::to_string(radius_um) + R"(,
      "medium": {
        "host_index": 1.557,
        "host_absorption_per_um": {"wavelengths_nm": [450, 650], "values": [0.02, 0.001]},
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]
      },
      "surface": {"roughness": 0.3}
    })";
}

inline std::string SmallThreadJobJson(uint64_t photons, uint64_t seed) {
  return R"({
    "thread": )" + SmallThreadJson(60) + R"(,
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]},
    "output_grid": {"resolution_deg": 30},
    "accuracy": {"photons": ")" + std::to_string(photons) + R"("},
    "seed": ")" + std::to_string(seed) + R"("
  })";
}

// SmallThreadJobJson parsed; a parse error fails the calling test (and gives an empty spec).
inline weft::v1::JobSpec SmallThreadJobSpec(uint64_t photons, uint64_t seed) {
  auto spec = convert::ParseJobSpecJson(SmallThreadJobJson(photons, seed));
  EXPECT_TRUE(spec.ok()) << spec.status().ToString();
  return spec.ok() ? *spec : weft::v1::JobSpec();
}

}  // namespace weft::testing
