// `weft run SPEC.json --out DIR [--threads N] [--photons N]`: runs a thread job in-process
// (issue 3, "Results people can use") and writes
//   DIR/brdf.exr        the thread BRDF table (core/io/exr_brdf.h; docs/format.md, docs/thread.md)
//   DIR/summary.json    reflected / transmitted / absorbed fractions per inclination and band
//   DIR/validation.png  radiance factor / pi in the plane perpendicular to the axis, ours beside
//                       the classical model (Lambertian volume part + Cook-Torrance)
// Progress goes to stderr: one updating line on a terminal, plain lines otherwise.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <google/protobuf/util/json_util.h>

#include "client/cli/command.h"
#include "client/cli/run_fabric.h"
#include "core/accuracy/thread_eta.h"
#include "core/base/math.h"
#include "core/io/brdf_figures.h"
#include "core/io/exr_brdf.h"
#include "core/io/thread_summary.h"
#include "core/optics/cook_torrance.h"
#include "core/thread/thread_job.h"
#include "proto/convert/fabric_convert.h"
#include "proto/convert/job_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "run";
constexpr const char* kModelVersion = "weft 0.1.0 thread-engine 6";


std::string SummaryJson(const thread::ThreadJob& job, const thread::ThreadResult& r, int threads) {
  const char* stopped_by = r.stopped_by_target ? "target_error" : r.stopped_by_time ? "time_budget" : "photons";
  return ThreadSummaryJson(job, r, {},
                           {{"threads", std::to_string(threads)},
                            {"seconds", JsonNumberOrNull(r.seconds)},
                            {"stopped_by", std::string("\"") + stopped_by + "\""}});
}

size_t NearestBand(const std::vector<double>& wl, double target) {
  size_t best = 0;
  for (size_t i = 0; i < wl.size(); ++i)
    if (std::abs(wl[i] - target) < std::abs(wl[best] - target)) best = i;
  return best;
}

// The source's validation figure for a thread: plane through the normal perpendicular to the axis
// (phi_i = 90 deg in the thread frame), f_BRDF = f_beam / cos theta_i = radiance factor / pi.
Status WriteValidationPng(const thread::ThreadJob& job, const TabulatedBrdf& total, const TabulatedBrdf& volume,
                          const std::string& path) {
  const double phi_i = 0.5 * kPi;
  const CookTorranceLobe lobe(MicrofacetDistribution(job.model.surface.model, job.model.surface.roughness,
                                                     job.model.surface.roughness),
                              job.model.surface.index);
  const auto& wl = total.metadata().wavelengths_nm;
  std::vector<size_t> bands;
  for (double t : {450.0, 550.0, 650.0}) {
    const size_t b = NearestBand(wl, t);
    if (bands.empty() || bands.back() != b) bands.push_back(b);
  }
  std::vector<plot::PlaneModel> models;
  for (size_t b : bands) {
    plot::PlaneModel m;
    m.label = "Weft " + std::to_string(static_cast<int>(std::round(wl[b]))) + " nm";
    m.f = [&total, b, phi_i](double ti, double to) {
      return total.EvalInPlane(ti, phi_i, to, b) / std::max(std::cos(ti), 1e-3);
    };
    models.push_back(m);
  }
  const bool surface = job.effects.surface;
  for (size_t b : bands) {
    plot::PlaneModel m;
    m.label = "classical " + std::to_string(static_cast<int>(std::round(wl[b]))) + " nm";
    m.style = plot::LineStyle::kDashed;
    m.f = [&volume, &lobe, b, phi_i, surface](double ti, double to) {
      // Lambertian volume part with the same volume albedo: rho_vol(theta_i) / pi, from the cell
      // holding wi (cell average of f_beam over the cell's mean cosine).
      const BrdfGrid& g = volume.grid();
      const int t = g.theta_in.Find(ti), p = g.phi_in.Find(phi_i);
      double rho = 0;
      if (t >= 0 && p >= 0) {
        const double c0 = std::cos(g.theta_in.edges()[t]), c1 = std::cos(g.theta_in.edges()[t + 1]);
        rho = volume.Hemispherical(t, p, b).reflectance / (0.5 * (c0 + c1));
      }
      const Vec3 wi(std::sin(ti) * std::cos(phi_i), std::sin(ti) * std::sin(phi_i), std::cos(ti));
      const double po = to < 0 ? phi_i : phi_i + kPi;
      const Vec3 wo(std::sin(std::abs(to)) * std::cos(po), std::sin(std::abs(to)) * std::sin(po), std::cos(to));
      return rho * kInvPi + (surface ? lobe.Eval(wo, wi) : 0.0);
    };
    models.push_back(m);
  }
  plot::IncidencePlaneOptions o;
  o.title = "Thread BRDF in the plane perpendicular to the axis: radiance factor / pi";
  o.theta_o_min_deg = -85;
  o.theta_o_max_deg = 85;
  auto fig = plot::IncidencePlaneFigure(o, models);
  if (!fig.ok()) return fig.status();
  // One colour per band (blue, green, red), solid for ours, dashed for the classical model.
  const plot::Rgb colours[3] = {{0, 90, 200}, {0, 150, 60}, {210, 30, 30}};
  for (auto& panel : fig->panels) {
    for (size_t i = 0; i < panel.series.size(); ++i) {
      panel.series[i].auto_color = false;
      panel.series[i].color = colours[(i % bands.size()) % 3];
    }
  }
  return plot::WriteFigurePng(*fig, path);
}

