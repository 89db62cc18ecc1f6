#include "core/brdf/tabulated_brdf.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"

namespace weft {
namespace {

constexpr double kDeg = kPi / 180;

BrdfMetadata Meta(std::vector<double> wl = {450, 550, 650}) {
  BrdfMetadata m;
  m.wavelengths_nm = std::move(wl);
  m.convention = kThreadConvention;
  m.model_version = "test";
  return m;
}

TabulatedBrdf MakeTable(const BrdfGrid& grid, size_t bands = 3) {
  std::vector<double> wl;
  for (size_t b = 0; b < bands; ++b) wl.push_back(400 + 10.0 * b);
  auto t = TabulatedBrdf::Create(grid, Meta(wl));
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  return std::move(t).value();
}

// ---- axes and validation ----

TEST(BrdfAxis, ValidatesEdges) {
  EXPECT_TRUE(BrdfAxis::Theta({0, 0.5, 1.0}).ok());
  auto r = BrdfAxis::Theta({0, 0.5, 0.5}, "grid.theta_in");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("grid.theta_in[2]"), std::string::npos) << r.status().ToString();
  EXPECT_NE(r.status().message().find("strictly increasing"), std::string::npos);
  EXPECT_FALSE(BrdfAxis::Theta({0}).ok());
  EXPECT_FALSE(BrdfAxis::Theta({-0.1, 1}).ok());
  EXPECT_FALSE(BrdfAxis::Theta({0, 3.2}).ok());
  EXPECT_FALSE(BrdfAxis::Theta({0, NAN}).ok());
  EXPECT_TRUE(BrdfAxis::Phi({0, 1, kTwoPi}).ok());
  EXPECT_TRUE(BrdfAxis::Phi({-0.1, 1, kTwoPi - 0.1}).ok());
  auto p = BrdfAxis::Phi({0, 1, 6}, "grid.phi_out");
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("full turn"), std::string::npos) << p.status().ToString();
}

TEST(BrdfAxis, FindAndWrap) {
  const BrdfAxis th = BrdfAxis::UniformTheta(0, kPi / 2, 9);
  EXPECT_EQ(th.Find(0), 0);
  EXPECT_EQ(th.Find(10 * kDeg + 1e-12), 1);
  EXPECT_EQ(th.Find(kPi / 2), 8);
  EXPECT_EQ(th.Find(kPi / 2 + 1e-9), -1);
  EXPECT_EQ(th.Find(-1e-9), -1);
  const BrdfAxis ph = BrdfAxis::UniformPhi(36, -5 * kDeg);  // bin 0 centred on phi = 0
  EXPECT_EQ(ph.Find(0), 0);
  EXPECT_EQ(ph.Find(kTwoPi - 1 * kDeg), 0);
  EXPECT_EQ(ph.Find(-1 * kDeg), 0);
  EXPECT_EQ(ph.Find(10 * kDeg), 1);
  EXPECT_EQ(ph.Find(10 * kDeg + 4 * kTwoPi), 1);
  EXPECT_EQ(ph.Find(354 * kDeg), 35);
}

TEST(TabulatedBrdf, RejectsBadShapesAndValues) {
  const BrdfGrid g = BrdfGrid::ThreadGrid(3, 4);
  const size_t n = g.incident_bins() * g.outgoing_bins() * 3;
  auto wrong = TabulatedBrdf::Create(g, Meta(), std::vector<float>(n - 1), std::vector<float>(n));
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("values"), std::string::npos) << wrong.status().ToString();
  std::vector<float> v(n, 0.1f), e(n, 0.01f);
  v[5] = NAN;
  auto nan = TabulatedBrdf::Create(g, Meta(), v, e);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("values[5]"), std::string::npos) << nan.status().ToString();
  v[5] = 0.1f;
  e[7] = -1;
  EXPECT_FALSE(TabulatedBrdf::Create(g, Meta(), v, e).ok());
  e[7] = 0;
  EXPECT_TRUE(TabulatedBrdf::Create(g, Meta(), v, e).ok());

  BrdfGrid swapped = g;
  std::swap(swapped.theta_out, swapped.phi_out);
  auto s = TabulatedBrdf::Create(swapped, Meta());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("grid.theta_out"), std::string::npos) << s.status().ToString();
}

