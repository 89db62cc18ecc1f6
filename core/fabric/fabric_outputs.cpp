// Outputs of a fabric job: the Monte Carlo and averaging tables, summary.json, the figures.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/base/math.h"
#include "core/fabric/fabric_job.h"
#include "core/io/brdf_figures.h"
#include "core/io/json_text.h"
#include "core/optics/cook_torrance.h"

namespace weft::fabric {
namespace {

std::string Num(double v) { return std::isfinite(v) ? json_text::Number(v) : "null"; }

size_t NearestBand(const std::vector<double>& wl, double target) {
  size_t best = 0;
  for (size_t i = 0; i < wl.size(); ++i)
    if (std::abs(wl[i] - target) < std::abs(wl[best] - target)) best = i;
  return best;
}

std::string SummaryJson(const FabricMcResult& r, const TabulatedBrdf& avg, double open_area,
                        const std::vector<SummaryField>& header, const std::vector<SummaryField>& run) {
  std::ostringstream s;
  s << "{\n  \"format\": \"weft-fabric-summary\",\n  \"version\": 1,\n";
  s << "  \"convention\": \"fabric frame z=normal (up) x=warp; BSDF 1/sr; theta_out > 90: transmission\",\n";
  for (const auto& [name, value] : header) s << "  \"" << name << "\": " << value << ",\n";
  s << "  \"rays_per_cell\": " << r.rays_per_cell << ",\n";
  for (const auto& [name, value] : run) s << "  \"" << name << "\": " << value << ",\n";
  s << "  \"open_area_fraction\": " << Num(open_area) << ",\n";
  const auto& c = r.counters;
  s << "  \"counters\": {\"rays\": " << c.rays << ", \"hits\": " << c.hits << ", \"escaped_top\": " << c.escaped_top
    << ", \"escaped_bottom\": " << c.escaped_bottom << ", \"absorbed\": " << c.absorbed
    << ", \"roulette_kills\": " << c.roulette_kills << ", \"lost_bounce_limit\": " << c.lost_bounce_limit
    << ", \"lost_wrap_limit\": " << c.lost_wrap_limit << ", \"inside_hits\": " << c.inside_hits
    << ", \"max_bounces\": " << c.max_bounces << "},\n";
  s << "  \"wavelengths_nm\": " << json_text::DoubleArray(r.wavelengths_nm) << ",\n";
  s << "  \"incident\": [";
  const BrdfGrid& g = r.grid;
  const size_t K = r.bands();
  bool first = true;
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
      const size_t cell = ti * g.phi_in.bins() + pi;
      if (!r.incident_filled[cell]) continue;
      s << (first ? "" : ",") << "\n    {\"theta_deg\": [" << Num(g.theta_in.edges()[ti] * 180 / kPi) << ", "
        << Num(g.theta_in.edges()[ti + 1] * 180 / kPi) << "], \"phi_deg\": [" << Num(g.phi_in.edges()[pi] * 180 / kPi)
        << ", " << Num(g.phi_in.edges()[pi + 1] * 180 / kPi) << "], \"T_direct\": "
        << Num(r.direct_fraction[cell]) << ", \"bands\": [";
      first = false;
      for (size_t k = 0; k < K; ++k) {
        const auto& f = r.fractions[cell * K + k];
        const auto h = avg.Hemispherical(ti, pi, k);
        s << (k ? ", " : "") << "{\"R\": " << Num(f.reflected) << ", \"R_se\": " << Num(f.reflected_se)
          << ", \"T\": " << Num(f.transmitted) << ", \"T_se\": " << Num(f.transmitted_se) << ", \"A\": "
          << Num(f.absorbed) << ", \"A_se\": " << Num(f.absorbed_se) << ", \"R_averaging\": " << Num(h.reflectance)
          << "}";
      }
      s << "]}";
    }
  s << "\n  ]\n}\n";
  return s.str();
}

// The source's validation figure for the fabric: plane of incidence along the warp (phi_i = 0),
// radiance factor / pi = f; Monte Carlo (solid), averaging (dotted), classical (dashed: Lambertian
// volume part with the Monte Carlo reflectance minus the Cook-Torrance albedo, plus Cook-Torrance).
Status WriteValidationPng(const TabulatedBrdf& mc, const TabulatedBrdf& avg, const FabricMcResult& r,
                          const thread::ThreadSurface& surf, const std::string& path) {
  const CookTorranceLobe lobe(MicrofacetDistribution(surf.model, surf.roughness, surf.roughness), surf.index);
  const auto& wl = mc.metadata().wavelengths_nm;
  std::vector<size_t> bands;
  for (double t : {450.0, 550.0, 650.0}) {
    const size_t b = NearestBand(wl, t);
    if (bands.empty() || bands.back() != b) bands.push_back(b);
  }
  std::vector<plot::PlaneModel> models;
  auto nm = [&wl](size_t b) { return std::to_string(static_cast<int>(std::round(wl[b]))) + " nm"; };
  for (size_t b : bands) {
    plot::PlaneModel m;
    m.label = "MC " + nm(b);
    m.f = [&mc, b](double ti, double to) { return mc.EvalInPlane(ti, 0.0, to, b); };
    models.push_back(m);
  }
  for (size_t b : bands) {
    plot::PlaneModel m;
    m.label = "averaging " + nm(b);
    m.style = plot::LineStyle::kDotted;
    m.f = [&avg, b](double ti, double to) { return avg.EvalInPlane(ti, 0.0, to, b); };
    models.push_back(m);
  }
  for (size_t b : bands) {
    plot::PlaneModel m;
    m.label = "classical " + nm(b);
    m.style = plot::LineStyle::kDashed;
    m.f = [&r, &lobe, b](double ti, double to) {
      if (std::abs(to) > 0.5 * kPi) return 0.0;
      const BrdfGrid& g = r.grid;
      const int t = g.theta_in.Find(ti), p = g.phi_in.Find(0.0);
      if (t < 0 || p < 0) return 0.0;
      const Vec3 wi(std::sin(ti), 0, std::cos(ti));
      const double rho = std::max(0.0, r.fractions[(t * g.phi_in.bins() + p) * r.bands() + b].reflected -
                                           lobe.Albedo(wi, 32));
      const double po = to < 0 ? 0.0 : kPi;
      const Vec3 wo(std::sin(std::abs(to)) * std::cos(po), std::sin(std::abs(to)) * std::sin(po), std::cos(to));
      return rho * kInvPi + lobe.Eval(wo, wi);
    };
    models.push_back(m);
  }
  plot::IncidencePlaneOptions o;
  o.title = "Fabric BRDF in the plane of incidence along the warp: radiance factor / pi";
  o.theta_o_min_deg = -85;
  o.theta_o_max_deg = 85;
  auto fig = plot::IncidencePlaneFigure(o, models);
  if (!fig.ok()) return fig.status();
  const plot::Rgb colours[3] = {{0, 90, 200}, {0, 150, 60}, {210, 30, 30}};
  for (auto& panel : fig->panels)
    for (size_t i = 0; i < panel.series.size(); ++i) {
      panel.series[i].auto_color = false;
      panel.series[i].color = colours[(i % bands.size()) % 3];
    }
  return plot::WriteFigurePng(*fig, path);
}

}  // namespace

