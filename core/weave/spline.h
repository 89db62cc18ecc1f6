// A periodic C2 cubic spline curve in 3-D: the interpolating cubic spline through control points
// P_0..P_{n-1} that repeats with a translation, P_{k+n} = P_k + T at parameter t_k + L. A closed
// loop has T = 0; a yarn path across a fabric tile has T = the tile's side along the yarn.
//
// Construction: the curve minus the linear drift T (t - t_0) / L is periodic with period L; each of
// its coordinates is a periodic (closed) natural-type cubic spline: C2 everywhere, also across the
// seam. Coincident control points (knot spacing <= 1e-12 L, or equal points under chord-length
// parameterisation) are merged into their mean instead of dividing by a zero knot step: the result
// stays finite. Units: whatever the caller uses (the fabric code uses micrometres for both the
// parameter and positions).
//
// Thread safety: immutable after construction; Eval and friends may be called concurrently.
#pragma once

#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"

namespace weft {

class PeriodicSpline3 {
 public:
  // knots: non-decreasing, spanning less than one period: t_{n-1} < t_0 + period. points: same
  // length, >= 1. period > 0. Errors name `field`.
  static StatusOr<PeriodicSpline3> Create(const std::vector<double>& knots,
                                          const std::vector<Vec3>& points, double period,
                                          const Vec3& period_vector,
                                          const std::string& field = "control_points");
  // Chord-length parameterisation: t_{k+1} - t_k = |P_{k+1} - P_k| and the period closes the loop
  // |P_0 + T - P_{n-1}|. Coincident points get a zero step and are merged.
  static StatusOr<PeriodicSpline3> ChordLength(const std::vector<Vec3>& points,
                                               const Vec3& period_vector,
                                               const std::string& field = "control_points");

  // Position, first and second derivative with respect to the parameter, for any real t (outside
  // [t_0, t_0 + L) the curve continues periodically, translated by T per period).
  Vec3 Eval(double t) const;
  Vec3 Derivative(double t) const;
  Vec3 SecondDerivative(double t) const;
  // All three at once (one segment search): position, first and second derivative.
  void EvalAll(double t, Vec3* p, Vec3* d1, Vec3* d2) const;

  double period() const { return period_; }
  const Vec3& period_vector() const { return period_vector_; }
  double first_knot() const { return knots_.front(); }
  int size() const { return static_cast<int>(knots_.size()); }  // after merging

 private:
  struct Local {
    int k;          // segment index
    double a, b;    // weights: a = (t_{k+1} - t) / h, b = 1 - a
    double h;       // knot step of the segment
    double shift;   // t - t_0 (unreduced), for the drift term
  };
  Local Locate(double t) const;

  std::vector<double> knots_;  // strictly increasing, size n, within one period
  std::vector<Vec3> q_;        // periodic part at the knots
  std::vector<Vec3> m_;        // its second derivatives at the knots
  double period_ = 1;
  Vec3 period_vector_;
};

}  // namespace weft
