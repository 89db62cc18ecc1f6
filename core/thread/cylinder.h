// Ray-cylinder geometry for the infinite thread (axis = world z, radius R). Only the transverse
// position (x, y) is tracked: the cylinder is invariant along its axis, and every estimator of the
// thread engine integrates the axial offset out, so z never enters a result.
// Thread safety: pure functions.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/base/vec3.h"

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
  const double r = std::hypot(*px, *py);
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

}  // namespace weft::thread
