// A thread job: what to simulate (model, effects, grid, bands), how accurately, and with which
// estimator; and its result: the thread BRDF table (volume part with standard errors, surface part),
// the reflected / transmitted / absorbed fractions, counters and error estimates.
//
// Convention of every table (docs/thread.md): beam-normalised, thread frame x = tangent, z = normal.
// Indexed in the frame of the exit point B (z = outward normal at B, x = thread tangent along the
// axis, y = z cross x). wi over the whole sphere (theta_in in [0, pi]: light may come from behind B,
// i.e. cross the thread), wo over B's upper hemisphere. The stored quantity is outgoing radiance at B
// per unit irradiance of the beam measured perpendicular to the beam,
//     f_beam(wi, wo) = dL_o(B, wo) / dE_perp(wi)   [1/sr];
// for wi above B the ordinary BRDF is f_beam / cos theta_i. The surface part in this convention is
// f_CT(wi, wo) max(0, cos theta_i). Values are averages over the table's cells (both directions
// uniform in solid angle over their cell).
//
// Thread safety: RunThreadJob is re-entrant; it uses job.threads worker threads internally and calls
// job.progress from the calling thread only.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <functional>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/spectral/response.h"
#include "core/thread/thread_model.h"
#include "core/thread/tracer.h"

namespace weft::thread {

// kBeam: the collimated-beam estimator (the whole cylinder under a parallel beam of sampled
//   inclination; every exit binned directly into its (wi_B, wo_B) cell). kVsf: the source's
//   estimator (photons into a reference element A from a grid of incident directions -> VSF ->
//   the source's loop over lit elements). Both estimate the same quantity (tested).
enum class Estimator { kBeam, kVsf };
// kShared: one path per photon serves every band (spectral MIS, tracer.h). kIndependent: every band
//   traces its own photons (the reference the shared mode is tested against; K times the work).
enum class SpectralMode { kShared, kIndependent };
enum class VolumeEffect { kNone, kSingle, kMultiple };

const char* EstimatorName(Estimator e);

// What a job simulates (issue 7; docs/effects.md). Every table cell that is not computed is 0, and
// ThreadResult::cell_selected says which cells are.
struct ThreadEffects {
  bool surface = true;                          // Cook-Torrance part
  VolumeEffect volume = VolumeEffect::kMultiple;
  // Transmission in the thread frame: light that reaches B from behind (theta_in > 90 deg, i.e.
  // light that crossed the thread: exits on the far half of the circumference from the light,
  // cos psi_B < 0). false: those incident cells are neither tallied nor output (0); the walk is
  // unchanged (every photon may still leave on either half), and the R / T / A fractions per
  // inclination are still reported. REQUIRES a theta_in edge at 90 degrees.
  bool transmission = true;
  // Incident directions (unit vectors, thread frame, pointing to the light); empty: the full grid.
  // Each selects the table's incident cell holding it; cells not selected stay 0 and photons are
  // traced only for inclinations that can reach a selected cell.
  std::vector<Vec3> incident_directions;
  // Incident-outgoing pairs (wi over the sphere, wo over B's upper hemisphere, unit vectors):
  // each selects one cell (cell of wi, cell of wo); only those cells (plus the full rows of
  // incident_directions) are tallied and output, and only the inclinations of the wi's are traced.
  struct Pair {
    Vec3 wi, wo;
  };
  std::vector<Pair> pairs;
  // Three channels of an RGB renderer: C_j = sum_k weights(j, k) f_k over the job's bands
  // (core/spectral/response.h; rgb.bands == model.bands.size()). Unset: no channels.
  std::optional<RgbBandWeights> rgb;
};

struct ThreadAccuracy {
  uint64_t photons = 1'000'000;  // photon budget (launched at the thread), > 0; always an upper cap
  double target_error = 0;       // stop once the volume part's energy-weighted relative error <= this; 0: off
  double time_budget_s = 0;      // stop after this wall time (between batches); 0: off
};

struct ThreadProgress {
  uint64_t photons_done = 0, photons_budget = 0;
  double error = 0;      // current energy-weighted relative error of the volume part (0: unknown)
  double elapsed_s = 0, eta_s = 0;
};

// kBeam, shared spectral sampling (or one band): the estimator's exact state after `rounds` rounds
// (fixed-point sums, per-photon records, the double sums merged in round order, counters). Resuming
// the round loop from it reproduces the uninterrupted run bit for bit (checkpoints of a running
// service task, docs/server.md). Layouts are RunBeam's (core/thread/beam_estimator.cpp).
struct BeamState {
  uint64_t rounds = 0, rounds_total = 0;  // rounds done / of the run
  std::vector<long long> s1, s2;          // table sums, 2^-28 and 2^-24 fixed point
  std::vector<uint64_t> tallies;          // records per cell
  std::vector<double> frac, cross;        // R/T/A sums per alpha bin, cross-section sums
  std::vector<uint64_t> frac_n;           // photons per alpha bin
  TraceCounters counters;
  uint64_t photons = 0;
};

struct ThreadJob {
  ThreadModel model;
  BrdfGrid grid = BrdfGrid::ThreadGrid(9, 36);  // must cover theta_in [0, pi], theta_out [0, pi/2]
  ThreadEffects effects;
  ThreadAccuracy accuracy;
  uint64_t seed = 1;
  Estimator estimator = Estimator::kBeam;
  SpectralMode spectral = SpectralMode::kShared;
  int threads = 1;                 // worker threads, >= 1; results do not depend on it
  int photons_per_batch = 2048;    // photons per (task, batch) random stream
  int strata = 16;                 // kBeam: inclination strata = tasks per round
  // kVsf: grid of the VSF (0: take it from the output grid): incident cells over A's hemisphere
  // (theta bins, phi bins), and bins of the angular offset psi_B - psi_A around the axis.
  int vsf_theta_bins = 0, vsf_phi_bins = 0, vsf_psi_bins = 0;
  int loop_subsamples = 1;         // kVsf: s x s directions per output incident cell in the loop
  bool fold_symmetries = true;     // tally the cylinder's mirror images of every exit (4-fold)
  // kBeam: the inclination density doubled near 90 deg, where the polar incident cells get their
  // light (docs/thread.md, "Estimator (b)"); false: p(alpha) ~ sin^2 alpha (the earlier sampling).
  bool beam_importance = true;
  // kBeam: forced exits per collision (tracer.h; 0 = off, every photon tallies its one real exit).
  int forced_exits = 0;
  // kBeam: a collision's forced-exit directions as a randomly shifted rank-1 lattice (stratified;
  // forced_lattice.h, docs/thread.md "Forced exits"); false: independent draws (the earlier walk).
  bool forced_lattice = true;
  // kBeam with kShared and several bands: the hero band's selection probabilities
  // (ThreadTracer::SetHeroWeights; docs/thread.md, "Hero selection"). Empty: set by a pilot run
  // of min(hero_pilot, photons / 16) photons (its outgoing energy per band e_k gives
  // pi_k = 0.25 / K + 0.75 e_k / sum e), or uniform if that is below 256 photons or
  // hero_pilot = 0.
  std::vector<double> hero_weights;
  int hero_pilot = 2048;
  // kBeam: Russian roulette on the table's exit records (docs/thread.md, "Tally roulette"): a
  // record whose largest band weight w is below this survives with probability w / threshold and
  // is then tallied with weight threshold (unbiased). 0 = off. R, T, A and the cross-section
  // always use the full weights.
  double tally_roulette = 0.01;
  std::function<void(const ThreadProgress&)> progress;  // between rounds, calling thread
  const std::atomic<bool>* cancel = nullptr;            // polled between rounds
  // kBeam with kShared (or one band) only; ignored otherwise (those restart from scratch).
  // beam_resume: continue from this state (InvalidArgument "beam_resume" if it does not fit the
  // job). on_beam_round: called on the calling thread after every round but the last, with the
  // state and whether the run stops there (cancel); the state is valid during the call only.
  const BeamState* beam_resume = nullptr;
  std::function<void(const BeamState&, bool stopping)> on_beam_round;

