// Small fabric job specs for the end-to-end fabric tests (fabric_test.cpp, fabric_durability_test.cpp).
#pragma once

#include <sstream>
#include <string>

#include "proto/convert/job_convert.h"
#include "tests/e2e/weftd_process.h"

namespace weft::e2e {

// Task size of the servers in the fabric tests (--photons-per-task).
inline constexpr uint64_t kPerTask = 2048;

// A small fabric job: plain weave, one 3-band thread for both yarns, 30-degree grids. Thread jobs of
// `photons` photons (3 tasks at kPerTask), `rays` rays per incident cell (36 incident cells, 8 per
// task at 256 rays: 5 tasks).
inline std::string FabricJson(uint64_t photons, uint64_t rays, uint64_t seed) {
  std::ostringstream s;
  s << R"({
    "description": "e2e fabric",
    "geometry": {
      "weave": {"preset": "plain"},
      "warp": {"radius_um": 100, "count_per_cm": 20, "thread_ref": "t"},
      "weft": {"radius_um": 100, "count_per_cm": 20, "thread_ref": "t"}
    },
    "threads": {"t": {
      "radius_um": 100,
      "medium": {
        "host_index": 1.557,
        "host_absorption_per_um": {"wavelengths_nm": [450, 650], "values": [0.02, 0.001]},
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]
      },
      "surface": {"roughness": 0.3}
    }},
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]},
    "thread_grid": {"resolution_deg": 30},
    "output_grid": {"resolution_deg": 30},
    "thread_accuracy": {"photons": )"
    << photons << R"(},
    "rays_per_cell": )" << rays << R"(,
    "seed": )" << seed << "\n}\n";
  return s.str();
}

inline weft::v1::JobSpec FabricSpec(uint64_t photons, uint64_t rays, uint64_t seed) {
  auto spec = convert::ParseAnyJobSpecJson(FabricJson(photons, rays, seed));
  EXPECT_TRUE(spec.ok()) << spec.status().ToString();
  return spec.ok() ? *spec : weft::v1::JobSpec();
}

inline weft::v1::ReadResultRequest ByName(const std::string& name, weft::v1::ResultBlob blob) {
  weft::v1::ReadResultRequest r;
  r.set_name(name);
  r.set_blob(blob);
  return r;
}

}  // namespace weft::e2e
