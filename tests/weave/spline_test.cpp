// Periodic cubic splines: interpolation, C2 continuity across knots and the seam, the drift term,
// convergence on an analytic curve, and the coincident-control-point stability case.
#include "core/weave/spline.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/math.h"

namespace weft {
namespace {

PeriodicSpline3 SineSpline(int n, double L) {
  std::vector<double> knots;
  std::vector<Vec3> pts;
  for (int k = 0; k < n; ++k) {
    const double t = L * k / n;
    knots.push_back(t);
    pts.push_back({t, 0, std::sin(kTwoPi * t / L)});
  }
  return *PeriodicSpline3::Create(knots, pts, L, {L, 0, 0});
}

TEST(PeriodicSpline, InterpolatesAndDrifts) {
  const std::vector<double> knots = {0.5, 1.5, 2.5, 3.5};
  const std::vector<Vec3> pts = {{0.5, 1, 1}, {1.5, 1, -1}, {2.5, 1, 1}, {3.5, 1, -1}};
  const auto s = PeriodicSpline3::Create(knots, pts, 4, {4, 0, 0});
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  for (size_t k = 0; k < knots.size(); ++k) {
    for (int period = -2; period <= 2; ++period) {
      const Vec3 p = s->Eval(knots[k] + 4 * period);
      EXPECT_NEAR(p.x, pts[k].x + 4 * period, 1e-12);
      EXPECT_NEAR(p.y, 1, 1e-12);
      EXPECT_NEAR(p.z, pts[k].z, 1e-12);
    }
  }
  // x is linear in t (the drift reproduces the straight axis exactly).
  for (double t = -3; t < 9; t += 0.173) EXPECT_NEAR(s->Eval(t).x, t, 1e-12);
}

TEST(PeriodicSpline, C2AcrossKnotsAndSeam) {
  const std::vector<double> knots = {0.2, 0.9, 1.3, 2.6, 3.1};  // non-uniform
  const std::vector<Vec3> pts = {{0, 0, 1}, {1, 2, -1}, {0, 1, 3}, {-1, 0, 0.5}, {2, 1, -2}};
  const auto s = PeriodicSpline3::Create(knots, pts, 4, {0, 0, 5});
  ASSERT_TRUE(s.ok());
  const double eps = 1e-10;
  std::vector<double> joints = knots;
  joints.push_back(0.2 + 4);  // the seam
  for (double t : joints) {
    const Vec3 d = s->Eval(t + eps) - s->Eval(t - eps);
    EXPECT_LT(Length(d), 1e-6) << "position jump at " << t;
    EXPECT_LT(Length(s->Derivative(t + eps) - s->Derivative(t - eps)), 1e-6) << "tangent jump at " << t;
    EXPECT_LT(Length(s->SecondDerivative(t + eps) - s->SecondDerivative(t - eps)), 1e-6)
        << "curvature jump at " << t;
  }
  // EvalAll agrees with the separate calls.
  for (double t = -2; t < 6; t += 0.41) {
    Vec3 p, d1, d2;
    s->EvalAll(t, &p, &d1, &d2);
    EXPECT_EQ(p, s->Eval(t));
    EXPECT_EQ(d1, s->Derivative(t));
    EXPECT_EQ(d2, s->SecondDerivative(t));
  }
  // Derivative is the derivative of Eval (central difference).
  for (double t = 0; t < 8; t += 0.37) {
    const Vec3 fd = (s->Eval(t + 1e-6) - s->Eval(t - 1e-6)) / 2e-6;
    EXPECT_LT(Length(fd - s->Derivative(t)), 1e-5) << t;
  }
}

TEST(PeriodicSpline, ConvergesAtFourthOrderOnASine) {
  // The periodic cubic spline interpolant's error is O(h^4) for smooth periodic data
  // (de Boor, A Practical Guide to Splines, 1978, ch. IV): halving h cuts it ~16x.
  auto max_err = [](int n) {
    const PeriodicSpline3 s = SineSpline(n, 1.0);
    double e = 0;
    for (int k = 0; k < 1000; ++k) {
      const double t = k / 1000.0;
      e = std::max(e, std::fabs(s.Eval(t).z - std::sin(kTwoPi * t)));
    }
    return e;
  };
  const double e8 = max_err(8), e16 = max_err(16), e32 = max_err(32);
  EXPECT_GT(e8 / e16, 12.0);
  EXPECT_GT(e16 / e32, 12.0);
  EXPECT_LT(e32, 2e-5);
}

TEST(PeriodicSpline, CoincidentControlPointsStayFinite) {
  // Duplicate knots (and points) are merged instead of dividing by a zero knot step.
  const std::vector<double> knots = {0, 1, 1, 1, 2, 3};
  const std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 1}, {1, 0, 1}, {1, 0, 1}, {2, 0, 0}, {3, 0, -1}};
  const auto s = PeriodicSpline3::Create(knots, pts, 4, {4, 0, 0});
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->size(), 4);
  for (double t = -1; t < 5; t += 0.01) {
    EXPECT_TRUE(IsFinite(s->Eval(t)) && IsFinite(s->Derivative(t)) && IsFinite(s->SecondDerivative(t))) << t;
  }
  EXPECT_NEAR(s->Eval(1).z, 1, 1e-12);
  // Chord length with repeated points: zero chords, merged.
  const auto c = PeriodicSpline3::ChordLength({{0, 0, 0}, {0, 0, 0}, {1, 1, 0}, {1, 1, 0}, {2, 0, 0}}, {3, 0, 0});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->size(), 3);
  for (double t = 0; t < c->period(); t += c->period() / 97) EXPECT_TRUE(IsFinite(c->Eval(t))) << t;
  // A last point that coincides with the first one of the next period is merged across the seam.
  const auto seam = PeriodicSpline3::Create({0, 1, 2 - 1e-15}, {{0, 0, 0}, {1, 0, 1}, {2, 0, 0}}, 2, {2, 0, 0});
  ASSERT_TRUE(seam.ok());
  EXPECT_EQ(seam->size(), 2);
  EXPECT_TRUE(IsFinite(seam->Eval(1.5)));
  // All points coincide and no drift: nothing to parameterise.
  EXPECT_FALSE(PeriodicSpline3::ChordLength({{1, 1, 1}, {1, 1, 1}}, {0, 0, 0}).ok());
}

