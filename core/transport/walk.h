// The photon walk: the one transport step of the project, WalkStep<G, Path>. The thread engine
// (thread::ThreadTracer, core/thread/tracer.h) and Tracer (tracer.h) run it through Walk (one
// photon until it ends); `weft slab` (slab_experiment.cpp) through WalkX4 (walk_x4.h: four
// photons at once, the common step - a collision that scatters - re-expressed in 4-wide vector
// code with the same operations, every other step WalkStep or its wall part CrossWall per lane;
// tests/transport/walk_x4_test.cpp checks the same bits photon by photon against Walk). What
// differs is the geometry G (the boundary: slab.h, cylinder.h, core/thread/cylinder.h) and the
// Path, the per-photon weight bookkeeping (one band, analog or weighted; or K bands with spectral
// MIS).
//
// One iteration (a "step"):
//  1. free path s = path.FreePath(rng) (Exp(1) / sigma_t from the ziggurat, exponential.h; +inf
//     when no collision can happen). The media are convex, so the path stays inside iff its end
//     point does (geometry.Contains): then it is a collision. Otherwise the wall distance t from
//     geometry.Exit (decided by the direction), and s < t still means a collision (rounding at the
//     wall). A fresh s after every wall reflection is exact (memorylessness).
//  2. collision at q = p + s d: path.Collide(geom, q, &d, rng) does absorption, roulette, the new
//     direction (and whatever else the path estimates there); it returns false when the photon
//     ends.
//  3. otherwise the photon reaches the wall: moved there and re-projected (geometry.Snap),
//     path.OnWall(t) (straight segment of length t), then Fresnel for unpolarised light with
//     eta = n_outside / n_inside: matched index -> leaves unchanged; else refract out with
//     probability 1 - R (path.Exit(p, d, hit, wo), the photon ends) or reflect (R = 1 under total
//     internal reflection), then path.OnReflect(rng) (false = ended).
//  4. rare ends: no wall ahead and no collision possible (a clear medium and a ray parallel to
//     every wall): path.End(Fate::kLost); more than max_steps iterations: path.End(Fate::kStepCap).
//     The path counts and reports them; they are never silent.
//
// The Path is any type with these members (inlined; see SingleBandPath in tracer.h and
// thread::SpectralPath in core/thread/tracer.h):
//   double FreePath(Rng& rng);
//   template <class G> bool Collide(const G& geom, const Vec3& q, Vec3* d, Rng& rng);
//   void OnWall(double t);
//   void Exit(const Vec3& p, const Vec3& d, const BoundaryHit& hit, const Vec3& wo);
//   bool OnReflect(Rng& rng);
//   void End(Fate why);
// p and d are the photon's position and unit direction, updated in place (the caller's storage).
// Thread safety: touches only its arguments.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/base/rng.h"
#include "core/base/vec3.h"
#include "core/optics/fresnel.h"
#include "core/transport/geometry.h"
#include "core/transport/photon.h"

namespace weft {

template <TransportGeometry G, class Path>
[[gnu::always_inline]] inline bool CrossWall(const G& geom, Path& path, Vec3& p, Vec3& d,
                                             const BoundaryHit& hit, Rng& rng);  // below

// One step of the walk (items 1-3 above, without the step cap): returns false when the photon
// ended (path.Collide or path.OnReflect returned false, it exited, or it is lost). Walk() and
// the interleaved pair driver (walk_pair.h) both run exactly this, so a photon's draws and
// arithmetic are the same whichever driver steps it.
template <TransportGeometry G, class Path>
[[gnu::always_inline]] inline bool WalkStep(const G& geom, Path& path, Vec3& p, Vec3& d,
                                            Rng& rng) {
  // The free path ends inside (the medium is convex, so the whole path is inside) or, when the
  // end point is outside, the wall decides: only then is Exit solved. The second test keeps the
  // exact s < t semantics where rounding makes Contains ambiguous (a photon on the wall with a
  // path shorter than the wall's rounding).
  const double s = path.FreePath(rng);
  const Vec3 q = p + d * s;
  BoundaryHit hit;
  bool collides = s < HUGE_VAL && geom.Contains(q);
  if (!collides) {
    hit = geom.Exit(p, d);
    collides = s < hit.t;
  }
  if (collides) {
    p = q;
    return path.Collide(geom, p, &d, rng);
  }
  if (!(hit.t < HUGE_VAL)) {  // no wall ahead and no collision: only in a clear medium
    path.End(Fate::kLost);
    return false;
  }
  return CrossWall(geom, path, p, d, hit, rng);
}

// Item 3 of the step: the photon at p heading d reaches the wall hit (hit.t < inf, no collision
// before it): exit or reflection. Returns false when the photon ended. WalkStep's end, and the
// 4-lane slab walk's (walk_x4.h) for its lanes at a wall.
template <TransportGeometry G, class Path>
[[gnu::always_inline]] inline bool CrossWall(const G& geom, Path& path, Vec3& p, Vec3& d,
                                             const BoundaryHit& hit, Rng& rng) {
  p = geom.Snap(p + d * hit.t, hit);
  path.OnWall(hit.t);
  const double n_in = geom.n_inside();
  const double cos_i = Dot(d, hit.n);  // >= 0 up to rounding
  if (hit.n_outside == n_in && cos_i > 0) {
    // Matched index: no reflection, no bending (R = 0 exactly).
    path.Exit(p, d, hit, d);
    return false;
  }
  const double eta = hit.n_outside / n_in;
  Vec3 wo;
  // Refract(-d, -n): the incident side is the inside, whose normal is -n.
  if (cos_i > 0 && Refract(-d, -hit.n, eta, &wo)) {
    const double fr = FresnelDielectric(cos_i, eta);
    if (!(rng.Uniform() < fr)) {
      path.Exit(p, d, hit, wo);
      return false;
    }
  }
  // Reflect back inside: remove twice the outward component (if rounding made it negative the
  // photon already heads inwards and is left alone).
  if (cos_i > 0) d -= hit.n * (2.0 * cos_i);
  return path.OnReflect(rng);
}

// The whole walk of one photon: WalkStep until it ends, or path.End(Fate::kStepCap) after
// max_steps steps.
template <TransportGeometry G, class Path>
void Walk(const G& geom, Path& path, Vec3& p, Vec3& d, Rng& rng, int64_t max_steps) {
  for (int64_t step = 0;; ++step) {
    if (step >= max_steps) {
      path.End(Fate::kStepCap);
      return;
    }
    if (!WalkStep(geom, path, p, d, rng)) return;
  }
}

}  // namespace weft
