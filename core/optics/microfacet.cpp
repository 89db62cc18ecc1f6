#include "core/optics/microfacet.h"

#include <cmath>
#include <cstdio>

#include "core/base/check.h"
#include "core/base/math.h"

namespace weft {
namespace {

constexpr double kSqrtPi = 1.7724538509055160273;
constexpr double kInvSqrtPi = 1.0 / kSqrtPi;
// Beyond |x| = 26 erfc(x) and exp(-x^2) are below 1e-295: the slope samplers stop there.
constexpr double kSlopeLimit = 26.0;
// Smallest probability handed to the inverse CDFs (u == 0 would map to an infinite slope).
constexpr double kMinProbability = 1e-300;

// x with Q(x) = p for the standard normal upper tail Q, 0 < p <= 0.5: the rational approximation
// of Abramowitz & Stegun (1964), eq. 26.2.23, |error| < 4.5e-4. Only a starting point for the
// iterations below, which make the results exact to round-off.
double NormalUpperQuantileApprox(double p) {
  const double t = std::sqrt(-2.0 * std::log(p));
  return t - (2.515517 + t * (0.802853 + t * 0.010328)) /
                 (1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308)));
}

// Approximate erfcinv(z) for z in (0, 1]: erfc(y) = 2 Q(y sqrt 2), so y = Q^-1(z / 2) / sqrt 2.
double ErfcInvApprox(double z) { return NormalUpperQuantileApprox(0.5 * z) * 0.70710678118654752; }

bool AlphaValid(double a) {
  return std::isfinite(a) && a >= MicrofacetDistribution::kMinAlpha &&
         a <= MicrofacetDistribution::kMaxAlpha;
}

// Standard normal-like deviate with density exp(-y^2) / sqrt(pi) (variance 1/2) from u in [0, 1):
// y = -erfcinv(2u) below the median, +erfcinv(2(1 - u)) above it (both arguments exact).
double SampleHalfVarianceGaussian(double u) {
  if (u < 0.5) return -ErfcInv(std::fmax(2.0 * u, kMinProbability));
  return ErfcInv(std::fmax(2.0 * (1.0 - u), kMinProbability));
}

}  // namespace

const char* MicrofacetModelName(MicrofacetModel model) {
  return model == MicrofacetModel::kBeckmann ? "beckmann" : "ggx";
}

double ErfcInv(double z) {
  if (!(z > 0)) return INFINITY;
  if (!(z < 2)) return -INFINITY;
  if (z > 1.0) return -ErfcInv(2.0 - z);
  if (z == 1.0) return 0.0;
  // Halley's iteration on f(x) = erfc(x) - z from the A&S starting point: with
  // f' = -2/sqrt(pi) exp(-x^2) and f'' = -2 x f', the step is r / (1 + x r), r = f / f'.
  // Convergence is cubic; from a start within 4.5e-4 two or three steps reach round-off.
  double x = ErfcInvApprox(z);
  for (int i = 0; i < 8; ++i) {
    const double r = (std::erfc(x) - z) / (-2.0 * kInvSqrtPi * std::exp(-x * x));
    const double step = r / (1.0 + x * r);
    x -= step;
    if (std::fabs(step) <= 1e-15 * (1.0 + x)) break;
  }
  return x;
}

