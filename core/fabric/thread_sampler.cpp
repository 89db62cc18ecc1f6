#include "core/fabric/thread_sampler.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/base/math.h"

namespace weft::fabric {

StatusOr<ThreadSampler> ThreadSampler::Build(const TabulatedBrdf& table, const ThreadSamplerOptions& o) {
  if (table.metadata().convention != kThreadConvention)
    return InvalidArgument("thread_table.convention",
                           "must be " + std::string(kThreadConvention) + ", got " + table.metadata().convention);
  const BrdfGrid& g = table.grid();
  if (g.theta_out.lo() != 0.0 || std::abs(g.theta_out.hi() - 0.5 * kPi) > 1e-12)
    return InvalidArgument("thread_table.grid.theta_out", "must cover exactly [0, pi/2]");
  if (g.theta_in.lo() != 0.0 || std::abs(g.theta_in.hi() - kPi) > 1e-12)
    return InvalidArgument("thread_table.grid.theta_in", "must cover exactly [0, pi]");
  ThreadSampler s;
  s.bands_ = table.bands();
  s.n_alpha_ = o.alpha_bins > 0 ? o.alpha_bins : static_cast<int>(g.theta_in.bins());
  s.n_psi_ = o.psi_bins > 0 ? o.psi_bins : static_cast<int>(g.phi_out.bins());
  if (!o.albedo.empty() && o.albedo.size() != s.bands_ * s.n_alpha_)
    return InvalidArgument("albedo", "needs alpha_bins * bands = " + std::to_string(s.bands_ * s.n_alpha_) +
                                         " entries, got " + std::to_string(o.albedo.size()));
  const TabulatedBrdf* local = o.local_part;
  if (local) {
    const BrdfGrid& lg = local->grid();
    if (local->bands() != table.bands() || lg.theta_in.edges() != g.theta_in.edges() ||
        lg.phi_in.edges() != g.phi_in.edges() || lg.theta_out.edges() != g.theta_out.edges() ||
        lg.phi_out.edges() != g.phi_out.edges())
      return InvalidArgument("local_part", "must have the grid and bands of the thread table");
  }
  // The transported part: table - local part (>= 0 up to float round-off).
  auto transported = [&](size_t ti, size_t pi, size_t to, size_t po, size_t k) {
    const double v = table.value(ti, pi, to, po, k);
    return local ? std::max(0.0, v - local->value(ti, pi, to, po, k)) : v;
  };
  s.theta_out_ = g.theta_out;
  s.phi_out_ = g.phi_out;
  s.theta_in_ = g.theta_in;
  s.phi_in_ = g.phi_in;
  const size_t n_to = g.theta_out.bins(), n_po = g.phi_out.bins(), K = s.bands_;
  s.entries_per_alpha_ = static_cast<size_t>(s.n_psi_) * n_to * n_po;
  s.cdf_.assign(s.n_alpha_ * s.entries_per_alpha_, 0.0);
  s.factor_.assign(s.n_alpha_ * s.entries_per_alpha_ * K, 0.0f);
  s.total_.assign(s.n_alpha_ * K, 0.0);
  s.empty_.assign(s.n_alpha_, 1);
  const double dpsi = 2 * kPi / s.n_psi_;
  std::vector<double> omega_perp(n_to * n_po);
  for (size_t to = 0; to < n_to; ++to) {
    const double t0 = g.theta_out.edges()[to], t1 = g.theta_out.edges()[to + 1];
    for (size_t po = 0; po < n_po; ++po) {
      const double dphi = g.phi_out.edges()[po + 1] - g.phi_out.edges()[po];
      omega_perp[to * n_po + po] = 0.5 * (Sqr(std::sin(t1)) - Sqr(std::sin(t0))) * dphi;
    }
  }
  std::vector<double> w(s.entries_per_alpha_ * K);
  const int M = std::max(1, o.subsamples);
  for (int a = 0; a < s.n_alpha_; ++a) {
    const double a0 = a * kPi / s.n_alpha_, a1 = (a + 1) * kPi / s.n_alpha_;
    // Average over the inclination bin in solid angle (weight sin a da): the 1/sin a of the density
    // cancels, leaving f cos theta_o da dpsi / 2 / (cos a0 - cos a1).
    const double norm = 1.0 / (2 * (std::cos(a0) - std::cos(a1)));
    const double da = (a1 - a0) / M, dps = dpsi / M;
    // Step 1: weights per entry and band, M x M midpoints per (inclination, psi) bin, each looked up
    // in the table cell holding wi_B.
    std::fill(w.begin(), w.end(), 0.0);
    std::vector<double> tot(K, 0.0), local_tot(K, 0.0);
    for (int p = 0; p < s.n_psi_; ++p)
      for (int ja = 0; ja < M; ++ja)
        for (int jp = 0; jp < M; ++jp) {
          const double alpha = a0 + (ja + 0.5) * da, psi = p * dpsi + (jp + 0.5) * dps;
          const double sa = std::sin(alpha), ca = std::cos(alpha);
          const Vec3 wi_b(ca, sa * std::sin(psi), sa * std::cos(psi));
          double th, ph;
          AnglesFromDirection(wi_b, &th, &ph);
          const int ti = g.theta_in.Find(th), pi = g.phi_in.Find(ph);
          if (ti < 0 || pi < 0) continue;
          for (size_t to = 0; to < n_to; ++to)
            for (size_t po = 0; po < n_po; ++po) {
              const size_t e = (static_cast<size_t>(p) * n_to + to) * n_po + po;
              const double c = omega_perp[to * n_po + po] * da * dps * norm;
              for (size_t k = 0; k < K; ++k) {
                const double v = transported(ti, pi, to, po, k) * c;
                w[e * K + k] += v;
                tot[k] += v;
                if (local) local_tot[k] += local->value(ti, pi, to, po, k) * c;
              }
            }
        }
    // Step 2: optional rescaling to the given albedos.
    for (size_t k = 0; k < K; ++k) {
      double scale = 1.0;
      if (!o.albedo.empty()) {
        const double target = o.albedo[a * K + k];
        if (!(target >= 0) || !std::isfinite(target))
          return InvalidArgument("albedo[" + std::to_string(a * K + k) + "]", "must be finite and >= 0");
        scale = tot[k] > 0 ? std::max(0.0, target - local_tot[k]) / tot[k] : 0.0;
      }
      for (size_t e = 0; e < s.entries_per_alpha_; ++e) w[e * K + k] *= scale;
      s.total_[a * K + k] = tot[k] * scale;
    }
    // Step 3: band-mean CDF and per-band factors w_b / P.
    double sum = 0;
    for (size_t e = 0; e < s.entries_per_alpha_; ++e) {
      double m = 0;
      for (size_t k = 0; k < K; ++k) m += w[e * K + k];
      sum += m / K;
      s.cdf_[a * s.entries_per_alpha_ + e] = sum;
    }
    if (!(sum > 0)) continue;
    s.empty_[a] = 0;
    for (size_t e = 0; e < s.entries_per_alpha_; ++e) {
      double& c = s.cdf_[a * s.entries_per_alpha_ + e];
      c /= sum;
      double m = 0;
      for (size_t k = 0; k < K; ++k) m += w[e * K + k];
      m /= K;
      if (m <= 0) continue;
      const double P = m / sum;
      for (size_t k = 0; k < K; ++k)
        s.factor_[(a * s.entries_per_alpha_ + e) * K + k] = static_cast<float>(w[e * K + k] / P);
    }
    s.cdf_[(a + 1) * s.entries_per_alpha_ - 1] = 1.0;
  }
  s.total_mean_.assign(s.n_alpha_, 0.0);
  for (int a = 0; a < s.n_alpha_; ++a) {
    if (s.empty_[a]) continue;
    for (size_t k = 0; k < K; ++k) s.total_mean_[a] += s.total_[a * K + k] / K;
  }
  if (local) s.BuildLocal(*local, omega_perp);
  return s;
}

void ThreadSampler::BuildLocal(const TabulatedBrdf& local, const std::vector<double>& omega_perp) {
  // Per incident cell above A's tangent plane: the ordinary BRDF f_beam / mean cos theta_i of the
  // cell (mean uniform in solid angle, the meaning of the table's cell average), times the exact
  // projected solid angle of each outgoing cell: the probability of leaving into that cell.
  const BrdfGrid& g = local.grid();
  const size_t n_ti = g.theta_in.bins(), n_pi = g.phi_in.bins(), n_out = g.outgoing_bins(), K = bands_;
  local_cdf_.assign(n_ti * n_pi * n_out, 0.0);
  local_factor_.assign(n_ti * n_pi * n_out * K, 0.0f);
  local_total_.assign(n_ti * n_pi * K, 0.0);
  local_mean_.assign(n_ti * n_pi, 0.0);
  const size_t n_po = g.phi_out.bins();
  std::vector<double> w(n_out * K);
  for (size_t ti = 0; ti < n_ti; ++ti) {
    const double t0 = g.theta_in.edges()[ti], t1 = g.theta_in.edges()[ti + 1];
    if (t1 > 0.5 * kPi + 1e-12) continue;  // light from behind A's tangent plane cannot enter at A
    const double mean_cos = (Sqr(std::sin(t1)) - Sqr(std::sin(t0))) / (2 * (std::cos(t0) - std::cos(t1)));
    for (size_t pi = 0; pi < n_pi; ++pi) {
      const size_t cell = ti * n_pi + pi;
      double sum = 0;
      for (size_t e = 0; e < n_out; ++e) {
        double m = 0;
        for (size_t k = 0; k < K; ++k) {
          const double v = std::max(0.0, static_cast<double>(local.value(ti, pi, e / n_po, e % n_po, k))) / mean_cos * omega_perp[e];
          w[e * K + k] = v;
          local_total_[cell * K + k] += v;
          m += v / K;
        }
        sum += m;
        local_cdf_[cell * n_out + e] = sum;
      }
      local_mean_[cell] = sum;
      if (!(sum > 0)) continue;
      for (size_t e = 0; e < n_out; ++e) {
        local_cdf_[cell * n_out + e] /= sum;
        double m = 0;
        for (size_t k = 0; k < K; ++k) m += w[e * K + k] / K;
        if (m <= 0) continue;
        for (size_t k = 0; k < K; ++k)
          local_factor_[(cell * n_out + e) * K + k] = static_cast<float>(w[e * K + k] * sum / m);
      }
      local_cdf_[(cell + 1) * n_out - 1] = 1.0;
    }
  }
}

int ThreadSampler::LocalCell(const Vec3& wi_local) const {
  double th, ph;
  AnglesFromDirection(wi_local, &th, &ph);
  const int ti = theta_in_.Find(th), pi = phi_in_.Find(ph);
  if (ti < 0 || pi < 0) return -1;
  return ti * static_cast<int>(phi_in_.bins()) + pi;
}

double ThreadSampler::LocalAlbedo(const Vec3& wi_local, size_t band) const {
  if (local_total_.empty()) return 0;
  const int c = LocalCell(wi_local);
  return c < 0 ? 0.0 : local_total_[c * bands_ + band];
}

int ThreadSampler::AlphaBin(double alpha) const {
  const int a = static_cast<int>(alpha / kPi * n_alpha_);
  return std::clamp(a, 0, n_alpha_ - 1);
}

double ThreadSampler::ExitAngleProbability(int a, int p) const {
  if (empty_[a]) return 0;
  const size_t per_psi = entries_per_alpha_ / n_psi_;
  const double* cdf = &cdf_[a * entries_per_alpha_];
  const double hi = cdf[(p + 1) * per_psi - 1];
  const double lo = p == 0 ? 0.0 : cdf[p * per_psi - 1];
  return hi - lo;
}

ThreadScatter ThreadSampler::Sample(const Vec3& wi, const Vec3& t, Rng& rng, double* weight) const {
  const Vec3 perp = wi - t * std::clamp(Dot(wi, t), -1.0, 1.0);
  const double lp = Length(perp);
  return Sample(wi, t, lp > 1e-9 ? perp / lp : Frame::FromNormal(t).s, rng, weight);
}

ThreadScatter ThreadSampler::Sample(const Vec3& wi, const Vec3& t, const Vec3& n_hit, Rng& rng,
                                    double* weight) const {
  const double ca = std::clamp(Dot(wi, t), -1.0, 1.0);
  const int a = AlphaBin(std::acos(ca));
  // Transverse frame: e1 towards the light's side, e2 = t x e1.
  Vec3 perp = wi - t * ca;
  const double lp = Length(perp);
  Vec3 e1 = lp > 1e-9 ? perp / lp : Frame::FromNormal(t).s;
  const Vec3 e2 = Cross(t, e1);
  ThreadScatter out{e1, wi, false};
  // Which part: local (exit at the hit) with probability m_L / (m_L + m_T), band means of the
  // local albedo at this entry and of the transported albedo at this inclination.
  int lcell = -1;
  double m_local = 0;
  if (has_local_part()) {
    const Vec3 wi_local(Dot(wi, t), Dot(wi, Cross(n_hit, t)), Dot(wi, n_hit));
    lcell = LocalCell(wi_local);
    if (lcell >= 0) m_local = local_mean_[lcell];
  }
  const double m_transport = total_mean_[a];
  if (!(m_local + m_transport > 0)) {
    out.absorbed = true;
    for (size_t k = 0; k < bands_; ++k) weight[k] = 0;
    return out;
  }
  const double q = m_local / (m_local + m_transport);
  const bool take_local = q >= 1 || (q > 0 && rng.Uniform() < q);
  const size_t n_to = theta_out_.bins(), n_po = phi_out_.bins();
  size_t to, po;
  Vec3 n_b;
  if (take_local) {
    const size_t n_out = n_to * n_po;
    const double* cdf = &local_cdf_[lcell * n_out];
    size_t e = std::upper_bound(cdf, cdf + n_out, rng.Uniform()) - cdf;
    e = std::min(e, n_out - 1);
    const float* f = &local_factor_[(lcell * n_out + e) * bands_];
    for (size_t k = 0; k < bands_; ++k) weight[k] *= f[k] / q;
    to = e / n_po;
    po = e % n_po;
    n_b = n_hit;
  } else {
    // Entry by inverse CDF (binary search), skipping zero-probability entries.
    const double* cdf = &cdf_[a * entries_per_alpha_];
    const double u = rng.Uniform();
    size_t e = std::upper_bound(cdf, cdf + entries_per_alpha_, u) - cdf;
    e = std::min(e, entries_per_alpha_ - 1);
    const float* f = &factor_[(a * entries_per_alpha_ + e) * bands_];
    const double inv = q > 0 ? 1 / (1 - q) : 1.0;
    for (size_t k = 0; k < bands_; ++k) weight[k] *= f[k] * inv;
    const size_t p = e / (n_to * n_po);
    to = (e / n_po) % n_to;
    po = e % n_po;
    // Exit position: psi uniform in its bin.
    const double psi = (p + rng.Uniform()) * 2 * kPi / n_psi_;
    n_b = e1 * std::cos(psi) + e2 * std::sin(psi);
  }
  // Exit direction: uniform in projected solid angle over the cell.
  const double s0 = Sqr(std::sin(theta_out_.edges()[to])), s1 = Sqr(std::sin(theta_out_.edges()[to + 1]));
  const double sin2 = s0 + (s1 - s0) * rng.Uniform();
  const double st = std::sqrt(sin2), ct = SafeSqrt(1 - sin2);
  const double ph = phi_out_.edges()[po] + (phi_out_.edges()[po + 1] - phi_out_.edges()[po]) * rng.Uniform();
  const Vec3 y_b = Cross(n_b, t);
  out.n_b = n_b;
  out.wo = Normalize(t * (st * std::cos(ph)) + y_b * (st * std::sin(ph)) + n_b * std::max(ct, 1e-9));
  return out;
}

std::string ThreadSampler::ToString() const {
  std::ostringstream s;
  s << "ThreadSampler{bands=" << bands_ << ", alpha_bins=" << n_alpha_ << ", psi_bins=" << n_psi_
    << ", entries_per_alpha=" << entries_per_alpha_ << "}";
  return s.str();
}

StatusOr<TabulatedBrdf> ThreadSurfacePart(const thread::ThreadJob& job, const TabulatedBrdf& table) {
  const BrdfGrid& g = table.grid();
  if (job.grid.incident_bins() != g.incident_bins() || job.grid.outgoing_bins() != g.outgoing_bins() ||
      job.grid.theta_in.edges() != g.theta_in.edges() || job.grid.phi_out.edges() != g.phi_out.edges())
    return InvalidArgument("thread_table.grid", "the table's grid is not the thread job's grid");
  BrdfMetadata m = table.metadata();
  m.model_version += " (surface part)";
  auto out = TabulatedBrdf::Create(g, m);
  if (!out.ok()) return out.status();
  if (!job.effects.surface) return out;
  const std::vector<double> surf = thread::SurfaceTable(g, job.model.surface, 2);
  auto v = out->mutable_values();
  const size_t K = table.bands();
  for (size_t c = 0; c < surf.size(); ++c)
    for (size_t k = 0; k < K; ++k) v[c * K + k] = static_cast<float>(surf[c]);
  return out;
}

}  // namespace weft::fabric
