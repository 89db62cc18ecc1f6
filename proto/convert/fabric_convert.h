// weft.v1.FabricGeometry (proto/weft/v1/fabric.proto) -> core FabricGeometryParams and TubeOptions,
// with validation naming each field by its JSON path (e.g. "geometry.weave.matrix.rows[1]").
// The proto's "unset" meanings (plain weave, radius 100 um, 20 per cm, derived crimp, 16 x 16
// tube resolution) are applied here. Thread safety: pure functions.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/weave/fabric.h"
#include "core/weave/tube.h"
#include "weft/v1/fabric.pb.h"

namespace weft::convert {

struct FabricGeometrySpec {
  FabricGeometryParams params;
  TubeOptions tube;
};

StatusOr<FabricGeometrySpec> FabricGeometryFromProto(const weft::v1::FabricGeometry& msg,
                                                     const std::string& field = "geometry");

// FabricGeometry::Build with the error's field prefixed by `field` ("geometry.warp.radius_um").
StatusOr<FabricGeometry> BuildFabricGeometry(const FabricGeometrySpec& spec,
                                             const std::string& field = "geometry");

// A JSON document holding a FabricGeometry message, or an object with a "geometry" member (as a
// fabric job will have; its other members are ignored here). Unknown fields inside the geometry
// are errors.
StatusOr<weft::v1::FabricGeometry> ParseFabricGeometryJson(const std::string& json);

}  // namespace weft::convert
