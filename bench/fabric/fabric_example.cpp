// Time and error of a fabric job's Monte Carlo (bench/README.md, "fabric"): runs the job's thread
// job once, then the fabric Monte Carlo in several estimator variants on the same thread table, and
// prints per variant the wall and CPU time of the Monte Carlo and the fabric table's
// energy-weighted relative error (worst band), with R, T of normal incidence.
//   fabric_example SPEC.json [--rays N] [--threads T]
// Variants: "transported" (every exit drawn from the whole thread, the model before the local
// part), "local" (the thread's surface reflection leaves at the hit), and local with exit
// splitting at 4 and 8 exits per scattering.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>

#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "core/scene/tile_scene.h"
#include "core/thread/thread_job.h"
#include "proto/convert/fabric_convert.h"
#include "proto/convert/thread_convert.h"

namespace {

using namespace weft;

// R + T per sampler inclination bin (the thread result's alpha_bins over [0, 90], mirrored to
// [0, 180]) and band: the thread engine's exact bookkeeping the sampler is rescaled to.
std::vector<double> AlbedoOf(const thread::ThreadResult& r) {
  const size_t K = r.bands();
  std::vector<double> a(2 * r.alpha_bins * K);
  for (int i = 0; i < 2 * r.alpha_bins; ++i) {
    const int f = i < r.alpha_bins ? i : 2 * r.alpha_bins - 1 - i;
    for (size_t k = 0; k < K; ++k) a[i * K + k] = r.fractions[f * K + k].reflected + r.fractions[f * K + k].transmitted;
  }
  return a;
}

int Fail(const std::string& what, const Status& s) {
  std::fprintf(stderr, "fabric_example: %s: %s\n", what.c_str(), s.ToString().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fabric_example SPEC.json [--rays N] [--threads T]\n");
    return 2;
  }
  uint64_t rays = 0;
  int threads = 2;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rays") rays = std::strtoull(argv[i + 1], nullptr, 10);
    if (a == "--threads") threads = std::atoi(argv[i + 1]);
  }
  std::ifstream in(argv[1]);
  std::stringstream text;
  text << in.rdbuf();
  auto spec = convert::ParseFabricJobSpecJson(text.str());
  if (!spec.ok()) return Fail("spec", spec.status());
  auto gspec = convert::FabricGeometryFromProto(spec->geometry());
  if (!gspec.ok()) return Fail("geometry", gspec.status());
  auto geo = convert::BuildFabricGeometry(*gspec);
  if (!geo.ok()) return Fail("geometry", geo.status());
  const double res = spec->has_output_grid() ? spec->output_grid().resolution_deg() : 10.0;
  auto grid = convert::FabricGridFromResolution(res, "output_grid.resolution_deg");
  if (!grid.ok()) return Fail("grid", grid.status());
  if (rays == 0) rays = spec->rays_per_cell() > 0 ? spec->rays_per_cell() : 20000;
  // The warp's thread job (the example's weft uses the same spec).
  auto jspec = convert::ThreadJobSpecForYarn(*spec, "warp");
  if (!jspec.ok()) return Fail("thread spec", jspec.status());
  auto conv = convert::ThreadJobFromProto(*jspec);
  if (!conv.ok()) return Fail("thread job", conv.status());
  thread::ThreadJob job = conv->job;
  job.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  auto result = thread::RunThreadJob(job);
  if (!result.ok()) return Fail("thread job", result.status());
  std::printf("thread job: %llu photons, %.1f s wall\n", static_cast<unsigned long long>(result->photons_launched),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  auto table = result->ToTable({});
  if (!table.ok()) return Fail("thread table", table.status());
  auto surface = fabric::ThreadSurfacePart(job, *table);
  if (!surface.ok()) return Fail("surface part", surface.status());
  fabric::ThreadSamplerOptions transported, local;
  transported.albedo = local.albedo = AlbedoOf(*result);
  local.local_part = &*surface;
  auto s_transported = fabric::ThreadSampler::Build(*table, transported);
  auto s_local = fabric::ThreadSampler::Build(*table, local);
  if (!s_transported.ok() || !s_local.ok()) return Fail("sampler", s_local.status());
  auto scene = TileScene::Build(*geo);
  if (!scene.ok()) return Fail("scene", scene.status());
  struct Variant { const char* name; const fabric::ThreadSampler* sampler; int splits; };
  const Variant variants[] = {{"transported, 1 exit", &*s_transported, 1}, {"local, 1 exit", &*s_local, 1},
                              {"local, 4 exits", &*s_local, 4}, {"local, 8 exits", &*s_local, 8}};
  std::printf("fabric: %zu x %zu cells, %zu bands, %llu rays per incident cell, %d threads\n", grid->incident_bins(),
              grid->outgoing_bins(), result->bands(), static_cast<unsigned long long>(rays), threads);
  for (const Variant& v : variants) {
    fabric::FabricMcOptions o;
    o.photons_per_cell = rays;
    o.threads = threads;
    o.seed = spec->has_seed() ? spec->seed() : 1;
    o.exit_splits = v.splits;
    const std::clock_t c0 = std::clock();
    auto mc = fabric::RunFabricMonteCarlo(*scene, *v.sampler, *v.sampler, *grid, result->wavelengths_nm, o);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (!mc.ok()) return Fail("fabric Monte Carlo", mc.status());
    auto t = mc->ToTable({});
    if (!t.ok()) return Fail("fabric table", t.status());
    const double err = t->metadata().error_estimates.at("energy_weighted_rel_error_worst_band");
    const auto& f = mc->fractions[std::min<size_t>(26, result->bands() - 1)];  // normal incidence (cell 0), 650 nm
    std::printf("%-22s MC %6.1f s wall %6.1f s CPU, error (worst band) %.3f, 650 nm at 0-10 deg: R %.4f +- %.4f, T %.4f"
                " +- %.4f; hits %llu\n",
                v.name, mc->seconds, cpu, err, f.reflected, f.reflected_se, f.transmitted, f.transmitted_se,
                static_cast<unsigned long long>(mc->counters.hits));
    std::fflush(stdout);
  }
  return 0;
}
