// Fabric geometry: default crimps keep warp and weft apart for every preset (checked by an
// independent brute-force search), periodic continuity of the yarn paths, and validation.
#include "core/weave/fabric.h"

#include <gtest/gtest.h>

#include <cmath>

namespace weft {
namespace {

FabricGeometry BuildOrDie(const FabricGeometryParams& p) {
  auto g = FabricGeometry::Build(p);
  EXPECT_TRUE(g.ok()) << g.status().ToString();
  return std::move(g).value();
}

// Independent of MinCenterlineDistance: brute force over sampled centre lines with spacing delta.
// Any curve point lies within delta/2 * max|c'| of a sample, so the true minimum is at least the
// sampled minimum minus delta * max|c'| (both curves). Returns that lower bound.
double BruteForceLowerBound(const FabricGeometry& g, double delta) {
  const double D = g.params().warp.radius_um + g.params().weft.radius_um;
  double best = INFINITY, max_speed = 0;
  for (int i = 0; i < g.weave().picks(); ++i) {
    for (int j = 0; j < g.weave().ends(); ++j) {
      const double xc = (i + 0.5) * g.pick_spacing_um(), yc = (j + 0.5) * g.end_spacing_um();
      const int n = static_cast<int>(std::ceil(2 * D / delta));
      std::vector<Vec3> a(n + 1), b(n + 1);
      for (int k = 0; k <= n; ++k) {
        a[k] = g.warp(j).path.Eval(xc - D + k * delta);
        b[k] = g.weft(i).path.Eval(yc - D + k * delta);
        max_speed = std::max({max_speed, Length(g.warp(j).path.Derivative(xc - D + k * delta)),
                              Length(g.weft(i).path.Derivative(yc - D + k * delta))});
      }
      for (const Vec3& p : a)
        for (const Vec3& q : b) best = std::min(best, Length(p - q));
    }
  }
  return best - delta * max_speed;
}

class PresetGeometry : public ::testing::TestWithParam<std::string> {};

TEST_P(PresetGeometry, DefaultsDoNotInterpenetrate) {
  FabricGeometryParams p;
  p.weave = *Weave::Preset(GetParam());
  const FabricGeometry g = BuildOrDie(p);
  const double D = p.warp.radius_um + p.weft.radius_um;
  EXPECT_GE(g.clearance().distance_um, D) << g.ToString();
  EXPECT_GE(BruteForceLowerBound(g, 0.5), D - 1e-3 * D) << g.ToString();
  EXPECT_LT(g.max_curvature_times_radius(), 1.0);
  EXPECT_TRUE(g.warnings().empty());
}

TEST_P(PresetGeometry, UnequalYarnsAtDefaultsDoNotInterpenetrate) {
  FabricGeometryParams p;
  p.weave = *Weave::Preset(GetParam());
  p.warp = {80, 24, std::nullopt, "warp-cotton"};
  p.weft = {120, 16, std::nullopt, "weft-cotton"};
  const FabricGeometry g = BuildOrDie(p);
  EXPECT_GE(BruteForceLowerBound(g, 0.5), 200 * (1 - 1e-3)) << g.ToString();
  EXPECT_NE(g.warp_crimp_um(), g.weft_crimp_um());
  EXPECT_EQ(g.params().warp.thread_ref, "warp-cotton");
}

TEST_P(PresetGeometry, PathsArePeriodicAcrossTheTile) {
  FabricGeometryParams p;
  p.weave = *Weave::Preset(GetParam());
  const FabricGeometry g = BuildOrDie(p);
  for (const Yarn& y : g.yarns()) {
    const bool warp = y.kind == YarnKind::kWarp;
    const Vec3 T = warp ? Vec3(g.tile_x_um(), 0, 0) : Vec3(0, g.tile_y_um(), 0);
    EXPECT_EQ(y.path.period_vector(), T);
    for (double s : {0.0, 1e-9, 13.7, 250.0}) {
      const double L = warp ? g.tile_x_um() : g.tile_y_um();
      EXPECT_LT(Length(y.path.Eval(s + L) - (y.path.Eval(s) + T)), 1e-9) << y.ToString();
      EXPECT_LT(Length(y.path.Derivative(s + L) - y.path.Derivative(s)), 1e-12) << y.ToString();
    }
    // Across the tile face itself: left and right limits agree.
    const double L = warp ? g.tile_x_um() : g.tile_y_um();
    EXPECT_LT(Length(y.path.Eval(L - 1e-7) - T - y.path.Eval(1e-7 - 0)), 1e-5);
    EXPECT_LT(Length(y.path.Derivative(L - 1e-7) - y.path.Derivative(1e-7)), 1e-6);
    // The sampled path's last point is the first shifted by one period.
    const auto pts = g.SamplePath(y, 8);
    EXPECT_LT(Length(pts.back() - (pts.front() + T)), 1e-9);
    // Up at its crossings where the weave says so.
    const int crossings = warp ? g.weave().picks() : g.weave().ends();
    for (int c = 0; c < crossings; ++c) {
      const double s = (c + 0.5) * (warp ? g.pick_spacing_um() : g.end_spacing_um());
      const bool up = warp ? g.weave().WarpUp(c, y.index) : !g.weave().WarpUp(y.index, c);
      EXPECT_NEAR(y.path.Eval(s).z, up ? (warp ? g.warp_crimp_um() : g.weft_crimp_um())
                                       : -(warp ? g.warp_crimp_um() : g.weft_crimp_um()), 1e-9);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllPresets, PresetGeometry, ::testing::ValuesIn(Weave::PresetNames()));

TEST(FabricGeometry, PlainWeaveDefaultCrimpIsTheTouchingCrimpPlusClearance) {
  // For the default plain weave (s = 500 um, r = 100 um) the closest approach is at the crossing,
  // where the centre lines are h_warp + h_weft apart: the default is 1.01 * (r + r) / 2 each.
  const FabricGeometry g = BuildOrDie({});
  // Bisection over s in [1, 8] with 24 steps: |error| <= 7 / 2^24 * D / 2 = 4.2e-5 um.
  EXPECT_NEAR(g.warp_crimp_um(), 101, 5e-5);
  EXPECT_NEAR(g.weft_crimp_um(), 101, 5e-5);
  EXPECT_NEAR(g.tile_x_um(), 1000, 1e-9);
  EXPECT_NEAR(g.OpenAreaFraction(), 0.6 * 0.6, 1e-12);
}

TEST(FabricGeometry, UserCrimpThatInterpenetratesIsAnError) {
  FabricGeometryParams p;
  p.warp.crimp_height_um = 50;
  p.weft.crimp_height_um = 50;
  const auto g = FabricGeometry::Build(p);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(g.status().message().find("warp.crimp_height_um: warp and weft centre lines come within 100 um"),
            std::string::npos) << g.status().ToString();
  // Accepted with a warning when asked for.
  p.allow_interpenetration = true;
  const auto w = FabricGeometry::Build(p);
  ASSERT_TRUE(w.ok()) << w.status().ToString();
  ASSERT_EQ(w->warnings().size(), 1u);
  EXPECT_NE(w->warnings()[0].find("interpenetrate"), std::string::npos);
}

TEST(FabricGeometry, OneCrimpGivenDerivesTheOther) {
  FabricGeometryParams p;
  p.warp.crimp_height_um = 60;
  const FabricGeometry g = BuildOrDie(p);
  EXPECT_EQ(g.warp_crimp_um(), 60);
  // The derived weft crimp is the smallest that leaves the 1 % clearance (bisection to ~1e-7 D).
  EXPECT_GE(g.weft_crimp_um(), 202 - 60);
  EXPECT_NEAR(g.clearance().distance_um, 202, 1e-3);
  EXPECT_GE(BruteForceLowerBound(g, 0.5), 200 * (1 - 1e-3));
}

TEST(FabricGeometry, ValidationErrorsNameTheField) {
  auto expect = [](FabricGeometryParams p, const std::string& what) {
    const auto g = FabricGeometry::Build(p);
    ASSERT_FALSE(g.ok()) << what;
    EXPECT_NE(g.status().message().find(what), std::string::npos) << g.status().ToString();
  };
  FabricGeometryParams p;
  p.warp.radius_um = 0;
  expect(p, "warp.radius_um: must be finite and > 0");
  p = {};
  p.weft.count_per_cm = NAN;
  expect(p, "weft.count_per_cm: must be finite and > 0");
  p = {};
  p.warp.count_per_cm = 60;  // 166.7 um apart < 200 um diameter
  expect(p, "warp.count_per_cm: ends are 166.667 um apart, closer than the yarn diameter");
  p = {};
  p.weft.crimp_height_um = -1;
  expect(p, "weft.crimp_height_um: must be finite and >= 0");
  p = {};
  // Huge crimps over a short pick spacing bend the warp tighter than its radius.
  p.weft.count_per_cm = 45;
  p.warp.crimp_height_um = 400;
  p.weft.crimp_height_um = 400;
  p.allow_interpenetration = true;  // reach the curvature check
  expect(p, "warp.crimp_height_um: the warp centre line bends with a radius of curvature of");
}

}  // namespace
}  // namespace weft

namespace weft {
namespace {

TEST(FabricGeometry, ParallelLayerIsFlatStraightAndTouching) {
  // One layer of parallel warp ends (the averaging-agreement configuration, docs/fabric.md):
  // straight centre lines at z = 0 in the planes y = (j + 1/2) e, no weft, open area 1 - 2r/e.
  YarnParams y;
  y.radius_um = 100;
  y.count_per_cm = 50;  // e = 200 um = 2r
  auto g = FabricGeometry::ParallelLayer(y);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  EXPECT_TRUE(g->is_layer());
  ASSERT_EQ(g->yarns().size(), 2u);
  for (const Yarn& yarn : g->yarns()) {
    EXPECT_EQ(yarn.kind, YarnKind::kWarp);
    for (double x = 0; x < g->tile_x_um(); x += 7.3) {
      const Vec3 p = yarn.path.Eval(x);
      EXPECT_NEAR(p.z, 0, 1e-9);
      EXPECT_NEAR(p.y, (yarn.index + 0.5) * 200, 1e-9);
      EXPECT_NEAR(p.x, x, 1e-9);
    }
  }
  EXPECT_NEAR(g->OpenAreaFraction(), 0, 1e-12);
  EXPECT_DOUBLE_EQ(g->z_max_um(), 100);
  EXPECT_DOUBLE_EQ(g->z_min_um(), -100);
  y.count_per_cm = 25;
  EXPECT_NEAR(FabricGeometry::ParallelLayer(y)->OpenAreaFraction(), 0.5, 1e-12);
  // Errors name the field: overlapping ends, a crimp.
  y.count_per_cm = 60;
  auto bad = FabricGeometry::ParallelLayer(y);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("warp.count_per_cm"), std::string::npos);
  y.count_per_cm = 50;
  y.crimp_height_um = 10;
  bad = FabricGeometry::ParallelLayer(y);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("warp.crimp_height_um"), std::string::npos);
}

}  // namespace
}  // namespace weft
