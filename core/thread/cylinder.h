// Ray-cylinder geometry for the infinite thread (axis = world z, radius R). Only the transverse
// position (x, y) is tracked: the cylinder is invariant along its axis, and every estimator of the
// thread engine integrates the axial offset out, so z never enters a result.
// Thread safety: pure functions.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/base/vec3.h"
#include "core/transport/geometry.h"

namespace weft::thread {

// Distance along the unit direction d from the point (px, py) inside the cylinder (px^2 + py^2 <=
// R^2 up to round-off) to the wall. +infinity when d is parallel to the axis. Both roots of
// |p + t d|_xy = R are taken in their cancellation-free form: a point on the wall moving inwards
// gets the full chord, one moving outwards gets ~0.
inline double DistanceToWall(double px, double py, const Vec3& d, double radius) {
  const double a = d.x * d.x + d.y * d.y;
  if (!(a > 0)) return std::numeric_limits<double>::infinity();
  const double h = px * d.x + py * d.y;
  const double c = std::min(px * px + py * py - radius * radius, 0.0);
  const double s = std::sqrt(h * h - a * c);
  return h <= 0 ? (s - h) / a : -c / (h + s);
}

// Puts a point that should lie on the wall exactly at radius R (removes the drift of repeated hits).
inline void ProjectToWall(double* px, double* py, double radius) {
  // sqrt of the sum of squares rather than hypot (a libm call): no overflow or underflow is
  // possible at the radii of a thread.
  const double r = std::sqrt(*px * *px + *py * *py);
  if (r > 0) {
    *px *= radius / r;
    *py *= radius / r;
  }
}

// Angular position of (x, y) in [0, 2 pi).
inline double AngleOf(double x, double y) {
  double a = std::atan2(y, x);
  if (a < 0) a += 2.0 * 3.14159265358979323846;
  return a;
}

// The thread's wall as a TransportGeometry (core/transport/geometry.h), the boundary the thread
// engine (tracer.h) runs in: the cylinder of radius R about world z, index n_inside in the fibre
// and 1 (air) outside. The same geometry as core/transport's CylinderGeometry; this one is kept
// as a second implementation of the concept because it is the cheaper of the two in the thread
// engine's loop (docs/thread.md, "Engine and geometry": measured with bench/thread). Exit
// computes the normal at the hit point re-projected onto the radius, so hit.n equals
// Snap(p + t d) / R bit for bit. Only (x, y) enter; z is carried along unchanged.
// Thread safety: immutable value.
class ThreadWall {
 public:
  ThreadWall(double radius, double n_inside) : r_(radius), n_in_(n_inside) {}
  double n_inside() const { return n_in_; }
  double radius() const { return r_; }
  BoundaryHit Exit(const Vec3& p, const Vec3& d) const { return ExitAt(p, d, DistanceToWall(p.x, p.y, d, r_)); }
  // Exit with its distance t = DistanceToWall(p, d) already known (ExitDistanceAndCosine's).
  BoundaryHit ExitAt(const Vec3& p, const Vec3& d, double t) const {
    BoundaryHit h;
    h.t = t;
    const Vec3 q = Snap(p + d * h.t, h);
    h.n = Vec3(q.x / r_, q.y / r_, 0.0);
    h.n_outside = 1.0;
    h.surface = 0;
    return h;
  }
  bool Contains(const Vec3& q) const { return q.x * q.x + q.y * q.y <= r_ * r_; }
  // A lower bound on the distance from q (inside) to the wall along any direction: R - |q_xy|
  // (the distance along d is (R - |q_xy|) / |d_xy| or more), shrunk by a relative 1e-12 so that
  // rounding cannot put it above Exit(q, d).t (the tracer's forced-exit roulette relies on it).
  double MinDistanceToWall(const Vec3& q) const {
    return std::max(0.0, (r_ - std::sqrt(q.x * q.x + q.y * q.y)) * (1 - 1e-12) - 1e-12 * r_);
  }
  // Exit(q, d).t, and the cosine of the incidence there from the unsnapped hit point (within a
  // few ulp of |d . Exit(q, d).n|): what the forced-exit roulette's first per-direction bound and
  // its test for total internal reflection need, without the snap, the normal or Fresnel.
  double ExitDistanceAndCosine(const Vec3& q, const Vec3& d, double* cos_inc) const {
    const double t = DistanceToWall(q.x, q.y, d, r_);
    const double hx = q.x + t * d.x, hy = q.y + t * d.y;
    *cos_inc = std::abs(hx * d.x + hy * d.y) / r_;
    return t;
  }
  Vec3 Snap(const Vec3& p, const BoundaryHit&) const {
    double x = p.x, y = p.y;
    ProjectToWall(&x, &y, r_);
    return {x, y, p.z};
  }

 private:
  double r_, n_in_;
};

static_assert(TransportGeometry<ThreadWall>);

}  // namespace weft::thread
