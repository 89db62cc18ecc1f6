#include "proto/convert/job_convert.h"

#include <google/protobuf/util/json_util.h>

#include "proto/convert/fabric_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft::convert {

StatusOr<weft::v1::JobSpec> ParseAnyJobSpecJson(const std::string& json) {
  if (LooksLikeFabricJob(json)) {
    auto f = ParseFabricJobSpecJson(json);
    if (!f.ok()) return f.status();
    weft::v1::JobSpec spec;
    *spec.mutable_fabric() = std::move(f).value();
    return spec;
  }
  return ParseJobSpecJson(json);
}

Status ValidateFabricJobSpecFields(const weft::v1::JobSpec& s) {
  auto unused = [](const char* field, const char* inner) {
    return InvalidArgument(field, std::string("not used by a fabric job; set ") + inner + " instead");
  };
  if (s.has_spectral_grid()) return unused("spectral_grid", "fabric.spectral_grid");
  if (s.has_output_grid()) return unused("output_grid", "fabric.output_grid (and fabric.thread_grid)");
  if (s.has_accuracy()) return unused("accuracy", "fabric.thread_accuracy and fabric.rays_per_cell");
  if (s.has_seed()) return unused("seed", "fabric.seed");
  if (s.estimator() != weft::v1::JobSpec::ESTIMATOR_UNSPECIFIED) return unused("estimator", "the threads' defaults");
  if (s.spectral_sampling() != weft::v1::JobSpec::SPECTRAL_SAMPLING_UNSPECIFIED)
    return unused("spectral_sampling", "the threads' defaults");
  if (s.has_effects()) return unused("effects", "the threads' defaults");
  if (s.has_forced_exits()) return unused("forced_exits", "fabric.forced_exits");
  return Status::Ok();
}

StatusOr<ConvertedFabricJob> FabricJobFromProto(const weft::v1::FabricJobSpec& spec) {
  ConvertedFabricJob out;
  fabric::FabricJob& job = out.job;
  if (!spec.has_geometry()) return InvalidArgument("geometry", "a fabric job needs a geometry");
  auto gspec = FabricGeometryFromProto(spec.geometry(), "geometry");
  if (!gspec.ok()) return gspec.status();
  auto geometry = BuildFabricGeometry(*gspec, "geometry");
  if (!geometry.ok()) return geometry.status();
  job.geometry = std::move(geometry).value();
  const double res = spec.has_output_grid() && spec.output_grid().has_resolution_deg()
                         ? spec.output_grid().resolution_deg() : 10.0;
  auto grid = FabricGridFromResolution(res, "output_grid.resolution_deg");
  if (!grid.ok()) return grid.status();
  job.grid = std::move(grid).value();
  job.rays_per_cell = spec.has_rays_per_cell() ? spec.rays_per_cell() : 20000;
  if (job.rays_per_cell < 16)
    return InvalidArgument("rays_per_cell", "must be >= 16, got " + std::to_string(job.rays_per_cell));
  job.seed = spec.has_seed() ? spec.seed() : 1;
  auto max_bounces = FabricMaxBounces(spec);  // with effects.inter_yarn_bounces (docs/effects.md)
  if (!max_bounces.ok()) return max_bounces.status();
  job.max_bounces = *max_bounces;
  google::protobuf::util::JsonPrintOptions jopt;
  jopt.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(spec, &job.spec_json, jopt);
  // Both yarns' thread specs, validated before any (long) thread job runs.
  const char* yarns[2] = {"warp", "weft"};
  for (int y = 0; y < 2; ++y) {
    auto jspec = ThreadJobSpecForYarn(spec, yarns[y]);
    if (!jspec.ok()) return jspec.status();
    auto conv = ThreadJobFromProto(*jspec);
    if (!conv.ok()) {
      const auto& ref = (y == 0 ? spec.geometry().warp() : spec.geometry().weft()).thread_ref();
      return Status(conv.status().code(), "threads[\"" + ref + "\"]." + conv.status().message() + " (the " +
                                              yarns[y] + "'s thread job)");
    }
    out.yarn_thread_spec[y] = std::move(jspec).value();
  }
  return out;
}

}  // namespace weft::convert
