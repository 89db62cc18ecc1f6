// The Embree tile: hits and their attributes, periodic re-entry against an explicitly larger tile,
// origin reduction, wrap limit, spawned rays not re-hitting, thread safety, RAII handles.
#include "core/scene/tile_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "core/base/math.h"
#include "core/base/rng.h"

namespace weft {
namespace {

const TileGeometryKind kKinds[] = {TileGeometryKind::kBSplineCurves, TileGeometryKind::kTriangles,
                                   TileGeometryKind::kLinearCurves};

FabricGeometry Plain() { return *FabricGeometry::Build({}); }

TileScene BuildOrDie(const FabricGeometry& g, TileGeometryKind kind, int max_wraps = 256) {
  TileSceneOptions o;
  o.kind = kind;
  o.max_wraps = max_wraps;
  o.tube.points_per_crossing = 32;
  o.tube.ring_segments = 32;
  auto s = TileScene::Build(g, o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(s).value();
}

// The radial tolerance of each representation: float round-off for the curves; the inscribed
// polygon (ring chord sagitta r (1 - cos(pi / M))) plus the chord between rings for the meshes.
double RadialTolerance(TileGeometryKind kind, double r) {
  if (kind == TileGeometryKind::kBSplineCurves) return 2e-3 * r;
  return r * (1 - std::cos(kPi / 32)) + 5e-3 * r;
}

TEST(TileScene, BSplineControlPointsReproduceTheSpline) {
  // The yarn's periodic C2 spline with uniform knots is a uniform cubic B-spline (de Boor 1978):
  // evaluate the B-spline from its control points and compare with the spline.
  const FabricGeometry g = *FabricGeometry::Build({Weave::Satin5(), {}, {}, false});
  for (int yi : {0, 3, 7}) {
    const int first = -2, segs = 9;
    const auto c = YarnBSplineControlPoints(g, yi, first, segs);
    const Yarn& y = g.yarns()[yi];
    const double sp = y.kind == YarnKind::kWarp ? g.pick_spacing_um() : g.end_spacing_um();
    for (int k = 0; k < segs; ++k) {
      for (double u : {0.0, 0.3, 0.5, 0.9}) {
        const double b0 = (1 - u) * (1 - u) * (1 - u) / 6, b1 = (3 * u * u * u - 6 * u * u + 4) / 6;
        const double b2 = (-3 * u * u * u + 3 * u * u + 3 * u + 1) / 6, b3 = u * u * u / 6;
        const Vec3 b = c[k] * b0 + c[k + 1] * b1 + c[k + 2] * b2 + c[k + 3] * b3;
        EXPECT_LT(Length(b - y.path.Eval((first + k + 0.5 + u) * sp)), 1e-9) << yi << " " << k << " " << u;
      }
    }
  }
}

TEST(TileScene, HitAttributesAreConsistent) {
  const FabricGeometry g = Plain();
  for (TileGeometryKind kind : kKinds) {
    const TileScene s = BuildOrDie(g, kind);
    Rng rng(7);
    int hits = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vec3 o(rng.Uniform() * s.tile_x(), rng.Uniform() * s.tile_y(), s.z_top() + 10);
      const double th = 0.9 * rng.Uniform() * kPi / 2, ph = kTwoPi * rng.Uniform();
      const Vec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th));
      const TraceResult r = s.Trace(o, d);
      if (r.outcome != TraceOutcome::kHit) continue;
      ++hits;
      const TileHit& h = r.hit;
      const Yarn& y = g.yarns()[h.yarn];
      ASSERT_EQ(h.thread.kind, y.kind);
      ASSERT_EQ(h.thread.index, y.index);
      ASSERT_GE(h.p.x, 0);
      ASSERT_LT(h.p.x, s.tile_x());
      ASSERT_GE(h.p.y, 0);
      ASSERT_LT(h.p.y, s.tile_y());
      ASSERT_LT(Length(h.p_world - (o + d * h.t)), 1e-6);
      ASSERT_LT(Length(h.p + Vec3(h.cell_x * s.tile_x(), h.cell_y * s.tile_y(), 0) - h.p_world), 1e-3);
      ASSERT_NEAR(Length(h.n), 1, 1e-12);
      ASSERT_NEAR(Length(h.tangent), 1, 1e-12);
      ASSERT_NEAR(Dot(h.n, h.tangent), 0, 1e-9);
      ASSERT_GT(Dot(h.ng, h.n), 0.9) << h.ToString();
      ASSERT_LT(Dot(d, h.ng), 0) << "a ray from outside must hit a front face: " << h.ToString();
      // The exact normal may face slightly away at grazing hits on facets (mesh and polyline).
      ASSERT_LT(Dot(d, h.n), kind == TileGeometryKind::kBSplineCurves ? 1e-3 : 0.2) << h.ToString();
      ASSERT_NEAR(h.radial_error_um, 0, RadialTolerance(kind, y.radius_um)) << TileGeometryKindName(kind) << " " << h.ToString();
      // The hit lies on the yarn that was reported: warps at y = (j + 1/2) e, wefts at x = (i + 1/2) p.
      if (y.kind == YarnKind::kWarp) {
        ASSERT_LE(std::fabs(h.p.y - (y.index + 0.5) * g.end_spacing_um()), y.radius_um * 1.001);
        ASSERT_GT(h.tangent.x, 0);
      } else {
        ASSERT_LE(std::fabs(h.p.x - (y.index + 0.5) * g.pick_spacing_um()), y.radius_um * 1.001);
        ASSERT_GT(h.tangent.y, 0);
      }
      const Frame f = h.ThreadFrame();
      ASSERT_NEAR(Dot(f.n, h.n), 1, 1e-12);
      ASSERT_NEAR(Dot(f.s, h.tangent), 1, 1e-9);
      ASSERT_NEAR(Dot(Cross(f.s, f.t), f.n), 1, 1e-9);  // right-handed
      // phi reconstructs n from the path's up normal.
      const Vec3 up = Normalize(Vec3(0, 0, 1) - h.tangent * h.tangent.z);
      const Vec3 rebuilt = up * std::cos(h.phi) + Cross(h.tangent, up) * std::sin(h.phi);
      ASSERT_LT(Length(rebuilt - h.n), 1e-9);
    }
    EXPECT_GT(hits, 1000) << TileGeometryKindName(kind);
  }
}

