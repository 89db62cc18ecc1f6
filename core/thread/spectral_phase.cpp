#include "core/thread/spectral_phase.h"

#include <algorithm>
#include <cmath>

#include "core/base/math.h"
#include "core/thread/vec4.h"

namespace weft::thread {
namespace {

using namespace vec4;  // the batch kernels' vector type and helpers

// SampleAt's solve within the sampled intervals (see there), 4 samples per vector: the same
// operations lane by lane, both branches computed and the scalar code's choice selected.
// In: u and the interval's ends (cdf c0, c1, density v0, v1, mu m0, m1), n4 a multiple of 4.
constexpr vec4::Const4 kZero = vec4::Constant4(0.0), kOne = vec4::Constant4(1.0),
                      kMinusOne = vec4::Constant4(-1.0), kTwoPi4 = vec4::Constant4(kTwoPi),
                      kTiny = vec4::Constant4(1e-300), kLinear = vec4::Constant4(1e-12),
                      kFour = vec4::Constant4(4.0), kTwo = vec4::Constant4(2.0), kHalf = vec4::Constant4(0.5);

#define WEFT_SOLVE_IN_INTERVALS(TARGET, NAME, SQRT)                                                \
  TARGET void NAME##SolveInIntervals(const double* u, const double* c0, const double* c1,         \
                                     const double* v0, const double* v1, const double* m0,         \
                                     const double* m1, double* mu, size_t n4) {                    \
    const V4 zero = kZero(), one = kOne(), mone = kMinusOne();                                    \
    for (size_t i = 0; i < n4; i += 4) {                                                          \
      const V4 vc0 = Load4(c0 + i), vc1 = Load4(c1 + i), vv0 = Load4(v0 + i);                     \
      const V4 vm0 = Load4(m0 + i), vdm = Load4(m1 + i) - vm0;                                    \
      const V4 va = (kHalf() * (Load4(v1 + i) - vv0)) / vdm;                                      \
      const V4 target = (Load4(u + i) - vc0) / kTwoPi4();                                    \
      /* std::abs(a) dm < 1e-12 std::max(v0, 1e-300): the linear case */                         \
      const V4 absa = va < zero ? -va : va;                                                       \
      const V4 floor = vv0 < kTiny() ? kTiny() : vv0;                               \
      const M4 lin = absa * vdm < kLinear() * floor;                                          \
      const V4 s_lin = target / vv0;                                                              \
      /* disc = std::max(0.0, v0 v0 + 4 a target); s = 2 target / (v0 + sqrt(disc)) */           \
      const V4 x = vv0 * vv0 + kFour() * va * target;                                         \
      const V4 disc = zero < x ? x : zero;                                                        \
      const V4 s_q = (kTwo() * target) / (vv0 + SQRT(disc));                                 \
      V4 s = lin ? s_lin : s_q;                                                                   \
      s = s > zero ? (s > vdm ? vdm : s) : zero;       /* Clamp(s, 0, dm), NaN -> 0 */            \
      V4 r = vm0 + s;                                                                             \
      r = r < mone ? mone : (r > one ? one : r);       /* Clamp(., -1, 1) */                      \
      vec4::Store4(mu + i, vc1 > vc0 ? r : vm0);       /* !(c1 > c0): the node's mu */             \
    }                                                                                             \
  }

WEFT_SOLVE_IN_INTERVALS(, Portable, SqrtSse2)
#if defined(__x86_64__)
WEFT_SOLVE_IN_INTERVALS([[gnu::target("avx2")]], Avx2, SqrtAvx2)
#endif
#undef WEFT_SOLVE_IN_INTERVALS

using SolveKernel = void (*)(const double*, const double*, const double*, const double*, const double*,
                             const double*, const double*, double*, size_t);

}  // namespace

