// accuracy_vs_time: what accuracy costs in time (issue 7; bench/README.md "accuracy vs time",
// docs/accuracy.md). Not a Google Benchmark and not a ctest test: a program that sweeps
//   * the thread example (examples/cotton-thread.json): photon budget x output grid resolution,
//   * the fabric example (examples/fabric-red-cotton.json): rays per incident cell x fabric grid
//     resolution (the thread table under it is computed once and shared by every point),
// on 1 and 2 threads, and for every point records the wall time and the error against a
// high-accuracy reference of the SAME grid (4x the largest point's budget, independent seed):
//   err_table = sqrt(max(0, D^2 - D_ref^2)), D^2 = sum p (f - f_ref)^2 / m / sum p m,
//               m = (f + f_ref) / 2, p = Omega_perp of the outgoing cell: the energy-weighted
//               relative error of docs/thread.md with |f - f_ref| for se (WeightedRelDiff below);
//               D_ref = the same sum with the reference's se (its noise, removed in quadrature);
//   err_R, err_T: the same for the hemispherical reflectance and transmittance (thread: per
//               inclination bin and band; fabric: per incident cell and band), p = 1;
//   noise_R, noise_T: what err_R, err_T are expected to be from the point's own reported standard
//               errors (the same sum with se_f^2 for (f - f_ref)^2). err ~ noise means the point
//               agrees with the reference within its noise; err >> noise at every budget would be
//               a bias. Both are dominated by the few entries with the most relative noise (the
//               thread's lowest inclination bin holds ~6 % of the photons at 30 degrees, 0.2 % at
//               10), so one point's err scatters by a factor ~2 around its noise.
// It fits error = C / sqrt(seconds) per (case, resolution, threads) and writes
//   OUT/accuracy_vs_time.csv, OUT/fits.csv, OUT/predictions.csv, OUT/accuracy_vs_time.png.
// Predictions: per thread resolution, a pilot (core/accuracy/pilot.h, 2 s, 2 threads) predicts
// photons and time for two target errors (the pilot's error / 1.5 and / 2.5); the job is then run
// with that target on 2 threads and the prediction compared.
//
// Defaults fit in ~15 minutes on 2 loaded cores: 3 bands (450, 550, 650 nm) instead of 33, and the
// budgets below; --scale multiplies every budget. The fits extrapolate to other errors.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/accuracy/cost_model.h"
#include "core/accuracy/pilot.h"
#include "core/base/math.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "core/io/png_plot.h"
#include "core/scene/tile_scene.h"
#include "core/thread/thread_job.h"
#include "proto/convert/fabric_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft {
namespace {

struct Options {
  std::string out = "runs/accuracy";
  double scale = 1;
  std::vector<double> resolutions = {10, 15, 30};
  std::vector<double> bands = {450, 550, 650};
  std::vector<int> threads = {1, 2};
  bool thread_case = true, fabric_case = true, predictions = true;
  std::string refit;  // CSV of an earlier run: only redo the fits and the plot
  bool sweep = true;  // false (--predictions-only): the thread predictions alone
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

[[noreturn]] void Die(const std::string& what) {
  std::cerr << "accuracy_vs_time: " << what << "\n";
  std::exit(1);
}

template <class T>
T Must(StatusOr<T> v, const std::string& what) {
  if (!v.ok()) Die(what + ": " + v.status().ToString());
  return std::move(v).value();
}

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double LoadAverage() {
  double l = 0;
  std::ifstream("/proc/loadavg") >> l;
  return l;
}

// Energy-weighted relative difference of f from a reference r, both estimates:
//   D^2 = sum p (f - r)^2 / m / sum p m,   m = (f + r) / 2,
// over the entries with m > 0 (p[entry / per_weight]: the projected solid angle). For r exact
// this is docs/thread.md's energy-weighted error with |f - r| in place of se (weights f p / sum f p,
// to first order); the mean m keeps cells that only one of the two runs reached bounded.
// With se_f, se_r given, the expected D^2 of two independent runs is the same sum with
// se_f^2 + se_r^2 in place of (f - r)^2; NoiseTerm(se_r) gives the se_r part, removed in
// quadrature, NoiseTerm(se_f) what is left for the point's own noise.
double WeightedRelDiff(const std::vector<double>& f, const std::vector<double>& r, const std::vector<double>& p,
                       size_t per_weight) {
  double num = 0, den = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    const double m = 0.5 * (f[i] + r[i]);
    if (!(m > 0)) continue;
    num += p[i / per_weight] * Sqr(f[i] - r[i]) / m;
    den += p[i / per_weight] * m;
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}
double NoiseTerm(const std::vector<double>& f, const std::vector<double>& r, const std::vector<double>& se,
                 const std::vector<double>& p, size_t per_weight) {
  double num = 0, den = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    const double m = 0.5 * (f[i] + r[i]);
    if (!(m > 0)) continue;
    num += p[i / per_weight] * Sqr(se[i]) / m;
    den += p[i / per_weight] * m;
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}
double NoiseRemoved(double diff, double ref_noise) {
  return std::sqrt(std::max(0.0, diff * diff - ref_noise * ref_noise));
}

// What a point of the sweep gives.
struct Quantities {
  std::vector<double> table, table_se;  // one entry per (cell, band)
  std::vector<double> weight;           // per cell (projected solid angle of the outgoing bin)
  size_t bands = 1;
  std::vector<double> R, R_se, T, T_se;  // hemispherical, per (incident bin, band)
  double self_error = 0;                 // the run's own error estimate
};

struct Row {
  std::string kase;
  double res = 0;
  int threads = 1;
  uint64_t budget = 0;  // photons (thread) or rays per incident cell (fabric)
  double seconds = 0, cpu_seconds = 0, self_error = 0, err_table = 0, err_R = 0, err_T = 0, ref_noise = 0;
  double noise_R = 0, noise_T = 0;  // err_R, err_T expected from the point's own standard errors
  int bands = 0;                     // spectral bands of the job
};

struct Errors {
  double table, R, T, ref_noise, noise_R, noise_T;
};
Errors Compare(const Quantities& q, const Quantities& ref) {
  Errors e;
  e.ref_noise = NoiseTerm(q.table, ref.table, ref.table_se, ref.weight, ref.bands);
  e.table = NoiseRemoved(WeightedRelDiff(q.table, ref.table, ref.weight, ref.bands), e.ref_noise);
  const std::vector<double> ones(ref.R.size(), 1.0);
  e.R = NoiseRemoved(WeightedRelDiff(q.R, ref.R, ones, 1), NoiseTerm(q.R, ref.R, ref.R_se, ones, 1));
  e.T = NoiseRemoved(WeightedRelDiff(q.T, ref.T, ones, 1), NoiseTerm(q.T, ref.T, ref.T_se, ones, 1));
  e.noise_R = NoiseTerm(q.R, ref.R, q.R_se, ones, 1);
  e.noise_T = NoiseTerm(q.T, ref.T, q.T_se, ones, 1);
  return e;
}

// ---- thread ----

thread::ThreadJob ThreadJobFor(const Options& o, double res) {
  auto spec = Must(convert::ParseJobSpecJson(ReadFile(std::string(WEFT_SOURCE_DIR) + "/examples/cotton-thread.json")),
                   "examples/cotton-thread.json");
  spec.mutable_output_grid()->set_resolution_deg(res);
  spec.mutable_spectral_grid()->clear_wavelengths_nm();
  for (double b : o.bands) spec.mutable_spectral_grid()->add_wavelengths_nm(b);
  return Must(convert::ThreadJobFromProto(spec), "thread job").job;
}

// The projected solid angle of every (incident, outgoing) cell, and R, T with their errors, of a
// thread result's FractionRows or a fabric result's FabricFractions (same field names).
template <class Fractions>
void FillWeightsAndFractions(const BrdfGrid& g, const std::vector<Fractions>& fractions, Quantities* q) {
  q->weight.resize(g.incident_bins() * g.outgoing_bins());
  for (size_t ib = 0; ib < g.incident_bins(); ++ib)
    for (size_t to = 0; to < g.theta_out.bins(); ++to)
      for (size_t po = 0; po < g.phi_out.bins(); ++po)
        q->weight[ib * g.outgoing_bins() + to * g.phi_out.bins() + po] = fabric::ProjectedSolidAngle(
            g.theta_out.edges()[to], g.theta_out.edges()[to + 1], g.phi_out.edges()[po + 1] - g.phi_out.edges()[po]);
  for (const auto& f : fractions) {
    q->R.push_back(f.reflected);
    q->R_se.push_back(f.reflected_se);
    q->T.push_back(f.transmitted);
    q->T_se.push_back(f.transmitted_se);
  }
}

Quantities ThreadQuantities(const thread::ThreadResult& r) {
  Quantities q;
  q.table = r.volume;
  q.table_se = r.volume_se;
  q.bands = r.bands();
  FillWeightsAndFractions(r.grid, r.fractions, &q);
  q.self_error = r.volume_error;
  return q;
}

struct Timed {
  thread::ThreadResult r;
  double wall, cpu;
};
Timed RunThread(thread::ThreadJob job, uint64_t photons, uint64_t seed, int threads, double target = 0) {
  job.accuracy.photons = photons;
  job.accuracy.target_error = target;
  job.seed = seed;
  job.threads = threads;
  const double c0 = CpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Must(thread::RunThreadJob(job), "RunThreadJob");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {std::move(r), wall, CpuSeconds() - c0};
}

// ---- fabric ----

struct FabricSetup {
  FabricGeometry geometry;
  std::unique_ptr<TileScene> scene;
  fabric::ThreadSampler sampler;
  std::vector<double> wavelengths;
  uint64_t seed = 1;
  double thread_seconds = 0, thread_error = 0;
};

FabricSetup MakeFabric(const Options& o) {
  auto spec = Must(convert::ParseFabricJobSpecJson(ReadFile(std::string(WEFT_SOURCE_DIR) +
                                                            "/examples/fabric-red-cotton.json")),
                   "examples/fabric-red-cotton.json");
  spec.mutable_spectral_grid()->clear_wavelengths_nm();
  for (double b : o.bands) spec.mutable_spectral_grid()->add_wavelengths_nm(b);
  FabricSetup s;
  auto gspec = Must(convert::FabricGeometryFromProto(spec.geometry(), "geometry"), "geometry");
  s.geometry = Must(convert::BuildFabricGeometry(gspec, "geometry"), "geometry");
  s.scene = std::make_unique<TileScene>(Must(TileScene::Build(s.geometry), "TileScene"));
  // Both yarns are the same thread (the example): one thread job serves warp and weft.
  auto tspec = Must(convert::ThreadJobSpecForYarn(spec, "warp"), "thread spec");
  thread::ThreadJob job = Must(convert::ThreadJobFromProto(tspec), "thread job").job;
  const uint64_t photons = static_cast<uint64_t>(100000 * o.scale);
  std::cerr << "fabric: thread table, " << photons << " photons, 2 threads\n";
  auto t = RunThread(job, photons, 1, 2);
  s.thread_seconds = t.wall;
  s.thread_error = t.r.volume_error;
  s.wavelengths = t.r.wavelengths_nm;
  BrdfMetadata meta;
  meta.model_version = "accuracy_vs_time";
  TabulatedBrdf table = Must(t.r.ToTable(meta), "thread table");
  // R + T per sampler inclination bin (2 alpha_bins over [0, 180], folded) and band, as weft run does.
  fabric::ThreadSamplerOptions so;
  const size_t K = t.r.bands();
  const int A = t.r.alpha_bins;
  for (int i = 0; i < 2 * A; ++i)
    for (size_t k = 0; k < K; ++k) {
      const auto& row = t.r.fractions[(i < A ? i : 2 * A - 1 - i) * K + k];
      so.albedo.push_back(row.reflected + row.transmitted);
    }
  s.sampler = Must(fabric::ThreadSampler::Build(table, so), "ThreadSampler");
  s.seed = spec.has_seed() ? spec.seed() : 1;
  return s;
}

Quantities FabricQuantities(const fabric::FabricMcResult& r) {
  Quantities q;
  q.table = r.value;
  q.table_se = r.se;
  q.bands = r.bands();
  FillWeightsAndFractions(r.grid, r.fractions, &q);
  double worst = 0;
  BrdfMetadata meta;
  auto t = r.ToTable(meta);
  if (t.ok())
    for (size_t k = 0; k < r.bands(); ++k) worst = std::max(worst, t->EnergyWeightedRelativeError(k));
  q.self_error = worst;
  return q;
}

struct FabricTimed {
  fabric::FabricMcResult r;
  double wall, cpu;
};
FabricTimed RunFabric(const FabricSetup& s, const BrdfGrid& grid, uint64_t rays, uint64_t seed, int threads) {
  fabric::FabricMcOptions mo;
  mo.photons_per_cell = rays;
  mo.seed = seed;
  mo.threads = threads;
  const double c0 = CpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Must(fabric::RunFabricMonteCarlo(*s.scene, s.sampler, s.sampler, grid, s.wavelengths, mo), "fabric MC");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {std::move(r), wall, CpuSeconds() - c0};
}

// ---- output ----

void WriteRows(const std::vector<Row>& rows, const std::string& path) {
  std::ofstream f(path);
  f << "case,resolution_deg,threads,budget,seconds,cpu_seconds,self_error,err_table,err_R,err_T,ref_noise,noise_R,"
       "noise_T,bands\n";
  for (const Row& r : rows) {
    char line[512];
    std::snprintf(line, sizeof line, "%s,%g,%d,%llu,%.4f,%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d\n", r.kase.c_str(),
                  r.res, r.threads, static_cast<unsigned long long>(r.budget), r.seconds, r.cpu_seconds, r.self_error,
                  r.err_table, r.err_R, r.err_T, r.ref_noise, r.noise_R, r.noise_T, r.bands);
    f << line;
  }
}

struct FitRow {
  std::string kase;
  double res;
  int threads;
  double c_time, exponent, s5, s1;  // wall time: error = c_time / sqrt(seconds)
  double c_cpu, cpu5, cpu1;         // the same against the process's CPU seconds
};

std::vector<FitRow> Fits(const std::vector<Row>& rows) {
  struct Group {
    std::vector<double> wall, cpu, err;
  };
  std::map<std::tuple<std::string, double, int>, Group> groups;
  for (const Row& r : rows) {
    auto& g = groups[{r.kase, r.res, r.threads}];
    g.wall.push_back(r.seconds);
    g.cpu.push_back(r.cpu_seconds);
    g.err.push_back(r.err_table);
  }
  std::vector<FitRow> out;
  for (const auto& [key, g] : groups) {
    auto c = accuracy::FitInverseSqrt(g.wall, g.err);
    auto cc = accuracy::FitInverseSqrt(g.cpu, g.err);
    auto p = accuracy::FitPowerLaw(g.wall, g.err);
    if (!c.ok() || !cc.ok()) continue;
    FitRow f{std::get<0>(key), std::get<1>(key), std::get<2>(key), *c, p.ok() ? p->exponent : NAN, 0, 0, *cc, 0, 0};
    f.s5 = Sqr(*c / 0.05);
    f.s1 = Sqr(*c / 0.01);
    f.cpu5 = Sqr(*cc / 0.05);
    f.cpu1 = Sqr(*cc / 0.01);
    out.push_back(f);
  }
  return out;
}

void WritePlot(const std::vector<Row>& rows, const std::vector<FitRow>& fits, const std::string& path) {
  plot::Figure fig;
  fig.width = 1600;
  fig.height = 1400;
  fig.cols = 2;
  fig.rows = 2;
  fig.title = "Energy-weighted error vs a reference of the same grid, against time";
  for (const bool cpu : {false, true}) {
    for (const char* kase : {"thread", "fabric"}) {
      plot::Panel p;
      // The panel's band counts, from its rows (one run may be refitted with another's).
      std::string bands;
      for (const Row& r : rows) {
        const std::string b = std::to_string(r.bands);
        if (r.kase == kase && (", " + bands + ", ").find(", " + b + ", ") == std::string::npos) {
          bands += (bands.empty() ? "" : ", ") + b;
        }
      }
      p.title = std::string(kase == std::string("thread") ? "thread (cotton example, " : "fabric (red cotton plain weave, ") +
                bands + " bands)";
      p.x.title = cpu ? "CPU time of the process (s)" : "wall time (s), shared machine";
      p.x.log = true;
      p.y.title = "relative error";
      p.y.log = true;
      int i = 0;
      for (const FitRow& f : fits) {
        if (f.kase != kase) continue;
        plot::Series s, line;
        s.label = std::to_string(static_cast<int>(f.res)) + "° " + std::to_string(f.threads) + " thr";
        s.marker = f.threads > 1 ? plot::Marker::kSquare : plot::Marker::kCircle;
        s.line = false;
        s.auto_color = line.auto_color = false;
        s.color = line.color = plot::PaletteColor(i);
        double lo = 1e300, hi = 0;
        for (const Row& r : rows)
          if (r.kase == kase && r.res == f.res && r.threads == f.threads && r.err_table > 0) {
            const double t = cpu ? r.cpu_seconds : r.seconds;
            s.x.push_back(t);
            s.y.push_back(r.err_table);
            lo = std::min(lo, t);
            hi = std::max(hi, t);
          }
        line.style = f.threads > 1 ? plot::LineStyle::kDashed : plot::LineStyle::kSolid;
        const double c = cpu ? f.c_cpu : f.c_time;
        for (double t : {lo / 2, hi * 2}) {
          line.x.push_back(t);
          line.y.push_back(c / std::sqrt(t));
        }
        p.series.push_back(s);
        p.series.push_back(line);
        ++i;
      }
      fig.panels.push_back(p);
    }
  }
  if (Status s = plot::WriteFigurePng(fig, path); !s.ok()) std::cerr << "plot: " << s.ToString() << "\n";
}

// Rows of an earlier run's CSV (--refit); a CSV without the noise_R, noise_T columns reads them as 0,
// one without the bands column as 3 bands (every run before the column was added used 3).
std::vector<Row> ReadRows(const std::string& path) {
  std::ifstream in(path);
  if (!in) Die(path + ": cannot read");
  std::vector<Row> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string f[14];
    for (auto& x : f) std::getline(ls, x, ',');
    Row r;
    r.kase = f[0];
    r.res = std::atof(f[1].c_str());
    r.threads = std::atoi(f[2].c_str());
    r.budget = std::strtoull(f[3].c_str(), nullptr, 10);
    r.seconds = std::atof(f[4].c_str());
    r.cpu_seconds = std::atof(f[5].c_str());
    r.self_error = std::atof(f[6].c_str());
    r.err_table = std::atof(f[7].c_str());
    r.err_R = std::atof(f[8].c_str());
    r.err_T = std::atof(f[9].c_str());
    r.ref_noise = std::atof(f[10].c_str());
    r.noise_R = std::atof(f[11].c_str());
    r.noise_T = std::atof(f[12].c_str());
    r.bands = f[13].empty() ? 3 : std::atoi(f[13].c_str());
    rows.push_back(r);
  }
  return rows;
}

std::vector<double> ParseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream in(s);
  std::string tok;
  while (std::getline(in, tok, ',')) v.push_back(std::atof(tok.c_str()));
  return v;
}

