#include "proto/convert/fabric_convert.h"

#include <algorithm>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

namespace weft::convert {
namespace {

std::string OneLine(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

// Protobuf 3.21 says "(warp) radiu: Cannot find field." for an unknown field; say it as
// "geometry.warp.radiu: unknown field" so that every error starts with a JSON path.
std::string JsonError(const std::string& prefix, const std::string& message) {
  const std::string kUnknown = ": Cannot find field.";
  if (message.size() > kUnknown.size() &&
      message.compare(message.size() - kUnknown.size(), kUnknown.size(), kUnknown) == 0) {
    std::string path = prefix, rest = message.substr(0, message.size() - kUnknown.size());
    if (!rest.empty() && rest[0] == '(') {
      const size_t close = rest.find(") ");
      if (close != std::string::npos) {
        path += "." + rest.substr(1, close - 1);
        rest = rest.substr(close + 2);
      }
    }
    return path + "." + rest + ": unknown field";
  }
  return prefix + ": " + message;
}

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

}  // namespace weft::convert