TEST(TabulatedBrdf, RejectsBadMetadata) {
  const BrdfGrid g = BrdfGrid::FabricGrid(2, 2);
  BrdfMetadata m = Meta({550, 500});
  EXPECT_FALSE(TabulatedBrdf::Create(g, m).ok());
  m = Meta({});
  EXPECT_FALSE(TabulatedBrdf::Create(g, m).ok());
  m = Meta();
  m.convention = "";
  auto c = TabulatedBrdf::Create(g, m);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("metadata.convention"), std::string::npos);
  m = Meta();
  m.photons_per_incident_bin = {1, 2, 3};  // 2 x 2 incident bins expected
  auto p = TabulatedBrdf::Create(g, m);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("photons_per_incident_bin"), std::string::npos);
  m.photons_per_incident_bin = {1, 2, 3, 4};
  ASSERT_TRUE(TabulatedBrdf::Create(g, m).ok());
  EXPECT_EQ(m.total_photons(), 10u);
  m.error_estimates["x"] = INFINITY;
  EXPECT_FALSE(TabulatedBrdf::Create(g, m).ok());
}

// ---- Eval ----

// A table filled with independent random values.
TabulatedBrdf RandomTable(const BrdfGrid& g, uint64_t seed) {
  TabulatedBrdf t = MakeTable(g);
  Rng rng(seed);
  for (float& v : t.mutable_values()) v = static_cast<float>(rng.Uniform());
  return t;
}

TEST(TabulatedBrdfEval, ExactOnBinCentres) {
  // Non-uniform theta edges and an offset phi axis.
  BrdfGrid g{*BrdfAxis::Theta({0, 0.2, 0.9, 1.5, 2.0, kPi}), BrdfAxis::UniformPhi(5, -0.3),
             *BrdfAxis::Theta({0, 0.3, 0.7, kPi / 2}), *BrdfAxis::Phi({0, 0.5, 2.5, 4.0, kTwoPi})};
  const TabulatedBrdf t = RandomTable(g, 7);
  const auto& G = t.grid();
  for (size_t ti = 0; ti < G.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < G.phi_in.bins(); ++pi)
      for (size_t to = 0; to < G.theta_out.bins(); ++to)
        for (size_t po = 0; po < G.phi_out.bins(); ++po)
          for (size_t b = 0; b < t.bands(); ++b) {
            const double want = t.value(ti, pi, to, po, b);
            ASSERT_EQ(t.EvalAngles(G.theta_in.centre(ti), G.phi_in.centre(pi), G.theta_out.centre(to),
                                   G.phi_out.centre(po), b),
                      want);
            ASSERT_EQ(t.EvalAngles(G.theta_in.centre(ti), G.phi_in.centre(pi), G.theta_out.centre(to),
                                   G.phi_out.centre(po), b, BrdfInterpolation::kNearest),
                      want);
            // Through directions: the angles round-trip to ~1e-16 rad, the values are O(1) and
            // change by O(1) per bin, so 1e-12 is far above round-off yet catches any misindexing.
            ASSERT_NEAR(t.Eval(t.IncidentDirection(ti, pi), t.OutgoingDirection(to, po), b), want, 1e-12);
          }
}

