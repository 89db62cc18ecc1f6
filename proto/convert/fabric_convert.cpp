#include "proto/convert/fabric_convert.h"

#include <algorithm>
#include <cmath>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "proto/convert/json_errors.h"

namespace weft::convert {
namespace {

// Core errors name fields relative to the geometry ("warp.radius_um", "weave.rows[1]"); prefix
// them with the geometry's own path.
Status Prefixed(const Status& s, const std::string& field) {
  if (s.ok() || s.code() != StatusCode::kInvalidArgument) return s;
  return Status(s.code(), field + "." + s.message());
}

YarnParams YarnFromProto(const weft::v1::YarnGeometry& y) {
  YarnParams p;
  if (y.has_radius_um()) p.radius_um = y.radius_um();
  if (y.has_count_per_cm()) p.count_per_cm = y.count_per_cm();
  if (y.has_crimp_height_um()) p.crimp_height_um = y.crimp_height_um();
  p.thread_ref = y.thread_ref();
  return p;
}

}  // namespace

StatusOr<FabricGeometrySpec> FabricGeometryFromProto(const weft::v1::FabricGeometry& msg,
                                                     const std::string& field) {
  FabricGeometrySpec spec;
  const auto& w = msg.weave();
  const std::string wf = field + ".weave";
  StatusOr<Weave> weave = Weave::Plain();
  switch (w.pattern_case()) {
    case weft::v1::Weave::kPreset:
      weave = Weave::Preset(w.preset(), wf + ".preset");
      break;
    case weft::v1::Weave::kMatrix:
      weave = Weave::FromStrings({w.matrix().rows().begin(), w.matrix().rows().end()}, wf + ".matrix");
      break;
    case weft::v1::Weave::kTwill:
      weave = Weave::Twill(static_cast<int>(std::min<uint32_t>(w.twill().up(), 1000)),
                           static_cast<int>(std::min<uint32_t>(w.twill().down(), 1000)), wf + ".twill");
      break;
    case weft::v1::Weave::kSatin:
      weave = Weave::Satin(static_cast<int>(std::min<uint32_t>(w.satin().n(), 1000)),
                           static_cast<int>(std::min<uint32_t>(w.satin().step(), 1000)), wf + ".satin");
      break;
    case weft::v1::Weave::PATTERN_NOT_SET:
      break;
  }
  if (!weave.ok()) return weave.status();
  spec.params.weave = *weave;
  spec.params.warp = YarnFromProto(msg.warp());
  spec.params.weft = YarnFromProto(msg.weft());
  spec.params.allow_interpenetration = msg.allow_interpenetration();
  if (msg.points_per_crossing() != 0) {
    spec.tube.points_per_crossing = static_cast<int>(std::min<uint32_t>(msg.points_per_crossing(), 1u << 20));
  }
  if (msg.ring_segments() != 0) {
    spec.tube.ring_segments = static_cast<int>(std::min<uint32_t>(msg.ring_segments(), 1u << 20));
  }
  WEFT_RETURN_IF_ERROR(ValidateTubeOptions(spec.tube, field));
  return spec;
}

StatusOr<FabricGeometry> BuildFabricGeometry(const FabricGeometrySpec& spec, const std::string& field) {
  auto g = FabricGeometry::Build(spec.params);
  if (!g.ok()) return Prefixed(g.status(), field);
  return g;
}

StatusOr<weft::v1::FabricGeometry> ParseFabricGeometryJson(const std::string& json) {
  namespace pb = google::protobuf;
  pb::Struct top;
  auto st = pb::util::JsonStringToMessage(json, &top);
  if (!st.ok()) return InvalidArgument("json", "not a JSON object: " + OneLine(std::string(st.message())));
  std::string geometry_json = json;
  if (auto it = top.fields().find("geometry"); it != top.fields().end()) {
    if (!it->second.has_struct_value()) return InvalidArgument("geometry", "must be a JSON object");
    geometry_json.clear();
    st = pb::util::MessageToJsonString(it->second.struct_value(), &geometry_json);
    if (!st.ok()) return Internal("re-serialising geometry: " + OneLine(std::string(st.message())));
  }
  weft::v1::FabricGeometry msg;
  st = pb::util::JsonStringToMessage(geometry_json, &msg);
  if (!st.ok()) {
    return Status(StatusCode::kInvalidArgument, JsonError("geometry", OneLine(std::string(st.message()))));
  }
  return msg;
}

// ---- Fabric jobs (owner: fabric) ----

StatusOr<weft::v1::FabricJobSpec> ParseFabricJobSpecJson(const std::string& json) {
  weft::v1::FabricJobSpec spec;
  google::protobuf::util::JsonParseOptions opts;
  opts.ignore_unknown_fields = false;
  const auto st = google::protobuf::util::JsonStringToMessage(json, &spec, opts);
  if (!st.ok()) {
    std::string m(st.message());
    std::replace(m.begin(), m.end(), '\n', ' ');
    return InvalidArgument("job", "not a valid FabricJobSpec JSON: " + m);
  }
  if (!spec.has_geometry()) return InvalidArgument("geometry", "a fabric job needs a geometry");
  return spec;
}

bool LooksLikeFabricJob(const std::string& json) {
  // Cheap check on the top level: a member "geometry" at brace depth 1 (outside strings).
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '{') ++depth;
    else if (c == '}') --depth;
    else if (c == '"') {
      if (depth == 1 && json.compare(i, 10, "\"geometry\"") == 0) return true;
      in_string = true;
    }
  }
  return false;
}

