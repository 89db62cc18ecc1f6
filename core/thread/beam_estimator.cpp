// The collimated-beam estimator (docs/thread.md, "Estimator (b)").
//
// World: axis z, light travelling along -wi with wi = (sin a, 0, cos a) (a = alpha, the inclination
// to the axis; the light's transverse direction is +x). A photon enters at impact parameter
// b ~ U(-R, R); it exits at angular position psi_B with direction wo. In B's frame
// wi_B = (cos a, sin a sin psi_B, sin a cos psi_B): polar axis x, polar angle a, azimuth psi_B, so
// d omega_i = sin a da dpsi. One photon carries E_perp 2R L sin a / N of power; B's bin has area
// R dpsi L; alpha has density p(a). Per photon and exit the tally X = w 2 sin^2 a / p(a) gives
//     E[sum X 1{cell, bin}] / N = integral_cell d omega_i integral_bin f cos theta_o d omega_o,
// so f(cell, bin) = sum X / (N Omega_cell Omega_perp,bin). We sample p(a) = c(a) (2/pi) sin^2 a / P
// (restricted to the inclinations that reach the selected cells; c = 2 in a window around 90 deg
// that feeds the polar incident cells, 1 elsewhere, see AlphaPieces), which makes X = pi P w / c:
// every photon of a piece counts the same. R, T, A and the cross-section weight a photon by 1 / c.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

#include "core/base/math.h"
#include "core/optics/fresnel.h"
#include "core/thread/beam_tally.h"
#include "core/thread/estimators.h"

namespace weft::thread::internal {
namespace {

// F(a) = P(alpha <= a) for p = (2/pi) sin^2 on [0, pi].
double AlphaCdf(double a) { return (a - std::sin(a) * std::cos(a)) / kPi; }

// Solves AlphaCdf(a) = v on [lo, hi] (monotone) by safeguarded Newton.
double InvertAlphaCdf(double v, double lo, double hi) {
  double a = 0.5 * (lo + hi);
  for (int it = 0; it < 100; ++it) {
    const double f = AlphaCdf(a) - v;
    if (f > 0) hi = a; else lo = a;
    const double d = (2.0 / kPi) * Sqr(std::sin(a));
    double next = d > 0 ? a - f / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - a) < 1e-15 || hi - lo < 1e-15) return next;
    a = next;
  }
  return a;
}

struct Interval {
  double lo, hi;
};

