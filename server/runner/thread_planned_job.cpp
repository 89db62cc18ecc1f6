// The job the slice cache plans for a thread job (slice_cache.h): tasks trace only the runs of the
// plan (rectangles of incident cells x bands, each split into photon tasks), and Finalize merges
// every run's tasks, merges the continued slices with their cached tallies, and assembles the
// result from the new and the cached slices. The result has the volume table (values and errors)
// and the surface part; the reflected / transmitted fractions per inclination and the
// cross-section are not kept per slice and are left out (summary.json then has none).
//
// Task i of run r (in plan order) is run r's photon task j = i - (tasks of the runs before r):
// RunThreadJob of the base job restricted to the run's bands and to one direction per cell (the
// cell's centre), budget SplitPhotons(run photons), seed TaskSeed(seed, run.stream, j). So a
// continuation (stream = photons already cached) never reuses the cached part's streams.
#include <algorithm>
#include <limits>
#include <map>

#include "core/brdf/tabulated_brdf.h"
#include "core/thread/estimators.h"
#include "server/runner/thread_prepared_job.h"

namespace weft::server {
namespace {

class ThreadPlannedJob final : public PreparedJob {
 public:
  ThreadPlannedJob(std::shared_ptr<const ThreadPreparedJob> base, std::vector<SliceRun> runs,
                   std::map<std::pair<int32_t, int32_t>, CachedSlice> cached)
      : base_(std::move(base)), runs_(std::move(runs)), cached_(std::move(cached)) {
    for (const SliceRun& r : runs_) {
      first_task_.push_back(tasks_);
      splits_.push_back(SplitPhotons(r.photons, base_->photons_per_task()));
      tasks_ += splits_.back().tasks;
      planned_ += r.photons;
    }
  }

  const std::string& cache_key() const override { return base_->cache_key(); }
  int32_t task_count() const override { return tasks_; }
  uint64_t photons_planned() const override { return planned_; }
  double CombinedError(const std::vector<double>& e) const override { return base_->CombinedError(e); }

  StatusOr<TaskOutcome> RunTask(int32_t index, const std::function<bool()>& should_stop,
                                const TaskProgressFn& progress) const override {
    if (index < 0 || index >= tasks_) return InvalidArgument("index", "no such task");
    const size_t r = RunOf(index);
    const SliceRun& run = runs_[r];
    const int32_t j = index - first_task_[r];
    const thread::ThreadJob& base = base_->job();
    thread::ThreadJob job = base;
    job.model.bands.clear();
    for (int32_t b : run.bands) job.model.bands.push_back(base.model.bands[static_cast<size_t>(b)]);
    job.effects.incident_directions.clear();
    const BrdfGrid& g = base.grid;
    for (int32_t c : run.cells) {
      const size_t ti = static_cast<size_t>(c) / g.phi_in.bins(), pi = static_cast<size_t>(c) % g.phi_in.bins();
      job.effects.incident_directions.push_back(
          DirectionFromAngles(0.5 * (g.theta_in.edges()[ti] + g.theta_in.edges()[ti + 1]),
                              0.5 * (g.phi_in.edges()[pi] + g.phi_in.edges()[pi + 1])));
    }
    job.accuracy.photons = splits_[r].Budget(j, run.photons);
    job.seed = TaskSeed(base.seed, run.stream, j);
    return base_->RunPart(std::move(job), should_stop, progress);
  }

