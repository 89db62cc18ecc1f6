#include "core/brdf/tabulated_brdf.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/base/check.h"
#include "core/base/math.h"

namespace weft {
namespace {

// Tolerance on "one full turn" for phi axes given as decimal text.
constexpr double kTurnTolerance = 1e-9;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

Status ValidateEdges(const std::vector<double>& e, const std::string& field) {
  if (e.size() < 2) return InvalidArgument(field, "needs at least 2 edges (1 bin), got " + std::to_string(e.size()));
  for (size_t i = 0; i < e.size(); ++i) {
    if (!std::isfinite(e[i])) return InvalidArgument(field + "[" + std::to_string(i) + "]", "must be finite");
    if (i > 0 && !(e[i] > e[i - 1])) {
      return InvalidArgument(field + "[" + std::to_string(i) + "]",
                             "edges must be strictly increasing, got " + Num(e[i - 1]) + " then " + Num(e[i]));
    }
  }
  return Status::Ok();
}

// Linear interpolation weights along one axis: value = (1 - t) v[i0] + t v[i1].
struct Lerp {
  size_t i0 = 0, i1 = 0;
  double t = 0;
};

// Returns false if `a` is outside a theta axis.
bool AxisLerp(const BrdfAxis& ax, double a, Lerp* out) {
  const size_t n = ax.bins();
  if (ax.periodic()) {
    const double lo = ax.lo();
    a -= kTwoPi * std::floor((a - lo) / kTwoPi);
    if (n == 1) {
      *out = {0, 0, 0};
      return true;
    }
    if (a < ax.centre(0)) a += kTwoPi;
    // Centres c_0 .. c_{n-1}, then c_n = c_0 + 2 pi closes the circle.
    for (size_t j = 0; j < n; ++j) {
      const double c0 = ax.centre(j);
      const double c1 = (j + 1 < n) ? ax.centre(j + 1) : ax.centre(0) + kTwoPi;
      if (a < c1 || j + 1 == n) {
        out->i0 = j;
        out->i1 = (j + 1) % n;
        out->t = Clamp((a - c0) / (c1 - c0), 0.0, 1.0);
        return true;
      }
    }
  }
  if (!(a >= ax.lo() && a <= ax.hi())) return false;
  // Centres first..last take part. If pi/2 is an inner edge, interpolation stays on the query's side
  // of the horizon (theta == pi/2 counts as upper): reflection and transmission, or light from above
  // and from below, are never blended.
  size_t first = 0, last = n - 1;
  const int h = ax.horizon_edge();
  if (h > 0) {
    if (a <= 0.5 * kPi) {
      last = size_t(h) - 1;
    } else {
      first = size_t(h);
    }
  }
  if (first == last || a <= ax.centre(first)) {
    *out = {first, first, 0};
    return true;
  }
  if (a >= ax.centre(last)) {
    *out = {last, last, 0};
    return true;
  }
  // The centres are increasing: find j with c_j <= a < c_{j+1}.
  size_t lo = first, hi = last;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (ax.centre(mid) <= a ? lo : hi) = mid;
  }
  out->i0 = lo;
  out->i1 = hi;
  out->t = (a - ax.centre(lo)) / (ax.centre(hi) - ax.centre(lo));
  return true;
}

// Integral of |cos theta| sin theta over [a, b], split at pi/2: {upper part, lower part}.
// sin^2 b - sin^2 a = sin(b - a) sin(b + a) avoids cancellation for narrow bins.
void CosWeights(double a, double b, double* upper, double* lower) {
  constexpr double kHalfPi = 0.5 * kPi;
  auto d = [](double x, double y) { return 0.5 * std::sin(y - x) * std::sin(y + x); };
  *upper = (a < kHalfPi) ? d(a, std::min(b, kHalfPi)) : 0.0;
  *lower = (b > kHalfPi) ? d(b, std::max(a, kHalfPi)) : 0.0;
}

}  // namespace

// ---- BrdfAxis ----

StatusOr<BrdfAxis> BrdfAxis::Theta(std::vector<double> edges, const std::string& field) {
  WEFT_RETURN_IF_ERROR(ValidateEdges(edges, field));
  if (edges.front() < 0 || edges.back() > kPi) {
    return InvalidArgument(field, "theta edges must lie in [0, pi], got [" + Num(edges.front()) + ", " +
                                      Num(edges.back()) + "]");
  }
  return BrdfAxis(Kind::kTheta, std::move(edges));
}

