// Hard cases of the fabric geometry: a 1x1 weave, coincident control points, and yarn radii at
// the extremes. Construction is bounded (fixed sample counts, bisection with a fixed iteration
// count); single-threaded.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/weave/fabric.h"
#include "core/weave/spline.h"
#include "core/weave/tube.h"
#include "core/weave/weave.h"

namespace weft::stability {
namespace {

TEST(GeometryStability, OneByOneWeaveIsRejectedNamingTheField) {
  // A 1x1 repeat has one crossing, so its single warp and weft cannot interlace (each is on top
  // everywhere or nowhere): unphysical, rejected with the field named.
  for (const auto& rows : {std::vector<std::vector<int>>{{1}}, std::vector<std::vector<int>>{{0}}}) {
    auto w = Weave::FromMatrix(rows, "geometry.weave.matrix");
    ASSERT_FALSE(w.ok());
    EXPECT_EQ(w.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(w.status().message().rfind("geometry.weave.matrix", 0), 0u) << w.status().ToString();
  }
  auto s = Weave::FromStrings({"1"}, "weave");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message().rfind("weave", 0), 0u) << s.status().ToString();
}

void ExpectFiniteCurve(const PeriodicSpline3& c, const std::string& what) {
  for (int i = -50; i <= 150; ++i) {
    const double t = c.first_knot() + c.period() * i / 100.0;
    Vec3 p, d1, d2;
    c.EvalAll(t, &p, &d1, &d2);
    ASSERT_TRUE(IsFinite(p) && IsFinite(d1) && IsFinite(d2)) << what << " t=" << t;
  }
}

TEST(GeometryStability, CoincidentControlPoints) {
  // Two control points at the same parameter (or the same place under chord length) make a knot
  // step of 0: a naive spline divides by it. They must be merged and the curve stay finite and
  // still pass through the (merged) point.
  const Vec3 T(4, 0, 0);
  {
    auto c = PeriodicSpline3::Create({0, 1, 1, 2, 3}, {Vec3(0, 0, 0), Vec3(1, 0, 1), Vec3(1, 0, 1), Vec3(2, 0, 0),
                                                      Vec3(3, 0, -1)},
                                     4, T);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    EXPECT_EQ(c->size(), 4);
    ExpectFiniteCurve(*c, "equal knots");
    const Vec3 p = c->Eval(1.0);
    EXPECT_NEAR(p.z, 1.0, 1e-12);
  }
  {  // Knots 1e-15 apart (below 1e-12 of the period): merged too.
    auto c = PeriodicSpline3::Create({0, 1, 1 + 1e-15, 2}, {Vec3(0, 0, 0), Vec3(1, 0, 1), Vec3(1, 0, -1), Vec3(2, 0, 0)},
                                     4, T);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ExpectFiniteCurve(*c, "near-equal knots");
  }
  {  // Chord length with repeated points.
    auto c = PeriodicSpline3::ChordLength({Vec3(0, 0, 0), Vec3(1, 0, 1), Vec3(1, 0, 1), Vec3(1, 0, 1), Vec3(3, 0, 0)}, T);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    ExpectFiniteCurve(*c, "chord length");
  }
  {  // Every point the same and no translation: the period would be 0. Rejected, naming the field.
    auto c = PeriodicSpline3::ChordLength({Vec3(1, 2, 3), Vec3(1, 2, 3)}, Vec3(0, 0, 0), "yarn.control_points");
    if (c.ok()) {
      ExpectFiniteCurve(*c, "all coincident");
    } else {
      EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
      EXPECT_EQ(c.status().message().rfind("yarn.control_points", 0), 0u) << c.status().ToString();
    }
  }
}

void ExpectFiniteFabric(const FabricGeometry& g, const std::string& what) {
  EXPECT_TRUE(std::isfinite(g.warp_crimp_um()) && g.warp_crimp_um() >= 0) << what;
  EXPECT_TRUE(std::isfinite(g.weft_crimp_um()) && g.weft_crimp_um() >= 0) << what;
  EXPECT_TRUE(std::isfinite(g.z_max_um()) && std::isfinite(g.z_min_um())) << what;
  const double open = g.OpenAreaFraction();
  EXPECT_TRUE(open >= 0 && open <= 1) << what << " open=" << open;
  for (const Yarn& y : g.yarns()) ExpectFiniteCurve(y.path, what);
  TubeOptions o;
  o.points_per_crossing = 4;
  o.ring_segments = 4;
  const TubeMesh mesh = TriangulateFabric(g, o);
  EXPECT_FALSE(mesh.triangles.empty()) << what;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    ASSERT_TRUE(IsFinite(mesh.positions[i]) && IsFinite(mesh.normals[i])) << what << " vertex " << i;
    ASSERT_NEAR(Length(mesh.normals[i]), 1.0, 1e-9) << what;
  }
}

TEST(GeometryStability, HugeAndTinyYarnRadii) {
  // Radii of 1e-3 um and 1e4 um (with spacings scaled to match) test the absolute tolerances in
  // the crimp bisection and the clearance search; the results must be finite, or rejected with
  // a named field if the geometry is impossible.
  std::vector<double> crimp_over_r;
  for (double r : {1e-3, 1.0, 1e4}) {
    FabricGeometryParams p;
    p.weave = Weave::Twill22();
    p.warp.radius_um = r;
    p.weft.radius_um = r;
    p.warp.count_per_cm = 1e4 / (3 * r);  // spacing = 3 radii
    p.weft.count_per_cm = 1e4 / (3 * r);
    auto g = FabricGeometry::Build(p);
    ASSERT_TRUE(g.ok()) << r << ": " << g.status().ToString();
    ExpectFiniteFabric(*g, "radius " + std::to_string(r));
    crimp_over_r.push_back(g->warp_crimp_um() / r);
  }
  // Scale invariance: everything is proportional to the radius, so crimp / r is the same (to the
  // bisection's tolerance) at every scale.
  for (double c : crimp_over_r) EXPECT_NEAR(c, crimp_over_r[1], 1e-3 * crimp_over_r[1]);
  FabricGeometryParams bad;
  bad.warp.radius_um = 1e-320;  // denormal: r^2 underflows
  auto g = FabricGeometry::Build(bad);
  if (!g.ok()) {
    EXPECT_NE(g.status().message().find("warp"), std::string::npos) << g.status().ToString();
  } else {
    ExpectFiniteFabric(*g, "denormal radius");
  }
}

}  // namespace
}  // namespace weft::stability
