// Internal to core/thread: the two volume estimators and the round runner they share.
// Determinism: work is split into rounds; a round runs `tasks` (task, round) batches, each with its
// own Rng(seed, task_offset + task, round), on any number of workers, and merges their outputs in task
// order. Results are therefore bit-identical for any worker count.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cmath>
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

// Runs the round's tasks on min(threads, tasks) workers: work(task, round, worker) with worker in
// [0, Workers(threads, tasks)), worker 0 being the calling thread (a worker may keep private
// accumulators, e.g. the beam estimator's integer table); then merge(batch) in task order.
inline int Workers(int threads, int tasks) { return std::max(1, std::min(threads, tasks)); }
template <class Work, class Merge>
void RunRoundOnWorkers(int threads, int tasks, uint64_t round, Work& work, Merge& merge) {
  using Batch = decltype(work(0, round, 0));
  std::vector<Batch> out(static_cast<size_t>(tasks));
  std::atomic<int> next{0};
  auto worker = [&](int id) {
    for (;;) {
      const int t = next.fetch_add(1);
      if (t >= tasks) break;
      out[static_cast<size_t>(t)] = work(t, round, id);
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < Workers(threads, tasks); ++i) pool.emplace_back(worker, i);
  worker(0);
  for (auto& th : pool) th.join();
  for (auto& b : out) merge(std::move(b));
}
template <class Work, class Merge>
void RunRound(int threads, int tasks, uint64_t round, Work& work, Merge& merge) {
  auto on_worker = [&work](int t, uint64_t r, int) { return work(t, r); };
  RunRoundOnWorkers(threads, tasks, round, on_worker, merge);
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

// R, T, A per inclination bin as weighted means over photons (both estimators; docs/thread.md,
// "R, T, A per incident direction"): a photon of weight v adds v x, v^2 x, v^2 x^2 for each of its
// fractions x, and (count, sum v, sum v^2) to its bin; the mean is m = sum v x / sum v (so
// R + T + A = 1 exactly, as per photon), se^2 = n/(n-1) sum v^2 (x - m)^2 / (sum v)^2 (delta
// method; for v = 1 the ordinary sample error). The beam's v is its importance weight (the ratio of
// the plain density of (alpha, b) to the sampled one), the VSF's the flux of its photon's cell.
constexpr int kFracQ = 5;  // reflected, transmitted, absorbed, absorbed tallied, specular
struct FracSums {
  std::vector<double> v;  // [alpha_bin * 3 + {count, sum v, sum v^2}]
  std::vector<double> q;  // [((alpha_bin * K + band) * kFracQ + quantity) * 3 + {v x, v^2 x, v^2 x^2}]
  void Resize(size_t n_alpha, size_t K) {
    v.assign(n_alpha * 3, 0.0);
    q.assign(n_alpha * K * kFracQ * 3, 0.0);
  }
  void Add(const FracSums& o) {
    for (size_t i = 0; i < v.size(); ++i) v[i] += o.v[i];
    for (size_t i = 0; i < q.size(); ++i) q[i] += o.q[i];
  }
  // One photon of weight v in bin ab: Fresnel reflection F at entry, volume exits pr (lit half) and
  // pt (far half) and tallied absorption per band.
  void AddPhoton(size_t ab, double wv, double F, const double* pr, const double* pt, const double* absorbed,
                 size_t K) {
    double* fv = &v[ab * 3];
    fv[0] += 1; fv[1] += wv; fv[2] += wv * wv;
    for (size_t b = 0; b < K; ++b) {
      const double r = F + pr[b], t = pt[b];
      const double x[kFracQ] = {r, t, 1.0 - r - t, absorbed[b], F};
      double* qq = &q[(ab * K + b) * kFracQ * 3];
      for (int i = 0; i < kFracQ; ++i) {
        qq[3 * i] += wv * x[i];
        qq[3 * i + 1] += wv * wv * x[i];
        qq[3 * i + 2] += wv * wv * x[i] * x[i];
      }
    }
  }
  // The rows [alpha_bin * K + band] (bins of 90 / n_alpha degrees of the folded inclination).
  std::vector<FractionRow> Rows(const ThreadModel& model) const {
    const size_t n_alpha = v.size() / 3, K = model.bands.size();
    std::vector<FractionRow> rows(n_alpha * K);
    for (size_t ab = 0; ab < n_alpha; ++ab) {
      const double cnt = v[ab * 3], sv = v[ab * 3 + 1], sv2 = v[ab * 3 + 2];
      for (size_t k = 0; k < K; ++k) {
        FractionRow& fr = rows[ab * K + k];
        fr.alpha_lo_deg = 90.0 * static_cast<double>(ab) / static_cast<double>(n_alpha);
        fr.alpha_hi_deg = 90.0 * static_cast<double>(ab + 1) / static_cast<double>(n_alpha);
        fr.wavelength_nm = model.bands[k].wavelength_nm;
        fr.photons = static_cast<uint64_t>(cnt);
        if (cnt < 2 || !(sv > 0)) continue;
        const double* qq = &q[(ab * K + k) * kFracQ * 3];
        double mean[kFracQ], se[kFracQ];
        for (int i = 0; i < kFracQ; ++i) {
          const double m = qq[3 * i] / sv;
          const double ss = qq[3 * i + 2] - 2 * m * qq[3 * i + 1] + m * m * sv2;
          mean[i] = m;
          se[i] = std::sqrt(std::max(0.0, ss) * cnt / (cnt - 1)) / sv;
        }
        fr.reflected = mean[0]; fr.reflected_se = se[0];
        fr.transmitted = mean[1]; fr.transmitted_se = se[1];
        fr.absorbed = mean[2]; fr.absorbed_se = se[2];
        fr.absorbed_tallied = mean[3]; fr.absorbed_tallied_se = se[3];
        fr.reflected_specular = mean[4]; fr.reflected_specular_se = se[4];
      }
    }
    return rows;
  }
};

// Projected solid angle of an outgoing bin and solid angle of an incident bin.
double ProjectedSolidAngle(const BrdfGrid& g, size_t to, size_t po);
double IncidentSolidAngle(const BrdfGrid& g, size_t ti, size_t pi);
// Bin of a direction (theta axis + phi axis); -1 if outside.
int IncidentBin(const BrdfGrid& g, const Vec3& w);
int OutgoingBin(const BrdfGrid& g, const Vec3& w);

// The beam estimator's bins of its exit records without inverse trigonometry (its hot loop):
// theta by comparing cos theta = w.z / |w| with the cosines of the theta edges, phi by the signs
// of w's cross products with the two edge directions of a guessed bin (guess from a 1e-5
// polynomial atan2), the cross-section bin of an inclination acos(z) by comparing z with the
// cosines of its edges. Same bins as IncidentBin / OutgoingBin / floor(acos(z) / pi * n),
// provably: the exact functions round to ~1e-15, so whenever every compared quantity is more than
// kMargin = 1e-10 from its edge both sides agree; otherwise (~1e-4 of the records, mostly phi
// guesses near an edge) the fast functions answer "unsure" and the caller uses the exact ones.
// tests/thread/exit_bins_test.cpp checks this on random directions and on directions at edges.
struct AxisBins {
  int t = -1, p = -1;  // theta and phi bin; t = -1: outside the theta axis
};
// The number of values of a decreasing list above z, or "unsure" (false) when z is within
// ExitBins::kMargin of one of them (or NaN). CountExactly: a binary search. Count: the same
// answers from a table over kCells equal cells of z in [-1, 1]: a cell that no value comes within
// 2 kMargin of (widened by 1e-12 for the rounding of the cell index) has one count and is sure
// for all its z; the others (about two per value) and z outside [-1, 1] take the binary search.
class EdgeCounter {
 public:
  static constexpr size_t kCells = 2048;
  EdgeCounter() = default;
  explicit EdgeCounter(std::vector<double> e);
  bool Count(double z, size_t* count) const {
    const double u = (z + 1.0) * scale_;
    if (u >= 0.0 && u < static_cast<double>(kCells)) {
      const uint8_t v = lut_[static_cast<size_t>(u)];
      if (v != kUnsure) {
        *count = v;
        return true;
      }
    }
    return CountExactly(z, count);
  }
  bool CountExactly(double z, size_t* count) const;
  size_t size() const { return e_.size(); }

 private:
  static constexpr uint8_t kUnsure = 255;
  std::vector<double> e_;
  std::vector<uint8_t> lut_ = std::vector<uint8_t>(kCells, kUnsure);
  double scale_ = 0.5 * static_cast<double>(kCells);
};
class ExitBins {
 public:
  static constexpr double kMargin = 1e-10;
  // `n_cross`: equal bins of the inclination acos(z) over [0, pi].
  ExitBins(const BrdfGrid& g, size_t n_cross);
  // false: unsure (call IncidentExact / OutgoingExact / CrossExact).
  bool Incident(const Vec3& w, AxisBins* out) const { return Find(in_, w, out); }
  bool Outgoing(const Vec3& w, AxisBins* out) const { return Find(out_, w, out); }
  bool Cross(double z, size_t* bin) const;
  AxisBins IncidentExact(const Vec3& w) const { return Exact(g_->theta_in, g_->phi_in, w); }
  AxisBins OutgoingExact(const Vec3& w) const { return Exact(g_->theta_out, g_->phi_out, w); }
  size_t CrossExact(double z) const;

 private:
  struct Pair {
    EdgeCounter cos_theta;          // cosines of the theta edges (decreasing)
    std::vector<double> ux, uy;     // phi edge directions, n + 1 (the last = the first's turn)
    double phi0 = 0, inv_dphi = 0;  // guess: bin = floor((phi - phi0) * inv_dphi) mod n
    bool fast_phi = false;          // every phi bin narrower than pi - 1e-6
  };
  static Pair Make(const BrdfAxis& theta, const BrdfAxis& phi);
  static bool Find(const Pair& a, const Vec3& w, AxisBins* out);
  static AxisBins Exact(const BrdfAxis& theta, const BrdfAxis& phi, const Vec3& w);
  const BrdfGrid* g_;
  Pair in_, out_;
  EdgeCounter cross_cos_;  // cos(k pi / n), k = 1..n-1
  size_t n_cross_;
};

}  // namespace weft::thread::internal