TEST(TileScene, StraightDownOntoACrossingHitsTheTopYarn) {
  // Crossing (pick 0, end 0) of the plain weave has the warp on top at z = +crimp: a vertical ray
  // there hits the warp at z = crimp + r with the normal straight up (phi = 0).
  const FabricGeometry g = Plain();
  for (TileGeometryKind kind : kKinds) {
    const TileScene s = BuildOrDie(g, kind);
    const Vec3 o(0.5 * g.pick_spacing_um(), 0.5 * g.end_spacing_um(), s.z_top() + 5);
    const TraceResult r = s.Trace(o, {0, 0, -1});
    ASSERT_EQ(r.outcome, TraceOutcome::kHit);
    EXPECT_EQ(r.hit.thread, (ThreadId{YarnKind::kWarp, 0}));
    EXPECT_NEAR(r.hit.p.z, g.warp_crimp_um() + g.params().warp.radius_um, 1e-3);
    EXPECT_NEAR(r.hit.phi, 0, 1e-3);
    EXPECT_NEAR(r.hit.s_um, 0.5 * g.pick_spacing_um(), 1e-2);
    // Next crossing along the warp (pick 1, end 0): weft on top.
    const TraceResult r2 = s.Trace(o + Vec3(g.pick_spacing_um(), 0, 0), {0, 0, -1});
    ASSERT_EQ(r2.outcome, TraceOutcome::kHit);
    EXPECT_EQ(r2.hit.thread, (ThreadId{YarnKind::kWeft, 1}));
    EXPECT_NEAR(r2.hit.p.z, g.weft_crimp_um() + g.params().weft.radius_um, 1e-3);
    // Through the gap between four yarns: straight through.
    const TraceResult r3 = s.Trace({0.0, 0.0, s.z_top() + 5}, {0, 0, -1});
    EXPECT_EQ(r3.outcome, TraceOutcome::kEscapedBottom);
    const TraceResult r4 = s.Trace({0.0, 0.0, s.z_bottom() - 5}, {0, 0, 1});
    EXPECT_EQ(r4.outcome, TraceOutcome::kEscapedTop);
  }
}

