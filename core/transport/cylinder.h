// An infinite, smooth, circular cylinder of radius R: the thread.
//
// Frame: the axis is world z through the origin; the medium is x^2 + y^2 <= R^2. At a surface
// point p the outward unit normal is (p.x, p.y, 0) / R, the tangent along the thread is +z.
// Index n_inside in the fibre, n_outside around it.
//
// Robustness (style.md item 12). Only the cross-section matters: with a = dx^2 + dy^2,
// b = px dx + py dy, c = px^2 + py^2 - R^2, the ray meets the circle at
// t = (-b +- sqrt(b^2 - a c)) / a.
//  * Exit (from inside or on the surface): always the larger root, computed in the form without
//    cancellation for either sign of b. Which wall is meant is decided by the direction, not by
//    an epsilon on t: heading inwards (b < 0) from the surface gives the full chord, heading
//    outwards (b >= 0) from the surface gives t = 0 (never a spurious t = 1e-17 self-hit that
//    would trap the photon, nor a negative t that would let it through the wall).
//  * Enter (from outside): a hit exists only if the ray heads towards the axis (b < 0 beyond the
//    rounding bound of b) and the discriminant is >= 0; the near root in cancellation-free form.
//    A ray leaving the surface never re-hits the convex cylinder, whatever rounding did to the
//    start point.
//  * Hit points are re-projected onto the radius (Snap), so a photon never drifts off the wall.
//  * Rays parallel to the axis (a == 0) never meet the wall: t = inf; nearly parallel ones get a
//    long but finite chord.
// Thread safety: immutable value; share freely.
#pragma once

#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "core/base/math.h"
#include "core/base/status.h"
#include "core/transport/geometry.h"

namespace weft {

class CylinderGeometry {
 public:
  // REQUIRES: Validate(...) ok.
  CylinderGeometry(double radius, double n_inside, double n_outside)
      : r_(radius), n_in_(n_inside), n_out_(n_outside) {}
  static Status Validate(double radius, double n_inside, double n_outside);

  double radius() const { return r_; }
  double n_inside() const { return n_in_; }
  double n_outside() const { return n_out_; }

  // Outward unit normal at (or radially through) p; p must not be on the axis.
  Vec3 Normal(const Vec3& p) const {
    const double inv = 1.0 / std::hypot(p.x, p.y);
    return {p.x * inv, p.y * inv, 0.0};
  }

  // The local frame of the surface at (or radially through) p: n = outward normal (local z),
  // s = +z, the thread tangent along the axis (local x), t = n x s, around the circumference
  // (local y; right-handed). Directions in this frame are what the thread BRDF is tabulated in.
  Frame SurfaceFrame(const Vec3& p) const {
    return Frame::FromNormalTangent(Normal(p), Vec3{0, 0, 1});
  }

  BoundaryHit Exit(const Vec3& p, const Vec3& d) const {
    BoundaryHit h;
    const double a = d.x * d.x + d.y * d.y;
    if (!(a > 0)) return h;  // along the axis: never meets the wall
    const double b = p.x * d.x + p.y * d.y;
    // Inside or on the wall, c <= 0; rounding may push it slightly above 0.
    const double c = DifferenceOfProducts(p.x, p.x, -p.y, p.y) - r_ * r_;
    const double disc = MaxZero(DifferenceOfProducts(b, b, a, c));
    const double root = std::sqrt(disc);
    // Larger root of a t^2 + 2 b t + c = 0 without cancellation.
    const double t = b <= 0 ? (root - b) / a : -c / (b + root);
    h.t = MaxZero(t);
    h.n = Normal(p + d * h.t);
    h.n_outside = n_out_;
    h.surface = 0;
    return h;
  }
  bool Contains(const Vec3& q) const { return q.x * q.x + q.y * q.y <= r_ * r_; }
  Vec3 Snap(const Vec3& p, const BoundaryHit&) const {
    const double s = r_ / std::hypot(p.x, p.y);
    return {p.x * s, p.y * s, p.z};
  }
  // From outside (or on the wall): distance to where the ray enters the fibre, or nullopt if it
  // misses or leaves. A start point inside by rounding gives 0 if the ray heads inwards.
  std::optional<double> Enter(const Vec3& p, const Vec3& d) const {
    const double a = d.x * d.x + d.y * d.y;
    if (!(a > 0)) return std::nullopt;
    const double b = p.x * d.x + p.y * d.y;
    // Heading away from the axis (b >= 0): the convex fibre is behind the ray. Within the
    // rounding of b and of the start point (|p| = R to ~1 ulp) the ray is tangent; it is treated
    // as a miss, which is what the physics gives anyway (Fresnel R -> 1 at grazing incidence).
    constexpr double kEps = std::numeric_limits<double>::epsilon();
    const double b_err =
        4 * kEps * (std::fabs(p.x * d.x) + std::fabs(p.y * d.y)) + 2 * kEps * r_ * std::sqrt(a);
    if (b >= -b_err) return std::nullopt;
    const double c = DifferenceOfProducts(p.x, p.x, -p.y, p.y) - r_ * r_;
    const double disc = DifferenceOfProducts(b, b, a, c);
    if (disc < 0) return std::nullopt;
    const double q = std::sqrt(disc) - b;  // > 0
    return MaxZero(c / q);
  }
  std::string ToString() const;

 private:
  double r_, n_in_, n_out_;
};

static_assert(TransportGeometry<CylinderGeometry>);

}  // namespace weft