TEST(TabulatedBrdfEval, LinearBetweenCentres) {
  // f multilinear in the four angles is reproduced exactly (up to float storage) between centres.
  const BrdfGrid g{BrdfAxis::UniformTheta(0, kPi, 7), BrdfAxis::UniformPhi(6),
                   *BrdfAxis::Theta({0, 0.2, 0.5, 1.2, kPi / 2}), BrdfAxis::UniformPhi(8, 0.4)};
  TabulatedBrdf t = MakeTable(g, 1);
  auto f = [](double a, double b, double c, double d) {
    return 0.5 + 0.3 * a + 0.1 * b + 0.2 * c + 0.05 * d + 0.07 * a * c + 0.02 * b * d + 0.01 * a * b * c * d;
  };
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi)
      for (size_t to = 0; to < g.theta_out.bins(); ++to)
        for (size_t po = 0; po < g.phi_out.bins(); ++po)
          t.mutable_values()[t.Index(ti, pi, to, po, 0)] = static_cast<float>(
              f(g.theta_in.centre(ti), g.phi_in.centre(pi), g.theta_out.centre(to), g.phi_out.centre(po)));
  Rng rng(11);
  auto between = [&](const BrdfAxis& ax) {
    const double lo = ax.centre(0), hi = ax.centre(ax.bins() - 1);
    return lo + (hi - lo) * rng.Uniform();
  };
  for (int k = 0; k < 2000; ++k) {
    const double a = between(g.theta_in), b = between(g.phi_in), c = between(g.theta_out), d = between(g.phi_out);
    // Stored floats carry a relative rounding of 6e-8 on values below ~4: 1e-6 absolute is safe.
    ASSERT_NEAR(t.EvalAngles(a, b, c, d, 0), f(a, b, c, d), 1e-6) << a << " " << b << " " << c << " " << d;
  }
}

TEST(TabulatedBrdfEval, PeriodicPhiWrap) {
  const BrdfGrid g{BrdfAxis::UniformTheta(0, kPi / 2, 3), BrdfAxis::UniformPhi(8),
                   BrdfAxis::UniformTheta(0, kPi / 2, 3), BrdfAxis::UniformPhi(12)};
  const TabulatedBrdf t = RandomTable(g, 3);
  const double ti = g.theta_in.centre(1), to = g.theta_out.centre(2);
  // Halfway between the last centre and the first one across phi = 2 pi: the mean of the two bins.
  for (double phi : {0.0, kTwoPi, -kTwoPi, 3 * kTwoPi}) {
    const double want = 0.5 * (double(t.value(1, 0, 2, 3, 0)) + t.value(1, 7, 2, 3, 0));
    EXPECT_NEAR(t.EvalAngles(ti, phi, to, g.phi_out.centre(3), 0), want, 1e-12) << phi;
  }
  // Quarter of the way from the last centre towards the first.
  const double c_last = g.phi_out.centre(11), step = kTwoPi / 12;
  const double want = 0.75 * double(t.value(1, 2, 2, 11, 1)) + 0.25 * t.value(1, 2, 2, 0, 1);
  EXPECT_NEAR(t.EvalAngles(ti, g.phi_in.centre(2), to, c_last + 0.25 * step, 1), want, 1e-12);
  EXPECT_NEAR(t.EvalAngles(ti, g.phi_in.centre(2), to, c_last + 0.25 * step - kTwoPi, 1), want, 1e-12);
  // Continuity across the seam of the stored range.
  const double eps = 1e-9;
  EXPECT_NEAR(t.EvalAngles(ti, kTwoPi - eps, to, 0.3, 2), t.EvalAngles(ti, eps, to, 0.3, 2), 1e-7);
}