StatusOr<SpectralPhaseTable> SpectralPhaseTable::Build(
    const std::vector<std::shared_ptr<const PhaseFunction>>& phases, int n_uniform) {
  if (phases.empty()) return InvalidArgument("phases", "at least one band is required");
  if (n_uniform < 16) return InvalidArgument("n_uniform", "must be >= 16");
  SpectralPhaseTable t;
  t.bands_ = phases.size();
  for (const auto& p : phases) t.identical_ = t.identical_ && p.get() == phases[0].get();

  // Nodes in theta: geometric near both poles, uniform in between; mu = cos theta, increasing.
  const double dtheta = kPi / n_uniform;
  std::vector<double> thetas;
  for (double th = 1e-5; th < dtheta; th *= 1.5) thetas.push_back(th);
  for (int i = 1; i < n_uniform; ++i) thetas.push_back(i * dtheta);
  for (double th = 1e-5; th < dtheta; th *= 1.5) thetas.push_back(kPi - th);
  std::sort(thetas.begin(), thetas.end());
  t.mus_.push_back(-1.0);
  for (auto it = thetas.rbegin(); it != thetas.rend(); ++it) {
    const double mu = std::cos(*it);
    if (mu > t.mus_.back() && mu < 1.0) t.mus_.push_back(mu);
  }
  t.mus_.push_back(1.0);

  const size_t n = t.mus_.size(), nb = t.bands_;
  t.values_.assign(n * nb, 0.0);
  t.cdf_.assign(n * nb, 0.0);
  t.g_.assign(nb, 0.0);
  IsotropicPhase iso;
  for (size_t b = 0; b < nb; ++b) {
    const PhaseFunction& src = phases[b] ? *phases[b] : static_cast<const PhaseFunction&>(iso);
    for (size_t i = 0; i < n; ++i) {
      const double v = src.Eval(t.mus_[i]);
      if (!std::isfinite(v) || v < 0)
        return InvalidArgument("phase[" + std::to_string(b) + "]", "density not finite or negative");
      t.values_[i * nb + b] = v;
    }
    // Normalise the interpolant; its CDF and mean cosine (trapezoid is exact for linear pieces).
    double total = 0, first = 0;
    for (size_t i = 0; i + 1 < n; ++i) {
      const double dm = t.mus_[i + 1] - t.mus_[i];
      const double v0 = t.values_[i * nb + b], v1 = t.values_[(i + 1) * nb + b];
      total += 0.5 * (v0 + v1) * dm;
      // integral of mu * (linear) over the interval, exact.
      const double m0 = t.mus_[i], m1 = t.mus_[i + 1];
      first += dm * (v0 * (2 * m0 + m1) + v1 * (m0 + 2 * m1)) / 6.0;
    }
    if (!(total > 0)) return InvalidArgument("phase[" + std::to_string(b) + "]", "density is zero");
    const double scale = 1.0 / (kTwoPi * total);
    double acc = 0;
    for (size_t i = 0; i < n; ++i) {
      t.values_[i * nb + b] *= scale;
      if (i > 0) {
        acc += 0.5 * (t.values_[(i - 1) * nb + b] + t.values_[i * nb + b]) * kTwoPi *
               (t.mus_[i] - t.mus_[i - 1]);
      }
      t.cdf_[b * n + i] = acc;
    }
    for (size_t i = 0; i < n; ++i) t.cdf_[b * n + i] /= acc;  // remove round-off: cdf(1) = 1
    t.g_[b] = first / total;
    t.g_error_ = std::max(t.g_error_, std::abs(t.g_[b] - src.MeanCosine()));
  }
  // Guide tables (see the header): upper_bound positions at the guide points.
  t.mu_guide_.resize(kGuide + 1);
  for (size_t j = 0; j <= kGuide; ++j) {
    const double x = -1.0 + static_cast<double>(j) * 2.0 / static_cast<double>(kGuide);
    t.mu_guide_[j] = static_cast<uint32_t>(std::upper_bound(t.mus_.begin(), t.mus_.end(), x) - t.mus_.begin());
  }
  t.cdf_guide_.resize(nb * (kCdfGuide + 1));
  for (size_t b = 0; b < nb; ++b) {
    const double* cdf = &t.cdf_[b * n];
    for (size_t j = 0; j <= kCdfGuide; ++j) {
      const double u = static_cast<double>(j) / static_cast<double>(kCdfGuide);
      t.cdf_guide_[b * (kCdfGuide + 1) + j] = static_cast<uint32_t>(std::upper_bound(cdf, cdf + n, u) - cdf);
    }
  }
  t.cnodes_.resize(nb * n);
  for (size_t b = 0; b < nb; ++b) {
    for (size_t i = 0; i < n; ++i) t.cnodes_[b * n + i] = {t.cdf_[b * n + i], t.values_[i * nb + b]};
  }
  // Ratio bounds (see the header): the least v_k / v_h over the nodes with v_h > 0 (a node with
  // v_h = 0 bounds nothing: the ratio is unbounded above there, or both vanish and the adjacent
  // interval's ratio is its other node's).
  t.ratio_min_.assign(nb * nb, HUGE_VAL);
  for (size_t i = 0; i < n; ++i) {
    const double* v = &t.values_[i * nb];
    for (size_t h = 0; h < nb; ++h) {
      if (!(v[h] > 0)) continue;
      for (size_t k = 0; k < nb; ++k) t.ratio_min_[h * nb + k] = std::min(t.ratio_min_[h * nb + k], v[k] / v[h]);
    }
  }
  for (size_t h = 0; h < nb; ++h) t.ratio_min_[h * nb + h] = 1.0;
  t.min_ratio_ = *std::min_element(t.ratio_min_.begin(), t.ratio_min_.end());
  t.ratio_group_ = nb <= 16 ? 1 : std::max<size_t>(4, (nb + 63) / 64);
  const size_t ng = (nb + t.ratio_group_ - 1) / t.ratio_group_;
  t.group_ratio_min_.assign(ng * nb, HUGE_VAL);
  for (size_t h = 0; h < nb; ++h) {
    for (size_t k = 0; k < nb; ++k) {
      double& m = t.group_ratio_min_[(k / t.ratio_group_) * nb + h];
      m = std::min(m, t.ratio_min_[h * nb + k]);
    }
  }
  t.own_group_ratio_min_.resize(nb);
  for (size_t h = 0; h < nb; ++h) t.own_group_ratio_min_[h] = t.group_ratio_min_[(h / t.ratio_group_) * nb + h];
  t.mu_guide_[0] = 0;  // a valid lower bound for any argument (also below the guide's range)
  for (size_t b = 0; b < nb; ++b) t.cdf_guide_[b * (kCdfGuide + 1)] = 0;
  const bool lo_fits = n - 2 <= kBinLoMask;
  t.batch_guide_.resize(nb * kCdfGuide);
  for (size_t b = 0; b < nb; ++b) {
    for (size_t j = 0; j < kCdfGuide; ++j) {
      // The sample's upper_bound position lies in [g0, g1], its interval is that minus 1, clamped.
      const size_t g0 = t.cdf_guide_[b * (kCdfGuide + 1) + j], g1 = t.cdf_guide_[b * (kCdfGuide + 1) + j + 1];
      const size_t lo = g0 == 0 ? 0 : std::min(g0 - 1, n - 2);
      uint32_t kind = kBinSearch;
      if (!lo_fits) {
        t.batch_guide_[b * kCdfGuide + j] = static_cast<uint16_t>(kBinSearch << kBinLoBits);
        continue;
      }
      if (g1 == g0 || (g1 == g0 + 1 && (g0 == 0 || g0 == n - 1))) {
        kind = kBinFixed;  // positions g0 (and g0 + 1) give lo after the clamp
      } else if (g1 == g0 + 1) {
        kind = kBinStep;  // 1 <= g0 <= n - 2: g0 (u < cdf[g0]) -> lo = g0 - 1, g0 + 1 -> lo + 1
      }
      t.batch_guide_[b * kCdfGuide + j] = static_cast<uint16_t>(lo | (kind << kBinLoBits));
    }
  }
  return t;
}