Point2 SampleBeckmannVisibleSlopes(double cos_theta, Point2 u) {
  cos_theta = Clamp(cos_theta, 0.0, 1.0);
  const double sin_theta = SafeSqrt(1.0 - cos_theta * cos_theta);
  // x slope: density (cos t - x sin t) exp(-x^2) on x < cot t, CDF up to a constant
  // C(x) = cos t sqrt(pi)/2 erfc(-x) + sin t exp(-x^2) / 2 (every term >= 0: no cancellation).
  auto cdf = [&](double x) {
    return cos_theta * 0.5 * kSqrtPi * std::erfc(-x) + sin_theta * 0.5 * std::exp(-x * x);
  };
  double lo = -kSlopeLimit;
  double hi = kSlopeLimit;
  if (sin_theta > 0 && cos_theta < kSlopeLimit * sin_theta) hi = cos_theta / sin_theta;
  const double target = std::fmax(u.x, kMinProbability) * cdf(hi);
  double x;
  if (target <= cdf(lo)) {
    x = lo;
  } else {
    // Solve h(x) = ln C(x) - ln target = 0. The density is log-concave (ln of a positive linear
    // function minus x^2), hence so is its CDF (Prekopa): h is concave and increasing, smooth
    // and close to quadratic in the tails, where Halley's iteration converges fast.
    // The start is the quantile of the Gaussian exp(-x^2) (the exact answer at normal
    // incidence, up to the approximation's 3e-4); a bracket [lo, hi] with bisection guards the
    // steps where the density vanishes (x -> cot t) or underflows.
    const double log_target = std::log(target);
    const double ux = std::fmax(u.x, kMinProbability);
    x = Clamp(ux < 0.5 ? -ErfcInvApprox(2.0 * ux) : ErfcInvApprox(2.0 * (1.0 - ux)), lo, hi);
    if (x == hi) x = 0.5 * (lo + hi);
    for (int i = 0; i < 100; ++i) {
      const double c = cdf(x);
      const double h = std::log(c) - log_target;
      if (h == 0) break;
      if (h < 0)
        lo = x;
      else
        hi = x;
      // Halley's step with h' = p / C and h'' = p' / C - h'^2, p the density.
      const double g = std::exp(-x * x);
      const double density = (cos_theta - x * sin_theta) * g;
      const double d1 = density / c;
      const double d2 = (-sin_theta - 2.0 * x * (cos_theta - x * sin_theta)) * g / c - d1 * d1;
      const double denom = d1 - 0.5 * h * d2 / d1;
      const double tol = 1e-14 * (1.0 + std::fabs(x));
      if (density > 0 && denom > 0) {
        const double next = x - h / denom;
        // A step below the tolerance has converged, even if round-off puts it on the bracket.
        if (std::fabs(next - x) <= tol) {
          x = next;
          break;
        }
        if (next > lo && next < hi) {
          x = next;
          continue;
        }
      }
      x = 0.5 * (lo + hi);
      if (hi - lo <= tol) break;
    }
  }
  return {x, SampleHalfVarianceGaussian(u.y)};
}

StatusOr<MicrofacetDistribution> MicrofacetDistribution::Create(MicrofacetModel model,
                                                                double alpha_x, double alpha_y) {
  char why[128];
  if (!AlphaValid(alpha_x)) {
    std::snprintf(why, sizeof why, "must be in [%g, %g], got %g", kMinAlpha, kMaxAlpha, alpha_x);
    return InvalidArgument("alpha_x", why);
  }
  if (!AlphaValid(alpha_y)) {
    std::snprintf(why, sizeof why, "must be in [%g, %g], got %g", kMinAlpha, kMaxAlpha, alpha_y);
    return InvalidArgument("alpha_y", why);
  }
  return MicrofacetDistribution(model, alpha_x, alpha_y);
}

MicrofacetDistribution::MicrofacetDistribution(MicrofacetModel model, double alpha_x,
                                               double alpha_y)
    : model_(model), alpha_x_(alpha_x), alpha_y_(alpha_y) {
  WEFT_CHECK(AlphaValid(alpha_x) && AlphaValid(alpha_y));
}

double MicrofacetDistribution::D(const Vec3& wm) const {
  const double z = wm.z;
  if (!(z > 0)) return 0.0;
  const double sx = wm.x / alpha_x_, sy = wm.y / alpha_y_;
  if (model_ == MicrofacetModel::kGgx) {
    // 1 / (pi ax ay (x^2/ax^2 + y^2/ay^2 + z^2)^2): no tangent, finite up to grazing.
    const double k = sx * sx + sy * sy + z * z;
    return 1.0 / (kPi * alpha_x_ * alpha_y_ * k * k);
  }
  // Beckmann: exp(-tan^2 / alpha^2) / (pi ax ay cos^4). If the exponent is below -700 the value
  // is 0; otherwise cos^2 > 1/700 (alpha <= 1), so the division is safe.
  const double z2 = z * z;
  const double e = (sx * sx + sy * sy) / z2;
  if (!(e < 700.0)) return 0.0;
  return std::exp(-e) / (kPi * alpha_x_ * alpha_y_ * z2 * z2);
}