StatusOr<weft::v1::JobSpec> ThreadJobSpecForYarn(const weft::v1::FabricJobSpec& spec, const std::string& yarn) {
  const auto& y = yarn == "warp" ? spec.geometry().warp() : spec.geometry().weft();
  const std::string field = "geometry." + yarn + ".thread_ref";
  if (y.thread_ref().empty()) return InvalidArgument(field, "must name one of the job's threads");
  auto it = spec.threads().find(y.thread_ref());
  if (it == spec.threads().end())
    return InvalidArgument(field, "\"" + y.thread_ref() + "\" is not among the job's threads");
  weft::v1::JobSpec job;
  job.set_description("thread " + y.thread_ref() + " of a fabric job");
  *job.mutable_thread() = it->second;
  if (spec.has_spectral_grid()) *job.mutable_spectral_grid() = spec.spectral_grid();
  if (spec.has_thread_grid()) *job.mutable_output_grid() = spec.thread_grid();
  if (spec.has_thread_accuracy()) *job.mutable_accuracy() = spec.thread_accuracy();
  if (spec.has_seed()) job.set_seed(spec.seed());
  job.set_forced_exits(spec.has_forced_exits() ? spec.forced_exits() : 2);
  return job;
}

StatusOr<int> FabricMaxBounces(const weft::v1::FabricJobSpec& spec) {
  if (spec.has_max_bounces() && (spec.max_bounces() < 1 || spec.max_bounces() > 1000000))
    return InvalidArgument("max_bounces", "must be in [1, 1000000], got " + std::to_string(spec.max_bounces()));
  const bool bounces = !spec.effects().has_inter_yarn_bounces() || spec.effects().inter_yarn_bounces();
  if (!bounces) {
    if (spec.has_max_bounces() && spec.max_bounces() > 1)
      return InvalidArgument("effects.inter_yarn_bounces",
                             "false allows one thread scattering per ray, but max_bounces is " +
                                 std::to_string(spec.max_bounces()));
    return 1;
  }
  return spec.has_max_bounces() ? static_cast<int>(spec.max_bounces()) : 256;
}

StatusOr<BrdfGrid> FabricGridFromResolution(double res, const std::string& field) {
  if (!(std::isfinite(res) && res >= 1 && res <= 90))
    return InvalidArgument(field, "must be in [1, 90] degrees, got " + std::to_string(res));
  const double n = 90.0 / res;
  if (std::abs(n - std::round(n)) > 1e-9) return InvalidArgument(field, "must divide 90 exactly");
  const int k = static_cast<int>(std::round(n));
  return BrdfGrid::FabricGrid(k, 4 * k);
}

}  // namespace weft::convert