size_t SpectralPhaseTable::Interval(double mu) const {
  // Guide bin j with x_j <= mu < x_{j+1}, x_j = -1 + 2 j / kGuide (exact in binary); the node
  // sought (first with mus_ > mu) lies in [mu_guide_[j], mu_guide_[j + 1]].
  const double scale = 0.5 * static_cast<double>(kGuide);
  if (!(mu >= -1.0)) mu = -1.0;  // (NaN too)
  size_t j = static_cast<size_t>(std::clamp((mu + 1.0) * scale, 0.0, static_cast<double>(kGuide - 1)));
  while (j > 0 && mu < -1.0 + static_cast<double>(j) / scale) --j;
  while (j + 1 < kGuide && mu >= -1.0 + static_cast<double>(j + 1) / scale) ++j;
  const auto first = mus_.begin() + mu_guide_[j], last = mus_.begin() + mu_guide_[j + 1];
  const auto it = std::upper_bound(first, last, mu);
  const size_t pos = static_cast<size_t>(it - mus_.begin());
  const size_t i = pos == 0 ? 0 : pos - 1;
  return std::min(i, mus_.size() - 2);
}

double SpectralPhaseTable::Eval(size_t b, double mu) const {
  if (!(mu >= -1.0 && mu <= 1.0)) return 0.0;
  const size_t i = Interval(mu);
  const double t = (mu - mus_[i]) / (mus_[i + 1] - mus_[i]);
  return values_[i * bands_ + b] * (1 - t) + values_[(i + 1) * bands_ + b] * t;
}

