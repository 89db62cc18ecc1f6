#include "proto/convert/medium_convert.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "proto/convert/json_errors.h"
#include "proto/convert/spectral_convert.h"

namespace weft::convert {

StatusOr<MediumDescription> MediumFromProto(const weft::v1::Medium& msg, const std::string& field) {
  MediumDescription d;
  if (msg.has_host_index()) d.host_index = msg.host_index();
  if (msg.has_host_absorption_per_um()) {
    auto s = SpectrumFromProto(msg.host_absorption_per_um(), field + ".host_absorption_per_um");
    if (!s.ok()) return s.status();
    d.host_absorption_per_um = *s;
  }
  for (int i = 0; i < msg.particles_size(); ++i) {
    const auto& pm = msg.particles(i);
    const std::string f = field + ".particles[" + std::to_string(i) + "]";
    ParticlePopulation p;
    p.name = pm.name();
    if (!pm.has_n()) return InvalidArgument(f + ".n", "is required (the particle's refractive index)");
    auto n = SpectrumFromProto(pm.n(), f + ".n");
    if (!n.ok()) return n.status();
    p.n = *n;
    if (pm.has_k()) {
      auto k = SpectrumFromProto(pm.k(), f + ".k");
      if (!k.ok()) return k.status();
      p.k = *k;
    }
    switch (pm.size_case()) {
      case weft::v1::ParticlePopulation::kRadiusUm:
        p.size.kind = ParticleSize::Kind::kMonodisperse;
        p.size.radius_um = pm.radius_um();
        break;
      case weft::v1::ParticlePopulation::kLogNormal:
        p.size.kind = ParticleSize::Kind::kLogNormal;
        p.size.median_radius_um = pm.log_normal().median_radius_um();
        p.size.sigma_g = pm.log_normal().sigma_g();
        break;
      default:
        return InvalidArgument(f, "needs a size: radius_um or log_normal");
    }
    switch (pm.concentration_case()) {
      case weft::v1::ParticlePopulation::kNumberDensityPerUm3:
        p.concentration = {Concentration::Kind::kNumberDensity, pm.number_density_per_um3()};
        break;
      case weft::v1::ParticlePopulation::kVolumeFraction:
        p.concentration = {Concentration::Kind::kVolumeFraction, pm.volume_fraction()};
        break;
      default:
        return InvalidArgument(f, "needs a concentration: number_density_per_um3 or volume_fraction");
    }
    d.particles.push_back(std::move(p));
  }
  if (msg.has_direct()) {
    const auto& dm = msg.direct();
    DirectOptics o;
    if (dm.has_sigma_s_per_um()) {
      auto s = SpectrumFromProto(dm.sigma_s_per_um(), field + ".direct.sigma_s_per_um");
      if (!s.ok()) return s.status();
      o.sigma_s_per_um = *s;
    }
    if (dm.has_sigma_a_per_um()) {
      auto s = SpectrumFromProto(dm.sigma_a_per_um(), field + ".direct.sigma_a_per_um");
      if (!s.ok()) return s.status();
      o.sigma_a_per_um = *s;
    }
    if (dm.has_g()) {
      auto s = SpectrumFromProto(dm.g(), field + ".direct.g");
      if (!s.ok()) return s.status();
      o.g = *s;
    }
    d.direct = o;
  }
  WEFT_RETURN_IF_ERROR(ValidateMedium(d, field));
  return d;
}

StatusOr<MediumDocument> ParseMediumJson(const std::string& json) {
  namespace pb = google::protobuf;
  pb::Struct top;
  auto st = pb::util::JsonStringToMessage(json, &top);
  if (!st.ok()) return InvalidArgument("json", "not a JSON object: " + OneLine(std::string(st.message())));
  MediumDocument doc;
  std::string medium_json = json;
  const auto& fields = top.fields();
  if (auto it = fields.find("medium"); it != fields.end()) {
    if (!it->second.has_struct_value()) return InvalidArgument("medium", "must be a JSON object");
    medium_json.clear();
    st = pb::util::MessageToJsonString(it->second.struct_value(), &medium_json);
    if (!st.ok()) return Internal("re-serialising medium: " + OneLine(std::string(st.message())));
    auto grid = fields.find("spectral_grid");
    if (grid == fields.end()) grid = fields.find("spectralGrid");
    if (grid != fields.end()) {
      std::string grid_json;
      weft::v1::SpectralGrid g;
      if (!grid->second.has_struct_value() ||
          !pb::util::MessageToJsonString(grid->second.struct_value(), &grid_json).ok() ||
          !pb::util::JsonStringToMessage(grid_json, &g).ok()) {
        return InvalidArgument("spectral_grid", "must be an object {\"wavelengths_nm\": [...]}");
      }
      doc.wavelengths_nm = std::vector<double>(g.wavelengths_nm().begin(), g.wavelengths_nm().end());
    }
  }
  st = pb::util::JsonStringToMessage(medium_json, &doc.medium);
  if (!st.ok()) return Status(StatusCode::kInvalidArgument, JsonError("medium", OneLine(std::string(st.message()))));
  return doc;
}

}  // namespace weft::convert
