// Tubes: watertight (periodically and with caps), outward normals, volume, no-twist frames.
#include "core/weave/tube.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>

#include "core/base/math.h"

namespace weft {
namespace {

// Every undirected edge (after mapping vertices through `twin`) must be used by exactly two
// triangles, once in each direction (consistent orientation). Returns the number of bad edges.
int BadEdges(const TubeMesh& m, bool use_twin) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  auto id = [&](uint32_t v) { return use_twin ? m.periodic_twin[v] : v; };
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) ++directed[{id(t[e]), id(t[(e + 1) % 3])}];
  int bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto rev = directed.find({edge.second, edge.first});
    if (count != 1 || rev == directed.end() || rev->second != 1) ++bad;
  }
  return bad;
}

double SignedVolume(const TubeMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    v += Dot(m.positions[t[0]], Cross(m.positions[t[1]], m.positions[t[2]])) / 6.0;
  }
  return v;
}

class PresetTubes : public ::testing::TestWithParam<std::string> {};

TEST_P(PresetTubes, WatertightWithOutwardNormals) {
  FabricGeometryParams p;
  p.weave = *Weave::Preset(GetParam());
  const FabricGeometry g = *FabricGeometry::Build(p);
  TubeOptions o;
  o.points_per_crossing = 12;
  o.ring_segments = 12;
  const TubeMesh periodic = TriangulateFabric(g, o);
  EXPECT_EQ(BadEdges(periodic, /*use_twin=*/true), 0) << "periodic tile mesh is not watertight";
  EXPECT_GT(BadEdges(periodic, /*use_twin=*/false), 0) << "open ends expected without the periodic map";

  o.caps = true;
  const TubeMesh capped = TriangulateFabric(g, o);
  EXPECT_EQ(BadEdges(capped, /*use_twin=*/false), 0) << "capped tubes are not watertight";

  // Outward: each side triangle's right-hand normal agrees with its vertices' outward normals;
  // cap triangles with the cap normals. Vertex normals are unit.
  for (size_t f = 0; f < capped.triangles.size(); ++f) {
    const auto& t = capped.triangles[f];
    const Vec3 fn = Cross(capped.positions[t[1]] - capped.positions[t[0]],
                          capped.positions[t[2]] - capped.positions[t[0]]);
    for (uint32_t v : t) {
      if (Dot(capped.normals[v], capped.tangents[v]) != 0 &&
          std::fabs(Dot(capped.normals[v], capped.tangents[v])) > 0.999) continue;  // cap centre
      ASSERT_NEAR(Length(capped.normals[v]), 1.0, 1e-12);
      ASSERT_NEAR(Length(capped.tangents[v]), 1.0, 1e-12);
      ASSERT_NEAR(Dot(capped.normals[v], capped.tangents[v]), 0.0, 1e-12) << "normal not across the yarn";
    }
    const Vec3 nsum = capped.normals[t[0]] + capped.normals[t[1]] + capped.normals[t[2]];
    EXPECT_GT(Dot(fn, nsum), 0) << "triangle " << f << " faces inwards";
  }
  // Closed outward surface: positive volume = polygon area x centre-line length (Pappus), to the
  // discretisation error of the chords (a few 1e-3 at 12 samples per crossing).
  double length = 0;
  for (const Yarn& y : g.yarns()) {
    const auto pts = g.SamplePath(y, 256);
    for (size_t k = 1; k < pts.size(); ++k) length += Length(pts[k] - pts[k - 1]);
  }
  const double r = p.warp.radius_um;
  const double area = 0.5 * o.ring_segments * r * r * std::sin(kTwoPi / o.ring_segments);
  EXPECT_NEAR(SignedVolume(capped) / (area * length), 1.0, 1e-2);
}

