#include "core/weave/spline.h"

#include <algorithm>
#include <cmath>

namespace weft {
namespace {

// Solves A x = rhs for a small dense system (Gaussian elimination with partial pivoting); A is the
// cyclic spline matrix, strictly diagonally dominant, so pivoting is only a safeguard.
void SolveDense(std::vector<double> a, int n, std::vector<Vec3>& rhs) {
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::fabs(a[r * n + c]) > std::fabs(a[p * n + c])) p = r;
    if (p != c) {
      for (int k = 0; k < n; ++k) std::swap(a[c * n + k], a[p * n + k]);
      std::swap(rhs[c], rhs[p]);
    }
    const double inv = 1.0 / a[c * n + c];
    for (int r = c + 1; r < n; ++r) {
      const double f = a[r * n + c] * inv;
      if (f == 0) continue;
      for (int k = c; k < n; ++k) a[r * n + k] -= f * a[c * n + k];
      rhs[r] -= rhs[c] * f;
    }
  }
  for (int c = n - 1; c >= 0; --c) {
    Vec3 s = rhs[c];
    for (int k = c + 1; k < n; ++k) s -= rhs[k] * a[c * n + k];
    rhs[c] = s / a[c * n + c];
  }
}

}  // namespace

StatusOr<PeriodicSpline3> PeriodicSpline3::Create(const std::vector<double>& knots,
                                                  const std::vector<Vec3>& points, double period,
                                                  const Vec3& period_vector, const std::string& field) {
  if (points.empty()) return InvalidArgument(field, "needs at least one control point");
  if (knots.size() != points.size()) {
    return InvalidArgument(field, "knots and points differ in length (" + std::to_string(knots.size()) +
                                      " vs " + std::to_string(points.size()) + ")");
  }
  if (!(period > 0) || !std::isfinite(period)) return InvalidArgument(field, "period must be finite and > 0");
  if (!IsFinite(period_vector)) return InvalidArgument(field, "period vector must be finite");
  for (size_t k = 0; k < knots.size(); ++k) {
    if (!std::isfinite(knots[k]) || !IsFinite(points[k])) {
      return InvalidArgument(field + "[" + std::to_string(k) + "]", "must be finite");
    }
    if (k > 0 && knots[k] < knots[k - 1]) {
      return InvalidArgument(field + "[" + std::to_string(k) + "]", "knots must be non-decreasing");
    }
  }
  if (knots.back() - knots.front() >= period) {
    return InvalidArgument(field, "knots must span less than one period");
  }
  if (points.size() > 1024) return InvalidArgument(field, "at most 1024 control points");

  PeriodicSpline3 s;
  s.period_ = period;
  s.period_vector_ = period_vector;
  const double t0 = knots.front();
  const double merge_eps = 1e-12 * period;
  // Merge runs of coincident knots (also across the seam) into one point at their mean.
  std::vector<double> kt;
  std::vector<Vec3> kp;
  std::vector<int> count;
  for (size_t k = 0; k < knots.size(); ++k) {
    const Vec3 q = points[k] - period_vector * ((knots[k] - t0) / period);
    if (!kt.empty() && knots[k] - kt.back() / count.back() <= merge_eps) {
      kt.back() += knots[k];
      kp.back() += q;
      ++count.back();
    } else {
      kt.push_back(knots[k]);
      kp.push_back(q);
      count.push_back(1);
    }
  }
  for (size_t k = 0; k < kt.size(); ++k) {
    kt[k] /= count[k];
    kp[k] = kp[k] / count[k];
  }
  if (kt.size() > 1 && kt.front() + period - kt.back() <= merge_eps) {
    // The last point coincides with the first one of the next period.
    const double w0 = count.front(), w1 = count.back();
    kp.front() = (kp.front() * w0 + kp.back() * w1) / (w0 + w1);
    kt.pop_back();
    kp.pop_back();
  }
  // Re-anchor the drift on the first merged knot so Eval's drift term matches q_.
  const double t0m = kt.front();
  for (size_t k = 0; k < kt.size(); ++k) kp[k] += period_vector * ((t0m - t0) / period);
  s.knots_ = kt;
  s.q_ = kp;
  const int n = static_cast<int>(kt.size());
  s.m_.assign(n, Vec3());
  if (n == 1) return s;  // a single point per period: the straight line along T

  // Cyclic system: h_{k-1} M_{k-1} + 2 (h_{k-1} + h_k) M_k + h_k M_{k+1}
  //              = 6 ((q_{k+1} - q_k) / h_k - (q_k - q_{k-1}) / h_{k-1}).
  auto h = [&](int k) {
    return k == n - 1 ? kt[0] + period - kt[n - 1] : kt[k + 1] - kt[k];
  };
  std::vector<double> a(static_cast<size_t>(n) * n, 0.0);
  std::vector<Vec3> rhs(n);
  for (int k = 0; k < n; ++k) {
    const int km = (k + n - 1) % n, kp1 = (k + 1) % n;
    const double hm = h(km), hk = h(k);
    a[k * n + km] += hm;
    a[k * n + k] += 2 * (hm + hk);
    a[k * n + kp1] += hk;
    rhs[k] = ((s.q_[kp1] - s.q_[k]) / hk - (s.q_[k] - s.q_[km]) / hm) * 6.0;
  }
  SolveDense(std::move(a), n, rhs);
  s.m_ = rhs;
  return s;
}