// Inclinations that can reach the selected incident cells (and their mirror images when folding):
// wi_B.x = cos a = sin theta cos phi over the cell.
std::vector<Interval> AlphaDomain(const BrdfGrid& g, const std::vector<uint8_t>& selected, bool fold) {
  bool all = true;
  for (uint8_t s : selected) all = all && s;
  if (all) return {{0.0, kPi}};
  std::vector<Interval> raw;
  const auto& te = g.theta_in.edges();
  const auto& pe = g.phi_in.edges();
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti) {
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
      if (!selected[ti * g.phi_in.bins() + pi]) continue;
      double xmin = 1, xmax = -1;
      const int n = 24;
      for (int i = 0; i <= n; ++i) {
        const double th = te[ti] + (te[ti + 1] - te[ti]) * i / n;
        for (int j = 0; j <= n; ++j) {
          const double ph = pe[pi] + (pe[pi + 1] - pe[pi]) * j / n;
          const double x = std::sin(th) * std::cos(ph);
          xmin = std::min(xmin, x);
          xmax = std::max(xmax, x);
        }
      }
      const double m = 0.02;  // margin for the sampling of the cell: a superset only costs photons
      const Interval iv{std::acos(std::min(1.0, xmax + m)), std::acos(std::max(-1.0, xmin - m))};
      raw.push_back(iv);
      if (fold) raw.push_back({kPi - iv.hi, kPi - iv.lo});
    }
  }
  std::sort(raw.begin(), raw.end(), [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
  std::vector<Interval> out;
  for (const Interval& iv : raw) {
    if (!out.empty() && iv.lo <= out.back().hi) out.back().hi = std::max(out.back().hi, iv.hi);
    else out.push_back(iv);
  }
  return out;
}

// The inclination density (docs/thread.md, "Estimator (b)"): p(a) = c(a) (2/pi) sin^2 a / P with
// c = kPolarGain within the polar window |a - 90 deg| < w and 1 elsewhere, w = the width of the
// grid's first theta_in row (the inclinations that can reach the polar incident cells, theta_in <
// w or > 180 deg - w: cos theta_in = sin a cos psi_B). Those cells have the smallest solid angles
// and, with c = 1, the largest relative errors; measured on the cotton example (bench/README.md).
constexpr double kPolarGain = 2.0;
struct AlphaPiece {
  double lo, hi;  // inclination interval
  double c;       // density gain
};
// The domain's intervals cut at 90 deg -+ w, those within the window with the gain (w <= 0 or
// gain 1: the intervals unchanged).
std::vector<AlphaPiece> AlphaPieces(const std::vector<Interval>& domain, double w, double gain) {
  const bool cut = w > 0 && gain != 1.0;
  const double cuts[4] = {0.0, std::max(0.0, 0.5 * kPi - w), std::min(kPi, 0.5 * kPi + w), kPi};
  std::vector<AlphaPiece> out;
  for (const Interval& iv : domain) {
    if (!cut) {
      out.push_back({iv.lo, iv.hi, 1.0});
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const double lo = std::max(iv.lo, cuts[k]), hi = std::min(iv.hi, cuts[k + 1]);
      if (hi > lo) out.push_back({lo, hi, k == 1 ? gain : 1.0});
    }
  }
  return out;
}

struct BeamBatch {
  FracSums frac;                // R, T, A sums (BeamState::frac: frac.v then frac.q)
  std::vector<uint64_t> frac_n; // photons per alpha bin
  std::vector<double> cross;    // [((ai * n_cross + ao) * K + band) * 2 + {sum, sum of squares}]
  TraceCounters counters;
  uint64_t photons = 0;
};

// Folding: bin j of a phi axis of n equal bins from 0 (n even) under image m of the cylinder's
// symmetries (RunBeam): 1 = y -> -y, 2 = axis reversal, 3 = both.
size_t ImageBin(size_t j, size_t n, int m) {
  switch (m) {
    case 1: return n - 1 - j;
    case 2: return (n / 2 + n - 1 - j) % n;
    case 3: return (j + n / 2) % n;
    default: return j;
  }
}

// A worker's private copy of the table's integer sums (RunBeam, "Tallies" in docs/thread.md),
// added into the shared table after every round; `dirty` flags blocks of kBlock cells touched.
struct WorkerTable {
  static constexpr size_t kBlock = 64;
  std::vector<long long> s1, s2;
  std::vector<uint64_t> n;
  std::vector<uint8_t> dirty;
};
// Private tables only while the extra copies stay below this (else the workers add atomically
// into the one shared table, as before): 2 threads on the 10-degree / 33-band table = 112 MB.
constexpr double kPrivateTableBytes = 1024.0 * 1024.0 * 1024.0;

// atan2(y, x) to ~1e-5 rad (x, y not both 0): octant reduction and the polynomial of
// Abramowitz & Stegun 4.4.49 (|error| <= 1e-5 on [0, 1]). Only guesses a phi bin (ExitBins).
double ApproxAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double a = std::min(ax, ay) / std::max(ax, ay), s = a * a;
  double r = ((((0.0208351 * s - 0.0851330) * s + 0.1801410) * s - 0.3302995) * s + 0.9998660) * a;
  if (ay > ax) r = 0.5 * kPi - r;
  if (x < 0) r = kPi - r;
  return y < 0 ? -r : r;
}

}  // namespace

EdgeCounter::EdgeCounter(std::vector<double> e) : e_(std::move(e)) {
  if (e_.size() >= kUnsure) return;  // the table holds counts below kUnsure: binary search only
  const double h = 2.0 / static_cast<double>(kCells), pad = 2 * ExitBins::kMargin + 1e-12;
  for (size_t i = 0; i < kCells; ++i) {
    const double lo = -1.0 + h * static_cast<double>(i) - pad, hi = -1.0 + h * static_cast<double>(i + 1) + pad;
    size_t above = 0;
    bool clear = true;
    for (double v : e_) {
      if (v >= lo && v <= hi) clear = false;
      if (v > hi) ++above;
    }
    if (clear) lut_[i] = static_cast<uint8_t>(above);
  }
}

// Branch-free binary search; only the two neighbours of z in the list can be within the margin.
bool EdgeCounter::CountExactly(double z, size_t* count) const {
  if (e_.empty()) {
    *count = 0;
    return true;
  }
  const double* base = e_.data();
  for (size_t n = e_.size(); n > 1;) {
    const size_t half = n / 2;
    base = base[half] > z ? base + half : base;
    n -= half;
  }
  const size_t c = static_cast<size_t>(base - e_.data()) + (base[0] > z ? 1 : 0);
  if (c > 0 && e_[c - 1] - z <= ExitBins::kMargin) return false;
  if (c < e_.size() && z - e_[c] <= ExitBins::kMargin) return false;
  *count = c;
  return !std::isnan(z);
}

ExitBins::ExitBins(const BrdfGrid& g, size_t n_cross)
    : g_(&g), in_(Make(g.theta_in, g.phi_in)), out_(Make(g.theta_out, g.phi_out)), n_cross_(n_cross) {
  std::vector<double> cc;
  for (size_t k = 1; k < n_cross; ++k) cc.push_back(std::cos(k * kPi / static_cast<double>(n_cross)));
  cross_cos_ = EdgeCounter(std::move(cc));
}