  Status Validate() const;
};

// Fractions of the power of a parallel beam hitting the thread, for inclinations alpha (angle
// between the light direction and the axis) in [alpha_lo, alpha_hi] (folded: alpha and pi - alpha
// are the same by symmetry), one band. Reflected: Fresnel reflection at entry plus volume exits on
// the lit half of the circumference (exit point normal facing the light's side, cos psi_B > 0);
// transmitted: volume exits on the far half; absorbed = 1 - R - T (so R + T + A = 1 per photon by
// bookkeeping); absorbed_tallied is the absorption tallied at collisions, an independent estimate of
// the same quantity (for kSingle it excludes the energy of orders >= 2, which is not simulated).
struct FractionRow {
  double alpha_lo_deg = 0, alpha_hi_deg = 0, wavelength_nm = 0;
  uint64_t photons = 0;
  double reflected = 0, reflected_se = 0, reflected_specular = 0, reflected_specular_se = 0;
  double transmitted = 0, transmitted_se = 0;
  double absorbed = 0, absorbed_se = 0;
  double absorbed_tallied = 0, absorbed_tallied_se = 0;
};

struct ThreadResult {
  BrdfGrid grid;
  std::vector<double> wavelengths_nm;
  // TabulatedBrdf layout (ti, pi, to, po, band).
  std::vector<double> volume, volume_se;
  std::vector<double> surface;            // (ti, pi, to, po), the same for every band
  std::vector<uint8_t> incident_selected; // per incident bin
  std::vector<uint8_t> cell_selected;     // per cell (ib * n_out + ob): computed (effects)
  // kBeam: (photon, cell) tally records per cell (into the canonical cell of its orbit when
  // folding), the counter that proves which cells were tallied. Empty for kVsf.
  std::vector<uint64_t> cell_tallies;
  // effects.rgb: the three channels (surface + volume = value), layout (ti, pi, to, po, channel).
  // volume_se: SHARED spectral sampling: sum_k |W_jk| se_k (the bands share paths and are
  // correlated; this bound holds for any correlation); INDEPENDENT: sqrt(sum_k W_jk^2 se_k^2)
  // (independent bands: exact).
  struct Rgb {
    std::array<std::string, 3> names;
    std::vector<double> volume, volume_se, surface;
    // kBeam: R, T, A per inclination bin and channel, [alpha_bin * 3 + channel] (the band
    // fractions weighted alike; errors as volume_se). wavelength_nm is 0.
    std::vector<FractionRow> fractions;
  };
  std::optional<Rgb> rgb;
  int alpha_bins = 0;
  std::vector<FractionRow> fractions;     // [alpha_bin * bands + band]; kBeam only (empty for kVsf)
  // kBeam only: the thread's volume scattering cross-section per unit length between inclination
  // bands, divided by R: Q(Ai, Ao) / R = (1/R) integral_Ai d wi integral_Ao d wo sigma(wi -> wo),
  // inclinations (angle to the axis, both directions pointing away from the thread) in
  // 2 * alpha_bins equal bins over [0, 180] degrees. Reciprocity: Q(Ai, Ao) = Q(Ao, Ai) (tested).
  // Layout [(ai * 2 alpha_bins + ao) * bands + band]. Surface reflection is not included.
  std::vector<double> cross_section, cross_section_se;
  TraceCounters counters;
  uint64_t photons_launched = 0;  // of the run itself (a hero pilot's photons are not included)
  // kBeam, several bands: the hero selection probabilities used (ThreadJob::hero_weights or the
  // pilot's); empty: uniform.
  std::vector<double> hero_weights;
  double volume_error = 0;   // energy-weighted relative error of the volume part (all bands)
  double total_error = 0;    // the same for surface + volume
  double seconds = 0;
  bool stopped_by_target = false, stopped_by_time = false;

