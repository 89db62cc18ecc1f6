#include "core/fabric/fabric_bsdf.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>

#include "core/base/math.h"
#include "core/base/rng.h"

namespace weft::fabric {

double ProjectedSolidAngle(double t0, double t1, double dphi) {
  // integral sin t |cos t| dt = |sin^2 t1 - sin^2 t0| / 2 on each side of pi/2.
  auto part = [](double a, double b) { return 0.5 * std::abs(Sqr(std::sin(b)) - Sqr(std::sin(a))); };
  const double h = 0.5 * kPi;
  double s = 0;
  if (t0 < h) s += part(t0, std::min(t1, h));
  if (t1 > h) s += part(std::max(t0, h), t1);
  return s * dphi;
}

// ---- averaging ----

StatusOr<TabulatedBrdf> AverageFabricBrdf(const TabulatedBrdf& warp, const TabulatedBrdf& weft,
                                          const BrdfGrid& grid, BrdfMetadata metadata) {
  for (const auto* t : {&warp, &weft})
    if (t->metadata().convention != kThreadConvention)
      return InvalidArgument(t == &warp ? "warp" : "weft", "thread table must use " + std::string(kThreadConvention));
  if (warp.metadata().wavelengths_nm != weft.metadata().wavelengths_nm)
    return InvalidArgument("weft", "thread tables of warp and weft must have the same bands");
  if (auto st = grid.Validate(); !st.ok()) return st;
  if (grid.theta_in.hi() > 0.5 * kPi + 1e-12)
    return InvalidArgument("grid.theta_in", "fabric incident directions must lie in the upper hemisphere");
  metadata.wavelengths_nm = warp.metadata().wavelengths_nm;
  metadata.convention = kFabricConvention;
  auto out = TabulatedBrdf::Create(grid, metadata);
  if (!out.ok()) return out.status();
  const size_t K = warp.bands();
  auto vals = out->mutable_values();
  auto errs = out->mutable_stderrs();
  // Thread frame at the top of the weft: x = fabric y, y = -fabric x, z = fabric z.
  auto to_weft = [](const Vec3& w) { return Vec3(w.y, -w.x, w.z); };
  auto nearest_se = [](const TabulatedBrdf& t, const Vec3& wi, const Vec3& wo, size_t k) {
    double a, b, c, d;
    AnglesFromDirection(wi, &a, &b);
    AnglesFromDirection(wo, &c, &d);
    const int ti = t.grid().theta_in.Find(a), pi = t.grid().phi_in.Find(b);
    const int to = t.grid().theta_out.Find(c), po = t.grid().phi_out.Find(d);
    if (ti < 0 || pi < 0 || to < 0 || po < 0) return 0.0;
    return static_cast<double>(t.stderr_at(ti, pi, to, po, k));
  };
  for (size_t ti = 0; ti < grid.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < grid.phi_in.bins(); ++pi) {
      const Vec3 wi = out->IncidentDirection(ti, pi);
      const double cos_i = std::max(wi.z, 1e-6);
      for (size_t to = 0; to < grid.theta_out.bins(); ++to) {
        if (grid.theta_out.centre(to) >= 0.5 * kPi) continue;  // transmission: not modelled
        for (size_t po = 0; po < grid.phi_out.bins(); ++po) {
          const Vec3 wo = out->OutgoingDirection(to, po);
          for (size_t k = 0; k < K; ++k) {
            const double f = 0.5 * (warp.Eval(wi, wo, k) + weft.Eval(to_weft(wi), to_weft(wo), k)) / cos_i;
            const double e = 0.5 * std::hypot(nearest_se(warp, wi, wo, k),
                                              nearest_se(weft, to_weft(wi), to_weft(wo), k)) / cos_i;
            const size_t idx = out->Index(ti, pi, to, po, k);
            vals[idx] = static_cast<float>(std::max(f, 0.0));
            errs[idx] = static_cast<float>(e);
          }
        }
      }
    }
  return out;
}

// ---- Monte Carlo ----

std::string FabricMcCounters::ToString() const {
  std::ostringstream s;
  s << "FabricMcCounters{rays=" << rays << ", hits=" << hits << ", top=" << escaped_top
    << ", bottom=" << escaped_bottom << ", absorbed=" << absorbed << ", roulette_kills=" << roulette_kills
    << ", lost_bounce_limit=" << lost_bounce_limit << ", lost_wrap_limit=" << lost_wrap_limit
    << ", inside_hits=" << inside_hits << ", max_bounces=" << max_bounces << "}";
  return s.str();
}

namespace {

struct CellTally {
  std::vector<double> sum, sum2;          // [out cell * K + k]
  std::vector<double> direct;             // [out cell * K + k], unscattered rays only
  std::vector<double> r, r2, t, t2;       // [k]
  FabricMcCounters c;
};

void Accumulate(FabricMcCounters& a, const FabricMcCounters& b) {
  a.rays += b.rays; a.hits += b.hits; a.escaped_top += b.escaped_top; a.escaped_bottom += b.escaped_bottom;
  a.absorbed += b.absorbed; a.roulette_kills += b.roulette_kills; a.lost_bounce_limit += b.lost_bounce_limit;
  a.lost_wrap_limit += b.lost_wrap_limit; a.inside_hits += b.inside_hits;
  a.max_bounces = std::max(a.max_bounces, b.max_bounces);
}

// Per-ray sums of the weight leaving into each outgoing cell and of R, T: with exit splitting a ray
// may contribute to many cells, and the standard errors need the per-ray totals.
class RayTally {
 public:
  RayTally(size_t n_out, size_t K) : acc_(n_out * K, 0.0), r_(K, 0.0), t_(K, 0.0), K_(K) {}
  void Add(int cell, bool top, const double* w, double scale) {
    if (cell >= 0) {
      double* a = &acc_[cell * K_];
      if (std::all_of(a, a + K_, [](double v) { return v == 0; })) touched_.push_back(cell);
      for (size_t k = 0; k < K_; ++k) a[k] += w[k] * scale;
    }
    double* rt = top ? r_.data() : t_.data();
    for (size_t k = 0; k < K_; ++k) rt[k] += w[k] * scale;
  }
  void FlushInto(CellTally* t) {
    for (int cell : touched_)
      for (size_t k = 0; k < K_; ++k) {
        double& a = acc_[cell * K_ + k];
        t->sum[cell * K_ + k] += a;
        t->sum2[cell * K_ + k] += a * a;
        a = 0;
      }
    touched_.clear();
    for (size_t k = 0; k < K_; ++k) {
      t->r[k] += r_[k]; t->r2[k] += r_[k] * r_[k]; r_[k] = 0;
      t->t[k] += t_[k]; t->t2[k] += t_[k] * t_[k]; t_[k] = 0;
    }
  }