TEST(TabulatedBrdfEval, ClampedInThetaZeroOutsideRange) {
  const BrdfGrid g = BrdfGrid::ThreadGrid(4, 4);  // theta_out over [0, pi/2]
  const TabulatedBrdf t = RandomTable(g, 5);
  const double c0 = g.theta_out.centre(0), cl = g.theta_out.centre(3);
  const double ti = g.theta_in.centre(2), pi = g.phi_in.centre(1), po = g.phi_out.centre(2);
  EXPECT_EQ(t.EvalAngles(ti, pi, 0.0, po, 0), t.EvalAngles(ti, pi, c0, po, 0));
  EXPECT_EQ(t.EvalAngles(ti, pi, 0.5 * c0, po, 0), double(t.value(2, 1, 0, 2, 0)));
  EXPECT_EQ(t.EvalAngles(ti, pi, kPi / 2, po, 0), double(t.value(2, 1, 3, 2, 0)));
  EXPECT_EQ(t.EvalAngles(ti, pi, 0.5 * (cl + kPi / 2), po, 0), t.EvalAngles(ti, pi, cl, po, 0));
  // Below the horizon the upper-hemisphere table has no data.
  EXPECT_EQ(t.EvalAngles(ti, pi, kPi / 2 + 1e-6, po, 0), 0.0);
  EXPECT_EQ(t.Eval({0, 0, 1}, Normalize(Vec3{0.3, 0.1, -0.5}), 0), 0.0);
  EXPECT_EQ(t.Eval({0, 0, 1}, Normalize(Vec3{0.3, 0.1, -0.5}), 0, BrdfInterpolation::kNearest), 0.0);
  // The incident axis covers the whole sphere: light from below the surface is in range.
  EXPECT_GT(t.Eval(Normalize(Vec3{0.2, 0.3, -0.9}), {0, 0, 1}, 0), 0.0);
}

TEST(TabulatedBrdfEval, NoBlendingAcrossTheHorizon) {
  // A fabric table: reflection 1 everywhere, transmission 0.25 everywhere.
  const BrdfGrid g = BrdfGrid::FabricGrid(9, 8);
  TabulatedBrdf t = MakeTable(g, 1);
  EXPECT_EQ(g.theta_out.horizon_edge(), 9);
  EXPECT_EQ(g.theta_in.horizon_edge(), -1);  // pi/2 is its last edge, not an inner one
  for (size_t ti = 0; ti < 9; ++ti)
    for (size_t pi = 0; pi < 8; ++pi)
      for (size_t to = 0; to < 18; ++to)
        for (size_t po = 0; po < 8; ++po) t.mutable_values()[t.Index(ti, pi, to, po, 0)] = to < 9 ? 1.0f : 0.25f;
  const double ti = 0.4, pi = 1.0, po = 2.0;
  EXPECT_EQ(t.EvalAngles(ti, pi, 88 * kDeg, po, 0), 1.0);
  EXPECT_EQ(t.EvalAngles(ti, pi, 90 * kDeg, po, 0), 1.0);
  EXPECT_EQ(t.EvalAngles(ti, pi, 90 * kDeg + 1e-9, po, 0), 0.25);
  EXPECT_EQ(t.EvalAngles(ti, pi, 92 * kDeg, po, 0), 0.25);
  // Away from the horizon interpolation is unchanged: between centres 85 and 95 degrees the
  // values would blend without the rule; between 75 and 85 they are both 1.
  EXPECT_EQ(t.EvalAngles(ti, pi, 80 * kDeg, po, 0), 1.0);
}

TEST(TabulatedBrdfEval, NearestReturnsTheBinValue) {
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 6);
  const TabulatedBrdf t = RandomTable(g, 9);
  // A point inside bin (1, 4, 5, 2), away from its centre.
  const double a = g.theta_in.edges()[1] + 0.1 * (g.theta_in.edges()[2] - g.theta_in.edges()[1]);
  const double b = g.phi_in.edges()[4] + 0.9 * (g.phi_in.edges()[5] - g.phi_in.edges()[4]);
  const double c = g.theta_out.edges()[5] + 0.6 * (g.theta_out.edges()[6] - g.theta_out.edges()[5]);
  const double d = g.phi_out.edges()[2] + 0.2 * (g.phi_out.edges()[3] - g.phi_out.edges()[2]);
  EXPECT_EQ(t.EvalAngles(a, b, c, d, 1, BrdfInterpolation::kNearest), double(t.value(1, 4, 5, 2, 1)));
  EXPECT_NE(t.EvalAngles(a, b, c, d, 1), double(t.value(1, 4, 5, 2, 1)));
}