  size_t bands() const { return wavelengths_nm.size(); }
  size_t Index(size_t ti, size_t pi, size_t to, size_t po, size_t band) const;
  double Value(size_t ti, size_t pi, size_t to, size_t po, size_t band) const;  // surface + volume
  // The thread BRDF (surface + volume) as a table; metadata gets wavelengths, convention, photon
  // counts and error estimates on top of `base` (job spec, model version).
  StatusOr<TabulatedBrdf> ToTable(BrdfMetadata base) const;
  // effects.rgb: the channels as a table of three "bands". The EXR format names channels by
  // wavelength, so the three get the nominal wavelengths 1, 2, 3 nm (metadata
  // "rgb_channels" in model_version says which is which); `base` as for ToTable. A channel with
  // negative band weights (e.g. linear sRGB) can come out below 0 in a cell (out of the gamut, or
  // Monte Carlo noise where it is near 0); a table holds values >= 0, so those are stored as 0
  // (their standard errors kept) and counted in model_version ("N negative channel values stored
  // as 0"). ThreadResult::rgb keeps the signed values.
  StatusOr<TabulatedBrdf> ToRgbTable(BrdfMetadata base) const;
};

StatusOr<ThreadResult> RunThreadJob(const ThreadJob& job);

// effects.rgb: the three channels of a result from its band values (RunThreadJob fills
// ThreadResult::rgb with it; weftd calls it on the merge of its tasks).
ThreadResult::Rgb RgbChannels(const RgbBandWeights& w, SpectralMode mode, const ThreadResult& r);

// Energy-weighted relative error sqrt(sum w (se/f)^2), w = f * projected solid angle of the
// outgoing bin / sum of the same, over all cells and bands with f > 0 (value + extra, se of value).
double EnergyWeightedError(const BrdfGrid& grid, size_t bands, const std::vector<double>& value,
                           const std::vector<double>& se, const std::vector<double>* extra_per_cell);

// Cook-Torrance part in the beam convention, averaged over the cells (s x s directions per cell).
std::vector<double> SurfaceTable(const BrdfGrid& grid, const ThreadSurface& surface, int s);

}  // namespace weft::thread