StatusOr<BrdfAxis> BrdfAxis::Phi(std::vector<double> edges, const std::string& field) {
  WEFT_RETURN_IF_ERROR(ValidateEdges(edges, field));
  if (edges.front() < -kTwoPi || edges.front() > kTwoPi) {
    return InvalidArgument(field, "first phi edge must lie in [-2 pi, 2 pi], got " + Num(edges.front()));
  }
  if (std::abs(edges.back() - edges.front() - kTwoPi) > kTurnTolerance) {
    return InvalidArgument(field, "phi edges must span one full turn (last - first = 2 pi), got " +
                                      Num(edges.back() - edges.front()));
  }
  return BrdfAxis(Kind::kPhi, std::move(edges));
}

BrdfAxis BrdfAxis::UniformTheta(double lo, double hi, int n) {
  WEFT_CHECK(n >= 1 && lo >= 0 && hi <= kPi && hi > lo);
  std::vector<double> e(n + 1);
  for (int i = 0; i <= n; ++i) e[i] = lo + (hi - lo) * i / n;
  e[n] = hi;
  return BrdfAxis(Kind::kTheta, std::move(e));
}

BrdfAxis BrdfAxis::UniformPhi(int n, double offset) {
  WEFT_CHECK(n >= 1 && offset >= -kTwoPi && offset <= kTwoPi);
  std::vector<double> e(n + 1);
  for (int i = 0; i <= n; ++i) e[i] = offset + kTwoPi * i / n;
  e[n] = offset + kTwoPi;
  return BrdfAxis(Kind::kPhi, std::move(e));
}

BrdfAxis::BrdfAxis(Kind kind, std::vector<double> edges) : kind_(kind), edges_(std::move(edges)) {
  if (kind_ != Kind::kTheta) return;
  for (size_t i = 1; i + 1 < edges_.size(); ++i) {
    if (std::abs(edges_[i] - 0.5 * kPi) <= 1e-12) horizon_ = int(i);
  }
}

int BrdfAxis::Find(double a) const {
  if (edges_.size() < 2 || !std::isfinite(a)) return -1;
  if (periodic()) {
    a -= kTwoPi * std::floor((a - lo()) / kTwoPi);
  } else if (a < lo() || a > hi()) {
    return -1;
  }
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), a);
  const int i = static_cast<int>(it - edges_.begin()) - 1;
  return std::clamp(i, 0, static_cast<int>(bins()) - 1);
}

std::string BrdfAxis::ToString() const {
  std::ostringstream s;
  s << (periodic() ? "phi" : "theta") << "[" << bins() << " bins";
  if (!edges_.empty()) s << ", " << Num(lo()) << ".." << Num(hi()) << " rad";
  s << "]";
  return s.str();
}

// ---- BrdfGrid ----

Status BrdfGrid::Validate() const {
  const struct {
    const BrdfAxis* axis;
    BrdfAxis::Kind kind;
    const char* name;
  } axes[] = {{&theta_in, BrdfAxis::Kind::kTheta, "grid.theta_in"},
              {&phi_in, BrdfAxis::Kind::kPhi, "grid.phi_in"},
              {&theta_out, BrdfAxis::Kind::kTheta, "grid.theta_out"},
              {&phi_out, BrdfAxis::Kind::kPhi, "grid.phi_out"}};
  for (const auto& a : axes) {
    if (a.axis->bins() == 0) return InvalidArgument(a.name, "axis has no bins");
    if (a.axis->kind() != a.kind) {
      return InvalidArgument(a.name, std::string("must be a ") +
                                         (a.kind == BrdfAxis::Kind::kTheta ? "theta" : "phi") + " axis");
    }
  }
  return Status::Ok();
}

BrdfGrid BrdfGrid::ThreadGrid(int n_theta, int n_phi) {
  return {BrdfAxis::UniformTheta(0, kPi, 2 * n_theta), BrdfAxis::UniformPhi(n_phi),
          BrdfAxis::UniformTheta(0, 0.5 * kPi, n_theta), BrdfAxis::UniformPhi(n_phi)};
}

BrdfGrid BrdfGrid::FabricGrid(int n_theta, int n_phi) {
  return {BrdfAxis::UniformTheta(0, 0.5 * kPi, n_theta), BrdfAxis::UniformPhi(n_phi),
          BrdfAxis::UniformTheta(0, kPi, 2 * n_theta), BrdfAxis::UniformPhi(n_phi)};
}

// ---- metadata ----

uint64_t BrdfMetadata::total_photons() const {
  uint64_t t = 0;
  for (uint64_t p : photons_per_incident_bin) t += p;
  return t;
}

