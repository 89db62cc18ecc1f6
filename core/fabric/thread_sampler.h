// Sampling a thread's scattering from its thread table, for the fabric Monte Carlo.
//
// Input: a thread BRDF table in the thread convention (kThreadConvention, docs/thread.md:
// beam-normalised f_beam(wi_B, wo_B) [1/sr] in the frame of the exit point B: z = outward normal at
// B, x = thread tangent, y = z x x; wi over the whole sphere, wo over B's upper hemisphere), surface
// plus volume part.
//
// Model (the local-cylinder approximation, docs/fabric.md): a ray that hits a yarn is treated as a
// photon of a parallel beam hitting a locally straight, infinite cylinder of the yarn's radius with
// the same inclination. Its exit is drawn from the whole thread's exit distribution for that
// inclination, i.e. averaged over where the beam enters the cylinder (the entry point is forgotten),
// and placed on the local cylinder at the same axial position as the hit.
//
// World frame of one sampling event: axis t (unit tangent), light direction wi (unit, towards the
// light) at inclination a = acos(wi . t) in [0, pi], transverse unit vector e1 = the part of wi
// normal to t, e2 = t x e1. The exit point B at angle psi has outward normal n_B = cos psi e1 +
// sin psi e2 (psi = 0: the point facing the light). In B's frame wi_B = (cos a, sin a sin psi,
// sin a cos psi).
//
// Density. For a beam of perpendicular irradiance E at inclination a, the power hitting a length L
// of the thread is E 2R L sin a, and the power leaving B's strip (area R dpsi L) into d wo is
// f_beam E cos theta_o d wo R dpsi L. So the probability (per unit of the power that hits the thread)
// of an exit at (psi, wo_B) is
//     p(psi, wo_B) dpsi d wo = f_beam(wi_B, wo_B) cos theta_o dpsi d wo / (2 sin a),
// whose integral is the thread's albedo R + T at that inclination (<= 1).
//
// Table. For every inclination bin A = [a0, a1] (n_alpha equal bins of [0, pi]) and band, the
// entries (psi bin P, outgoing cell of the thread grid) get the density averaged over the bin in
// solid angle (weight sin a da; the 1/sin a cancels):
//     w = Omega_perp(wo cell) / (2 (cos a0 - cos a1)) * integral_A integral_P f_beam(wi_B(a, psi), wo cell) da dpsi,
// by M x M midpoints (`subsamples`), f_beam from the table cell holding wi_B (Omega_perp = exact
// projected solid angle of the wo cell). Accuracy: limited by the thread table's resolution in its
// own (theta_B, phi_B) coordinates, which are coarse in (a, psi) near the axis (a -> 0 or pi: light
// along the yarn, theta_B -> 90 deg): a Lambertian cylinder's albedo comes out within 1 % for
// inclinations >= 15 deg from the axis on a 5-degree table, but up to ~50 % high in the first bin
// (tests/fabric). Hence the optional rescaling below, which the fabric job always applies. The band mean of w is the sampling
// distribution (one alias-free CDF per inclination); a draw returns per-band weight factors w_b / P,
// so the estimator is unbiased for every band (P = mean_b w / sum mean_b w). Optionally the totals
// are rescaled per (inclination, band) to given albedos (the thread engine's R + T fractions, which
// are exact bookkeeping, whereas the table's sum carries binning error): the table then gives the
// shape of the exit distribution and the fractions its norm.
//
// Within a drawn entry, psi is uniform over its bin and wo_B is uniform in projected solid angle over
// its cell (sin^2 theta uniform, phi uniform), matching the cell-average meaning of the table.
//
// Thread safety: immutable after Build; Sample() is const and may be called concurrently.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/rng.h"
#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/thread/thread_job.h"

