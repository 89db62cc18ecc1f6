// The fabric part of `weft run` (docs/fabric.md): the yarns' thread jobs (each distinct spec once,
// split into tasks exactly as weftd splits them), the fabric Monte Carlo over the Embree tile, the
// averaging model, and the outputs, all through core/fabric/fabric_job.h.
#include "client/cli/run_fabric.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "core/fabric/fabric_job.h"
#include "core/io/exr_brdf.h"
#include "core/io/json_text.h"
#include "proto/convert/job_convert.h"
#include "server/runner/fabric_runner.h"
#include "server/runner/job_runner.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "run";

}  // namespace

int RunFabricJob(const Args& args, weft::v1::FabricJobSpec spec, const std::string& spec_path) {
  int threads = 1, threads_exit = 0;
  if (!ThreadsFlag(args, kName, &threads, &threads_exit)) return threads_exit;
  if (args.Has("photons")) {
    const auto n = args.GetInt("photons");
    if (!n) return kExitBadInput;
    if (*n < 16) return BadInput(kName, "--photons: must be >= 16, got " + args.Get("photons"));
    spec.mutable_thread_accuracy()->set_photons(static_cast<uint64_t>(*n));
  }
  if (args.Has("rays")) {
    const auto n = args.GetInt("rays");
    if (!n) return kExitBadInput;
    if (*n < 16) return BadInput(kName, "--rays: must be >= 16, got " + args.Get("rays"));
    spec.set_rays_per_cell(static_cast<uint64_t>(*n));
  }
  server::RunnerOptions ro;
  if (args.Has("photons-per-task")) {
    const auto n = args.GetInt("photons-per-task");
    if (!n) return kExitBadInput;
    if (*n < 16) return BadInput(kName, "--photons-per-task: must be >= 16, got " + args.Get("photons-per-task"));
    ro.photons_per_task = static_cast<uint64_t>(*n);
  }
  // Everything validated (geometry, grids, both yarns' thread specs) before any long job runs.
  auto conv = convert::FabricJobFromProto(spec);
  if (!conv.ok()) return BadInput(kName, spec_path + ": " + conv.status().message());
  const fabric::FabricJob& job = conv->job;

  // Thread jobs, each distinct spec (cache key) once, as weftd runs them (tasks merged in order).
  const auto thread_runner = server::MakeThreadJobRunner(ro);
  std::map<std::string, std::shared_ptr<const fabric::YarnOptics>> by_key;
  std::shared_ptr<const fabric::YarnOptics> optics[2];
  std::vector<double> thread_seconds;
  const char* yarn_names[2] = {"warp", "weft"};
  for (int y = 0; y < 2; ++y) {
    auto prepared = thread_runner->Prepare(conv->yarn_thread_spec[y]);
    if (!prepared.ok()) return BadInput(kName, std::string(yarn_names[y]) + " thread: " + prepared.status().message());
    auto it = by_key.find((*prepared)->cache_key());
    if (it != by_key.end()) {
      optics[y] = it->second;
      continue;
    }
    std::cerr << "weft run: thread job for the " << yarn_names[y] << ": " << (*prepared)->photons_planned()
              << " photons in " << (*prepared)->task_count() << " task(s) on " << threads << " thread(s)\n";
    const auto t0 = std::chrono::steady_clock::now();
    auto outputs = server::RunJobInProcess(**prepared, threads);
    if (!outputs.ok()) {
      std::cerr << "weft run: " << outputs.status().ToString() << "\n";
      return kExitFailed;
    }
    auto input = server::ThreadInputFromOutputs(conv->yarn_thread_spec[y], *outputs);
    if (!input.ok()) {
      std::cerr << "weft run: " << input.status().ToString() << "\n";
      return kExitFailed;
    }
    input->computed = true;
    input->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    thread_seconds.push_back(input->seconds);
    auto built = fabric::BuildYarnOptics(std::move(input).value());
    if (!built.ok()) {
      std::cerr << "weft run: " << built.status().ToString() << "\n";
      return kExitFailed;
    }
    optics[y] = by_key[(*prepared)->cache_key()] = *built;
  }

  // The fabric Monte Carlo over every incident cell, and the outputs.
  std::cerr << "weft run: fabric " << job.geometry.weave().ends() << " x " << job.geometry.weave().picks()
            << " repeat, " << job.grid.incident_bins() << " x " << job.grid.outgoing_bins() << " cells, "
            << job.rays_per_cell << " rays per incident cell, " << threads << " thread(s)\n";
  auto mc = fabric::RunFabricCells(job, *optics[0], *optics[1], {}, threads);
  if (!mc.ok()) {
    std::cerr << "weft run: " << mc.status().ToString() << "\n";
    return mc.status().code() == StatusCode::kInvalidArgument ? kExitBadInput : kExitFailed;
  }
  const double fabric_seconds = mc->seconds;
  const uint64_t rays = mc->counters.rays;
  const int computed = static_cast<int>(thread_seconds.size());
  auto out = fabric::AssembleFabricOutputs(
      job, *optics[0], *optics[1], std::move(mc).value(), {},
      {{"threads", std::to_string(threads)},
       {"seconds", "{\"fabric\": " + json_text::Number(fabric_seconds) + ", \"thread_jobs\": " +
                       json_text::DoubleArray(thread_seconds) + "}"},
       {"thread_jobs_computed", std::to_string(computed)}});
  if (!out.ok()) {
    std::cerr << "weft run: " << out.status().ToString() << "\n";
    return kExitFailed;
  }

  const std::filesystem::path dir = args.Get("out");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::cerr << "weft run: --out: cannot create " << dir << ": " << ec.message() << "\n";
    return kExitIo;
  }
  for (auto [t, name] : {std::pair{&out->table, "brdf.exr"}, std::pair{&out->averaging, "brdf-averaging.exr"}})
    if (Status s = WriteBrdfExr(*t, (dir / name).string()); !s.ok()) {
      std::cerr << "weft run: " << s.ToString() << "\n";
      return kExitIo;
    }
  {
    std::ofstream js(dir / "summary.json");
    js << out->summary;
    if (!js) {
      std::cerr << "weft run: cannot write " << (dir / "summary.json") << "\n";
      return kExitIo;
    }
  }
  auto figures = fabric::WriteFabricFigures(*out, *optics[0], dir.string());
  if (!figures.ok()) {
    std::cerr << "weft run: " << figures.status().ToString() << "\n";
    return kExitIo;
  }
  std::printf("fabric: %llu rays in %.1f s on %d thread(s); thread jobs computed: %d (%.1f s); energy-weighted "
              "relative error of the fabric table, worst band: %.2f%%\n",
              static_cast<unsigned long long>(rays), fabric_seconds, threads, computed,
              thread_seconds.empty() ? 0.0 : thread_seconds[0], 100 * out->worst_band_error);
  std::printf("wrote %s, %s, %s, %s, %s\n", (dir / "brdf.exr").c_str(), (dir / "brdf-averaging.exr").c_str(),
              (dir / "summary.json").c_str(), (*figures)[0].c_str(), (*figures)[1].c_str());
  return kExitOk;
}

}  // namespace weft::cli
