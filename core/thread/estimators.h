// Internal to core/thread: the two volume estimators and the round runner they share.
// Determinism: work is split into rounds; a round runs `tasks` (task, round) batches, each with its
// own Rng(seed, task_offset + task, round), on any number of workers, and merges their outputs in task
// order. Results are therefore bit-identical for any worker count.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "core/thread/thread_job.h"

namespace weft::thread::internal {

struct VolumeRun {
  std::vector<double> value, se;      // TabulatedBrdf layout, this run's bands
  std::vector<FractionRow> fractions; // [alpha_bin * bands + band]
  std::vector<double> cross, cross_se; // kBeam: [(alpha_i bin * n + alpha_o bin) * bands + band]
  TraceCounters counters;
  // kBeam: (photon, cell) records added to each table cell (canonical cells when folding; the
  // counter that proves which cells a job tallies, issue 7). Empty for kVsf.
  std::vector<uint64_t> cell_tallies;
  uint64_t photons = 0;
  double error = 0;
  bool stopped_by_target = false, stopped_by_time = false, cancelled = false;
};

// Progress/stop bookkeeping shared by the estimators (and by the bands of kIndependent).
struct RunClock {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  uint64_t photons_before = 0;  // photons of earlier parts (kIndependent: earlier bands)
  uint64_t photons_total = 0;   // budget of the whole job
  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
};

// Decides after a round whether to stop; reports progress. Returns true to stop.
bool AfterRound(const ThreadJob& job, RunClock& clock, uint64_t done, uint64_t budget, double error,
                VolumeRun* run);

template <class Work, class Merge>
void RunRound(int threads, int tasks, uint64_t round, Work& work, Merge& merge) {
  using Batch = decltype(work(0, round));
  std::vector<Batch> out(static_cast<size_t>(tasks));
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (;;) {
      const int t = next.fetch_add(1);
      if (t >= tasks) break;
      out[static_cast<size_t>(t)] = work(t, round);
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads && i < tasks; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  for (auto& b : out) merge(std::move(b));
}

// `selected`: per incident bin, the bins to fill. `cells`: per table cell (ib * n_out + ob), the
// cells to tally and output (effects.pairs); empty: every cell of the selected incident bins.
// RunBeam: `resume` (optional) continues the round loop from a saved state; `on_round` (optional)
// gets the state after every round but the last (ThreadJob::beam_resume / on_beam_round).
StatusOr<VolumeRun> RunBeam(const ThreadJob& job, const ThreadModel& model,
                            const std::vector<uint8_t>& selected, const std::vector<uint8_t>& cells,
                            uint64_t task_offset, RunClock& clock, const BeamState* resume = nullptr,
                            const std::function<void(const BeamState&, bool)>* on_round = nullptr);
StatusOr<VolumeRun> RunVsf(const ThreadJob& job, const ThreadModel& model,
                           const std::vector<uint8_t>& selected, const std::vector<uint8_t>& cells,
                           uint64_t task_offset, RunClock& clock);

// Projected solid angle of an outgoing bin and solid angle of an incident bin.
double ProjectedSolidAngle(const BrdfGrid& g, size_t to, size_t po);
double IncidentSolidAngle(const BrdfGrid& g, size_t ti, size_t pi);
// Bin of a direction (theta axis + phi axis); -1 if outside.
int IncidentBin(const BrdfGrid& g, const Vec3& w);
int OutgoingBin(const BrdfGrid& g, const Vec3& w);

}  // namespace weft::thread::internal