// The same cloth described with a 3x3 larger repeat (the plain matrix tiled) is the same surface;
// tracing it with few wraps must give the same hits as the small tile with many wraps.
TEST(TileScene, ReentryMatchesALargerExplicitTile) {
  FabricGeometryParams small;
  small.weave = Weave::Twill21();
  std::vector<std::vector<int>> big_rows;
  for (int bi = 0; bi < 9; ++bi) {
    std::vector<int> row;
    for (int bj = 0; bj < 9; ++bj) row.push_back(small.weave.WarpUp(bi, bj) ? 1 : 0);
    big_rows.push_back(row);
  }
  FabricGeometryParams big = small;
  big.weave = *Weave::FromMatrix(big_rows);
  const FabricGeometry gs = *FabricGeometry::Build(small);
  // Same crimps as the small tile (the derived crimp is the same for the same cloth, but pin it).
  big.warp.crimp_height_um = gs.warp_crimp_um();
  big.weft.crimp_height_um = gs.weft_crimp_um();
  const FabricGeometry gb = *FabricGeometry::Build(big);
  for (TileGeometryKind kind : {TileGeometryKind::kBSplineCurves, TileGeometryKind::kTriangles}) {
    const TileScene ss = BuildOrDie(gs, kind, 10000);
    const TileScene sb = BuildOrDie(gb, kind, 10000);
    Rng rng(11);
    int wrapped = 0, compared = 0;
    for (int i = 0; i < 3000; ++i) {
      // Origins anywhere in the big tile's middle third, low grazing directions: many wraps.
      const Vec3 o(gs.tile_x_um() * (1 + rng.Uniform()), gs.tile_y_um() * (1 + rng.Uniform()),
                   ss.z_bottom() + (ss.z_top() - ss.z_bottom()) * rng.Uniform());
      const double th = kPi / 2 * (0.7 + 0.29 * rng.Uniform()), ph = kTwoPi * rng.Uniform();
      const Vec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                   (rng.Uniform() < 0.5 ? -1 : 1) * std::cos(th));
      const TraceResult a = ss.Trace(o, d);
      const TraceResult b = sb.Trace(o, d);
      ASSERT_EQ(a.outcome == TraceOutcome::kHit, b.outcome == TraceOutcome::kHit) << i;
      if (a.outcome != TraceOutcome::kHit) {
        EXPECT_EQ(a.outcome, b.outcome);
        continue;
      }
      wrapped += a.wraps > 0;
      ++compared;
      EXPECT_NEAR(a.hit.t, b.hit.t, 2e-3 + 1e-5 * a.hit.t) << i;
      EXPECT_LT(Length(a.hit.p_world - b.hit.p_world), 2e-3 + 1e-5 * a.hit.t) << i;
      EXPECT_EQ(a.hit.thread.kind, b.hit.thread.kind);
      EXPECT_EQ(a.hit.thread.index, b.hit.thread.index % 3);
      EXPECT_LT(Length(a.hit.n - b.hit.n), 1e-4);
    }
    EXPECT_GT(compared, 2000);
    EXPECT_GT(wrapped, 500) << "the test must exercise the re-entry";
  }
}

TEST(TileScene, BSplinePhantomHitIsRejected) {
  // A ray found while testing (plain weave, defaults) on which Embree's round B-spline intersector
  // reports warp 0 at t = 423.28, 86 um off that tube; the true first hit is weft 1 at t = 425.78
  // (triangles and linear curves agree). The scene must reject the phantom.
  // The phantom depends on the exact float geometry: pin the crimps to the values it was found with.
  FabricGeometryParams p;
  p.warp.crimp_height_um = 101.00000007078052;
  p.weft.crimp_height_um = 101.00000007078052;
  const FabricGeometry g = *FabricGeometry::Build(p);
  const TileScene s = BuildOrDie(g, TileGeometryKind::kBSplineCurves);
  const Vec3 o(298.36488863652755, 242.87877789072755, 208.00000007078052);
  const Vec3 d(0.83191962348304205, -0.35686906299703303, -0.42491671176767465);
  const TraceResult r = s.Trace(o, d);
  ASSERT_EQ(r.outcome, TraceOutcome::kHit);
  EXPECT_EQ(r.hit.thread, (ThreadId{YarnKind::kWeft, 1})) << r.hit.ToString();
  EXPECT_NEAR(r.hit.t, 425.78, 0.01);
  EXPECT_LT(std::fabs(r.hit.radial_error_um), 1e-2);
  EXPECT_EQ(s.phantom_hits(), 1u) << "the phantom must have been seen and skipped";
  const TileScene tri = BuildOrDie(g, TileGeometryKind::kTriangles);
  const TraceResult rt = tri.Trace(o, d);
  EXPECT_EQ(rt.hit.thread, (ThreadId{YarnKind::kWeft, 1}));
  EXPECT_NEAR(rt.hit.t, r.hit.t, 0.5);
}

