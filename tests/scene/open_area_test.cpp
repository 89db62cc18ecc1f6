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

TEST(OpenArea, AnalyticValues) {
  // Hand values: plain default e = p = 500 um, r = 100 um: (1 - 0.4)^2 = 0.36.
  EXPECT_NEAR(FabricGeometry::Build({})->OpenAreaFraction(), 0.36, 1e-12);
  // Unequal: e = 1e4/24, p = 1e4/16: (1 - 160 * 24 / 1e4)(1 - 240 * 16 / 1e4) = 0.616 * 0.616.
  EXPECT_NEAR(FabricGeometry::Build(Cases()[1].params)->OpenAreaFraction(), 0.616 * 0.616, 1e-12);
}

}  // namespace
}  // namespace weft