namespace weft::fabric {

struct ThreadSamplerOptions {
  int alpha_bins = 0;  // inclination bins over [0, pi]; 0: the table's theta_in bin count
  int psi_bins = 0;    // exit-angle bins around the axis; 0: the table's phi_out bin count
  int subsamples = 4;  // midpoints per axis of each (inclination, psi) bin, >= 1
  // Optional albedo per [alpha_bin * bands + band] to rescale to (empty: keep the table's sums).
  // With a local part, the transported part is rescaled to albedo minus the local part's albedo of
  // a fully lit cylinder at that inclination (same quadrature), clamped at 0.
  std::vector<double> albedo;
  // The part of `table` that leaves the thread where it entered: the thread's surface reflection
  // (the thread engine's ThreadResult::surface), or the whole table for a surface law. Sampled as a
  // BRDF at the hit point A (the entry-conditioned model, docs/fabric.md): exit at A, direction
  // from f_beam(cell of wi_A, wo) / mean cos theta of that cell, in A's frame. The rest,
  // table - local_part, is sampled from the whole thread's exit distribution as described above.
  // Same grid and bands as `table`; not owned, only read during Build. nullptr: all transported.
  const TabulatedBrdf* local_part = nullptr;
};

struct ThreadScatter {
  Vec3 n_b;        // outward normal at the exit point, world (also the offset direction from the axis)
  Vec3 wo;         // exit direction, world, unit, Dot(wo, n_b) > 0
  bool absorbed;   // the thread has zero albedo at this inclination: nothing leaves
};

class ThreadSampler {
 public:
  static StatusOr<ThreadSampler> Build(const TabulatedBrdf& thread_table, const ThreadSamplerOptions& options = {});

  size_t bands() const { return bands_; }
  int alpha_bins() const { return n_alpha_; }
  // Albedo (sum of the entries' weights) for one inclination bin and band.
  double Albedo(int alpha_bin, size_t band) const { return total_[alpha_bin * bands_ + band]; }
  int AlphaBin(double alpha) const;
  int psi_bins() const { return n_psi_; }
  // Probability that a draw at this inclination bin exits in psi bin p (band-mean distribution).
  double ExitAngleProbability(int alpha_bin, int p) const;

  // Draws an exit for light from wi (unit, towards the light) hitting a thread with unit tangent t
  // at the point with outward unit normal n_hit (perpendicular to t; the local part exits there).
  // Multiplies weight[0..bands) by the per-band factors. REQUIRES: weight has bands() entries.
  ThreadScatter Sample(const Vec3& wi, const Vec3& t, const Vec3& n_hit, Rng& rng, double* weight) const;
  // The same with the hit taken at the point facing the light (n_hit = e1).
  ThreadScatter Sample(const Vec3& wi, const Vec3& t, Rng& rng, double* weight) const;

  bool has_local_part() const { return !local_cdf_.empty(); }
  // Local albedo (per unit power entering there) for light from wi_local (A's frame), one band.
  double LocalAlbedo(const Vec3& wi_local, size_t band) const;

  std::string ToString() const;

 private:
  size_t bands_ = 0;
  int n_alpha_ = 0, n_psi_ = 0;
  BrdfAxis theta_out_, phi_out_;
  size_t entries_per_alpha_ = 0;  // n_psi * outgoing cells
  std::vector<double> cdf_;       // [alpha][entry]: cumulative band-mean weight (normalised to 1 at the end)
  std::vector<float> factor_;     // [alpha][entry][band]: w_b / P (the weight factor of a draw)
  std::vector<double> total_;     // [alpha][band]
  std::vector<uint8_t> empty_;    // [alpha]: no weight at all
  // Local part, per incident cell of the table (ti * n_phi_in + pi; lower-hemisphere cells empty):
  // entries = outgoing cells.
  BrdfAxis theta_in_, phi_in_;
  std::vector<double> local_cdf_;     // [in cell][out cell], normalised
  std::vector<float> local_factor_;   // [in cell][out cell][band]: w_b / P
  std::vector<double> local_total_;   // [in cell][band]: local albedo
  std::vector<double> local_mean_;    // [in cell]: band mean of local_total_
  std::vector<double> total_mean_;    // [alpha]: band mean of total_
  int LocalCell(const Vec3& wi_local) const;  // -1: none
  void BuildLocal(const TabulatedBrdf& local, const std::vector<double>& omega_perp);
};

// The local part of a thread engine result, for ThreadSamplerOptions::local_part: its surface
// (Cook-Torrance) reflection, recomputed from the job exactly as RunThreadJob tabulates it
// (thread::SurfaceTable, 2 x 2 directions per cell), on the grid and bands of `table` (the job's
// table); all zero when job.effects.surface is off. The surface reflection leaves where the light
// entered, so the fabric Monte Carlo samples it at the hit point (docs/fabric.md).
StatusOr<TabulatedBrdf> ThreadSurfacePart(const thread::ThreadJob& job, const TabulatedBrdf& table);

}  // namespace weft::fabric