TEST(TileScene, OriginsAreReducedIntoTheTile) {
  const FabricGeometry g = Plain();
  const TileScene s = BuildOrDie(g, TileGeometryKind::kBSplineCurves);
  const Vec3 d = Normalize(Vec3(0.3, -0.2, -1));
  const Vec3 o(123.4, 567.8, s.z_top() + 3);
  const TraceResult a = s.Trace(o, d);
  ASSERT_EQ(a.outcome, TraceOutcome::kHit);
  for (int kx : {-7, 3, 1000}) {
    for (int ky : {-2, 5}) {
      const Vec3 shift(kx * s.tile_x(), ky * s.tile_y(), 0);
      const TraceResult b = s.Trace(o + shift, d);
      ASSERT_EQ(b.outcome, TraceOutcome::kHit);
      EXPECT_NEAR(a.hit.t, b.hit.t, 1e-3);
      EXPECT_LT(Length(a.hit.p - b.hit.p), 1e-3);
      EXPECT_EQ(b.hit.cell_x - a.hit.cell_x, kx);
      EXPECT_EQ(b.hit.cell_y - a.hit.cell_y, ky);
      EXPECT_EQ(a.hit.yarn, b.hit.yarn);
    }
  }
}

TEST(TileScene, WrapLimitAndHorizontalRays) {
  const FabricGeometry g = Plain();
  const TileScene s = BuildOrDie(g, TileGeometryKind::kBSplineCurves, 3);
  // Horizontal rays outside the slab escape at once.
  EXPECT_EQ(s.Trace({1, 1, s.z_top() + 1}, {1, 0, 0}).outcome, TraceOutcome::kEscapedTop);
  EXPECT_EQ(s.Trace({1, 1, s.z_bottom() - 1}, {1, 0, 0}).outcome, TraceOutcome::kEscapedBottom);
  // Along +y at x = 0 (midway between picks: no weft there, |x - x_i| >= 150 um > r) and 1 um
  // below the slab top (far above the warps, whose centre lines cross z = 0 there): nothing is in
  // the way, and climbing at 1e-4 the ray leaves the slab after 1e4 um = 10 tiles.
  const Vec3 d = Normalize(Vec3(0, 1, 1e-4));
  const Vec3 o(0.0, 0.0, s.z_top() - 1);
  const TraceResult r = s.Trace(o, d);
  EXPECT_EQ(r.outcome, TraceOutcome::kWrapLimit) << TraceOutcomeName(r.outcome);
  EXPECT_EQ(r.wraps, 3);
  const TileScene unlimited = BuildOrDie(g, TileGeometryKind::kBSplineCurves, 100000);
  const TraceResult u = unlimited.Trace(o, d);
  EXPECT_EQ(u.outcome, TraceOutcome::kEscapedTop) << TraceOutcomeName(u.outcome);
  EXPECT_GE(u.wraps, 9);
  EXPECT_LE(u.wraps, 10);
  // Exactly horizontal inside the slab: it never leaves; the wrap limit ends it.
  EXPECT_EQ(unlimited.Trace(o, {0, 1, 0}).outcome, TraceOutcome::kWrapLimit);
  TileSceneOptions bad;
  bad.max_wraps = -1;
  EXPECT_FALSE(TileScene::Build(g, bad).ok());
  bad = {};
  bad.tube.ring_segments = 2;
  bad.kind = TileGeometryKind::kTriangles;
  const auto e = TileScene::Build(g, bad);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("scene.tube.ring_segments"), std::string::npos);
}

TEST(TileScene, SpawnedRaysDoNotReHitTheirYarn) {
  // Rays leaving a yarn surface, offset by SpawnOffset(), must not hit the same yarn at a distance
  // ~0. The tube is convex around its axis but concave along the inside of its bends (bend radius
  // of the surface >= R_c - r >= 100 um here), where a ray leaving at angle a to the surface
  // legitimately re-hits after a chord 2 (R_c - r) sin a; with cos(theta) >= 0.3 (a >= 17 deg)
  // that chord is > 50 um, so any re-hit closer than 5 um is an intersection error.
  const FabricGeometry g = Plain();
  for (TileGeometryKind kind : kKinds) {
    const TileScene s = BuildOrDie(g, kind);
    Rng rng(5);
    int spawned = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vec3 o(rng.Uniform() * s.tile_x(), rng.Uniform() * s.tile_y(), s.z_top() + 1);
      const TraceResult r = s.Trace(o, {0, 0, -1});
      if (r.outcome != TraceOutcome::kHit) continue;
      const Frame f = r.hit.ThreadFrame();
      const double ct = 0.3 + 0.7 * rng.Uniform(), st = std::sqrt(1 - ct * ct), ph = kTwoPi * rng.Uniform();
      const Vec3 w = f.FromLocal({st * std::cos(ph), st * std::sin(ph), ct});
      // Spawn from the geometric surface actually hit, along the normal of that primitive.
      const Vec3 start = r.hit.p_world + r.hit.ng * s.SpawnOffset();
      if (Dot(w, r.hit.ng) <= 0) continue;
      const TraceResult again = s.Trace(start, w);
      ++spawned;
      if (again.outcome == TraceOutcome::kHit && again.hit.yarn == r.hit.yarn) {
        EXPECT_GT(again.hit.t, 0.05 * g.params().warp.radius_um)
            << TileGeometryKindName(kind) << " re-hit its own yarn at once: " << again.hit.ToString();
      }
    }
    EXPECT_GT(spawned, 1000);
  }
}