StatusOr<PeriodicSpline3> PeriodicSpline3::ChordLength(const std::vector<Vec3>& points,
                                                       const Vec3& period_vector,
                                                       const std::string& field) {
  if (points.empty()) return InvalidArgument(field, "needs at least one control point");
  std::vector<double> knots(points.size(), 0.0);
  for (size_t k = 1; k < points.size(); ++k) knots[k] = knots[k - 1] + Length(points[k] - points[k - 1]);
  const double closing = Length(points.front() + period_vector - points.back());
  const double period = knots.back() + closing;
  if (!(period > 0)) return InvalidArgument(field, "all control points coincide and the period vector is zero");
  return Create(knots, points, period, period_vector, field);
}

PeriodicSpline3::Local PeriodicSpline3::Locate(double t) const {
  const double t0 = knots_.front();
  const double shift = t - t0;
  double r = shift - period_ * std::floor(shift / period_);
  if (r >= period_) r = 0;  // round-off at the seam
  const double tr = t0 + r;
  const int n = static_cast<int>(knots_.size());
  int k = static_cast<int>(std::upper_bound(knots_.begin(), knots_.end(), tr) - knots_.begin()) - 1;
  k = std::clamp(k, 0, n - 1);
  const double tk = knots_[k];
  const double tk1 = (k == n - 1) ? t0 + period_ : knots_[k + 1];
  const double hk = tk1 - tk;
  Local loc;
  loc.k = k;
  loc.h = hk;
  loc.a = (tk1 - tr) / hk;
  loc.b = 1 - loc.a;
  loc.shift = shift;
  return loc;
}

Vec3 PeriodicSpline3::Eval(double t) const {
  const Local l = Locate(t);
  const Vec3 drift = period_vector_ * (l.shift / period_);
  const int n = size();
  if (n == 1) return q_[0] + drift;
  const int k1 = (l.k + 1) % n;
  const double h2 = l.h * l.h / 6.0;
  const Vec3 p = q_[l.k] * l.a + q_[k1] * l.b +
                 (m_[l.k] * (l.a * l.a * l.a - l.a) + m_[k1] * (l.b * l.b * l.b - l.b)) * h2;
  return p + drift;
}

Vec3 PeriodicSpline3::Derivative(double t) const {
  const Local l = Locate(t);
  const Vec3 drift = period_vector_ / period_;
  const int n = size();
  if (n == 1) return drift;
  const int k1 = (l.k + 1) % n;
  const Vec3 d = (q_[k1] - q_[l.k]) / l.h +
                 (m_[k1] * (3 * l.b * l.b - 1) - m_[l.k] * (3 * l.a * l.a - 1)) * (l.h / 6.0);
  return d + drift;
}

Vec3 PeriodicSpline3::SecondDerivative(double t) const {
  const Local l = Locate(t);
  const int n = size();
  if (n == 1) return Vec3();
  const int k1 = (l.k + 1) % n;
  return m_[l.k] * l.a + m_[k1] * l.b;
}

void PeriodicSpline3::EvalAll(double t, Vec3* p, Vec3* d1, Vec3* d2) const {
  const Local l = Locate(t);
  const int n = size();
  if (n == 1) {
    *p = q_[0] + period_vector_ * (l.shift / period_);
    *d1 = period_vector_ / period_;
    *d2 = Vec3();
    return;
  }
  const int k1 = (l.k + 1) % n;
  const double h2 = l.h * l.h / 6.0;
  *p = q_[l.k] * l.a + q_[k1] * l.b + (m_[l.k] * (l.a * l.a * l.a - l.a) + m_[k1] * (l.b * l.b * l.b - l.b)) * h2 +
       period_vector_ * (l.shift / period_);
  *d1 = (q_[k1] - q_[l.k]) / l.h + (m_[k1] * (3 * l.b * l.b - 1) - m_[l.k] * (3 * l.a * l.a - 1)) * (l.h / 6.0) +
        period_vector_ / period_;
  *d2 = m_[l.k] * l.a + m_[k1] * l.b;
}

}  // namespace weft
