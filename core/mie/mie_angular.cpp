// The angular side of the Mie series: S1, S2 and the phase function from the coefficients
// a_n, b_n (BH eqs. 4.74, 4.47), one angle at a time or a batch of angles at once.
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft::mie {

using Complex = std::complex<double>;

Amplitudes MieCoefficients::AmplitudesAt(double mu) const {
  // Angular functions pi_n, tau_n by upward recurrence (BH eq. 4.47), exact at mu = +-1.
  Complex s1 = 0, s2 = 0;
  double pi_prev = 0, pi = 1;
  const int terms = static_cast<int>(a.size());
  for (int n = 1; n <= terms; ++n) {
    const double tau = n * mu * pi - (n + 1) * pi_prev;
    const double f = (2.0 * n + 1.0) / (n * (n + 1.0));
    s1 += f * (a[n - 1] * pi + b[n - 1] * tau);
    s2 += f * (a[n - 1] * tau + b[n - 1] * pi);
    const double pi_next = ((2.0 * n + 1.0) * mu * pi - (n + 1.0) * pi_prev) / n;
    pi_prev = pi;
    pi = pi_next;
  }
  return {amplitude_scale * s1, amplitude_scale * s2};
}

double MieCoefficients::Phase(double mu) const {
  // The shape always comes from a, b (which for amplitude_scale == 0 hold the limit shape), so
  // normalise with the Q_sca of those same coefficients.
  Complex s1 = 0, s2 = 0;
  double pi_prev = 0, pi = 1, sum = 0;
  const int terms = static_cast<int>(a.size());
  for (int n = 1; n <= terms; ++n) {
    const double tau = n * mu * pi - (n + 1) * pi_prev;
    const double f = (2.0 * n + 1.0) / (n * (n + 1.0));
    s1 += f * (a[n - 1] * pi + b[n - 1] * tau);
    s2 += f * (a[n - 1] * tau + b[n - 1] * pi);
    sum += (2.0 * n + 1.0) * (std::norm(a[n - 1]) + std::norm(b[n - 1]));
    const double pi_next = ((2.0 * n + 1.0) * mu * pi - (n + 1.0) * pi_prev) / n;
    pi_prev = pi;
    pi = pi_next;
  }
  // x^2 Q_sca = 2 sum; p = (|S1|^2 + |S2|^2) / (2 pi x^2 Q_sca).
  if (!(sum > 0)) return 1.0 / kFourPi;
  return (std::norm(s1) + std::norm(s2)) / (kFourPi * sum);
}

void MieCoefficients::AddPhase(const double* mus, size_t count, double weight, double* values) const {
  AddPhaseMixture({this}, {weight}, mus, count, values);
}

// On x86-64 also compiled for AVX2 (4 angles per vector instead of 2; the clone is chosen at load
// time). Each lane does the same IEEE operations in the same order (no FMA: AVX2 does not imply
// it, and contraction is off), so both clones give bit-identical results.
#if defined(__x86_64__)
#define WEFT_MIE_VECTOR_CLONES [[gnu::target_clones("avx2", "default")]]
#else
#define WEFT_MIE_VECTOR_CLONES
#endif
WEFT_MIE_VECTOR_CLONES void AddPhaseMixture(const std::vector<const MieCoefficients*>& parts,
                                            const std::vector<double>& weights, const double* mus,
                                            size_t count, double* values) {
  // The same p(mu) as Phase(), through S+ = S1 + S2 = sum f_n (a_n + b_n)(pi_n + tau_n) and
  // S- = S1 - S2 = sum f_n (a_n - b_n)(pi_n - tau_n), f_n = (2n+1)/(n(n+1)) (Wiscombe 1980):
  // |S1|^2 + |S2|^2 = (|S+|^2 + |S-|^2) / 2. Per block of angles, pi_n +- tau_n are formed once
  // for all parts (they do not depend on the sphere); each part then only accumulates its
  // constants f_n (a_n +- b_n) against them, in an inner loop over the angles with no division
  // (it vectorises).
  struct Part {
    size_t offset = 0;  // into `k`: Re, Im of f (a + b), f (a - b) per order
    int terms = 0;
    double scale = 0;  // weight / (8 pi sum), sum = x^2 Q_sca / 2 of these coefficients
  };
  thread_local std::vector<double> k;
  std::vector<Part> ps;
  ps.reserve(parts.size());
  k.clear();
  int max_terms = 0;
  for (size_t q = 0; q < parts.size(); ++q) {
    const MieCoefficients& c = *parts[q];
    const int terms = static_cast<int>(c.a.size());
    double sum = 0;
    for (int n = 1; n <= terms; ++n) sum += (2.0 * n + 1.0) * (std::norm(c.a[n - 1]) + std::norm(c.b[n - 1]));
    if (!(sum > 0)) {  // as Phase(): isotropic
      for (size_t i = 0; i < count; ++i) values[i] += weights[q] / kFourPi;
      continue;
    }
    // p = (|S1|^2 + |S2|^2) / (2 pi x^2 Q_sca) = (|S+|^2 + |S-|^2) / (8 pi sum).
    ps.push_back({k.size(), terms, weights[q] / (2.0 * kFourPi * sum)});
    for (int n = 1; n <= terms; ++n) {
      const double f = (2.0 * n + 1.0) / (n * (n + 1.0));
      const Complex p = f * (c.a[n - 1] + c.b[n - 1]), m = f * (c.a[n - 1] - c.b[n - 1]);
      k.insert(k.end(), {p.real(), p.imag(), m.real(), m.imag()});
    }
    max_terms = std::max(max_terms, terms);
  }
  if (ps.empty()) return;
  constexpr size_t kBlock = 16;
  thread_local std::vector<double> plus, minus;  // [n - 1][lane]: pi_n +- tau_n
  plus.resize(kBlock * static_cast<size_t>(max_terms));
  minus.resize(kBlock * static_cast<size_t>(max_terms));
  for (size_t start = 0; start < count; start += kBlock) {
    const size_t len = std::min(kBlock, count - start);
    // Unused lanes of the last block run at mu = 0 and are not read back.
    double mu[kBlock], pi[kBlock], pi_prev[kBlock];
    for (size_t j = 0; j < kBlock; ++j) {
      mu[j] = j < len ? mus[start + j] : 0.0;
      pi[j] = 1;
      pi_prev[j] = 0;
    }
    for (int n = 1; n <= max_terms; ++n) {
      const double dn = n, dn1 = n + 1.0, inv_n = 1.0 / n;
      double* __restrict pl = &plus[kBlock * static_cast<size_t>(n - 1)];
      double* __restrict mi = &minus[kBlock * static_cast<size_t>(n - 1)];
      for (size_t j = 0; j < kBlock; ++j) {
        // tau_n = n mu pi_n - (n+1) pi_{n-1};  pi_{n+1} = ((2n+1) mu pi_n - (n+1) pi_{n-1}) / n
        //                                              = (tau_n + (n+1) mu pi_n) / n.
        const double mp = mu[j] * pi[j];
        const double tau = dn * mp - dn1 * pi_prev[j];
        pl[j] = pi[j] + tau;
        mi[j] = pi[j] - tau;
        const double next = (tau + dn1 * mp) * inv_n;
        pi_prev[j] = pi[j];
        pi[j] = next;
      }
    }
    for (const Part& part : ps) {
      double sp_re[kBlock] = {}, sp_im[kBlock] = {}, sm_re[kBlock] = {}, sm_im[kBlock] = {};
      const double* kn = &k[part.offset];
      for (int n = 0; n < part.terms; ++n, kn += 4) {
        const double p_re = kn[0], p_im = kn[1], m_re = kn[2], m_im = kn[3];
        const double* pl = &plus[kBlock * static_cast<size_t>(n)];
        const double* mi = &minus[kBlock * static_cast<size_t>(n)];
        for (size_t j = 0; j < kBlock; ++j) {
          sp_re[j] += p_re * pl[j];
          sp_im[j] += p_im * pl[j];
          sm_re[j] += m_re * mi[j];
          sm_im[j] += m_im * mi[j];
        }
      }
      for (size_t j = 0; j < len; ++j) {
        values[start + j] +=
            part.scale * (sp_re[j] * sp_re[j] + sp_im[j] * sp_im[j] + sm_re[j] * sm_re[j] + sm_im[j] * sm_im[j]);
      }
    }
  }
}

}  // namespace weft::mie