TEST_P(PresetTubes, EndRingIsStartRingShiftedByThePeriod) {
  FabricGeometryParams p;
  p.weave = *Weave::Preset(GetParam());
  const FabricGeometry g = *FabricGeometry::Build(p);
  TubeOptions o;
  for (int yi = 0; yi < static_cast<int>(g.yarns().size()); ++yi) {
    const TubeMesh m = TriangulateYarn(g, yi, o);
    const Vec3 T = g.yarns()[yi].path.period_vector();
    const size_t M = o.ring_segments, last = m.positions.size() - M;
    for (size_t j = 0; j < M; ++j) {
      EXPECT_LT(Length(m.positions[last + j] - m.positions[j] - T), 1e-9);
      EXPECT_LT(Length(m.normals[last + j] - m.normals[j]), 1e-12);
      EXPECT_LT(Length(m.tangents[last + j] - m.tangents[j]), 1e-12);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllPresets, PresetTubes, ::testing::ValuesIn(Weave::PresetNames()));

TEST(Tube, PlanarYarnsKeepTheirSidesHorizontal) {
  // Warp paths lie in planes y = const: the transported frame never twists, so the ring vertex at
  // a quarter turn sits exactly at y_j +- r (the projected width at normal incidence is 2r).
  const FabricGeometry g = *FabricGeometry::Build({});
  TubeOptions o;
  o.ring_segments = 16;
  const TubeMesh m = TriangulateYarn(g, 0, o);
  const double yj = 0.5 * g.end_spacing_um(), r = g.params().warp.radius_um;
  double ymin = INFINITY, ymax = -INFINITY;
  for (const Vec3& v : m.positions) ymin = std::min(ymin, v.y), ymax = std::max(ymax, v.y);
  EXPECT_NEAR(ymax, yj + r, 1e-9);
  EXPECT_NEAR(ymin, yj - r, 1e-9);
}

TEST(Tube, ParallelTransportHasNoTwistAndCloses) {
  // A closed non-planar loop (a (2,3) torus knot: torsion != 0, nonzero holonomy). A rotation-minimising
  // frame has no angular velocity about the tangent; with the holonomy spread evenly, the twist
  // per step is the same constant everywhere, and the frame closes.
  const int n = 2000;
  std::vector<Vec3> x(n + 1), t(n + 1);
  for (int k = 0; k <= n; ++k) {
    const double a = kTwoPi * k / n;
    const double rr = 2 + std::cos(3 * a);
    x[k] = {rr * std::cos(2 * a), rr * std::sin(2 * a), std::sin(3 * a)};
    t[k] = Normalize(Vec3(-3 * std::sin(3 * a) * std::cos(2 * a) - 2 * rr * std::sin(2 * a),
                          -3 * std::sin(3 * a) * std::sin(2 * a) + 2 * rr * std::cos(2 * a),
                          3 * std::cos(3 * a)));
  }
  t[n] = t[0];
  x[n] = x[0];
  const auto r = ParallelTransportNormals(x, t, {0, 0, 1}, true);
  EXPECT_LT(Length(r[n] - r[0]), 1e-12);
  std::vector<double> twist;
  for (int k = 0; k < n; ++k) {
    const Vec3 b = Cross(t[k], r[k]), b1 = Cross(t[k + 1], r[k + 1]);
    twist.push_back(Dot(r[k + 1] - r[k], (b + b1) * 0.5));
    ASSERT_NEAR(Dot(r[k], t[k]), 0, 1e-12);
    ASSERT_NEAR(Length(r[k]), 1, 1e-12);
  }
  const double mean = std::accumulate(twist.begin(), twist.end(), 0.0) / n;
  for (double w : twist) EXPECT_NEAR(w, mean, 2e-5);
  // The loop has a nonzero holonomy, so the correction is doing work (not a trivial pass).
  EXPECT_GT(std::fabs(mean * n), 1e-3);
  // Coincident points: zero chords are skipped without NaN.
  std::vector<Vec3> xd = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  std::vector<Vec3> td(4, Vec3(1, 0, 0));
  for (const Vec3& v : ParallelTransportNormals(xd, td, {0, 0, 1}, true)) EXPECT_TRUE(IsFinite(v));
}

TEST(Tube, OptionsAreValidated) {
  TubeOptions o;
  o.ring_segments = 2;
  EXPECT_NE(ValidateTubeOptions(o).message().find("tube.ring_segments: must be in [3, 1024]"), std::string::npos);
  o = {};
  o.points_per_crossing = 1;
  EXPECT_NE(ValidateTubeOptions(o).message().find("tube.points_per_crossing"), std::string::npos);
  o = {};
  o.caps = true;
  o.extend_rings = 2;
  EXPECT_FALSE(ValidateTubeOptions(o).ok());
  EXPECT_TRUE(ValidateTubeOptions({}).ok());
}

}  // namespace
}  // namespace weft
