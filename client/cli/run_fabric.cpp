// The fabric part of `weft run` (docs/fabric.md): thread jobs (cached), the fabric Monte Carlo over
// the Embree tile, the averaging model, and the outputs.
#include "client/cli/run_fabric.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <google/protobuf/util/json_util.h>

#include "core/base/math.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_cache.h"
#include "core/fabric/thread_sampler.h"
#include "core/io/brdf_figures.h"
#include "core/io/exr_brdf.h"
#include "core/io/json_text.h"
#include "core/optics/cook_torrance.h"
#include "core/scene/tile_scene.h"
#include "proto/convert/fabric_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "run";
constexpr const char* kModelVersion = "weft 0.1.0 fabric 1";

std::string Num(double v) { return std::isfinite(v) ? json_text::Number(v) : "null"; }

size_t NearestBand(const std::vector<double>& wl, double target) {
  size_t best = 0;
  for (size_t i = 0; i < wl.size(); ++i)
    if (std::abs(wl[i] - target) < std::abs(wl[best] - target)) best = i;
  return best;
}

struct YarnOptics {
  std::shared_ptr<const thread::ThreadResult> result;
  thread::ThreadJob job;
  TabulatedBrdf table;
  fabric::ThreadSampler sampler;
};

// R + T of the thread per sampler inclination bin (2 x alpha_bins over [0, 180], folded) and band.
std::vector<double> ThreadAlbedo(const thread::ThreadResult& r) {
  const size_t K = r.bands();
  if (r.fractions.empty() || 2 * static_cast<size_t>(r.alpha_bins) != r.grid.theta_in.bins()) return {};
  std::vector<double> a(2 * r.alpha_bins * K);
  for (int i = 0; i < 2 * r.alpha_bins; ++i) {
    const int f = i < r.alpha_bins ? i : 2 * r.alpha_bins - 1 - i;
    for (size_t k = 0; k < K; ++k) {
      const auto& row = r.fractions[f * K + k];
      a[i * K + k] = row.reflected + row.transmitted;
    }
  }
  return a;
}

