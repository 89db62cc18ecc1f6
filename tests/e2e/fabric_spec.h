// Small fabric job specs for the end-to-end fabric tests (fabric_test.cpp, fabric_durability_test.cpp).
#pragma once

#include <string>

#include "proto/convert/job_convert.h"
#include "tests/e2e/weftd_process.h"
#include "tests/support/fabric_json.h"

namespace weft::e2e {

// Task size of the servers in the fabric tests (--photons-per-task).
inline constexpr uint64_t kPerTask = 2048;

// A small fabric job: plain weave, one 3-band thread for both yarns, 30-degree grids. Thread jobs of
// `photons` photons (3 tasks at kPerTask), `rays` rays per incident cell (36 incident cells, 8 per
// task at 256 rays: 5 tasks).
inline std::string FabricJson(uint64_t photons, uint64_t rays, uint64_t seed) {
  return testing::SmallFabricJobJson(photons, rays, static_cast<int64_t>(seed));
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