ExitBins::Pair ExitBins::Make(const BrdfAxis& theta, const BrdfAxis& phi) {
  Pair a;
  std::vector<double> ct;
  for (double e : theta.edges()) ct.push_back(std::cos(e));
  a.cos_theta = EdgeCounter(std::move(ct));
  const std::vector<double>& pe = phi.edges();
  double widest = 0;
  for (size_t i = 0; i < pe.size(); ++i) {
    a.ux.push_back(std::cos(pe[i]));
    a.uy.push_back(std::sin(pe[i]));
    if (i > 0) widest = std::max(widest, pe[i] - pe[i - 1]);
  }
  a.phi0 = pe.front();
  a.inv_dphi = static_cast<double>(phi.bins()) / (pe.back() - pe.front());
  a.fast_phi = phi.bins() >= 1 && widest < kPi - 1e-6;
  return a;
}

// w: a unit vector (to 1e-12). Outside the margins of every edge, the exact functions' angles
// (atan2, within ~1e-15 of the true ones) lie on the same side of every edge as w, and so do
// those of any vector within 1e-11 of w (the beam estimator's exit frame is computed without
// trigonometry, ~1e-15 from the exact one's).
bool ExitBins::Find(const Pair& a, const Vec3& w, AxisBins* out) {
  // theta > edge  <=>  cos theta = w.z < cos(edge); |d cos| <= |d theta|.
  const size_t ne = a.cos_theta.size();
  size_t count;
  if (!a.cos_theta.Count(w.z, &count)) return false;
  if (count == 0 || count == ne) {  // outside [lo, hi]
    out->t = out->p = -1;
    return true;
  }
  if (!a.fast_phi) return false;
  // Guess the phi bin, then check it: w strictly counter-clockwise of its lower edge and clockwise
  // of its upper one (cross products = r sin(angle to the edge), r = |w_xy|); a bin narrower than
  // pi then holds w. Near the poles (r <= margin) the products cannot pass: exact.
  const int n = static_cast<int>(a.ux.size()) - 1;
  // j = floor(guess) mod n in [0, n): for a guess in [-n, 2n) (always, for phi edges starting within
  // a turn of -pi) by a truncation and one wrap, without libm's floor and an integer division.
  const double guess = (ApproxAtan2(w.y, w.x) - a.phi0) * a.inv_dphi;
  int j;
  if (guess >= -n && guess < 2 * n) {
    j = static_cast<int>(guess);
    if (j > guess) --j;
    j = j < 0 ? j + n : j >= n ? j - n : j;
  } else {
    j = static_cast<int>(std::floor(guess)) % n;
    if (j < 0) j += n;
  }
  const double lo = a.ux[j] * w.y - a.uy[j] * w.x, hi = a.ux[j + 1] * w.y - a.uy[j + 1] * w.x;
  if (!(lo > kMargin && hi < -kMargin)) return false;
  out->t = static_cast<int>(count) - 1;
  out->p = j;
  return true;
}

AxisBins ExitBins::Exact(const BrdfAxis& theta, const BrdfAxis& phi, const Vec3& w) {
  double th, ph;
  AnglesFromDirection(w, &th, &ph);
  AxisBins b;
  b.t = theta.Find(th);
  b.p = phi.Find(ph);
  if (b.t < 0 || b.p < 0) b.t = b.p = -1;
  return b;
}

bool ExitBins::Cross(double z, size_t* bin) const {
  // acos z > k pi / n  <=>  z < cos(k pi / n); |d acos| >= |d z|.
  return cross_cos_.Count(z, bin);
}

size_t ExitBins::CrossExact(double z) const {
  const double incl = std::acos(Clamp(z, -1.0, 1.0));
  return std::min(n_cross_ - 1, static_cast<size_t>(std::max(0.0, incl) / kPi * static_cast<double>(n_cross_)));
}