Status ValidateBrdfMetadata(const BrdfMetadata& m, size_t incident_bins) {
  if (m.wavelengths_nm.empty()) return InvalidArgument("metadata.wavelengths_nm", "needs at least one band");
  for (size_t i = 0; i < m.wavelengths_nm.size(); ++i) {
    const double w = m.wavelengths_nm[i];
    const std::string f = "metadata.wavelengths_nm[" + std::to_string(i) + "]";
    if (!std::isfinite(w) || w <= 0) return InvalidArgument(f, "must be finite and > 0, got " + Num(w));
    if (i > 0 && !(w > m.wavelengths_nm[i - 1])) return InvalidArgument(f, "must be strictly increasing");
  }
  if (m.convention.empty()) return InvalidArgument("metadata.convention", "must name the frame/convention");
  if (m.value_units.empty()) return InvalidArgument("metadata.value_units", "must not be empty");
  if (!m.photons_per_incident_bin.empty() && m.photons_per_incident_bin.size() != incident_bins) {
    return InvalidArgument("metadata.photons_per_incident_bin",
                           "must be empty or have one count per incident bin (" + std::to_string(incident_bins) +
                               "), got " + std::to_string(m.photons_per_incident_bin.size()));
  }
  for (const auto& [k, v] : m.error_estimates) {
    if (k.empty()) return InvalidArgument("metadata.error_estimates", "keys must not be empty");
    for (unsigned char c : k) {
      if (c < 0x20) return InvalidArgument("metadata.error_estimates", "key has a control character");
    }
    if (!std::isfinite(v)) return InvalidArgument("metadata.error_estimates." + k, "must be finite");
  }
  return Status::Ok();
}

std::string HemisphericalResult::ToString() const {
  return "{R=" + Num(reflectance) + "+-" + Num(reflectance_stderr) + ", T=" + Num(transmittance) + "+-" +
         Num(transmittance_stderr) + "}";
}

// ---- TabulatedBrdf ----

StatusOr<TabulatedBrdf> TabulatedBrdf::Create(BrdfGrid grid, BrdfMetadata metadata) {
  WEFT_RETURN_IF_ERROR(grid.Validate());
  const size_t n = grid.incident_bins() * grid.outgoing_bins() * metadata.wavelengths_nm.size();
  return Create(std::move(grid), std::move(metadata), std::vector<float>(n, 0.0f), std::vector<float>(n, 0.0f));
}

StatusOr<TabulatedBrdf> TabulatedBrdf::Create(BrdfGrid grid, BrdfMetadata metadata, std::vector<float> values,
                                              std::vector<float> stderrs) {
  TabulatedBrdf t(std::move(grid), std::move(metadata), std::move(values), std::move(stderrs));
  WEFT_RETURN_IF_ERROR(t.Validate());
  return t;
}

Status TabulatedBrdf::Validate() const {
  WEFT_RETURN_IF_ERROR(grid_.Validate());
  WEFT_RETURN_IF_ERROR(ValidateBrdfMetadata(metadata_, grid_.incident_bins()));
  const size_t n = grid_.incident_bins() * grid_.outgoing_bins() * bands();
  if (values_.size() != n) {
    return InvalidArgument("values", "expected " + std::to_string(n) + " = theta_in x phi_in x theta_out x "
                                     "phi_out x bands entries, got " + std::to_string(values_.size()));
  }
  if (stderrs_.size() != n) {
    return InvalidArgument("stderrs", "expected " + std::to_string(n) + " entries, got " +
                                          std::to_string(stderrs_.size()));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values_[i]) || values_[i] < 0) {
      return InvalidArgument("values[" + std::to_string(i) + "]", "must be finite and >= 0, got " + Num(values_[i]));
    }
    if (!std::isfinite(stderrs_[i]) || stderrs_[i] < 0) {
      return InvalidArgument("stderrs[" + std::to_string(i) + "]", "must be finite and >= 0, got " + Num(stderrs_[i]));
    }
  }
  return Status::Ok();
}

double TabulatedBrdf::EvalAngles(double theta_i, double phi_i, double theta_o, double phi_o, size_t band,
                                 BrdfInterpolation mode) const {
  WEFT_DCHECK(band < bands());
  if (mode == BrdfInterpolation::kNearest) {
    const int ti = grid_.theta_in.Find(theta_i), pi = grid_.phi_in.Find(phi_i);
    const int to = grid_.theta_out.Find(theta_o), po = grid_.phi_out.Find(phi_o);
    if (ti < 0 || pi < 0 || to < 0 || po < 0) return 0.0;
    return value(ti, pi, to, po, band);
  }
  Lerp l[4];
  if (!AxisLerp(grid_.theta_in, theta_i, &l[0]) || !AxisLerp(grid_.phi_in, phi_i, &l[1]) ||
      !AxisLerp(grid_.theta_out, theta_o, &l[2]) || !AxisLerp(grid_.phi_out, phi_o, &l[3])) {
    return 0.0;
  }
  // Sum over the 16 corners; corners with zero weight are skipped so that a query on a bin centre
  // returns the stored value exactly.
  double sum = 0;
  for (int c = 0; c < 16; ++c) {
    double w = 1;
    size_t idx[4];
    for (int k = 0; k < 4; ++k) {
      const bool upper = (c >> k) & 1;
      w *= upper ? l[k].t : 1.0 - l[k].t;
      idx[k] = upper ? l[k].i1 : l[k].i0;
    }
    if (w == 0) continue;
    sum += w * value(idx[0], idx[1], idx[2], idx[3], band);
  }
  return sum;
}

