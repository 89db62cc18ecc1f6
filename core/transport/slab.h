// A plane-parallel slab, infinite in x and y: the medium fills -thickness <= z <= 0.
//
// Frame: world z is the slab normal; the top surface z = 0 has outward normal +z and faces the
// light (index n_above over it); the bottom z = -thickness has outward normal -z (index n_below
// under it). thickness = +inf is a semi-infinite medium (no bottom).
// Thread safety: immutable value; share freely.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include "core/base/status.h"
#include "core/transport/geometry.h"

namespace weft {

class SlabGeometry {
 public:
  static constexpr int kTop = 0, kBottom = 1;

  // REQUIRES: Validate(...) ok.
  SlabGeometry(double thickness, double n_slab, double n_above, double n_below)
      : thickness_(thickness), bottom_(-thickness), n_(n_slab), n_above_(n_above),
        n_below_(n_below) {}
  static Status Validate(double thickness, double n_slab, double n_above, double n_below);

  double thickness() const { return thickness_; }
  double n_inside() const { return n_; }
  double n_above() const { return n_above_; }
  double n_below() const { return n_below_; }

  BoundaryHit Exit(const Vec3& p, const Vec3& d) const {
    // Which face is decided by the sign of d.z alone; written with selects, not branches (the
    // sign is a coin flip for the branch predictor). d.z == 0 gives t = inf (or NaN -> inf).
    BoundaryHit h;
    const bool up = d.z > 0;
    const double plane = up ? 0.0 : bottom_;  // -inf for the semi-infinite slab
    const double t = (plane - p.z) / d.z;
    h.t = d.z != 0 ? MaxZero(t) : std::numeric_limits<double>::infinity();
    h.n = {0, 0, up ? 1.0 : -1.0};
    h.n_outside = up ? n_above_ : n_below_;
    h.surface = up ? kTop : kBottom;
    return h;
  }
  bool Contains(const Vec3& q) const { return q.z <= 0.0 && q.z >= bottom_; }
  Vec3 Snap(const Vec3& p, const BoundaryHit& hit) const {
    return {p.x, p.y, hit.surface == kTop ? 0.0 : bottom_};
  }
  std::string ToString() const;

 private:
  double thickness_, bottom_, n_, n_above_, n_below_;  // bottom_ = -thickness_
};

static_assert(TransportGeometry<SlabGeometry>);

}  // namespace weft