SpectralPhaseTable::Rows SpectralPhaseTable::Locate(double mu) const {
  mu = Clamp(mu, -1.0, 1.0);
  const size_t i = Interval(mu);
  const double t = (mu - mus_[i]) / (mus_[i + 1] - mus_[i]);
  return {&values_[i * bands_], &values_[(i + 1) * bands_], t};
}

void SpectralPhaseTable::EvalAll(double mu, double* out) const {
  const Rows r = Locate(mu);
  const double t = r.t;
  for (size_t b = 0; b < bands_; ++b) out[b] = r.v0[b] * (1 - t) + r.v1[b] * t;
}

double SpectralPhaseTable::Sample(size_t b, double u) const {
  size_t lo;
  return SampleAt(b, u, &lo);
}

double SpectralPhaseTable::SampleRows(size_t b, double u, Rows* rows) const {
  size_t lo;
  const double mu = SampleAt(b, u, &lo);
  // mu lies in [mus_[lo], mus_[lo + 1]] up to the rounding of mus_[lo] + s: then the interval
  // is Interval(mu)'s, or its neighbour when mu is a node, where both give the node's value
  // exactly (weight 0 or 1). Otherwise search as Locate does. (The nodes' mu and dm are the
  // sampling nodes' copies of mus_[lo], mus_[lo + 1] - mus_[lo]: the same bits.)
  *rows = RowsAt(b, mu, lo);
  return mu;
}

SpectralPhaseTable::Rows SpectralPhaseTable::RowsAt(size_t b, double mu, size_t lo) const {
  const double m0 = mus_[lo], m1 = mus_[lo + 1];
  if (mu >= m0 && mu <= m1) return {&values_[lo * bands_], &values_[(lo + 1) * bands_], (mu - m0) / (m1 - m0)};
  return Locate(mu);
}

size_t SpectralPhaseTable::IntervalIn(size_t b, size_t j, uint32_t entry, double u) const {
  const size_t n = mus_.size();
  const CdfNode* nodes = &cnodes_[b * n];
  const size_t l = entry & kBinLoMask;
  const uint32_t kind = entry >> kBinLoBits;
  if (kind == kBinSearch) {
    // The first CDF node > u lies in [guide[j], guide[j + 1]] (the nodes the bin holds).
    const uint32_t* guide = &cdf_guide_[b * (kCdfGuide + 1)];
    const size_t pos = static_cast<size_t>(std::upper_bound(nodes + guide[j], nodes + guide[j + 1], u,
                                                            [](double x, const CdfNode& c) { return x < c.cdf; }) -
                                           nodes);
    return pos == 0 ? 0 : std::min(pos - 1, n - 2);
  }
  // kBinStep: the position is g0 + 1 (interval l + 1) when u >= the CDF at g0 = l + 1; kBinFixed: l.
  return l + static_cast<size_t>(kind & static_cast<uint32_t>(!(u < nodes[l + 1].cdf)));
}