  StatusOr<JobOutputs> Finalize(const std::vector<std::string>& tallies) const override {
    if (static_cast<int32_t>(tallies.size()) != tasks_)
      return Internal("Finalize: " + std::to_string(tallies.size()) + " tallies for " + std::to_string(tasks_) +
                      " tasks");
    const thread::ThreadJob& job = base_->job();
    const size_t K = job.model.bands.size();
    const size_t n_in = job.grid.incident_bins(), n_out = job.grid.outgoing_bins();
    thread::ThreadResult res;
    std::map<std::pair<int32_t, int32_t>, SliceTally> fresh;  // slices this job traced or continued
    int64_t continued = 0, computed = 0;
    uint64_t traced = 0;
    for (size_t r = 0; r < runs_.size(); ++r) {
      std::vector<ThreadTally> ts;
      for (int32_t i = first_task_[r]; i < first_task_[r] + splits_[r].tasks; ++i) {
        auto t = DecodeThreadTally(tallies[static_cast<size_t>(i)]);
        if (!t.ok()) return t.status();
        ts.push_back(std::move(t).value());
      }
      auto m = MergeThreadTallies(ts);
      if (!m.ok()) return m.status();
      const SliceRun& run = runs_[r];
      if (m->volume.size() != n_in * n_out * run.bands.size())
        return Internal("Finalize: run " + std::to_string(r) + " has a tally of another layout");
      traced += m->photons;
      res.counters.Add(m->counters);
      for (int32_t c : run.cells)
        for (size_t k = 0; k < run.bands.size(); ++k) {
          const std::pair<int32_t, int32_t> slot{c, run.bands[k]};
          SliceTally s = base_->SliceOf(*m, c, k, run.bands.size(), run.stream);
          auto old = cached_.find(slot);
          if (old != cached_.end()) {
            auto merged = MergeSliceTallies(old->second.tally, s);
            if (!merged.ok()) return merged.status();
            s = std::move(merged).value();
            ++continued;
          } else {
            ++computed;
          }
          fresh[slot] = std::move(s);
        }
    }
    // Assemble: every requested slot from a fresh slice or a cached one.
    res.grid = job.grid;
    for (const auto& b : job.model.bands) res.wavelengths_nm.push_back(b.wavelength_nm);
    res.incident_selected.assign(n_in, 0);
    res.volume.assign(n_in * n_out * K, 0.0);
    res.volume_se.assign(res.volume.size(), 0.0);
    res.alpha_bins = static_cast<int>(job.grid.theta_out.bins());
    uint64_t photons = std::numeric_limits<uint64_t>::max();
    for (int32_t c : base_->slice_cells()) {
      res.incident_selected[static_cast<size_t>(c)] = 1;
      for (size_t k = 0; k < K; ++k) {
        const std::pair<int32_t, int32_t> slot{c, static_cast<int32_t>(k)};
        const SliceTally* s = nullptr;
        if (auto f = fresh.find(slot); f != fresh.end()) s = &f->second;
        else if (auto h = cached_.find(slot); h != cached_.end()) s = &h->second.tally;
        if (s == nullptr || s->value.size() != n_out)
          return Internal("Finalize: no slice for " + ResultSlot{c, slot.second}.ToString());
        photons = std::min(photons, s->photons);
        for (size_t ob = 0; ob < n_out; ++ob) {
          const size_t i = (static_cast<size_t>(c) * n_out + ob) * K + k;
          res.volume[i] = s->value[ob];
          res.volume_se[i] = s->se[ob];
        }
      }
    }
    res.photons_launched = photons;
    res.surface.assign(n_in * n_out, 0.0);
    if (job.effects.surface) res.surface = thread::SurfaceTable(job.grid, job.model.surface, 2);
    for (size_t ib = 0; ib < n_in; ++ib)
      if (!res.incident_selected[ib])
        std::fill(res.surface.begin() + ib * n_out, res.surface.begin() + (ib + 1) * n_out, 0.0);
    res.volume_error = thread::EnergyWeightedError(job.grid, K, res.volume, res.volume_se, nullptr);
    res.total_error = thread::EnergyWeightedError(job.grid, K, res.volume, res.volume_se, &res.surface);
    const int64_t served = static_cast<int64_t>(base_->slice_cells().size() * K) - continued - computed;
    auto out = base_->Outputs(res, tasks_,
                              {{"slices_served", std::to_string(served)},
                               {"slices_continued", std::to_string(continued)},
                               {"slices_computed", std::to_string(computed)}});
    if (!out.ok()) return out;
    out->photons_traced = traced;
    for (auto& [slot, s] : fresh)
      out->slices.push_back(CacheSlice{base_->slice_keys()[static_cast<size_t>(slot.second)], slot.first,
                                       static_cast<int64_t>(s.photons), EncodeSliceTally(s)});
    return out;
  }

 private:
  size_t RunOf(int32_t index) const {
    size_t r = 0;
    while (r + 1 < first_task_.size() && first_task_[r + 1] <= index) ++r;
    return r;
  }

  std::shared_ptr<const ThreadPreparedJob> base_;
  std::vector<SliceRun> runs_;
  std::map<std::pair<int32_t, int32_t>, CachedSlice> cached_;  // by (cell, band)
  std::vector<int32_t> first_task_;
  std::vector<TaskSplit> splits_;
  int32_t tasks_ = 0;
  uint64_t planned_ = 0;
};

}  // namespace

StatusOr<std::shared_ptr<const PreparedJob>> ThreadPreparedJob::WithSlicePlan(const weft::v1::SlicePlan& plan,
                                                                              std::vector<CachedSlice> cached) const {
  if (!sliceable_) return FailedPrecondition("this job cannot use the slice cache");
  const size_t K = conv_.job.model.bands.size(), n_out = conv_.job.grid.outgoing_bins();
  auto requested = [&](int32_t c) { return std::binary_search(cells_.begin(), cells_.end(), c); };
  std::vector<SliceRun> runs;
  for (const auto& r : plan.runs()) {
    SliceRun run{{r.cells().begin(), r.cells().end()}, {r.bands().begin(), r.bands().end()}, r.photons(), r.stream()};
    if (run.cells.empty() || run.bands.empty() || run.photons == 0)
      return InvalidArgument("slice_plan.runs", "a run needs cells, bands and photons");
    for (int32_t c : run.cells)
      if (!requested(c)) return InvalidArgument("slice_plan.runs", "cell " + std::to_string(c) + " is not requested");
    for (int32_t b : run.bands)
      if (b < 0 || static_cast<size_t>(b) >= K)
        return InvalidArgument("slice_plan.runs", "band " + std::to_string(b) + " out of range");
    runs.push_back(std::move(run));
  }
  std::map<std::pair<int32_t, int32_t>, CachedSlice> by_slot;
  for (CachedSlice& c : cached) {
    if (!requested(c.cell) || c.band < 0 || static_cast<size_t>(c.band) >= K || c.tally.value.size() != n_out)
      return InvalidArgument("slice_plan.cached", "slice " + ResultSlot{c.cell, c.band}.ToString() +
                                                      " does not fit this job");
    const std::pair<int32_t, int32_t> slot{c.cell, c.band};
    by_slot[slot] = std::move(c);
  }
  return std::shared_ptr<const PreparedJob>(
      std::make_shared<ThreadPlannedJob>(shared_from_this(), std::move(runs), std::move(by_slot)));
}

}  // namespace weft::server