std::string SummaryJson(const fabric::FabricMcResult& r, const TabulatedBrdf& avg, double open_area,
                        const std::vector<double>& thread_seconds, int threads, int cache_misses) {
  std::ostringstream s;
  s << "{\n  \"format\": \"weft-fabric-summary\",\n  \"version\": 1,\n";
  s << "  \"convention\": \"fabric frame z=normal (up) x=warp; BSDF 1/sr; theta_out > 90: transmission\",\n";
  s << "  \"rays_per_cell\": " << r.rays_per_cell << ",\n  \"threads\": " << threads << ",\n";
  s << "  \"seconds\": {\"fabric\": " << Num(r.seconds) << ", \"thread_jobs\": " << json_text::DoubleArray(thread_seconds)
    << "},\n  \"thread_jobs_computed\": " << cache_misses << ",\n";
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
Status WriteValidationPng(const TabulatedBrdf& mc, const TabulatedBrdf& avg, const fabric::FabricMcResult& r,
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

int RunFabricJob(const Args& args, const std::string& json, const std::string& spec_path) {
  auto spec = convert::ParseFabricJobSpecJson(json);
  if (!spec.ok()) return BadInput(kName, spec_path + ": " + spec.status().message());
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (args.Has("threads")) {
    const auto t = args.GetInt("threads");
    if (!t) return kExitBadInput;
    if (*t < 1 || *t > 256) return BadInput(kName, "--threads: must be in [1, 256], got " + args.Get("threads"));
    threads = static_cast<int>(*t);
  }
  if (args.Has("photons")) {
    const auto n = args.GetInt("photons");
    if (!n) return kExitBadInput;
    if (*n < 16) return BadInput(kName, "--photons: must be >= 16, got " + args.Get("photons"));
    spec->mutable_thread_accuracy()->set_photons(static_cast<uint64_t>(*n));
  }
  uint64_t rays = spec->has_rays_per_cell() ? spec->rays_per_cell() : 20000;
  if (args.Has("rays")) {
    const auto n = args.GetInt("rays");
    if (!n) return kExitBadInput;
    rays = static_cast<uint64_t>(std::max<int64_t>(0, *n));
  }
  if (rays < 16) return BadInput(kName, "rays_per_cell: must be >= 16, got " + std::to_string(rays));

  // Geometry and grids.
  auto gspec = convert::FabricGeometryFromProto(spec->geometry(), "geometry");
  if (!gspec.ok()) return BadInput(kName, gspec.status().message());
  auto geometry = convert::BuildFabricGeometry(*gspec, "geometry");
  if (!geometry.ok()) return BadInput(kName, geometry.status().message());
  const double res = spec->has_output_grid() && spec->output_grid().has_resolution_deg()
                         ? spec->output_grid().resolution_deg() : 10.0;
  auto grid = convert::FabricGridFromResolution(res, "output_grid.resolution_deg");
  if (!grid.ok()) return BadInput(kName, grid.status().message());

  // Thread jobs, each distinct spec once.
  fabric::ThreadResultCache cache;
  YarnOptics optics[2];
  std::vector<double> thread_seconds;
  google::protobuf::util::JsonPrintOptions jopt;
  jopt.preserve_proto_field_names = true;
  const char* yarn_names[2] = {"warp", "weft"};
  // Validate both yarns' thread specs before any (long) thread job runs.
  for (const char* yarn : yarn_names) {
    auto jspec = convert::ThreadJobSpecForYarn(*spec, yarn);
    if (!jspec.ok()) return BadInput(kName, jspec.status().message());
    auto conv = convert::ThreadJobFromProto(*jspec);
    if (!conv.ok()) return BadInput(kName, std::string("geometry.") + yarn + ".thread_ref -> " + conv.status().message());
  }
  for (int y = 0; y < 2; ++y) {
    auto jspec = convert::ThreadJobSpecForYarn(*spec, yarn_names[y]);
    if (!jspec.ok()) return BadInput(kName, jspec.status().message());
    auto conv = convert::ThreadJobFromProto(*jspec);
    if (!conv.ok()) return BadInput(kName, "threads[\"" +
                                               (y == 0 ? spec->geometry().warp() : spec->geometry().weft()).thread_ref() +
                                               "\"]." + conv.status().message());
    thread::ThreadJob job = conv->job;
    job.threads = threads;
    std::string key;
    (void)google::protobuf::util::MessageToJsonString(*jspec, &key, jopt);
    auto res_or = cache.GetOrCompute(key, [&]() -> StatusOr<thread::ThreadResult> {
      std::cerr << "weft run: thread job for the " << yarn_names[y] << ": " << job.model.ToString() << "\n";
      return thread::RunThreadJob(job);
    });
    if (!res_or.ok()) {
      std::cerr << "weft run: " << res_or.status().ToString() << "\n";
      return kExitFailed;
    }
    optics[y].result = *res_or;
    optics[y].job = job;
    if (cache.misses() > static_cast<int>(thread_seconds.size())) thread_seconds.push_back((*res_or)->seconds);
    BrdfMetadata meta;
    meta.job_spec_json = key;
    meta.model_version = "weft thread engine (via fabric job)";
    auto table = optics[y].result->ToTable(meta);
    if (!table.ok()) {
      std::cerr << "weft run: " << table.status().ToString() << "\n";
      return kExitFailed;
    }
    optics[y].table = std::move(*table);
    fabric::ThreadSamplerOptions so;
    so.albedo = ThreadAlbedo(*optics[y].result);
    auto sampler = fabric::ThreadSampler::Build(optics[y].table, so);
    if (!sampler.ok()) {
      std::cerr << "weft run: " << sampler.status().ToString() << "\n";
      return kExitFailed;
    }
    optics[y].sampler = std::move(*sampler);
  }

  // The fabric Monte Carlo and the averaging model.
  auto scene = TileScene::Build(*geometry);
  if (!scene.ok()) {
    std::cerr << "weft run: " << scene.status().ToString() << "\n";
    return kExitFailed;
  }
  fabric::FabricMcOptions mo;
  mo.photons_per_cell = rays;
  mo.threads = threads;
  mo.seed = spec->has_seed() ? spec->seed() : 1;
  if (spec->has_max_bounces()) mo.max_bounces = static_cast<int>(spec->max_bounces());
  std::cerr << "weft run: fabric " << geometry->weave().ends() << " x " << geometry->weave().picks() << " repeat, " << grid->incident_bins() << " x "
            << grid->outgoing_bins() << " cells, " << rays << " rays per incident cell, " << threads << " thread(s)\n";
  const auto& wl = optics[0].result->wavelengths_nm;
  auto mc = fabric::RunFabricMonteCarlo(*scene, optics[0].sampler, optics[1].sampler, *grid, wl, mo);
  if (!mc.ok()) {
    std::cerr << "weft run: " << mc.status().ToString() << "\n";
    return mc.status().code() == StatusCode::kInvalidArgument ? kExitBadInput : kExitFailed;
  }
  BrdfMetadata meta;
  (void)google::protobuf::util::MessageToJsonString(*spec, &meta.job_spec_json, jopt);
  meta.model_version = std::string(kModelVersion) + " (Monte Carlo over the Embree tile, local-cylinder thread "
                       "scattering; convention: fabric frame z=normal x=warp, BSDF)";
  auto table = mc->ToTable(meta);
  BrdfMetadata ameta = meta;
  ameta.model_version = std::string(kModelVersion) + " (averaging of warp and weft thread BRDFs at the thread top)";
  auto avg = fabric::AverageFabricBrdf(optics[0].table, optics[1].table, *grid, ameta);
  if (!table.ok() || !avg.ok()) {
    std::cerr << "weft run: " << (table.ok() ? avg.status() : table.status()).ToString() << "\n";
    return kExitFailed;
  }

  // Outputs.
  const std::filesystem::path out = args.Get("out");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::cerr << "weft run: --out: cannot create " << out << ": " << ec.message() << "\n";
    return kExitIo;
  }
  for (auto [t, name] : {std::pair{&*table, "brdf.exr"}, std::pair{&*avg, "brdf-averaging.exr"}})
    if (Status s = WriteBrdfExr(*t, (out / name).string()); !s.ok()) {
      std::cerr << "weft run: " << s.ToString() << "\n";
      return kExitIo;
    }
  {
    std::ofstream js(out / "summary.json");
    js << SummaryJson(*mc, *avg, geometry->OpenAreaFraction(), thread_seconds, threads, cache.misses());
    if (!js) {
      std::cerr << "weft run: cannot write " << (out / "summary.json") << "\n";
      return kExitIo;
    }
  }
  if (Status s = WriteValidationPng(*table, *avg, *mc, optics[0].job.model.surface, (out / "validation.png").string());
      !s.ok()) {
    std::cerr << "weft run: validation.png: " << s.ToString() << "\n";
    return kExitIo;
  }
  {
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
    auto diffuse = mc->ToTable(meta, /*include_direct=*/false);
    if (!diffuse.ok()) {
      std::cerr << "weft run: " << diffuse.status().ToString() << "\n";
      return kExitFailed;
    }
    auto fig = plot::PolarLobeFigure(*diffuse, bands, po);
    Status s = fig.ok() ? plot::WriteFigurePng(*fig, (out / "polar.png").string()) : fig.status();
    if (!s.ok()) {
      std::cerr << "weft run: polar.png: " << s.ToString() << "\n";
      return kExitIo;
    }
  }
  std::printf("fabric: %llu rays in %.1f s on %d thread(s); thread jobs computed: %d (%.1f s); energy-weighted "
              "relative error of the fabric table, worst band: %.2f%%\n",
              static_cast<unsigned long long>(mc->counters.rays), mc->seconds, threads, cache.misses(),
              thread_seconds.empty() ? 0.0 : thread_seconds[0],
              100 * table->metadata().error_estimates.at("energy_weighted_rel_error_worst_band"));
  std::printf("wrote %s, %s, %s, %s, %s\n", (out / "brdf.exr").c_str(), (out / "brdf-averaging.exr").c_str(),
              (out / "summary.json").c_str(), (out / "validation.png").c_str(), (out / "polar.png").c_str());
  return kExitOk;
}

}  // namespace weft::cli