TEST(TabulatedBrdfEval, PlaneOfIncidence) {
  const BrdfGrid g = BrdfGrid::FabricGrid(9, 36);
  const TabulatedBrdf t = RandomTable(g, 13);
  const double ti = 35 * kDeg, pi = 20 * kDeg;
  for (double to : {-80.0, -45.0, -3.0, 0.5, 30.0, 89.0, 120.0, -170.0}) {
    const double a = std::abs(to) * kDeg;
    const double phi = to < 0 ? pi : pi + kPi;
    EXPECT_EQ(t.EvalInPlane(ti, pi, to * kDeg, 1), t.EvalAngles(ti, pi, a, phi, 1)) << to;
  }
  // The specular direction of wi lies at +theta_i in the plane.
  const Vec3 wi = DirectionFromAngles(ti, pi);
  const Vec3 spec{-wi.x, -wi.y, wi.z};
  EXPECT_NEAR(t.EvalInPlane(ti, pi, ti, 0), t.Eval(wi, spec, 0), 1e-12);
}

// ---- hemispherical integrals ----

TEST(TabulatedBrdfHemispherical, ConstantBrdfGivesOne) {
  // f = 1/pi: integral of f |cos| over a hemisphere is exactly 1. The table's quadrature integrates
  // |cos theta| exactly over each bin, so its error is zero for piecewise-constant f; what remains is
  // float storage of 1/pi (relative 3e-8) and double summation (~1e-15).
  const float inv_pi = static_cast<float>(kInvPi);
  const double tol = 1e-7;
  for (const BrdfGrid& g : {BrdfGrid::ThreadGrid(9, 36), BrdfGrid::FabricGrid(9, 36), BrdfGrid::FabricGrid(1, 1),
                            // a bin straddling the horizon, non-uniform phi
                            BrdfGrid{BrdfAxis::UniformTheta(0, kPi / 2, 2), BrdfAxis::UniformPhi(3),
                                     *BrdfAxis::Theta({0, 0.7, 1.9, kPi}), *BrdfAxis::Phi({0, 0.1, 3.0, kTwoPi})}}) {
    TabulatedBrdf t = MakeTable(g, 2);
    for (float& v : t.mutable_values()) v = inv_pi;
    const bool lower = g.theta_out.hi() > kPi / 2;
    for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
      for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
        const HemisphericalResult h = t.Hemispherical(ti, pi, 1);
        ASSERT_NEAR(h.reflectance, 1.0, tol) << h.ToString();
        ASSERT_NEAR(h.transmittance, lower ? 1.0 : 0.0, tol) << h.ToString();
        ASSERT_EQ(h.reflectance_stderr, 0.0);
      }
  }
}

TEST(TabulatedBrdfHemispherical, SmoothLobeConvergesAtSecondOrder) {
  // f = (3 / 2 pi) cos theta_o has R = 1. Bin-constant f sampled at bin centres is a midpoint rule:
  // its error must fall about 4x per halving of the bin width.
  double err[3];
  int k = 0;
  for (int n : {6, 12, 24}) {
    const BrdfGrid g{BrdfAxis::UniformTheta(0, kPi / 2, 1), BrdfAxis::UniformPhi(1),
                     BrdfAxis::UniformTheta(0, kPi / 2, n), BrdfAxis::UniformPhi(4)};
    TabulatedBrdf t = MakeTable(g, 1);
    for (size_t to = 0; to < g.theta_out.bins(); ++to)
      for (size_t po = 0; po < 4; ++po)
        t.mutable_values()[t.Index(0, 0, to, po, 0)] =
            static_cast<float>(1.5 * kInvPi * std::cos(g.theta_out.centre(to)));
    err[k++] = std::abs(t.Hemispherical(0, 0, 0).reflectance - 1.0);
  }
  EXPECT_GT(err[0], 1e-4);  // the quadrature error is real and visible at 15-degree bins
  EXPECT_NEAR(err[0] / err[1], 4.0, 0.3);
  EXPECT_NEAR(err[1] / err[2], 4.0, 0.3);
}

