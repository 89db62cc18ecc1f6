// Robustness of the analytic ray-cylinder intersection (style.md item 12; after pbrt-v4's
// shapes_test.cpp "Cylinder, Reintersect", written for our exit/enter semantics).
#include "core/transport/cylinder.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/transport/slab.h"

namespace weft {
namespace {

Vec3 UniformSphere(Rng& rng) {
  const double z = 1 - 2 * rng.Uniform();
  const double phi = kTwoPi * rng.Uniform();
  const double r = SafeSqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// A random point on the wall of a cylinder of radius R (re-projected like the tracer does).
Vec3 OnWall(const CylinderGeometry& cyl, Rng& rng) {
  const double phi = kTwoPi * rng.Uniform();
  const Vec3 p{cyl.radius() * std::cos(phi), cyl.radius() * std::sin(phi),
               (rng.Uniform() - 0.5) * 100 * cyl.radius()};
  return cyl.Snap(p, BoundaryHit{});
}

// Directions that stress the solver: uniform, nearly along the axis, nearly tangent.
Vec3 StressDirection(Rng& rng, const Vec3& n, int kind) {
  if (kind == 0) return UniformSphere(rng);
  if (kind == 1) {
    const double eps = std::pow(10.0, -1 - 14 * rng.Uniform());  // 1e-1 .. 1e-15 off the axis
    const double phi = kTwoPi * rng.Uniform();
    const double along = rng.Uniform() < 0.5 ? 1.0 : -1.0;
    return Normalize(Vec3{eps * std::cos(phi), eps * std::sin(phi), along});
  }
  // Nearly tangent to the wall: mostly along the tangent, a tiny normal part of either sign.
  const Vec3 tangent = Normalize(Cross(Vec3{0, 0, 1}, n));
  const double eps = std::pow(10.0, -1 - 15 * rng.Uniform()) * (rng.Uniform() < 0.5 ? 1 : -1);
  return Normalize(tangent + n * eps + Vec3{0, 0, 2 * rng.Uniform() - 1});
}

TEST(Cylinder, RaysLeavingTheWallNeverHitItAgain) {
  Rng rng(31);
  for (double radius : {1e-3, 1.0, 12.5, 1e4}) {
    const CylinderGeometry cyl(radius, 1.5, 1.0);
    int hits = 0;
    for (int i = 0; i < 1000000 / 4; ++i) {
      const Vec3 p = OnWall(cyl, rng);
      const Vec3 n = cyl.Normal(p);
      Vec3 d = StressDirection(rng, n, i % 3);
      if (Dot(d, n) < 0) d = d - n * (2 * Dot(d, n));  // make it leave
      if (Dot(d, n) <= 0) continue;                      // exactly tangent: not "leaving"
      if (cyl.Enter(p, d).has_value()) ++hits;
    }
    EXPECT_EQ(hits, 0) << "radius " << radius;
  }
}

TEST(Cylinder, ChordsFromInsideAlwaysReachTheWall) {
  Rng rng(32);
  for (double radius : {1e-3, 1.0, 1e4}) {
    const CylinderGeometry cyl(radius, 1.5, 1.0);
    for (int i = 0; i < 1000000 / 3; ++i) {
      Vec3 p, d;
      if (i % 2 == 0) {
        // Interior point, uniform in the disk, random direction.
        const double rr = radius * std::sqrt(rng.Uniform());
        const double phi = kTwoPi * rng.Uniform();
        p = {rr * std::cos(phi), rr * std::sin(phi), 0};
        d = StressDirection(rng, cyl.Normal(p + Vec3{1e-300, 0, 0}), (i / 2) % 2);
      } else {
        // On the wall after a refraction in or a reflection: heading inwards.
        p = OnWall(cyl, rng);
        const Vec3 n = cyl.Normal(p);
        d = StressDirection(rng, n, (i / 2) % 3);
        if (Dot(d, n) > 0) d = d - n * (2 * Dot(d, n));
      }
      const BoundaryHit h = cyl.Exit(p, d);
      const double a = d.x * d.x + d.y * d.y;
      if (a == 0) {
        EXPECT_TRUE(std::isinf(h.t));
        continue;
      }
      ASSERT_TRUE(std::isfinite(h.t)) << p.ToString() << " " << d.ToString();
      ASSERT_GE(h.t, 0.0);
      const Vec3 q = cyl.Snap(p + d * h.t, h);
      // The hit is on the wall and the ray leaves there (or grazes it).
      ASSERT_NEAR(std::hypot(q.x, q.y), radius, 1e-14 * radius);
      ASSERT_GE(Dot(d, h.n), -1e-7) << p.ToString() << " " << d.ToString();
      // The chord is as long as the exact geometry says: |p_xy + t d_xy| = R.
      const double cx = p.x + h.t * d.x, cy = p.y + h.t * d.y;
      ASSERT_NEAR(std::hypot(cx, cy), radius, 1e-9 * radius) << p.ToString() << d.ToString();
    }
  }
}

TEST(Cylinder, InwardRayFromTheWallCrossesTheWholeChord) {
  // A photon that just refracted in at the wall must get the far side, never t ~ 0.
  const CylinderGeometry cyl(2.0, 1.5, 1.0);
  Rng rng(33);
  for (int i = 0; i < 100000; ++i) {
    const Vec3 p = OnWall(cyl, rng);
    const Vec3 n = cyl.Normal(p);
    // Direction in the cross-section plane at angle alpha from the inward normal.
    const double alpha = (rng.Uniform() - 0.5) * (kPi - 1e-6);
    const Vec3 tangent = Normalize(Cross(Vec3{0, 0, 1}, n));
    const Vec3 d = -n * std::cos(alpha) + tangent * std::sin(alpha);
    const BoundaryHit h = cyl.Exit(p, d);
    // Exact chord of a circle: 2 R cos(alpha). The start point is on the wall only to rounding
    // (c = |p|^2 - R^2 ~ 4 eps R^2), which moves the root by ~c / (R cos alpha) near tangency.
    const double tol = 1e-12 + 4 * 2.2e-16 * 4.0 / (2.0 * std::cos(alpha));
    ASSERT_NEAR(h.t, 2 * 2.0 * std::cos(alpha), tol) << "alpha " << alpha;
  }
}

TEST(Cylinder, OutwardRayFromTheWallExitsAtOnce) {
  const CylinderGeometry cyl(1.0, 1.5, 1.0);
  Rng rng(34);
  for (int i = 0; i < 100000; ++i) {
    const Vec3 p = OnWall(cyl, rng);
    Vec3 d = UniformSphere(rng);
    const Vec3 n = cyl.Normal(p);
    if (Dot(d, n) < 0) d = -d;
    if (Dot(d, n) == 0) continue;
    // A photon on the wall heading out is at its exit: t = 0 (up to the wall's rounding).
    EXPECT_LE(cyl.Exit(p, d).t, 1e-15 / Dot(d, n));
  }
}

TEST(Cylinder, OutsideRaysHitWhereTheGeometrySays) {
  const CylinderGeometry cyl(1.0, 1.5, 1.0);
  Rng rng(35);
  int hits = 0;
  for (int i = 0; i < 200000; ++i) {
    // From a point at distance 3, towards a random point of the plane x = 0 near the axis.
    const double phi = kTwoPi * rng.Uniform();
    const Vec3 o{3 * std::cos(phi), 3 * std::sin(phi), 0};
    const double b = 2 * rng.Uniform() - 1;  // signed impact parameter in [-1, 1] (R = 1)
    const Vec3 radial = Normalize(-o);
    const Vec3 side = Normalize(Cross(Vec3{0, 0, 1}, radial));
    const Vec3 target = side * (1.5 * b);    // |b| > 2/3 misses
    const Vec3 d = Normalize(target - o);
    const auto t = cyl.Enter(o, d);
    // Distance of the line from the axis.
    const double dist = std::fabs(Cross(o, d).z) / std::hypot(d.x, d.y);
    if (dist < 1 - 1e-12) {
      ASSERT_TRUE(t.has_value()) << dist;
      const Vec3 q = o + d * *t;
      ASSERT_NEAR(std::hypot(q.x, q.y), 1.0, 1e-12);
      ASSERT_LT(Dot(d, cyl.Normal(q)), 0.0);
      ++hits;
    } else if (dist > 1 + 1e-12) {
      ASSERT_FALSE(t.has_value()) << dist;
    }
  }
  EXPECT_GT(hits, 0);
}

TEST(Cylinder, SurfaceFrameIsNormalAxisAndCircumference) {
  const CylinderGeometry cyl(3.0, 1.5, 1.0);
  const Frame f = cyl.SurfaceFrame({0, 3, 7});
  EXPECT_EQ(f.n, (Vec3{0, 1, 0}));  // outward normal
  EXPECT_EQ(f.s, (Vec3{0, 0, 1}));  // along the axis
  EXPECT_NEAR(Dot(Cross(f.s, f.t), f.n), 1.0, 1e-15);  // right-handed
  EXPECT_NEAR(f.ToLocal(Vec3{1, 0, 0}).y, 1.0, 1e-15);  // t = n x s = (1, 0, 0) here
}

TEST(Slab, ExitIsDecidedByDirection) {
  const SlabGeometry slab(2.0, 1.4, 1.0, 1.5);
  // On the top surface heading down: the bottom, 2 / cos away.
  BoundaryHit h = slab.Exit({0, 0, 0}, Normalize(Vec3{1, 0, -1}));
  EXPECT_NEAR(h.t, 2 * std::sqrt(2.0), 1e-14);
  EXPECT_EQ(h.surface, SlabGeometry::kBottom);
  EXPECT_EQ(h.n_outside, 1.5);
  // On the bottom heading up: the top.
  h = slab.Exit({0, 0, -2}, Vec3{0, 0, 1});
  EXPECT_EQ(h.t, 2.0);
  EXPECT_EQ(h.surface, SlabGeometry::kTop);
  // Slightly above the top by rounding, heading up: t = 0, not negative.
  EXPECT_EQ(slab.Exit({0, 0, 1e-17}, Vec3{0, 0, 1}).t, 0.0);
  // Parallel to the faces: never.
  EXPECT_TRUE(std::isinf(slab.Exit({0, 0, -1}, Vec3{1, 0, 0}).t));
  // Semi-infinite: never reaches a bottom.
  const SlabGeometry half(INFINITY, 1.0, 1.0, 1.0);
  EXPECT_TRUE(std::isinf(half.Exit({0, 0, -5}, Vec3{0, 0, -1}).t));
}

TEST(Geometry, ValidationNamesTheField) {
  EXPECT_EQ(CylinderGeometry::Validate(0, 1.5, 1).message().find("radius"), 0u);
  EXPECT_FALSE(CylinderGeometry::Validate(1, -1, 1).ok());
  EXPECT_EQ(SlabGeometry::Validate(-1, 1, 1, 1).message().find("thickness"), 0u);
  EXPECT_TRUE(SlabGeometry::Validate(INFINITY, 1, 1, 1).ok());
  EXPECT_FALSE(SlabGeometry::Validate(NAN, 1, 1, 1).ok());
}

}  // namespace
}  // namespace weft
