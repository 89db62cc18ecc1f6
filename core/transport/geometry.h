// The boundary interface shared by the tracer's geometries (SlabGeometry, CylinderGeometry).
//
// The tracer is a template over the geometry (no virtual call in the inner loop); a geometry G
// satisfies TransportGeometry:
//
//   double n_inside() const;                     refractive index of the medium
//   BoundaryHit Exit(const Vec3& p, const Vec3& d) const;
//       For a photon in the medium or on its boundary at p travelling along unit d: where the ray
//       leaves the medium. The answer is decided by the direction, never by an epsilon on t: a
//       photon on the boundary heading inwards gets the far side, one heading outwards gets
//       t = 0. t = +inf if the ray never meets the boundary.
//   Vec3 Snap(const Vec3& p, const BoundaryHit& hit) const;
//       Re-projects a computed hit point p = p0 + t d exactly onto the surface of `hit`.
//   bool Contains(const Vec3& q) const;
//       q in the closed medium. The media are convex, so a free path from a point inside stays
//       inside iff its end point does: the tracer tests the end point (no division, no root)
//       and solves for the wall only when the path leaves. At the wall the two tests agree to
//       rounding; an interaction placed an ulp outside is harmless (Exit from there still goes
//       by the direction).
//
// BoundaryHit::n is the unit outward normal at the hit (Dot(d, n) >= 0 up to rounding for an
// exit), n_outside the index across that surface, surface an id (slab: 0 top, 1 bottom;
// cylinder: 0).
#pragma once

#include <concepts>
#include <limits>

#include "core/base/vec3.h"

namespace weft {

// max(v, 0) as a compare (std::fmax is an out-of-line call without -ffast-math). NaN stays NaN.
inline double MaxZero(double v) { return v < 0 ? 0.0 : v; }

struct BoundaryHit {
  double t = std::numeric_limits<double>::infinity();
  Vec3 n;
  double n_outside = 1.0;
  int surface = -1;
};

template <typename G>
concept TransportGeometry = requires(const G& g, const Vec3& v, const BoundaryHit& h) {
  { g.n_inside() } -> std::convertible_to<double>;
  { g.Exit(v, v) } -> std::same_as<BoundaryHit>;
  { g.Snap(v, h) } -> std::same_as<Vec3>;
  { g.Contains(v) } -> std::same_as<bool>;
};

}  // namespace weft