StatusOr<VolumeRun> RunBeam(const ThreadJob& job, const ThreadModel& model,
                            const std::vector<uint8_t>& selected, const std::vector<uint8_t>& cells,
                            uint64_t task_offset, RunClock& clock, const BeamState* resume,
                            const std::function<void(const BeamState&, bool)>* on_round) {
  const VolumeOrder order =
      job.effects.volume == VolumeEffect::kSingle ? VolumeOrder::kSingle : VolumeOrder::kMultiple;
  auto tracer_or = ThreadTracer::Create(model, order);
  if (!tracer_or.ok()) return tracer_or.status();
  WEFT_RETURN_IF_ERROR(tracer_or->SetHeroWeights(job.hero_weights));
  tracer_or->SetForcedLattice(job.forced_lattice);
  const ThreadTracer& tracer = *tracer_or;
  const BrdfGrid& g = job.grid;
  const size_t K = model.bands.size();
  const size_t n_in = g.incident_bins(), n_out = g.outgoing_bins();
  const size_t n_alpha = g.theta_out.bins();
  const double R = model.radius_um, n_h = model.n_host;
  const bool fold = job.fold_symmetries;
  const double roulette = job.tally_roulette;
  const size_t n_cross = 2 * n_alpha;
  auto cross_bin = [n_cross](double incl) {
    return std::min(n_cross - 1, static_cast<size_t>(std::max(0.0, incl) / kPi * n_cross));
  };

  // The inclination density: pieces of the domain with their gains c (AlphaPieces).
  const double polar_width = g.theta_in.edges()[1] - g.theta_in.edges()[0];
  const std::vector<AlphaPiece> pieces = AlphaPieces(AlphaDomain(g, selected, fold), polar_width,
                                                     job.beam_importance ? kPolarGain : 1.0);
  std::vector<double> cum;  // cumulative probability of the pieces
  double p_dom = 0;         // P: the normaliser of c sin^2 over the domain
  for (const AlphaPiece& pc : pieces) {
    p_dom += pc.c * (AlphaCdf(pc.hi) - AlphaCdf(pc.lo));
    cum.push_back(p_dom);
  }
  const double X = kPi * p_dom;  // tally per photon weight (see the file comment) for c = 1

  const int S = std::max(1, job.strata);
  const uint64_t per_batch = static_cast<uint64_t>(job.photons_per_batch);
  const uint64_t budget = job.accuracy.photons;
  const uint64_t per_round = per_batch * static_cast<uint64_t>(S);
  const uint64_t rounds = std::max<uint64_t>(1, (budget + per_round - 1) / per_round);
  // Photons per batch of a round: full batches, the last round shortened (equally for every
  // stratum) so that the total does not exceed the budget by more than S - 1.
  auto BatchPhotons = [&](uint64_t round) {
    if (round + 1 < rounds) return per_batch;
    const uint64_t left = budget - round * per_round;
    return std::min(per_batch, (left + S - 1) / S);
  };

  // Folding: the four images of a cell (phi_in, phi_out) -> (-phi_in, -phi_out) (y -> -y),
  // (pi - phi_in, pi - phi_out) (axis reversal) and their product. For phi axes of n equal bins from
  // 0 (n even) a bin j maps to n-1-j, (n/2-1-j) mod n and (j+n/2) mod n; every orbit has 4 cells.
  const size_t npi = g.phi_in.bins(), npo = g.phi_out.bins();
  std::vector<size_t> img_pi(4 * npi), img_po(4 * npo);  // ImageBin per image and bin
  for (int m = 0; m < 4; ++m) {
    for (size_t j = 0; j < npi; ++j) img_pi[m * npi + j] = ImageBin(j, npi, m);
    for (size_t j = 0; j < npo; ++j) img_po[m * npo + j] = ImageBin(j, npo, m);
  }
  // The table cell of an exit in bins (ti, pi, to, po): with folding the smallest of its orbit.
  // The images keep ti and to, so the smallest is the image with the smallest (pi, po) pair,
  // whatever ti and to: canon[pi * npo + po] = that image's pi * n_out + po.
  std::vector<uint32_t> canon(npi * npo);
  for (size_t pi = 0; pi < npi; ++pi)
    for (size_t po = 0; po < npo; ++po) {
      size_t c = pi * n_out + po;
      for (int m = 1; m < 4 && fold; ++m) c = std::min(c, img_pi[m * npi + pi] * n_out + img_po[m * npo + po]);
      canon[pi * npo + po] = static_cast<uint32_t>(c);
    }
  auto CellOf = [&](size_t ti, size_t pi, size_t to, size_t po) {
    return ti * npi * n_out + to * npo + canon[pi * npo + po];
  };
  auto Canonical = [&](size_t ib, size_t ob) { return CellOf(ib / npi, ib % npi, ob / npo, ob % npo); };
  // A tally counts if any cell of its orbit is selected.
  std::vector<uint8_t> cell_selected(n_in * n_out, 0);
  for (size_t ib = 0; ib < n_in; ++ib) {
    for (size_t ob = 0; ob < n_out; ++ob) {
      const size_t c = Canonical(ib, ob);
      if (cells.empty() ? selected[ib] : cells[ib * n_out + ob]) cell_selected[c] = 1;
    }
  }
  // The table's sums in fixed point (see the tally below): 2^-28 and 2^-24 resolution.
  constexpr double kQ1 = 268435456.0, kQ2 = 16777216.0, kInvQ1 = 1.0 / kQ1, kInvQ2 = 1.0 / kQ2;
  BeamState st;  // the loop's state (checkpoints: ThreadJob::on_beam_round)
  std::vector<long long>& S1 = st.s1;
  std::vector<long long>& S2 = st.s2;
  std::vector<uint64_t>& tallies = st.tallies;  // records per cell (VolumeRun::cell_tallies)
  ZeroedTable(S1, n_in * n_out * K);  // huge pages where the kernel gives them (beam_tally.h)
  ZeroedTable(S2, n_in * n_out * K);
  ZeroedTable(tallies, n_in * n_out);
  // Who adds where: one worker adds plainly into the shared table; with more workers, worker 0
  // keeps doing so and the others add into private copies, added into the shared table after every
  // round (integer sums: the same bits in any order), unless the copies would exceed
  // kPrivateTableBytes: then every worker adds atomically into the shared table.
  const int workers = Workers(job.threads, S);
  const double table_bytes = static_cast<double>(S1.size() * 2 + tallies.size()) * sizeof(long long);
  const bool private_tables = workers > 1 && (workers - 1) * table_bytes <= kPrivateTableBytes;
  const bool atomic_adds = workers > 1 && !private_tables;
  std::vector<WorkerTable> worker_tables(private_tables ? static_cast<size_t>(workers - 1) : 0);
  const ExitBins bins(g, n_cross);
  const double inv_R = 1.0 / tracer.radius();
  const ThreadWall wall(tracer.radius(), tracer.n_host());
  auto work = [&](int task, uint64_t round, int worker) {
    BeamBatch out;
    out.frac.Resize(n_alpha, K);
    out.frac_n.assign(n_alpha, 0);
    out.cross.assign(n_cross * n_cross * K * 2, 0.0);
    long long *t1 = S1.data(), *t2 = S2.data();
    uint64_t* tn = tallies.data();
    uint8_t* dirty = nullptr;
    if (private_tables && worker > 0) {
      WorkerTable& wt = worker_tables[static_cast<size_t>(worker - 1)];
      if (wt.s1.empty()) {
        ZeroedTable(wt.s1, S1.size());
        ZeroedTable(wt.s2, S2.size());
        ZeroedTable(wt.n, tallies.size());
        wt.dirty.assign(tallies.size() / WorkerTable::kBlock + 1, 0);
      }
      t1 = wt.s1.data();
      t2 = wt.s2.data();
      tn = wt.n.data();
      dirty = wt.dirty.data();
    }
    Rng rng(job.seed, task_offset + static_cast<uint64_t>(task), round);
    std::vector<double> scratch(6 * K), absorbed(K), pr(K), pt(K), pcross(n_cross * K), acc(K);
    std::vector<uint8_t> cross_used(n_cross);
    std::vector<uint64_t> rec_key;  // a record's cell << 32 | its index (its weights: rec_w)
    std::vector<double> rec_w;  // record i's band weights at [i K, (i + 1) K) (grown, never shrunk)
    const uint64_t count = BatchPhotons(round);
    for (uint64_t p = 0; p < count; ++p) {
      out.photons++;
      // Inclination: stratum `task` of the domain's probability.
      const double u = (task + rng.Uniform()) / S * p_dom;
      size_t j = 0;
      while (j + 1 < pieces.size() && u > cum[j]) ++j;
      const AlphaPiece& pc = pieces[j];
      const double base = j == 0 ? 0.0 : cum[j - 1];
      const double alpha =
          Clamp(InvertAlphaCdf(AlphaCdf(pc.lo) + (pc.c == 1.0 ? u - base : (u - base) / pc.c), pc.lo, pc.hi), pc.lo,
                pc.hi);
      const double sa = std::sin(alpha), ca = std::cos(alpha);
      const Vec3 wi(sa, 0.0, ca);
      const double b = R * (2.0 * rng.Uniform() - 1.0);
      // The photon's weight v = 1 / c: the ratio of the plain density (sin^2 a / P_domain) to p(a).
      const double v_ph = pc.c == 1.0 ? 1.0 : 1.0 / pc.c;
      const double X_ph = X * v_ph;
      const double x0 = std::sqrt(std::max(0.0, R * R - b * b));
      const Vec3 n(x0 / R, b / R, 0.0);
      const double cos_i = Dot(wi, n);
      const double F = cos_i > 0 ? FresnelDielectric(cos_i, n_h) : 1.0;
      const size_t ab = std::min(n_alpha - 1, static_cast<size_t>(std::min(alpha, kPi - alpha) / (0.5 * kPi) * n_alpha));
      std::fill(absorbed.begin(), absorbed.end(), 0.0);
      std::fill(pr.begin(), pr.end(), 0.0);
      std::fill(pt.begin(), pt.end(), 0.0);
      rec_key.clear();
      const size_t ai = cross_bin(alpha);
      Vec3 d;
      if (cos_i > 0 && F < 1.0 && Refract(wi, n, n_h, &d)) {
        // Trace's walk, with the exit point itself (its cos psi, sin psi = p / R) instead of psi.
        tracer.TraceIn(wall, Vec3(x0, b, 0.0), Normalize(d), 1.0 - F, rng, scratch.data(), absorbed.data(),
                       &out.counters,
                       [&](const Vec3& q, const BoundaryHit&, const Vec3& wo, const double* w, int) {
                         // cos psi, sin psi of the exit point, within ~1e-15 of cos / sin of its
                         // angle (ExitBins decides the bins from them; near an edge: exact path).
                         const double cp = q.x * inv_R, sp = q.y * inv_R;
                         const bool lit =
                             std::abs(cp) > ExitBins::kMargin ? cp > 0 : std::cos(AngleOf(q.x, q.y)) > 0;
                         // Inclination cross-section (no folding: it is the reciprocity check).
                         size_t ao;
                         if (!bins.Cross(wo.z, &ao)) ao = bins.CrossExact(wo.z);
                         cross_used[ao] = 1;
                         const double wmax = AddTwiceMax(w, lit ? pr.data() : pt.data(), &pcross[ao * K], K);
                         // Tally roulette (see the job field): most forced-exit records carry a
                         // tiny weight (deep collisions) and cost as much as the others to bin and
                         // add; they survive with probability w_max / threshold, scaled up to it.
                         double boost = 1.0;
                         if (roulette > 0 && wmax < roulette) {
                           if (!(wmax > 0) || rng.Uniform() * roulette >= wmax) return;
                           boost = roulette / wmax;
                         }
                         // Tally into the table: wi and wo in B's frame (SurfaceFrame(psi)). With
                         // folding, into the canonical cell of the exit's orbit under the
                         // cylinder's symmetries (the orbit's four cells share the tally at the end).
                         const Vec3 wib(ca, sa * sp, sa * cp);
                         const Vec3 wob(wo.z, sp * wo.x - cp * wo.y, cp * wo.x + sp * wo.y);
                         AxisBins bi, bo;
                         if (!bins.Incident(wib, &bi) || !bins.Outgoing(wob, &bo)) {
                           const double psi = AngleOf(q.x, q.y);
                           bi = bins.IncidentExact(Vec3(ca, sa * std::sin(psi), sa * std::cos(psi)));
                           bo = bins.OutgoingExact(SurfaceFrame(psi).ToLocal(wo));
                         }
                         if (bi.t < 0 || bo.t < 0) return;
                         const size_t c = CellOf(static_cast<size_t>(bi.t), static_cast<size_t>(bi.p),
                                                 static_cast<size_t>(bo.t), static_cast<size_t>(bo.p));
                         if (!cell_selected[c]) return;
                         // The photon's end adds to these rows: fetched while it is traced on.
                         PrefetchRow(t1 + c * K, K * sizeof(long long));
                         PrefetchRow(t2 + c * K, K * sizeof(long long));
                         __builtin_prefetch(tn + c, 1, 3);
                         rec_key.push_back(static_cast<uint64_t>(c) << 32 | rec_key.size());
                         const double xb = X_ph * boost;
                         const size_t at = (rec_key.size() - 1) * K;
                         if (rec_w.size() < at + K) rec_w.resize(2 * (at + K));
                         ScaleBands(rec_w.data() + at, w, xb, K);  // xb * w[bnd], 4 bands at a time
                       },
                       job.forced_exits, roulette);  // the tracer's pre-roulette (tracer.h)
      }
      // This photon's tallies, merged per cell (so the sums of squares are per photon), added to
      // the table in fixed point: integer sums are associative, so the result does not depend on
      // the order in which workers add.
      // Sorted by cell (the keys compare as the cells alone: the order std::sort gives the records
      // of a cell, and so each cell's sum of doubles, is the one it gave sorting the indices by
      // cell, as before).
      std::sort(rec_key.begin(), rec_key.end(), [](uint64_t x, uint64_t y) { return (x >> 32) < (y >> 32); });
      const size_t n_rec = rec_key.size();
      for (size_t i = 0; i < n_rec;) {
        const size_t c = static_cast<size_t>(rec_key[i] >> 32);
        const double* sum = &rec_w[static_cast<size_t>(rec_key[i] & 0xffffffffu) * K];  // one record
        if (++i < n_rec && (rec_key[i] >> 32) == c) {
          std::copy(sum, sum + K, acc.begin());
          for (; i < n_rec && (rec_key[i] >> 32) == c; ++i) {
            const double* w = &rec_w[static_cast<size_t>(rec_key[i] & 0xffffffffu) * K];
            for (size_t bnd = 0; bnd < K; ++bnd) acc[bnd] += w[bnd];
          }
          sum = acc.data();
        }
        if (atomic_adds) {
          std::atomic_ref<uint64_t>(tn[c]).fetch_add(1, std::memory_order_relaxed);
          for (size_t bnd = 0; bnd < K; ++bnd) {
            const double v = sum[bnd];
            if (v == 0) continue;
            // Weights are >= 0: x + 0.5 truncated is round-half-up (inline; llround is a libm call).
            std::atomic_ref<long long>(t1[c * K + bnd]).fetch_add(static_cast<long long>(v * kQ1 + 0.5),
                                                                  std::memory_order_relaxed);
            std::atomic_ref<long long>(t2[c * K + bnd]).fetch_add(static_cast<long long>(v * v * kQ2 + 0.5),
                                                                  std::memory_order_relaxed);
          }
        } else {
          tn[c]++;
          if (dirty) dirty[c / WorkerTable::kBlock] = 1;
          AddFixedPoint(t1 + c * K, t2 + c * K, sum, kQ1, kQ2, K);  // the same integers, 4 bands at a time
        }
      }
      // Rows of the cross-section this photon reached (the others add zeros).
      for (size_t ao = 0; ao < n_cross; ++ao) {
        if (!cross_used[ao]) continue;
        cross_used[ao] = 0;
        double* q = &out.cross[(ai * n_cross + ao) * K * 2];
        double* v = &pcross[ao * K];
        for (size_t bnd = 0; bnd < K; ++bnd) {
          const double x = v_ph * v[bnd];
          q[2 * bnd] += x;
          q[2 * bnd + 1] += x * x;
          v[bnd] = 0;
        }
      }
      // Fractions of this photon's power: weighted means (weight v, ratio estimators: R + T + A = 1).
      out.frac_n[ab]++;
      out.frac.AddPhoton(ab, v_ph, F, pr.data(), pt.data(), absorbed.data(), K);
    }
    return out;
  };
  // After a round: the private tables into the shared one (blocks they touched), zeroed.
  auto add_worker_tables = [&]() {
    for (WorkerTable& wt : worker_tables) {
      for (size_t blk = 0; blk < wt.dirty.size(); ++blk) {
        if (!wt.dirty[blk]) continue;
        wt.dirty[blk] = 0;
        const size_t c0 = blk * WorkerTable::kBlock, c1 = std::min(tallies.size(), c0 + WorkerTable::kBlock);
        for (size_t c = c0; c < c1; ++c) {
          tallies[c] += wt.n[c];
          wt.n[c] = 0;
        }
        for (size_t i = c0 * K; i < c1 * K; ++i) {
          S1[i] += wt.s1[i];
          S2[i] += wt.s2[i];
          wt.s1[i] = wt.s2[i] = 0;
        }
      }
    }
  };

  VolumeRun run;
  std::vector<double>& frac = st.frac;
  std::vector<uint64_t>& frac_n = st.frac_n;
  std::vector<double>& cross = st.cross;
  frac.assign(n_alpha * 3 + n_alpha * K * kFracQ * 3, 0.0);  // FracSums v, then q
  frac_n.assign(n_alpha, 0);
  cross.assign(n_cross * n_cross * K * 2, 0.0);
  uint64_t first_round = 0;
  if (resume) {
    // Exactly the state after resume->rounds rounds of this same run (sizes and round count).
    if (resume->rounds_total != rounds || resume->rounds == 0 || resume->rounds >= rounds ||
        resume->s1.size() != S1.size() || resume->s2.size() != S2.size() ||
        resume->tallies.size() != tallies.size() || resume->frac.size() != frac.size() ||
        resume->frac_n.size() != frac_n.size() || resume->cross.size() != cross.size())
      return InvalidArgument("beam_resume", "the saved state does not belong to this job (sizes or rounds differ)");
    st = *resume;
    run.counters = resume->counters;
    run.photons = resume->photons;
    first_round = resume->rounds;
  }
  auto merge = [&](BeamBatch&& b) {
    for (size_t i = 0; i < b.frac.v.size(); ++i) frac[i] += b.frac.v[i];
    for (size_t i = 0; i < b.frac.q.size(); ++i) frac[b.frac.v.size() + i] += b.frac.q[i];
    for (size_t i = 0; i < n_alpha; ++i) frac_n[i] += b.frac_n[i];
    for (size_t i = 0; i < cross.size(); ++i) cross[i] += b.cross[i];
    run.counters.Add(b.counters);
    run.photons += b.photons;
  };

  // Normalisation per cell: 1 / (Omega_cell Omega_perp_bin).
  std::vector<double> omega_in(n_in), proj(n_out);  // solid angle of ib, projected one of ob
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < npi; ++pi) omega_in[ti * npi + pi] = IncidentSolidAngle(g, ti, pi);
  for (size_t to = 0; to < g.theta_out.bins(); ++to)
    for (size_t po = 0; po < npo; ++po) proj[to * npo + po] = ProjectedSolidAngle(g, to, po);
  std::vector<double> norm(n_in * n_out, 0.0);
  for (size_t ib = 0; ib < n_in; ++ib)
    for (size_t ob = 0; ob < n_out; ++ob) norm[ib * n_out + ob] = 1.0 / (omega_in[ib] * proj[ob]);
  // The table's values and errors from the sums, and the run's error: EnergyWeightedError's sums
  // (thread_job.cpp) in its order (cells, then bands) and with its terms, over the same nonzero
  // values, formed here in the same pass. store = false: the error only (between rounds, where
  // the values are not used; the last round and a stop store them).
  bool stored = false;  // run.value / run.se hold the current sums
  auto finish = [&](bool store) {
    const double N = static_cast<double>(run.photons);
    if (store) {
      ZeroedTable(run.value, S1.size());
      ZeroedTable(run.se, S1.size());
    }
    double num = 0, den = 0;
    for (size_t c = 0; c < n_in * n_out; ++c) {
      const size_t src = fold ? Canonical(c / n_out, c % n_out) : c;
      // Folded: each of the orbit's four cells gets a quarter of every photon's tally.
      const double f1 = fold ? 0.25 : 1.0, f2 = f1 * f1;
      if (!(cells.empty() ? selected[c / n_out] : cells[c])) continue;
      const double pr = proj[c % n_out];
      for (size_t k = 0; k < K; ++k) {
        const size_t i = c * K + k, is = src * K + k;
        if (S1[is] == 0) continue;
        // f1 x / kQ as f1 x times 1 / kQ: a scaling by an exact power of two either way (f1 = 1/4
        // or 1, kQ = 2^28 or 2^24), so the quotient's bits without a division.
        const double s1 = f1 * static_cast<double>(S1[is]) * kInvQ1, s2 = f2 * static_cast<double>(S2[is]) * kInvQ2;
        const double f = s1 / N * norm[c];
        const double var = std::max(0.0, s2 - s1 * s1 / N) / (N * (N - 1));
        const double s = std::sqrt(var) * norm[c];
        if (store) {
          run.value[i] = f;
          run.se[i] = s;
        }
        if (!(f > 0)) continue;
        num += pr * s * s / f;
        den += pr * f;
      }
    }
    run.error = den > 0 ? std::sqrt(num / den) : 0.0;
    stored = store;
  };
  // Between rounds the error is only read by the progress report and the target-error stop.
  const bool error_each_round = job.progress || job.accuracy.target_error > 0;

  for (uint64_t round = first_round; round < rounds; ++round) {
    RunRoundOnWorkers(job.threads, S, round, work, merge);
    add_worker_tables();
    const bool last = round + 1 == rounds;
    if (last || error_each_round) finish(last);
    else stored = false;
    const bool stop = AfterRound(job, clock, run.photons, budget, run.error, &run);
    if (on_round && *on_round && round + 1 < rounds) {
      st.rounds = round + 1;
      st.rounds_total = rounds;
      st.counters = run.counters;
      st.photons = run.photons;
      (*on_round)(st, stop);
    }
    if (stop) break;
  }
  if (!stored) finish(true);
  run.cell_tallies = std::move(tallies);

  // Cross-section between inclination bands: Q / R = 4 pi integral sin^2 a P(Ao | a) da
  // = 2 pi^2 P_domain E[w 1{Ai} 1{Ao}].
  {
    const double N = static_cast<double>(run.photons);
    run.cross.assign(n_cross * n_cross * K, 0.0);
    run.cross_se.assign(run.cross.size(), 0.0);
    const double scale = 2.0 * kPi * kPi * p_dom;
    for (size_t i = 0; i < run.cross.size(); ++i) {
      const double s1 = cross[2 * i], s2 = cross[2 * i + 1];
      run.cross[i] = scale * s1 / N;
      run.cross_se[i] = scale * std::sqrt(std::max(0.0, s2 - s1 * s1 / N) / (N * (N - 1)));
    }
  }
  // Fractions: weighted means, se by the delta method (FracSums).
  {
    FracSums fs;
    fs.Resize(n_alpha, K);
    std::copy(frac.begin(), frac.begin() + static_cast<std::ptrdiff_t>(fs.v.size()), fs.v.begin());
    std::copy(frac.begin() + static_cast<std::ptrdiff_t>(fs.v.size()), frac.end(), fs.q.begin());
    run.fractions = fs.Rows(model);
  }
  return run;
}

}  // namespace weft::thread::internal
