#include "core/optics/sampling.h"

#include <cmath>

namespace weft {
namespace {

// A unit direction from cos theta and phi; sin theta from (1 - c)(1 + c), which keeps precision
// near the poles.
Vec3 FromCosThetaPhi(double cos_theta, double phi) {
  const double sin_theta = SafeSqrt((1.0 - cos_theta) * (1.0 + cos_theta));
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

// 1 - w.z for a unit w, computed without cancellation near the +z pole.
double OneMinusCos(const Vec3& w) {
  if (w.z <= 0) return 1.0 - w.z;
  return (w.x * w.x + w.y * w.y) / (1.0 + w.z);
}

constexpr double kPiOver4 = kPi / 4.0;

}  // namespace

double AzimuthOf(double x, double y) {
  const double phi = std::atan2(y, x);
  if (phi >= 0) return phi;
  // A tiny negative angle rounds to 2 pi; map it to 0, the same point of the circle.
  const double wrapped = phi + kTwoPi;
  return wrapped < kTwoPi ? wrapped : 0.0;
}

Vec3 SampleUniformSphere(Point2 u) { return FromCosThetaPhi(1.0 - 2.0 * u.x, kTwoPi * u.y); }

Point2 InvertUniformSphereSample(const Vec3& w) {
  return {0.5 * OneMinusCos(w), AzimuthOf(w.x, w.y) / kTwoPi};
}

Vec3 SampleUniformHemisphere(Point2 u) { return FromCosThetaPhi(u.x, kTwoPi * u.y); }

Point2 InvertUniformHemisphereSample(const Vec3& w) { return {w.z, AzimuthOf(w.x, w.y) / kTwoPi}; }

Point2 SampleUniformDiskConcentric(Point2 u) {
  // Map to [-1, 1]^2, then send the square's concentric squares to the disk's concentric circles:
  // in the wedge where |ox| > |oy| the radius is ox and the angle (pi/4) oy/ox, and vice versa.
  const double ox = 2.0 * u.x - 1.0, oy = 2.0 * u.y - 1.0;
  if (ox == 0 && oy == 0) return {0, 0};
  double r, theta;
  if (std::fabs(ox) > std::fabs(oy)) {
    r = ox;
    theta = kPiOver4 * (oy / ox);
  } else {
    r = oy;
    theta = 2.0 * kPiOver4 - kPiOver4 * (ox / oy);
  }
  return {r * std::cos(theta), r * std::sin(theta)};
}

Point2 InvertUniformDiskConcentric(Point2 p) {
  // The forward map sends (ox, oy) with |ox| > |oy| to ox (cos t, sin t), t = (pi/4) oy/ox, so
  // |x| >= |y| there, ox = sign(x) r and oy = ox (4/pi) atan(y/x); the other wedge is symmetric.
  const double r = std::hypot(p.x, p.y);
  if (r == 0) return {0.5, 0.5};
  double ox, oy;
  if (std::fabs(p.x) > std::fabs(p.y)) {
    ox = std::copysign(r, p.x);
    oy = ox * std::atan(p.y / p.x) / kPiOver4;
  } else {
    oy = std::copysign(r, p.y);
    ox = oy * std::atan(p.x / p.y) / kPiOver4;
  }
  return {0.5 * (ox + 1.0), 0.5 * (oy + 1.0)};
}

Vec3 SampleCosineHemisphere(Point2 u) {
  const Point2 d = SampleUniformDiskConcentric(u);
  const double z = SafeSqrt(1.0 - d.x * d.x - d.y * d.y);
  return {d.x, d.y, z};
}

Point2 InvertCosineHemisphereSample(const Vec3& w) {
  return InvertUniformDiskConcentric({w.x, w.y});
}

Vec3 SampleUniformCone(Point2 u, double cos_theta_max) {
  // 1 - cos theta = u.x (1 - cos_theta_max): form the sine from it directly so that narrow cones
  // keep their precision.
  const double one_minus_cos = u.x * (1.0 - cos_theta_max);
  const double cos_theta = 1.0 - one_minus_cos;
  const double sin_theta = SafeSqrt(one_minus_cos * (2.0 - one_minus_cos));
  const double phi = kTwoPi * u.y;
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

Point2 InvertUniformConeSample(const Vec3& w, double cos_theta_max) {
  return {OneMinusCos(w) / (1.0 - cos_theta_max), AzimuthOf(w.x, w.y) / kTwoPi};
}

}  // namespace weft