int Main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) Die(a + " needs a value");
      return argv[++i];
    };
    if (a == "--out") o.out = next();
    else if (a == "--scale") o.scale = std::atof(next().c_str());
    else if (a == "--resolutions") o.resolutions = ParseList(next());
    else if (a == "--bands") o.bands = ParseList(next());
    else if (a == "--threads") {
      o.threads.clear();
      for (double t : ParseList(next())) o.threads.push_back(static_cast<int>(t));
    } else if (a == "--only") {
      const std::string w = next();
      o.thread_case = w == "thread";
      o.fabric_case = w == "fabric";
    } else if (a == "--no-predictions") o.predictions = false;
    else if (a == "--refit") o.refit = next();
    else if (a == "--predictions-only") {
      o.sweep = false;
      o.fabric_case = false;
    }
    else {
      std::cerr << "usage: accuracy_vs_time [--out DIR] [--scale X] [--resolutions 10,15,30] [--bands 450,550,650]\n"
                   "                        [--threads 1,2] [--only thread|fabric]\n"
                   "                        [--no-predictions | --predictions-only]\n"
                   "       accuracy_vs_time --refit OUT/accuracy_vs_time.csv [--out DIR]\n";
      return 2;
    }
  }
  if (!(o.scale > 0)) Die("--scale must be > 0");
  std::filesystem::create_directories(o.out);
  std::vector<Row> rows;
  const auto start = std::chrono::steady_clock::now();
  if (!o.refit.empty()) {
    rows = ReadRows(o.refit);
    o.thread_case = o.fabric_case = false;
  }
  std::cerr << "accuracy_vs_time: load average " << LoadAverage() << " at start\n";

  // Photon budgets per point (thread) / rays per incident cell (fabric) at scale 1; the reference
  // gets 4x the largest point, with an independent seed.
  const std::vector<uint64_t> photon_points = {8192, 32768, 131072};
  const std::vector<uint64_t> ray_points = {250, 1000, 4000};
  std::ofstream pred_csv;
  if (o.thread_case) {
    if (o.predictions) {
      pred_csv.open(o.out + "/predictions.csv");
      pred_csv << "resolution_deg,threads,pilot_photons,pilot_seconds,C,fitted_exponent,seconds_per_photon,setup_s,"
                  "target,predicted_photons,predicted_photons_upper,actual_photons,predicted_seconds,"
                  "predicted_seconds_upper,actual_seconds,actual_error\n";
    }
    for (double res : o.resolutions) {
      const thread::ThreadJob job = ThreadJobFor(o, res);
      if (o.sweep) {  // the sweep against a reference (not with --predictions-only)
        const uint64_t ref_photons = static_cast<uint64_t>(4 * photon_points.back() * o.scale);
        std::cerr << "thread " << res << " deg: reference " << ref_photons << " photons\n";
        const Timed ref = RunThread(job, ref_photons, 987654321, 2);
        const Quantities qref = ThreadQuantities(ref.r);
        for (uint64_t n0 : photon_points) {
          const uint64_t n = static_cast<uint64_t>(n0 * o.scale);
          for (int th : o.threads) {
            const Timed t = RunThread(job, n, 1, th);
            const Errors e = Compare(ThreadQuantities(t.r), qref);
            rows.push_back({"thread", res, th, n, t.wall, t.cpu, t.r.volume_error, e.table, e.R, e.T, e.ref_noise,
                            e.noise_R, e.noise_T, static_cast<int>(o.bands.size())});
            std::fprintf(stderr,
                         "  %llu photons, %d thr: %.2f s (cpu %.2f), self %.4f, vs ref %.4f, R %.4f (noise %.4f), "
                         "T %.4f (noise %.4f)\n",
                         static_cast<unsigned long long>(n), th, t.wall, t.cpu, t.r.volume_error, e.table, e.R,
                         e.noise_R, e.T, e.noise_T);
          }
        }
      }
      if (o.predictions) {
        // Pilot on 2 threads, then the job with a target error on 2 threads.
        accuracy::PilotOptions po;
        po.threads = 2;
        po.seconds = 2 * o.scale;
        auto pilot = Must(accuracy::RunPilot(job, po), "pilot");
        // The target runs use the pilot's batch size, so that they stop within a few thousand
        // photons of the target (a default round is 16 x 2048 photons).
        thread::ThreadJob tjob = job;
        tjob.photons_per_batch = accuracy::kPilotPhotonsPerBatch;
        for (double f : {1.5, 2.5}) {
          const double target = pilot.error / f;
          const accuracy::Prediction pr = accuracy::Predict(pilot.model, target, 2);
          const Timed t = RunThread(tjob, 1ull << 40, 1, 2, target);
          char line[512];
          std::snprintf(line, sizeof line,
                        "%g,2,%llu,%.3f,%.6g,%.4f,%.6g,%.4f,%.6f,%.0f,%.0f,%llu,%.3f,%.3f,%.3f,%.6f\n", res,
                        static_cast<unsigned long long>(pilot.photons), pilot.seconds, pilot.model.error_constant,
                        pilot.model.fitted_exponent, pilot.model.seconds_per_photon, pilot.model.setup_s, target,
                        pr.photons, pr.photons_upper, static_cast<unsigned long long>(t.r.photons_launched),
                        pr.seconds, pr.seconds_upper, t.wall, t.r.volume_error);
          pred_csv << line << std::flush;
          std::fprintf(stderr,
                       "  target %.4f: predicted %.0f (upper %.0f) photons %.2f s, actual %llu photons %.2f s\n", target,
                       pr.photons, pr.photons_upper, pr.seconds,
                       static_cast<unsigned long long>(t.r.photons_launched), t.wall);
        }
      }
      WriteRows(rows, o.out + "/accuracy_vs_time.csv");
    }
  }
  if (o.fabric_case) {
    const FabricSetup fs = MakeFabric(o);
    std::fprintf(stderr, "fabric: thread table %.1f s, volume error %.4f\n", fs.thread_seconds, fs.thread_error);
    for (double res : o.resolutions) {
      const BrdfGrid grid = Must(convert::FabricGridFromResolution(res, "resolution"), "fabric grid");
      // Rays per incident cell scale with the cell's size, (res / 10)^2, so that every resolution
      // traces the same total number of rays per point.
      const double cell_factor = Sqr(10.0 / res);
      const uint64_t ref_rays = static_cast<uint64_t>(4 * ray_points.back() * o.scale / cell_factor);
      std::cerr << "fabric " << res << " deg: reference " << ref_rays << " rays per incident cell\n";
      const FabricTimed ref = RunFabric(fs, grid, ref_rays, 987654321, 2);
      const Quantities qref = FabricQuantities(ref.r);
      for (uint64_t n0 : ray_points) {
        const uint64_t n = std::max<uint64_t>(16, static_cast<uint64_t>(n0 * o.scale / cell_factor));
        for (int th : o.threads) {
          const FabricTimed t = RunFabric(fs, grid, n, fs.seed, th);
          const Quantities q = FabricQuantities(t.r);
          const Errors e = Compare(q, qref);
          rows.push_back({"fabric", res, th, n, t.wall, t.cpu, q.self_error, e.table, e.R, e.T, e.ref_noise, e.noise_R,
                          e.noise_T, static_cast<int>(o.bands.size())});
          std::fprintf(stderr,
                       "  %llu rays/cell, %d thr: %.2f s (cpu %.2f), self %.4f, vs ref %.4f, R %.4f (noise %.4f), "
                       "T %.4f (noise %.4f)\n",
                       static_cast<unsigned long long>(n), th, t.wall, t.cpu, q.self_error, e.table, e.R, e.noise_R,
                       e.T, e.noise_T);
        }
      }
      WriteRows(rows, o.out + "/accuracy_vs_time.csv");
    }
  }
  if (!o.sweep) return 0;
  if (o.refit.empty()) WriteRows(rows, o.out + "/accuracy_vs_time.csv");
  const std::vector<FitRow> fits = Fits(rows);
  {
    std::ofstream f(o.out + "/fits.csv");
    f << "case,resolution_deg,threads,C_seconds,fitted_exponent,seconds_at_5pct,seconds_at_1pct,C_cpu_seconds,"
         "cpu_seconds_at_5pct,cpu_seconds_at_1pct\n";
    for (const FitRow& r : fits) {
      char line[256];
      std::snprintf(line, sizeof line, "%s,%g,%d,%.6g,%.4f,%.4g,%.4g,%.6g,%.4g,%.4g\n", r.kase.c_str(), r.res,
                    r.threads, r.c_time, r.exponent, r.s5, r.s1, r.c_cpu, r.cpu5, r.cpu1);
      f << line;
      std::printf("%-6s %4g deg %d thr: error = %.4f / sqrt(wall s) (log-log slope %.3f): 5 %% %.4g s, 1 %% %.4g s;"
                  " = %.4f / sqrt(CPU s): 5 %% %.4g CPU s, 1 %% %.4g CPU s\n",
                  r.kase.c_str(), r.res, r.threads, r.c_time, r.exponent, r.s5, r.s1, r.c_cpu, r.cpu5, r.cpu1);
    }
  }
  if (!o.refit.empty()) WriteRows(rows, o.out + "/accuracy_vs_time.csv");  // normalised (every column)
  WritePlot(rows, fits, o.out + "/accuracy_vs_time.png");
  std::printf("wrote %s/{accuracy_vs_time.csv,fits.csv,predictions.csv,accuracy_vs_time.png} in %.0f s; "
              "load average %.2f\n",
              o.out.c_str(), std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
              LoadAverage());
  return 0;
}

}  // namespace
}  // namespace weft

int main(int argc, char** argv) { return weft::Main(argc, argv); }
