// Open-area fraction: the fraction of vertical rays that pass through the tile, traced with Embree,
// against the fraction computed from the geometry alone. Each yarn's centre line lies in a vertical
// plane, so its round tube (a swept sphere) shadows exactly a band of width 2r: the open fraction is
// (1 - 2 r_warp / e)(1 - 2 r_weft / p) for any crimp (docs/fabric-geometry.md). The meshes keep
// that width exactly when ring_segments is a multiple of 4 (their side vertices sit at +-r).
//
// Statistics: N rays at independent uniform points (fixed seed); passing count ~ Binomial(N, f);
// tolerance 4 standard errors, 4 sqrt(f (1 - f) / N) (two-sided 6e-5 per check, 9 checks).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/scene/tile_scene.h"

namespace weft {
namespace {

struct Case {
  const char* name;
  FabricGeometryParams params;
};

std::vector<Case> Cases() {
  FabricGeometryParams plain;
  FabricGeometryParams unequal;
  unequal.weave = Weave::Twill22();
  unequal.warp = {80, 24, std::nullopt, ""};
  unequal.weft = {120, 16, std::nullopt, ""};
  FabricGeometryParams satin;
  satin.weave = Weave::Satin8();
  satin.warp.radius_um = 150;  // tighter: 300 of 500 um covered along y
  return {{"plain", plain}, {"twill_2_2_unequal", unequal}, {"satin_8", satin}};
}

TEST(OpenArea, TracedMatchesGeometryWithinBinomialError) {
  const int n = 200000;
  for (const Case& c : Cases()) {
    const FabricGeometry g = *FabricGeometry::Build(c.params);
    const double f = g.OpenAreaFraction();
    const double se = std::sqrt(f * (1 - f) / n);
    for (TileGeometryKind kind : {TileGeometryKind::kBSplineCurves, TileGeometryKind::kTriangles,
                                  TileGeometryKind::kLinearCurves}) {
      TileSceneOptions o;
      o.kind = kind;
      o.tube.points_per_crossing = 16;
      o.tube.ring_segments = 16;
      const TileScene s = std::move(TileScene::Build(g, o)).value();
      Rng rng(2024, static_cast<uint64_t>(kind), 0);
      int through = 0;
      for (int i = 0; i < n; ++i) {
        const Vec3 origin(rng.Uniform() * s.tile_x(), rng.Uniform() * s.tile_y(), s.z_top() + 1);
        through += s.Trace(origin, {0, 0, -1}).outcome == TraceOutcome::kEscapedBottom;
      }
      const double traced = static_cast<double>(through) / n;
      EXPECT_NEAR(traced, f, 4 * se) << c.name << " " << TileGeometryKindName(kind) << ": traced " << traced
                                     << " vs geometry " << f << " (se " << se << ")";
    }
  }
}

// At oblique incidence the inscribed-polygon tube shadows less than the round one, by a width
// ~ 2 r (1 - cos(pi / M)) per yarn: triangles overestimate transmission, with a bias that falls
// like 1 / M^2, while the exact B-spline tube has none. Same rays for every scene, so differences
// are paired: their standard error is sqrt(#rays that disagree) / N.
TEST(OpenArea, TriangleTubesConvergeToTheExactTubeAtObliqueIncidence) {
  const FabricGeometry g = *FabricGeometry::Build({});
  const int n = 100000;
  const double th = 60 * kPi / 180;
  const Vec3 d(std::sin(th) * std::cos(0.3), std::sin(th) * std::sin(0.3), -std::cos(th));
  auto passes = [&](TileGeometryKind kind, int m) {
    TileSceneOptions o;
    o.kind = kind;
    o.tube.points_per_crossing = m;
    o.tube.ring_segments = m;
    const TileScene s = std::move(TileScene::Build(g, o)).value();
    Rng rng(77);
    std::vector<char> out(n);
    for (int i = 0; i < n; ++i) {
      const Vec3 origin(rng.Uniform() * s.tile_x(), rng.Uniform() * s.tile_y(), s.z_top());
      out[i] = s.Trace(origin, d).outcome == TraceOutcome::kEscapedBottom;
    }
    return out;
  };
  const auto exact = passes(TileGeometryKind::kBSplineCurves, 16);
  struct Diff { double bias, se; };
  auto diff = [&](const std::vector<char>& a) {
    long long da = 0, disagree = 0;
    for (int i = 0; i < n; ++i) {
      da += a[i] - exact[i];
      disagree += a[i] != exact[i];
    }
    return Diff{static_cast<double>(da) / n, std::sqrt(static_cast<double>(disagree)) / n};
  };
  const Diff d8 = diff(passes(TileGeometryKind::kTriangles, 8));
  const Diff d16 = diff(passes(TileGeometryKind::kTriangles, 16));
  const Diff d64 = diff(passes(TileGeometryKind::kTriangles, 64));
  long long t_exact = 0;
  for (char c : exact) t_exact += c;
  std::printf("transmission at 60 deg: exact tube %.5f; triangle tubes minus exact: M=8 %+.5f, M=16 %+.5f, "
              "M=64 %+.5f (paired se %.5f, %.5f, %.5f)\n",
              static_cast<double>(t_exact) / n, d8.bias, d16.bias, d64.bias, d8.se, d16.se, d64.se);
  EXPECT_GT(d8.bias, 4 * d8.se) << "M=8 should visibly overestimate transmission";
  EXPECT_GT(d16.bias, 4 * d16.se);
  EXPECT_LT(d16.bias, d8.bias);
  // 1/M^2: bias(64) ~ bias(16) / 16; allow / 4 plus 4 standard errors.
  EXPECT_LT(d64.bias, d16.bias / 4 + 4 * d64.se) << d16.bias << " " << d64.bias;
  EXPECT_GT(d64.bias, -4 * d64.se);
}

TEST(OpenArea, AnalyticValues) {
  // Hand values: plain default e = p = 500 um, r = 100 um: (1 - 0.4)^2 = 0.36.
  EXPECT_NEAR(FabricGeometry::Build({})->OpenAreaFraction(), 0.36, 1e-12);
  // Unequal: e = 1e4/24, p = 1e4/16: (1 - 160 * 24 / 1e4)(1 - 240 * 16 / 1e4) = 0.616 * 0.616.
  EXPECT_NEAR(FabricGeometry::Build(Cases()[1].params)->OpenAreaFraction(), 0.616 * 0.616, 1e-12);
}

}  // namespace
}  // namespace weft