double MicrofacetDistribution::Lambda(const Vec3& w) const {
  const double z = std::fabs(w.z);
  if (z == 0) return INFINITY;
  // q = (alpha_w sin theta)^2, so a = 1 / (alpha_w tan theta) = z / sqrt(q).
  const double q = Sqr(alpha_x_ * w.x) + Sqr(alpha_y_ * w.y);
  if (q == 0) return 0.0;
  if (model_ == MicrofacetModel::kGgx) {
    const double s = q / (z * z);  // 1 / a^2
    // (sqrt(1 + s) - 1) / 2, rewritten for small s to avoid cancellation.
    return s > 1.0 ? 0.5 * (std::sqrt(1.0 + s) - 1.0) : 0.5 * s / (std::sqrt(1.0 + s) + 1.0);
  }
  const double a = z / std::sqrt(q);
  const double lambda = 0.5 * (std::exp(-a * a) * kInvSqrtPi / a - std::erfc(a));
  return lambda > 0 ? lambda : 0.0;
}

double MicrofacetDistribution::VisibleD(const Vec3& w, const Vec3& wm) const {
  if (!(w.z > 0) || !(wm.z > 0)) return 0.0;
  const double cos_wm = Dot(w, wm);
  if (!(cos_wm > 0)) return 0.0;
  return G1(w) * cos_wm * D(wm) / w.z;
}

Vec3 MicrofacetDistribution::SampleVisibleNormal(const Vec3& w, Point2 u) const {
  WEFT_DCHECK(w.z > 0);
  return model_ == MicrofacetModel::kGgx ? SampleVisibleGgx(w, u) : SampleVisibleBeckmann(w, u);
}

Vec3 MicrofacetDistribution::SampleVisibleGgx(const Vec3& w, Point2 u) const {
  // Stretch w to the configuration where the microsurface is a hemisphere of radius 1.
  const Vec3 wh = Normalize(Vec3(alpha_x_ * w.x, alpha_y_ * w.y, w.z));
  // An orthonormal basis around wh (t1 horizontal).
  const double len2 = wh.x * wh.x + wh.y * wh.y;
  const Vec3 t1 = len2 > 0 ? Vec3(-wh.y, wh.x, 0) / std::sqrt(len2) : Vec3(1, 0, 0);
  const Vec3 t2 = Cross(wh, t1);
  // A uniform point on the disk, then the half of it hidden behind the hemisphere's edge is
  // squeezed onto the visible projected area.
  const double r = std::sqrt(u.x);
  const double phi = kTwoPi * u.y;
  const double p1 = r * std::cos(phi);
  double p2 = r * std::sin(phi);
  const double s = 0.5 * (1.0 + wh.z);
  p2 = (1.0 - s) * SafeSqrt(1.0 - p1 * p1) + s * p2;
  // Lift to the hemisphere and unstretch the normal.
  const Vec3 nh = t1 * p1 + t2 * p2 + wh * SafeSqrt(1.0 - p1 * p1 - p2 * p2);
  return Normalize(Vec3(alpha_x_ * nh.x, alpha_y_ * nh.y, std::fmax(0.0, nh.z)));
}

Vec3 MicrofacetDistribution::SampleVisibleBeckmann(const Vec3& w, Point2 u) const {
  // Stretch w to unit roughness; its polar angle sets the standard configuration.
  const Vec3 ws = Normalize(Vec3(alpha_x_ * w.x, alpha_y_ * w.y, w.z));
  const double sin_theta = std::hypot(ws.x, ws.y);
  const double cos_phi = sin_theta > 0 ? ws.x / sin_theta : 1.0;
  const double sin_phi = sin_theta > 0 ? ws.y / sin_theta : 0.0;
  const Point2 slope = SampleBeckmannVisibleSlopes(ws.z, u);
  // Rotate the slopes to w's azimuth and scale them back to the roughness.
  const double sx = alpha_x_ * (cos_phi * slope.x - sin_phi * slope.y);
  const double sy = alpha_y_ * (sin_phi * slope.x + cos_phi * slope.y);
  return Normalize(Vec3(-sx, -sy, 1.0));
}

std::string MicrofacetDistribution::ToString() const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "MicrofacetDistribution{model=%s, alpha_x=%.6g, alpha_y=%.6g}",
                MicrofacetModelName(model_), alpha_x_, alpha_y_);
  return buf;
}

}  // namespace weft
