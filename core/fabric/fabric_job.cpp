// Fabric jobs: yarn optics from thread results, the fabric Monte Carlo over cell subsets, merging.
// Outputs (tables, summary, figures): fabric_outputs.cpp.
#include "core/fabric/fabric_job.h"

#include <algorithm>

namespace weft::fabric {

std::vector<double> ThreadAlbedo(const std::vector<double>& rt, int alpha_bins, size_t K, size_t theta_in_bins) {
  if (alpha_bins <= 0 || rt.size() != static_cast<size_t>(alpha_bins) * K ||
      2 * static_cast<size_t>(alpha_bins) != theta_in_bins)
    return {};
  std::vector<double> a(2 * static_cast<size_t>(alpha_bins) * K);
  for (int i = 0; i < 2 * alpha_bins; ++i) {
    const int f = i < alpha_bins ? i : 2 * alpha_bins - 1 - i;
    for (size_t k = 0; k < K; ++k) a[i * K + k] = rt[f * K + k];
  }
  return a;
}

std::vector<double> ThreadAlbedo(const thread::ThreadResult& r) {
  const size_t K = r.bands();
  if (r.fractions.size() != static_cast<size_t>(std::max(0, r.alpha_bins)) * K) return {};
  std::vector<double> rt(r.fractions.size());
  for (size_t i = 0; i < rt.size(); ++i) rt[i] = r.fractions[i].reflected + r.fractions[i].transmitted;
  return ThreadAlbedo(rt, r.alpha_bins, K, r.grid.theta_in.bins());
}

StatusOr<std::shared_ptr<const YarnOptics>> BuildYarnOptics(ThreadInput input) {
  ThreadSamplerOptions so;
  so.albedo = input.albedo;
  // The thread's surface reflection leaves where the light entered (entry-conditioned model,
  // docs/fabric.md): recomputed from the job as the thread engine tabulates it.
  auto local = ThreadSurfacePart(input.job, input.table);
  if (!local.ok()) return local.status();
  so.local_part = &*local;
  auto sampler = ThreadSampler::Build(input.table, so);
  if (!sampler.ok()) return sampler.status();
  auto y = std::make_shared<YarnOptics>();
  y->input = std::move(input);
  y->sampler = std::move(sampler).value();
  return std::shared_ptr<const YarnOptics>(std::move(y));
}

StatusOr<FabricMcResult> RunFabricCells(const FabricJob& job, const YarnOptics& warp, const YarnOptics& weft,
                                        const std::vector<int>& cells, int threads, const std::atomic<bool>* cancel) {
  if (warp.input.table.bands() != weft.input.table.bands() ||
      warp.input.table.metadata().wavelengths_nm != weft.input.table.metadata().wavelengths_nm)
    return InvalidArgument("threads", "the warp and weft thread results have different bands");
  auto scene = TileScene::Build(job.geometry);
  if (!scene.ok()) return scene.status();
  FabricMcOptions mo;
  mo.photons_per_cell = job.rays_per_cell;
  mo.threads = std::max(1, threads);
  mo.seed = job.seed;
  mo.max_bounces = job.max_bounces;
  mo.incident_cells = cells;
  mo.cancel = cancel;
  return RunFabricMonteCarlo(*scene, warp.sampler, weft.sampler, job.grid, warp.input.table.metadata().wavelengths_nm,
                             mo);
}

FabricMcResult EmptyFabricResult(const FabricJob& job, const std::vector<double>& wl) {
  FabricMcResult r;
  r.grid = job.grid;
  r.wavelengths_nm = wl;
  r.rays_per_cell = job.rays_per_cell;
  const size_t n_in = job.grid.incident_bins(), n_out = job.grid.outgoing_bins(), K = wl.size();
  r.value.assign(n_in * n_out * K, 0.0);
  r.se.assign(n_in * n_out * K, 0.0);
  r.direct_value.assign(n_in * n_out * K, 0.0);
  r.direct_fraction.assign(n_in, 0.0);
  r.fractions.assign(n_in * K, {});
  r.incident_filled.assign(n_in, 0);
  return r;
}

Status AddFabricCells(const FabricMcResult& p, FabricMcResult* t) {
  if (!(p.grid == t->grid) || p.wavelengths_nm != t->wavelengths_nm || p.rays_per_cell != t->rays_per_cell ||
      p.value.size() != t->value.size() || p.incident_filled.size() != t->incident_filled.size())
    return InvalidArgument("part", "a fabric result of another grid, band set or ray count");
  const size_t n_out = p.grid.outgoing_bins(), K = p.bands(), row = n_out * K;
  for (size_t c = 0; c < p.incident_filled.size(); ++c) {
    if (!p.incident_filled[c]) continue;
    if (t->incident_filled[c]) return InvalidArgument("part", "incident cell " + std::to_string(c) + " filled twice");
    t->incident_filled[c] = 1;
    std::copy_n(p.value.begin() + c * row, row, t->value.begin() + c * row);
    std::copy_n(p.se.begin() + c * row, row, t->se.begin() + c * row);
    std::copy_n(p.direct_value.begin() + c * row, row, t->direct_value.begin() + c * row);
    t->direct_fraction[c] = p.direct_fraction[c];
    std::copy_n(p.fractions.begin() + c * K, K, t->fractions.begin() + c * K);
  }
  FabricMcCounters& a = t->counters;
  const FabricMcCounters& b = p.counters;
  a.rays += b.rays; a.hits += b.hits; a.escaped_top += b.escaped_top; a.escaped_bottom += b.escaped_bottom;
  a.absorbed += b.absorbed; a.roulette_kills += b.roulette_kills; a.lost_bounce_limit += b.lost_bounce_limit;
  a.lost_wrap_limit += b.lost_wrap_limit; a.inside_hits += b.inside_hits;
  a.max_bounces = std::max(a.max_bounces, b.max_bounces);
  t->seconds += p.seconds;
  return Status::Ok();
}

std::vector<std::vector<int>> SplitIncidentCells(const FabricJob& job, uint64_t rays_per_task) {
  const int n = static_cast<int>(job.grid.incident_bins());
  const uint64_t per = std::max<uint64_t>(1, rays_per_task / std::max<uint64_t>(1, job.rays_per_cell));
  const int cells_per_task = static_cast<int>(std::min<uint64_t>(per, static_cast<uint64_t>(std::max(1, n))));
  std::vector<std::vector<int>> tasks;
  for (int c = 0; c < n; c += cells_per_task) {
    tasks.emplace_back();
    for (int i = c; i < std::min(n, c + cells_per_task); ++i) tasks.back().push_back(i);
  }
  return tasks;
}

}  // namespace weft::fabric