double TabulatedBrdf::Eval(const Vec3& wi, const Vec3& wo, size_t band, BrdfInterpolation mode) const {
  double ti, pi, to, po;
  AnglesFromDirection(wi, &ti, &pi);
  AnglesFromDirection(wo, &to, &po);
  return EvalAngles(ti, pi, to, po, band, mode);
}

double TabulatedBrdf::EvalInPlane(double theta_i, double phi_i, double theta_o_signed, size_t band,
                                  BrdfInterpolation mode) const {
  const double phi_o = theta_o_signed < 0 ? phi_i : phi_i + kPi;
  return EvalAngles(theta_i, phi_i, std::abs(theta_o_signed), phi_o, band, mode);
}

HemisphericalResult TabulatedBrdf::Hemispherical(size_t ti, size_t pi, size_t band) const {
  HemisphericalResult r;
  double var_r = 0, var_t = 0;
  const auto& th = grid_.theta_out.edges();
  const auto& ph = grid_.phi_out.edges();
  for (size_t to = 0; to < grid_.theta_out.bins(); ++to) {
    double up, down;
    CosWeights(th[to], th[to + 1], &up, &down);
    for (size_t po = 0; po < grid_.phi_out.bins(); ++po) {
      const double dphi = ph[po + 1] - ph[po];
      const double f = value(ti, pi, to, po, band), se = stderr_at(ti, pi, to, po, band);
      r.reflectance += f * up * dphi;
      r.transmittance += f * down * dphi;
      var_r += Sqr(se * up * dphi);
      var_t += Sqr(se * down * dphi);
    }
  }
  r.reflectance_stderr = std::sqrt(var_r);
  r.transmittance_stderr = std::sqrt(var_t);
  return r;
}

double TabulatedBrdf::EnergyWeightedRelativeError(size_t band) const {
  const auto& th = grid_.theta_out.edges();
  const auto& ph = grid_.phi_out.edges();
  double wsum = 0, acc = 0;
  for (size_t ti = 0; ti < grid_.theta_in.bins(); ++ti) {
    for (size_t pi = 0; pi < grid_.phi_in.bins(); ++pi) {
      for (size_t to = 0; to < grid_.theta_out.bins(); ++to) {
        double up, down;
        CosWeights(th[to], th[to + 1], &up, &down);
        for (size_t po = 0; po < grid_.phi_out.bins(); ++po) {
          const double f = value(ti, pi, to, po, band);
          if (f <= 0) continue;
          const double w = f * (up + down) * (ph[po + 1] - ph[po]);
          wsum += w;
          acc += w * Sqr(stderr_at(ti, pi, to, po, band) / f);
        }
      }
    }
  }
  return wsum > 0 ? std::sqrt(acc / wsum) : 0.0;
}

Vec3 TabulatedBrdf::IncidentDirection(size_t ti, size_t pi) const {
  return DirectionFromAngles(grid_.theta_in.centre(ti), grid_.phi_in.centre(pi));
}

Vec3 TabulatedBrdf::OutgoingDirection(size_t to, size_t po) const {
  return DirectionFromAngles(grid_.theta_out.centre(to), grid_.phi_out.centre(po));
}

std::string TabulatedBrdf::ToString() const {
  std::ostringstream s;
  s << "TabulatedBrdf{convention=" << metadata_.convention << ", theta_in=" << grid_.theta_in.ToString()
    << ", phi_in=" << grid_.phi_in.ToString() << ", theta_out=" << grid_.theta_out.ToString()
    << ", phi_out=" << grid_.phi_out.ToString() << ", bands=" << bands();
  if (bands() > 0) s << " (" << Num(metadata_.wavelengths_nm.front()) << ".." << Num(metadata_.wavelengths_nm.back()) << " nm)";
  s << ", units=" << metadata_.value_units << ", photons=" << metadata_.total_photons()
    << ", model=" << metadata_.model_version << "}";
  return s.str();
}

Vec3 DirectionFromAngles(double theta, double phi) {
  const double st = std::sin(theta);
  return {st * std::cos(phi), st * std::sin(phi), std::cos(theta)};
}

void AnglesFromDirection(const Vec3& w, double* theta, double* phi) {
  // atan2 of the in-plane length is accurate near both poles, unlike acos(z).
  *theta = std::atan2(std::sqrt(w.x * w.x + w.y * w.y), w.z);
  double p = std::atan2(w.y, w.x);
  if (p < 0) p += kTwoPi;
  if (p >= kTwoPi) p = 0;
  *phi = p;
}

}  // namespace weft