TEST(TabulatedBrdfHemispherical, StandardErrorsAddInQuadrature) {
  // One bin per hemisphere: R = f pi, sigma_R = sigma pi.
  const BrdfGrid g{BrdfAxis::UniformTheta(0, kPi / 2, 1), BrdfAxis::UniformPhi(1),
                   BrdfAxis::UniformTheta(0, kPi, 2), BrdfAxis::UniformPhi(1)};
  TabulatedBrdf t = MakeTable(g, 1);
  t.mutable_values()[t.Index(0, 0, 0, 0, 0)] = 0.25f;
  t.mutable_stderrs()[t.Index(0, 0, 0, 0, 0)] = 0.01f;
  t.mutable_values()[t.Index(0, 0, 1, 0, 0)] = 0.125f;
  t.mutable_stderrs()[t.Index(0, 0, 1, 0, 0)] = 0.02f;
  HemisphericalResult h = t.Hemispherical(0, 0, 0);
  EXPECT_NEAR(h.reflectance, 0.25 * kPi, 1e-12);
  EXPECT_NEAR(h.reflectance_stderr, double(0.01f) * kPi, 1e-12);
  EXPECT_NEAR(h.transmittance, 0.125 * kPi, 1e-12);
  EXPECT_NEAR(h.transmittance_stderr, double(0.02f) * kPi, 1e-12);
  // Split the upper bin in four equal-phi bins of equal error s: sigma_R = sqrt(4 (s pi / 4)^2) = s pi / 2.
  const BrdfGrid g4{g.theta_in, g.phi_in, g.theta_out, BrdfAxis::UniformPhi(4)};
  TabulatedBrdf t4 = MakeTable(g4, 1);
  for (size_t po = 0; po < 4; ++po) t4.mutable_stderrs()[t4.Index(0, 0, 0, po, 0)] = 0.01f;
  EXPECT_NEAR(t4.Hemispherical(0, 0, 0).reflectance_stderr, double(0.01f) * kPi / 2, 1e-12);
}

TEST(TabulatedBrdf, EnergyWeightedRelativeError) {
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 4);
  TabulatedBrdf t = RandomTable(g, 21);
  EXPECT_EQ(MakeTable(g).EnergyWeightedRelativeError(0), 0.0);
  for (size_t i = 0; i < t.size(); ++i) t.mutable_stderrs()[i] = 0.03f * t.values()[i];
  EXPECT_NEAR(t.EnergyWeightedRelativeError(0), 0.03, 1e-7);
  // Doubling the error of every bin doubles the measure.
  for (size_t i = 0; i < t.size(); ++i) t.mutable_stderrs()[i] *= 2;
  EXPECT_NEAR(t.EnergyWeightedRelativeError(2), 0.06, 2e-7);
}

TEST(TabulatedBrdf, DirectionsAndAngles) {
  const BrdfGrid g = BrdfGrid::ThreadGrid(9, 36);
  const TabulatedBrdf t = MakeTable(g, 1);
  const Vec3 w = t.IncidentDirection(0, 0);  // theta 5 deg, phi 5 deg
  EXPECT_NEAR(w.z, std::cos(5 * kDeg), 1e-15);
  EXPECT_NEAR(w.y / w.x, std::tan(5 * kDeg), 1e-14);
  double th, ph;
  AnglesFromDirection(Vec3{0, -1, 0}, &th, &ph);
  EXPECT_NEAR(th, kPi / 2, 1e-15);
  EXPECT_NEAR(ph, 1.5 * kPi, 1e-15);
  AnglesFromDirection(Vec3{0, 0, -1}, &th, &ph);
  EXPECT_EQ(th, kPi);
  EXPECT_NE(t.ToString().find("weft.thread"), std::string::npos);
}

}  // namespace
}  // namespace weft