void SpectralPhaseTable::SampleBatch(size_t b, const double* u, size_t count, double* mu,
                                     uint32_t* lo) const {
  // SampleAt in passes: for up to 64 samples their batch_guide_ entries prefetched, then read and
  // the two nodes of each bin's first interval prefetched; then per 16 samples each one's interval
  // (that one or the next, without a branch, or a search in the ~4 % of bins that hold more than
  // one node) and its ends gathered, and the solve in vectors.
  static const SolveKernel solve = WEFT_VEC4_PICK(&Avx2SolveInIntervals, &PortableSolveInIntervals);
  constexpr size_t kChunk = 16;
  const size_t n = mus_.size();
  const CdfNode* nodes = &cnodes_[b * n];
  const double* mus = mus_.data();
  const uint16_t* bguide = &batch_guide_[b * kCdfGuide];
  // The table reads of up to kAhead samples are issued before any is used (a caller with all
  // of a collision's samples at hand passes them in one call: their misses then overlap).
  constexpr size_t kAhead = 64;
  uint32_t bin[kAhead], first[kAhead];
  for (size_t at = 0; at < count; at += kChunk) {
    const size_t m = std::min(kChunk, count - at), m4 = (m + 3) & ~size_t{3};
    const double* uu = u + at;
    if (at % kAhead == 0) {
      const size_t ma = std::min(kAhead, count - at);
      for (size_t i = 0; i < ma; ++i) {
        bin[i] = static_cast<uint32_t>(GuideBin(uu[i]));
        __builtin_prefetch(&bguide[bin[i]]);
      }
      for (size_t i = 0; i < ma; ++i) {
        // The interval of the bin's start (the sample's, or the one before it), and its kind.
        const uint32_t g = bguide[bin[i]];
        first[i] = g;
        const size_t l = g & kBinLoMask;
        __builtin_prefetch(&nodes[l]);
        __builtin_prefetch(&nodes[l + 1]);
      }
    }
    const uint32_t* cbin = bin + at % kAhead;
    const uint32_t* cfirst = first + at % kAhead;
    alignas(32) double us[kChunk], c0[kChunk], c1[kChunk], v0[kChunk], v1[kChunk], m0[kChunk], m1[kChunk],
        out[kChunk];
    for (size_t i = 0; i < m; ++i) {
      const size_t l = IntervalIn(b, cbin[i], cfirst[i], uu[i]);
      lo[at + i] = static_cast<uint32_t>(l);
      us[i] = uu[i];
      c0[i] = nodes[l].cdf;
      c1[i] = nodes[l + 1].cdf;
      v0[i] = nodes[l].v;
      v1[i] = nodes[l + 1].v;
      m0[i] = mus[l];
      m1[i] = mus[l + 1];
    }
    for (size_t i = m; i < m4; ++i) {  // harmless padding
      us[i] = c0[i] = m0[i] = 0.0;
      c1[i] = v0[i] = v1[i] = m1[i] = 1.0;
    }
    solve(us, c0, c1, v0, v1, m0, m1, out, m4);
    for (size_t i = 0; i < m; ++i) mu[at + i] = out[i];
  }
}

void SpectralPhaseTable::SampleRowsBatch(size_t b, const double* u, size_t count, double* mu,
                                         Rows* rows) const {
  for (size_t i = 0; i < count; ++i) PrefetchGuide(b, u[i]);
  for (size_t i = 0; i < count; ++i) PrefetchNode(b, u[i]);  // the node and both rows
  for (size_t i = 0; i < count; ++i) mu[i] = SampleRows(b, u[i], &rows[i]);
}

double SpectralPhaseTable::SampleAt(size_t b, double u, size_t* lo_out) const {
  const size_t n = mus_.size();
  const CdfNode* nodes = &cnodes_[b * n];
  const size_t j = GuideBin(u);
  const size_t lo = IntervalIn(b, j, batch_guide_[b * kCdfGuide + j], u);
  *lo_out = lo;
  const double c0 = nodes[lo].cdf, c1 = nodes[lo + 1].cdf;
  const double v0 = nodes[lo].v, m0 = mus_[lo], dm = mus_[lo + 1] - m0;
  const double a = 0.5 * (nodes[lo + 1].v - v0) / dm;  // the quadratic's coefficient
  // Within the interval the CDF is c0 + 2 pi (v0 s + (v1 - v0) s^2 / (2 dm)), s = mu - mu_lo.
  // Solve for s with the cancellation-free quadratic form.
  const double target = (u - c0) / kTwoPi;
  if (!(c1 > c0)) return m0;
  double s;
  if (std::abs(a) * dm < 1e-12 * std::max(v0, 1e-300)) {
    s = target / v0;
  } else {
    const double disc = std::max(0.0, v0 * v0 + 4 * a * target);
    s = 2 * target / (v0 + std::sqrt(disc));
  }
  // (0 / 0 when u lies on a node of zero density: the node itself.)
  return Clamp(m0 + (s > 0 ? std::min(s, dm) : 0.0), -1.0, 1.0);
}

}  // namespace weft::thread
