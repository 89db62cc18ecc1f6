// weft.v1.Medium (proto/weft/v1/medium.proto) -> core MediumDescription, with validation that
// names each field by its JSON path under `field` (e.g. "medium.particles[0].radius_um").
// The proto's "unset" meanings (host_index 1.557, k = 0, ...) are applied here.
// Thread safety: pure functions.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/medium/medium.h"
#include "weft/v1/medium.pb.h"

namespace weft::convert {

StatusOr<MediumDescription> MediumFromProto(const weft::v1::Medium& msg, const std::string& field = "medium");

// A JSON document that holds a medium: either a Medium message itself, or an object with a
// "medium" member (a job spec) and optionally a "spectral_grid" member; other members of such
// an object are ignored here. Parsed with Protobuf's JSON mapping (field names as in the .proto or
// lowerCamelCase); unknown fields inside the medium are errors.
struct MediumDocument {
  weft::v1::Medium medium;
  std::optional<std::vector<double>> wavelengths_nm;  // from "spectral_grid", if present
};
StatusOr<MediumDocument> ParseMediumJson(const std::string& json);

}  // namespace weft::convert