TEST(TileScene, ConcurrentQueriesMatchSerial) {
  const FabricGeometry g = *FabricGeometry::Build({Weave::Satin8(), {}, {}, false});
  const TileScene s = BuildOrDie(g, TileGeometryKind::kBSplineCurves);
  const int n = 4000;
  std::vector<Vec3> o(n), d(n);
  Rng rng(3);
  for (int i = 0; i < n; ++i) {
    o[i] = {rng.Uniform() * s.tile_x(), rng.Uniform() * s.tile_y(), s.z_top()};
    const double th = 1.4 * rng.Uniform(), ph = kTwoPi * rng.Uniform();
    d[i] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th)};
  }
  std::vector<double> serial(n), parallel(n);
  for (int i = 0; i < n; ++i) serial[i] = s.Trace(o[i], d[i]).hit.t;
  std::thread a([&] { for (int i = 0; i < n; i += 2) parallel[i] = s.Trace(o[i], d[i]).hit.t; });
  std::thread b([&] { for (int i = 1; i < n; i += 2) parallel[i] = s.Trace(o[i], d[i]).hit.t; });
  a.join();
  b.join();
  EXPECT_EQ(serial, parallel);
}

TEST(TileScene, HandlesAreMoveOnly) {
  static_assert(!std::is_copy_constructible_v<EmbreeSceneHandle>);
  static_assert(!std::is_copy_assignable_v<EmbreeGeometryHandle>);
  static_assert(std::is_nothrow_move_constructible_v<EmbreeSceneHandle>);
  static_assert(!std::is_copy_constructible_v<TileScene>);
  auto dev = EmbreeDevice::Create();
  ASSERT_TRUE(dev.ok());
  EmbreeSceneHandle a(rtcNewScene((*dev)->get()));
  ASSERT_TRUE(a);
  EmbreeSceneHandle b(std::move(a));
  EXPECT_FALSE(a);  // NOLINT: moved-from is empty by contract
  EXPECT_TRUE(b);
  // The device's error callback records errors: an invalid geometry type is one.
  EmbreeGeometryHandle geom(rtcNewGeometry((*dev)->get(), static_cast<RTCGeometryType>(12345)));
  EXPECT_FALSE(geom);
  EXPECT_GT((*dev)->error_count(), 0);
  EXPECT_NE((*dev)->TakeError().find("embree error"), std::string::npos);
  EXPECT_EQ((*dev)->TakeError(), "");
  // A scene can share the device; a TileScene can be moved and still traces.
  TileSceneOptions o;
  o.device = *dev;
  auto s = TileScene::Build(Plain(), o);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  TileScene moved = std::move(s).value();
  EXPECT_EQ(moved.Trace({250, 250, moved.z_top() + 1}, {0, 0, -1}).outcome, TraceOutcome::kHit);
}

}  // namespace
}  // namespace weft

namespace weft {
namespace {

TEST(TileScene, TouchingParallelLayerHasNoGapsFromAnyDirection) {
  // A layer of touching parallel yarns (spacing 2r) covers the plane seen from every direction:
  // every ray from above hits a yarn, none passes through.
  YarnParams y;
  y.radius_um = 100;
  y.count_per_cm = 50;
  auto g = FabricGeometry::ParallelLayer(y).value();
  auto s = TileScene::Build(g).value();
  Rng rng(3, 0, 0);
  for (int i = 0; i < 20000; ++i) {
    const double ct = std::max(0.02, rng.Uniform()), ph = 2 * kPi * rng.Uniform(), st = std::sqrt(1 - ct * ct);
    const Vec3 o(rng.Uniform() * s.tile_x(), rng.Uniform() * s.tile_y(), s.z_top() + 1);
    const TraceResult r = s.Trace(o, Vec3(st * std::cos(ph), st * std::sin(ph), -ct));
    ASSERT_EQ(r.outcome, TraceOutcome::kHit) << i << " " << o.ToString();
    EXPECT_EQ(r.hit.thread.kind, YarnKind::kWarp);
  }
}

}  // namespace
}  // namespace weft