StatusOr<FabricOutputs> AssembleFabricOutputs(const FabricJob& job, const YarnOptics& warp, const YarnOptics& weft,
                                              FabricMcResult mc, const std::vector<SummaryField>& header,
                                              const std::vector<SummaryField>& run) {
  BrdfMetadata meta;
  meta.job_spec_json = job.spec_json;
  meta.model_version = std::string(kFabricModelVersion) + " (Monte Carlo over the Embree tile, local-cylinder thread "
                       "scattering; convention: fabric frame z=normal x=warp, BSDF)";
  auto table = mc.ToTable(meta);
  if (!table.ok()) return table.status();
  BrdfMetadata ameta = meta;
  ameta.model_version = std::string(kFabricModelVersion) + " (averaging of warp and weft thread BRDFs at the thread top)";
  auto avg = AverageFabricBrdf(warp.input.table, weft.input.table, job.grid, ameta);
  if (!avg.ok()) return avg.status();
  FabricOutputs out;
  out.summary = SummaryJson(mc, *avg, job.geometry.OpenAreaFraction(), header, run);
  out.worst_band_error = table->metadata().error_estimates.at("energy_weighted_rel_error_worst_band");
  out.table = std::move(table).value();
  out.averaging = std::move(avg).value();
  out.mc = std::move(mc);
  return out;
}

StatusOr<std::vector<std::string>> WriteFabricFigures(const FabricOutputs& out, const YarnOptics& warp,
                                                      const std::string& dir) {
  const std::filesystem::path d(dir);
  const std::string validation = (d / "validation.png").string(), polar = (d / "polar.png").string();
  Status vs = WriteValidationPng(out.table, out.averaging, out.mc, warp.input.job.model.surface, validation);
  if (!vs.ok()) return Status(vs.code(), "validation.png: " + vs.message());
  const auto& wl = out.mc.wavelengths_nm;
  std::vector<size_t> bands;
  for (double t : {450.0, 550.0, 650.0}) {
    const size_t b = NearestBand(wl, t);
    if (bands.empty() || bands.back() != b) bands.push_back(b);
  }
  plot::PolarLobeOptions po;
  po.title = "Fabric (MC) along the warp: reflection up, scattered transmission down";
  po.width = 1400;
  po.height = 1400;
  // Without the direct transmission through the gaps (a delta that would dwarf the lobes).
  auto diffuse = out.mc.ToTable(out.table.metadata(), /*include_direct=*/false);
  if (!diffuse.ok()) return diffuse.status();
  auto fig = plot::PolarLobeFigure(*diffuse, bands, po);
  Status ps = fig.ok() ? plot::WriteFigurePng(*fig, polar) : fig.status();
  if (!ps.ok()) return Status(ps.code(), "polar.png: " + ps.message());
  return std::vector<std::string>{validation, polar};
}

}  // namespace weft::fabric