TEST(PeriodicSpline, DegenerateSizes) {
  const auto one = PeriodicSpline3::Create({0.5}, {{0.5, 2, 3}}, 1, {1, 0, 0});
  ASSERT_TRUE(one.ok());
  EXPECT_NEAR(one->Eval(2.25).x, 2.25, 1e-12);
  EXPECT_NEAR(one->Eval(2.25).z, 3, 1e-12);
  const auto two = PeriodicSpline3::Create({0, 1}, {{0, 0, 1}, {1, 0, -1}}, 2, {2, 0, 0});
  ASSERT_TRUE(two.ok());
  EXPECT_NEAR(two->Eval(0).z, 1, 1e-12);
  EXPECT_NEAR(two->Eval(1).z, -1, 1e-12);
  EXPECT_NEAR(two->Eval(0.5).z, 0, 1e-12);  // symmetric
}

TEST(PeriodicSpline, RejectsBadInput) {
  EXPECT_FALSE(PeriodicSpline3::Create({}, {}, 1, {}).ok());
  EXPECT_FALSE(PeriodicSpline3::Create({0, 1}, {{0, 0, 0}}, 2, {}).ok());
  EXPECT_FALSE(PeriodicSpline3::Create({1, 0}, {{0, 0, 0}, {1, 0, 0}}, 2, {}).ok());
  EXPECT_FALSE(PeriodicSpline3::Create({0, 2}, {{0, 0, 0}, {1, 0, 0}}, 2, {}).ok());
  EXPECT_FALSE(PeriodicSpline3::Create({0}, {{0, NAN, 0}}, 2, {}).ok());
  EXPECT_FALSE(PeriodicSpline3::Create({0}, {{0, 0, 0}}, 0, {}).ok());
}

}  // namespace
}  // namespace weft