class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool tty) : tty_(tty) {}
  void operator()(const thread::ThreadProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (!tty_ && now - last_ < std::chrono::seconds(5) && p.photons_done < p.photons_budget) return;
    last_ = now;
    char line[200];
    std::snprintf(line, sizeof line, "photons %llu/%llu (%.0f%%)  error %.2f%%  elapsed %.1f s  ETA %.1f s",
                  static_cast<unsigned long long>(p.photons_done), static_cast<unsigned long long>(p.photons_budget),
                  p.photons_budget ? 100.0 * p.photons_done / p.photons_budget : 0.0, 100 * p.error, p.elapsed_s,
                  p.eta_s);
    if (tty_) std::cerr << "\r" << line << "   " << std::flush;
    else std::cerr << line << "\n";
    printed_ = true;
  }
  void Finish() {
    if (tty_ && printed_) std::cerr << "\n";
  }

 private:
  bool tty_;
  bool printed_ = false;
  std::chrono::steady_clock::time_point last_{};
};

int RunJob(const Args& args) {
  if (args.positional.size() != 1) return BadInput(kName, "exactly one job file is required: weft run SPEC.json --out DIR");
  if (args.Get("out").empty()) return BadInput(kName, "--out: an output directory is required");
  const std::string spec_path = args.positional[0];
  std::ifstream in(spec_path);
  if (!in) return BadInput(kName, spec_path + ": cannot read the job file");
  std::stringstream buf;
  buf << in.rdbuf();
  // A thread job, or a fabric job (a bare FabricJobSpec with a top-level "geometry", or a JobSpec
  // with "fabric"): client/cli/run_fabric.cpp.
  auto spec = convert::ParseAnyJobSpecJson(buf.str());
  if (!spec.ok()) return BadInput(kName, spec_path + ": " + spec.status().message());
  if (spec->has_fabric()) {
    if (Status s = convert::ValidateFabricJobSpecFields(*spec); !s.ok()) return BadInput(kName, spec_path + ": " + s.message());
    return RunFabricJob(args, spec->fabric(), spec_path);
  }
  if (args.Has("photons")) {
    const auto n = args.GetInt("photons");
    if (!n) return kExitBadInput;
    if (*n < 16) return BadInput(kName, "--photons: must be >= 16, got " + args.Get("photons"));
    spec->mutable_accuracy()->set_photons(static_cast<uint64_t>(*n));
  }
  auto converted = convert::ThreadJobFromProto(*spec);
  if (!converted.ok()) return BadInput(kName, converted.status().message());
  thread::ThreadJob& job = converted->job;
  int threads = 1, threads_exit = 0;
  if (!ThreadsFlag(args, kName, &threads, &threads_exit)) return threads_exit;
  job.threads = threads;
  ProgressPrinter printer(isatty(2));
  job.progress = [&printer, acc = job.accuracy](const thread::ThreadProgress& p) {
    thread::ThreadProgress q = p;
    q.eta_s = accuracy::ThreadJobEta(p, acc);  // core/accuracy's model (docs/accuracy.md)
    printer(q);
  };

  std::cerr << "weft run: " << job.model.ToString() << ", " << job.grid.incident_bins() << " x "
            << job.grid.outgoing_bins() << " cells, estimator " << thread::EstimatorName(job.estimator) << ", "
            << threads << " thread(s)\n";
  auto result = thread::RunThreadJob(job);
  printer.Finish();
  if (!result.ok()) {
    std::cerr << "weft run: " << result.status().ToString() << "\n";
    return result.status().code() == StatusCode::kCancelled ? kExitCancelled : kExitFailed;
  }

  // Outputs.
  const std::filesystem::path out = args.Get("out");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::cerr << "weft run: --out: cannot create " << out << ": " << ec.message() << "\n";
    return kExitIo;
  }
  BrdfMetadata meta;
  google::protobuf::util::JsonPrintOptions jopt;
  jopt.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(*spec, &meta.job_spec_json, jopt);
  meta.model_version = std::string(kModelVersion) + " (estimator " + thread::EstimatorName(job.estimator) +
                       ", forced_exits " + std::to_string(job.forced_exits) +
                       "; convention: beam-normalised, thread frame x=tangent z=normal)";
  auto table = result->ToTable(meta);
  if (!table.ok()) {
    std::cerr << "weft run: " << table.status().ToString() << "\n";
    return kExitFailed;
  }
  if (Status s = WriteBrdfExr(*table, (out / "brdf.exr").string()); !s.ok()) {
    std::cerr << "weft run: " << s.ToString() << "\n";
    return kExitIo;
  }
  {
    std::ofstream js(out / "summary.json");
    js << SummaryJson(job, *result, threads);
    if (!js) {
      std::cerr << "weft run: cannot write " << (out / "summary.json") << "\n";
      return kExitIo;
    }
  }
  // Volume-only table for the classical model's albedo.
  thread::ThreadResult vol = *result;
  std::fill(vol.surface.begin(), vol.surface.end(), 0.0);
  auto vtable = vol.ToTable(meta);
  if (vtable.ok()) {
    if (Status s = WriteValidationPng(job, *table, *vtable, (out / "validation.png").string()); !s.ok()) {
      std::cerr << "weft run: validation.png: " << s.ToString() << "\n";
      return kExitIo;
    }
  }
  std::printf("photons %llu in %.1f s on %d thread(s); energy-weighted relative error: volume %.2f%%, total %.2f%%\n",
              static_cast<unsigned long long>(result->photons_launched), result->seconds, threads,
              100 * result->volume_error, 100 * result->total_error);
  std::printf("wrote %s, %s, %s\n", (out / "brdf.exr").c_str(), (out / "summary.json").c_str(),
              (out / "validation.png").c_str());
  return kExitOk;
}

Command MakeRunCommand() {
  Command c;
  c.name = kName;
  c.summary = "run a thread or fabric job in-process: BRDF table (EXR), summary.json, figures";
  c.usage = "weft run SPEC.json --out DIR [--threads N] [--photons N] [--rays N]";
  c.flags = {{"out", true, "output directory (created if missing)", ""},
             {"threads", true, "worker threads (results do not depend on it)", "all cores"},
             {"photons", true, "photon budget, overrides accuracy.photons of the spec", ""},
             {"rays", true, "fabric jobs: rays per incident cell, overrides rays_per_cell", ""},
             {"photons-per-task", true,
              "fabric jobs: task size of the thread jobs, as weftd's flag (equal values: equal bytes)", "262144"}};
  c.run = RunJob;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeRunCommand);

}  // namespace weft::cli