 private:
  std::vector<double> acc_, r_, t_;
  std::vector<int> touched_;
  size_t K_;
};

void TraceCell(const TileScene& scene, const ThreadSampler& warp, const ThreadSampler& weft, const BrdfGrid& grid,
               size_t K, const FabricMcOptions& o, size_t cell, CellTally* tally) {
  const size_t n_pi = grid.phi_in.bins(), n_po = grid.phi_out.bins();
  const size_t ti = cell / n_pi, pi = cell % n_pi;
  const double s0 = Sqr(std::sin(grid.theta_in.edges()[ti])), s1 = Sqr(std::sin(grid.theta_in.edges()[ti + 1]));
  const double p0 = grid.phi_in.edges()[pi], p1 = grid.phi_in.edges()[pi + 1];
  tally->sum.assign(grid.outgoing_bins() * K, 0.0);
  tally->sum2.assign(grid.outgoing_bins() * K, 0.0);
  tally->direct.assign(grid.outgoing_bins() * K, 0.0);
  tally->r.assign(K, 0.0); tally->r2.assign(K, 0.0); tally->t.assign(K, 0.0); tally->t2.assign(K, 0.0);
  FabricMcCounters& c = tally->c;
  Rng rng(o.seed, cell, 0);
  std::vector<double> w(K), wj(K), w_next(K);
  RayTally ray(grid.outgoing_bins(), K);
  const auto& yarns = scene.geometry().yarns();
  const double off = scene.SpawnOffset();
  const int M = o.exit_splits;
  const double inv_m = 1.0 / M;
  auto out_cell = [&](const Vec3& d) {
    double th, phi;
    AnglesFromDirection(d, &th, &phi);
    const int to = grid.theta_out.Find(th), po = grid.phi_out.Find(phi);
    return to >= 0 && po >= 0 ? static_cast<int>(to * n_po + po) : -1;
  };
  for (uint64_t n = 0; n < o.photons_per_cell; ++n) {
    ++c.rays;
    // Step 1: incident direction uniform in projected solid angle over the cell (sin^2 theta
    // uniform: the flux of a uniform radiance), origin uniform above the tile.
    const double sin2 = s0 + (s1 - s0) * rng.Uniform();
    const double st = std::sqrt(sin2), ct = SafeSqrt(1 - sin2);
    const double ph = p0 + (p1 - p0) * rng.Uniform();
    const Vec3 wi(st * std::cos(ph), st * std::sin(ph), ct);
    Vec3 pos(rng.Uniform() * scene.tile_x(), rng.Uniform() * scene.tile_y(), scene.z_top() + 1.0);
    Vec3 dir = -wi;
    std::fill(w.begin(), w.end(), 1.0);
    TraceResult tr = scene.Trace(pos, dir);
    if (tr.outcome == TraceOutcome::kWrapLimit) { ++c.lost_wrap_limit; continue; }
    if (tr.outcome != TraceOutcome::kHit) {
      // Through a gap, unscattered: the direct transmission (or, for a ray launched upwards, none).
      const bool top = tr.outcome == TraceOutcome::kEscapedTop;
      ++(top ? c.escaped_top : c.escaped_bottom);
      const int oc = out_cell(dir);
      ray.Add(oc, top, w.data(), 1.0);
      if (oc >= 0)
        for (size_t k = 0; k < K; ++k) tally->direct[oc * K + k] += w[k];
      ray.FlushInto(tally);
      continue;
    }
    // Invariant: tr is a hit of the ray (pos, dir) carrying weight w after `bounce` scatterings.
    for (int bounce = 0;; ++bounce) {
      if (bounce >= o.max_bounces) { ++c.lost_bounce_limit; break; }
      // Step 2: scattering by the yarn that was hit (thread_sampler.h), split into M exits that
      // share the history: each exit that escapes is tallied with weight w f_j / M; the ray
      // continues from exit 0 if that one hits a yarn (with its full weight w f_0).
      ++c.hits;
      const TileHit h = tr.hit;
      if (Dot(dir, h.n) > 0) ++c.inside_hits;
      const ThreadSampler& s = h.thread.kind == YarnKind::kWarp ? warp : weft;
      const Vec3 axis_point = h.p - h.n * yarns[h.yarn].radius_um;
      const Vec3 wi_hit = -dir;
      bool cont = false;
      for (int j = 0; j < M; ++j) {
        std::copy(w.begin(), w.end(), wj.begin());
        const ThreadScatter sc = s.Sample(wi_hit, h.tangent, h.n, rng, wj.data());
        double wmax = 0;
        for (double v : wj) wmax = std::max(wmax, v);
        if (sc.absorbed || wmax <= 0) { if (j == 0) ++c.absorbed; continue; }
        // Step 3: Russian roulette on the largest band weight.
        if (o.roulette_threshold > 0 && wmax < o.roulette_threshold) {
          const double q = wmax / o.roulette_threshold;
          if (rng.Uniform() >= q) { if (j == 0) ++c.roulette_kills; continue; }
          for (double& v : wj) v /= q;
        }
        const Vec3 pj = axis_point + sc.n_b * (yarns[h.yarn].radius_um + off);
        const TraceResult tj = scene.Trace(pj, sc.wo);
        if (tj.outcome == TraceOutcome::kWrapLimit) { ++c.lost_wrap_limit; continue; }
        if (tj.outcome != TraceOutcome::kHit) {
          // Step 4: escape; tally the exit direction's cell.
          const bool top = tj.outcome == TraceOutcome::kEscapedTop;
          ++(top ? c.escaped_top : c.escaped_bottom);
          ray.Add(out_cell(sc.wo), top, wj.data(), inv_m);
          c.max_bounces = std::max<uint64_t>(c.max_bounces, bounce + 1);
          continue;
        }
        if (j == 0) {
          cont = true;
          tr = tj;
          pos = pj;
          dir = sc.wo;
          std::copy(wj.begin(), wj.end(), w_next.begin());
        }
      }
      if (!cont) break;
      std::swap(w, w_next);
    }
    ray.FlushInto(tally);
  }
}

}  // namespace

StatusOr<FabricMcResult> RunFabricMonteCarlo(const TileScene& scene, const ThreadSampler& warp,
                                             const ThreadSampler& weft, const BrdfGrid& grid,
                                             const std::vector<double>& wavelengths_nm,
                                             const FabricMcOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (auto st = grid.Validate(); !st.ok()) return st;
  if (grid.theta_in.hi() > 0.5 * kPi + 1e-12)
    return InvalidArgument("grid.theta_in", "fabric incident directions must lie in the upper hemisphere");
  if (grid.theta_out.lo() != 0.0 || std::abs(grid.theta_out.hi() - kPi) > 1e-12)
    return InvalidArgument("grid.theta_out", "must cover exactly [0, pi] (reflection and transmission)");
  const size_t K = wavelengths_nm.size();
  if (K == 0) return InvalidArgument("wavelengths_nm", "needs at least one band");
  if (warp.bands() != K || weft.bands() != K)
    return InvalidArgument("threads", "warp and weft samplers must have " + std::to_string(K) + " bands");
  if (o.photons_per_cell < 2) return InvalidArgument("photons_per_cell", "must be >= 2");
  if (o.threads < 1) return InvalidArgument("threads", "must be >= 1");
  if (o.max_bounces < 1) return InvalidArgument("max_bounces", "must be >= 1");
  if (o.exit_splits < 1) return InvalidArgument("exit_splits", "must be >= 1");
  const size_t n_in = grid.incident_bins(), n_out = grid.outgoing_bins();
  std::vector<int> cells = o.incident_cells;
  if (cells.empty())
    for (size_t i = 0; i < n_in; ++i) cells.push_back(static_cast<int>(i));
  for (int cidx : cells)
    if (cidx < 0 || static_cast<size_t>(cidx) >= n_in)
      return InvalidArgument("incident_cells", "cell " + std::to_string(cidx) + " outside [0, " +
                                                   std::to_string(n_in) + ")");
  FabricMcResult res;
  res.grid = grid;
  res.wavelengths_nm = wavelengths_nm;
  res.rays_per_cell = o.photons_per_cell;
  res.value.assign(n_in * n_out * K, 0.0);
  res.se.assign(n_in * n_out * K, 0.0);
  res.direct_value.assign(n_in * n_out * K, 0.0);
  res.direct_fraction.assign(n_in, 0.0);
  res.fractions.assign(n_in * K, {});
  res.incident_filled.assign(n_in, 0);

  // Workers take cells in order; each cell has its own stream, results merged per cell.
  std::vector<CellTally> tallies(cells.size());
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t j; (j = next.fetch_add(1)) < cells.size();) {
      if (o.cancel && o.cancel->load()) return;
      TraceCell(scene, warp, weft, grid, K, o, cells[j], &tallies[j]);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < o.threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (o.cancel && o.cancel->load()) return Cancelled("fabric Monte Carlo cancelled");

  const double N = static_cast<double>(o.photons_per_cell);
  auto mean_se = [N](double s, double s2, double* m, double* e) {
    *m = s / N;
    *e = std::sqrt(std::max(0.0, s2 / N - *m * *m) / (N - 1));
  };
  const size_t n_po = grid.phi_out.bins();
  for (size_t j = 0; j < cells.size(); ++j) {
    const size_t cell = cells[j];
    const CellTally& t = tallies[j];
    res.incident_filled[cell] = 1;
    Accumulate(res.counters, t.c);
    for (size_t oc = 0; oc < n_out; ++oc) {
      const size_t to = oc / n_po, po = oc % n_po;
      const double op = ProjectedSolidAngle(grid.theta_out.edges()[to], grid.theta_out.edges()[to + 1],
                                            grid.phi_out.edges()[po + 1] - grid.phi_out.edges()[po]);
      for (size_t k = 0; k < K; ++k) {
        double m, e;
        mean_se(t.sum[oc * K + k], t.sum2[oc * K + k], &m, &e);
        res.value[(cell * n_out + oc) * K + k] = m / op;
        res.se[(cell * n_out + oc) * K + k] = e / op;
        res.direct_value[(cell * n_out + oc) * K + k] = t.direct[oc * K + k] / N / op;
        if (k == 0) res.direct_fraction[cell] += t.direct[oc * K] / N;
      }
    }
    for (size_t k = 0; k < K; ++k) {
      FabricFractions& f = res.fractions[cell * K + k];
      mean_se(t.r[k], t.r2[k], &f.reflected, &f.reflected_se);
      mean_se(t.t[k], t.t2[k], &f.transmitted, &f.transmitted_se);
      f.absorbed = 1 - f.reflected - f.transmitted;
      // Per ray: a = 1 - r - t; r and t are exclusive, so var(a) <= (se_r + se_t)^2 (bound).
      f.absorbed_se = f.reflected_se + f.transmitted_se;
    }
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

StatusOr<TabulatedBrdf> FabricMcResult::ToTable(BrdfMetadata base, bool include_direct) const {
  base.wavelengths_nm = wavelengths_nm;
  base.convention = kFabricConvention;
  base.photons_per_incident_bin.assign(grid.incident_bins(), 0);
  for (size_t i = 0; i < incident_filled.size(); ++i)
    if (incident_filled[i]) base.photons_per_incident_bin[i] = rays_per_cell;
  std::vector<float> v(value.begin(), value.end()), e(se.begin(), se.end());
  if (!include_direct)
    for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(std::max(0.0, value[i] - direct_value[i]));
  auto t = TabulatedBrdf::Create(grid, std::move(base), std::move(v), std::move(e));
  if (!t.ok()) return t.status();
  double worst = 0;
  for (size_t k = 0; k < bands(); ++k) worst = std::max(worst, t->EnergyWeightedRelativeError(k));
  t->mutable_metadata().error_estimates["energy_weighted_rel_error_worst_band"] = worst;
  return t;
}

}  // namespace weft::fabric
