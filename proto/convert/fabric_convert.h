// weft.v1.FabricGeometry (proto/weft/v1/fabric.proto) -> core FabricGeometryParams and TubeOptions,
// with validation naming each field by its JSON path (e.g. "geometry.weave.matrix.rows[1]").
// The proto's "unset" meanings (plain weave, radius 100 um, 20 per cm, derived crimp, 16 x 16
// tube resolution) are applied here. Thread safety: pure functions.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/weave/fabric.h"
#include "core/weave/tube.h"
#include "weft/v1/fabric.pb.h"
#include "weft/v1/job.pb.h"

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

// ---- Fabric jobs (owner: fabric; docs/fabric.md) ----

// Parses a fabric job file (Protobuf JSON mapping of FabricJobSpec; unknown fields are errors).
StatusOr<weft::v1::FabricJobSpec> ParseFabricJobSpecJson(const std::string& json);

// True if the JSON text looks like a fabric job (a top-level "geometry" member), for dispatch.
bool LooksLikeFabricJob(const std::string& json);

// The thread job of one yarn system: the spec named by `thread_ref` with the job's spectral grid,
// thread grid, thread accuracy, seed and forced exits. Errors name "geometry.warp.thread_ref" etc.
StatusOr<weft::v1::JobSpec> ThreadJobSpecForYarn(const weft::v1::FabricJobSpec& spec, const std::string& yarn);

// The fabric Monte Carlo's max_bounces of a job, with its effects (docs/effects.md):
// effects.inter_yarn_bounces = false gives 1 (one thread scattering per ray); otherwise
// max_bounces (unset: 256). Errors name the field: max_bounces outside [1, 1000000], or
// inter_yarn_bounces = false with max_bounces set above 1.
StatusOr<int> FabricMaxBounces(const weft::v1::FabricJobSpec& spec);

// The fabric grid of a resolution in degrees (divides 90): res-degree bins, incidence [0, 90],
// outgoing [0, 180], azimuths over [0, 360].
StatusOr<BrdfGrid> FabricGridFromResolution(double resolution_deg, const std::string& field);

}  // namespace weft::convert
