// Hard cases of the thread engine (issue 7, "Hard cases stay numerically stable"). Every case:
// outputs finite and non-negative, energy conserved within the error (exactly where the
// bookkeeping makes it exact), bit-identical on 1 and 2 threads (RunOnOneAndTwoThreads), and
// bounded in time by construction: a fixed photon budget, roulette below 5 % of the entry weight,
// and ThreadTracer::kMaxEvents per photon (docs/stability.md).
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/thread/cylinder.h"
#include "core/thread/thread_job.h"
#include "core/thread/tracer.h"
#include "tests/stability/stability_util.h"

namespace weft::stability {
namespace {

using thread::FractionRow;
using thread::ThreadJob;
using thread::ThreadResult;

constexpr double kDeg = kPi / 180;

// One band, no absorption: every photon keeps its weight (no roulette), so R + T = 1 per photon
// and therefore exactly (up to rounding) for every inclination.
void ExpectLossless(const ThreadResult& r, const std::string& what) {
  for (const FractionRow& f : r.fractions) {
    if (f.photons == 0) continue;
    EXPECT_NEAR(f.reflected + f.transmitted, 1.0, 1e-12) << what << " alpha " << f.alpha_lo_deg;
  }
  EXPECT_EQ(r.counters.roulette_kills, 0u) << what;
  EXPECT_EQ(r.counters.step_limit, 0u) << what;
}

TEST(ThreadStability, GrazingIncidence) {
  // At 89.99 degrees the light is 1e-4 rad from the tangent plane of B: cos theta_i ~ 1.7e-4 makes
  // the Cook-Torrance 1/cos terms, the Fresnel limit R -> 1 and the entry points at the edge of
  // the lit half all extreme at once.
  ThreadJob job = SmallJob(40, 0.1, 0.0, 0.6, 1.557, 20000);
  job.effects.surface = true;
  job.effects.incident_directions = {DirectionFromAngles(89.99 * kDeg, 0.3),
                                     DirectionFromAngles(90.01 * kDeg, 2.0)};
  const ThreadResult r = RunOnOneAndTwoThreads(job, "grazing");
  ExpectLossless(r, "grazing");
  EXPECT_GT(r.photons_launched, 0u);
}

TEST(ThreadStability, ExactlyNormalIncidence) {
  // theta_i = 0 exactly: the azimuth of wi is undefined (phi = atan2(0, 0)) and the half vector of
  // the specular direction is the normal itself; both must give finite, well-defined cells.
  ThreadJob job = SmallJob(40, 0.1, 0.0, 0.6, 1.557, 20000);
  job.effects.surface = true;
  job.effects.incident_directions = {Vec3(0, 0, 1)};
  const ThreadResult r = RunOnOneAndTwoThreads(job, "normal");
  ExpectLossless(r, "normal");
  double surf = 0;
  for (double v : r.surface) surf += v;
  EXPECT_GT(surf, 0.0);
}

TEST(ThreadStability, LightAlongTheAxis) {
  // A beam exactly along the axis (wi = tangent, inclination 0) meets the cylinder nowhere: zero
  // projected width, so any normalisation by the lit width is 0/0 unless handled.
  ThreadJob job = SmallJob(40, 0.1, 0.0, 0.6, 1.557, 20000);
  job.effects.incident_directions = {Vec3(1, 0, 0), Vec3(-1, 0, 0)};
  const ThreadResult r = RunOnOneAndTwoThreads(job, "axis");
  ExpectLossless(r, "axis");
}

TEST(ThreadStability, PhotonAlongTheAxisInsideEnds) {
  // Inside a clear thread a photon travelling exactly along the axis never reaches the wall
  // (DistanceToWall = inf) and never collides: the tracer must end it at once (counted as
  // step_limit), not loop. A direction 60 degrees off the axis meets the wall at 30 degrees, inside
  // the critical angle of n = 1.557 (40 degrees), and must leave at the first hit or soon after.
  thread::ThreadModel m;
  m.radius_um = 10;
  m.bands = {Band(550, 0.0, 0.0, 0.0)};
  auto tracer = thread::ThreadTracer::Create(m, thread::VolumeOrder::kMultiple);
  ASSERT_TRUE(tracer.ok()) << tracer.status().ToString();
  std::vector<double> scratch(4), absorbed(1, 0.0);
  thread::TraceCounters c;
  Rng rng(1, 2, 3);
  int exits = 0;
  tracer->Trace(10, 0, Vec3(0, 0, 1), 1.0, rng, scratch.data(), absorbed.data(), &c,
                [&](double, const Vec3&, const double*, int) { ++exits; });
  EXPECT_EQ(exits, 0);
  EXPECT_EQ(c.step_limit, 1u);
  EXPECT_EQ(c.wall_hits, 0u);
  for (int i = 0; i < 100; ++i) {
    thread::TraceCounters c2;
    int n = 0;
    tracer->Trace(10, 0, Vec3(-std::sin(60 * kDeg), 0, std::cos(60 * kDeg)), 1.0, rng, scratch.data(),
                  absorbed.data(), &c2, [&](double psi, const Vec3& w, const double* wt, int order) {
                    ++n;
                    EXPECT_TRUE(std::isfinite(psi) && IsFinite(w) && std::isfinite(wt[0]));
                    EXPECT_EQ(order, 0);
                  });
    EXPECT_EQ(n, 1) << c2.ToString();
    EXPECT_EQ(c2.step_limit, 0u);
  }
}

TEST(ThreadStability, TangentHitsOnTheWall) {
  // A ray that touches the circle tangentially has discriminant ~ 0 and b ~ 0: the chord must be
  // >= 0 and finite from any wall point, the end point back on the wall, and a photon on the wall
  // heading outwards (even by 1 ulp) must get ~0, never a full chord through the wall.
  const double R = 37.0;
  Rng rng(9, 0, 0);
  for (int i = 0; i < 20000; ++i) {
    const double psi = 2 * kPi * rng.Uniform();
    double px = R * std::cos(psi), py = R * std::sin(psi);
    // Tangent direction, tilted inwards or outwards by 0, 1 ulp or 1e-12 rad.
    const double tilt = (i % 5 == 0) ? 0.0 : (i % 5 == 1 ? 1e-16 : (i % 5 == 2 ? -1e-16 : (i % 5 == 3 ? 1e-12 : -1e-12)));
    const Vec3 tangent(-std::sin(psi), std::cos(psi), 0);
    const Vec3 inward(-std::cos(psi), -std::sin(psi), 0);
    const Vec3 d = Normalize(tangent + inward * tilt + Vec3(0, 0, rng.Uniform() - 0.5));
    const double t = thread::DistanceToWall(px, py, d, R);
    ASSERT_TRUE(std::isfinite(t) && t >= 0) << "psi=" << psi << " tilt=" << tilt << " t=" << t;
    // The chord of a ray at angle tilt inside the tangent is 2 R tilt in the cross-section. The
    // start point is on the wall only to rounding, |p| = R (1 - eps) with eps ~ 1e-16, and from
    // there the exact tangent chord is 2 R sqrt(2 eps) ~ 3e-8 R: allow 1e-7 R for that.
    const double dxy = std::hypot(d.x, d.y);
    EXPECT_LE(t * dxy, 2 * R * std::max(tilt, 0.0) + 1e-7 * R) << psi << " " << tilt;
    const double ex = px + t * d.x, ey = py + t * d.y;
    EXPECT_NEAR(std::hypot(ex, ey), R, 1e-9 * R);
    thread::ProjectToWall(&px, &py, R);
    EXPECT_NEAR(std::hypot(px, py), R, 4e-16 * R);
  }
}

TEST(ThreadStability, TotalInternalReflectionDominates) {
  // Host index 2.5: the critical angle is 23.6 degrees, so most internal hits are totally
  // reflected and photons circle the fibre for many bounces before they escape.
  ThreadJob job = SmallJob(30, 0.05, 0.0, 0.9, 2.5, 20000);
  job.model.surface.index = 2.5;
  job.effects.surface = true;
  const ThreadResult r = RunOnOneAndTwoThreads(job, "tir");
  ExpectLossless(r, "tir");
  EXPECT_GT(r.counters.wall_hits, 3 * r.counters.exits);  // it is TIR-dominated
}

TEST(ThreadStability, IndexMatchedBoundary) {
  // n = 1 inside and out: Fresnel R = 0 exactly and no refraction; eta - 1 = 0 must not produce
  // 0/0 in the Fresnel terms, and the Cook-Torrance part (F = 0) must be exactly 0.
  {  // Clear: everything passes straight through, nothing reflects or is absorbed.
    ThreadJob job = SmallJob(25, 0.0, 0.0, 0.0, 1.0, 8000);
    job.model.surface.index = 1.0;
    job.effects.surface = true;
    const ThreadResult r = RunOnOneAndTwoThreads(job, "matched clear");
    for (const FractionRow& f : r.fractions) {
      if (f.photons == 0) continue;
      EXPECT_EQ(f.reflected, 0.0) << f.alpha_lo_deg;
      EXPECT_NEAR(f.transmitted, 1.0, 1e-12) << f.alpha_lo_deg;
    }
    for (double v : r.surface) EXPECT_EQ(v, 0.0);
    EXPECT_EQ(r.counters.wall_hits, r.counters.exits);  // no internal reflection at all
  }
  {  // Scattering: still lossless.
    ThreadJob job = SmallJob(25, 0.2, 0.0, 0.5, 1.0, 20000);
    job.model.surface.index = 1.0;
    const ThreadResult r = RunOnOneAndTwoThreads(job, "matched scattering");
    ExpectLossless(r, "matched scattering");
    EXPECT_EQ(r.counters.wall_hits, r.counters.exits);
  }
}

TEST(ThreadStability, AlbedoZero) {
  // sigma_s = 0, sigma_a > 0: the first collision absorbs everything (weight exactly 0), so only
  // unscattered light leaves; order 0 only.
  ThreadJob job = SmallJob(40, 0.0, 0.02, 0.0, 1.557, 20000);
  const ThreadResult r = RunOnOneAndTwoThreads(job, "albedo 0");
  EXPECT_EQ(r.counters.max_order, 0);
  for (const FractionRow& f : r.fractions) {
    if (f.photons == 0) continue;
    EXPECT_GT(f.absorbed, 0.1) << f.alpha_lo_deg;  // 2 R sigma_a = 1.6 optical diameters
    EXPECT_NEAR(f.absorbed, f.absorbed_tallied, 4 * std::hypot(f.absorbed_se, f.absorbed_tallied_se));
  }
}

TEST(ThreadStability, ClearAndNonAbsorbing) {
  // sigma_s = sigma_a = 0: no collision is ever sampled (free path = inf).
  ThreadJob job = SmallJob(40, 0.0, 0.0, 0.0, 1.557, 8000);
  const ThreadResult r = RunOnOneAndTwoThreads(job, "clear");
  ExpectLossless(r, "clear");
  EXPECT_EQ(r.counters.collisions, 0u);
}

TEST(ThreadStability, OpticalRadiusOneMillionth) {
  // R sigma_t = 1e-6: a collision happens in ~1 photon of 1e6, so the volume part is almost only
  // the unscattered (order 0) light, and the scattered cells are almost empty (se = value).
  ThreadJob job = SmallJob(1.0, 1e-6, 0.0, 0.0, 1.557, 20000);
  const ThreadResult r = RunOnOneAndTwoThreads(job, "optical radius 1e-6");
  ExpectLossless(r, "optical radius 1e-6");
  EXPECT_LE(r.counters.collisions, 5u);
}

TEST(ThreadStability, RadiusScaleInvariance) {
  // Only the optical radius R sigma_t matters: R = 1e-3 um, 1 um and 1e6 um with sigma scaled by
  // 1/R must agree within 4 combined standard errors (lengths of 1e-3 and 1e6 stress the
  // absolute tolerances in the ray-cylinder code). Same seed, but different rounding, so the
  // paths diverge: a statistical comparison.
  std::vector<ThreadResult> rs;
  for (double R : {1e-3, 1.0, 1e6}) {
    ThreadJob job = SmallJob(R, 0.5 / R, 0.1 / R, 0.7, 1.557, 20000);
    rs.push_back(RunOnOneAndTwoThreads(job, "radius " + std::to_string(R)));
  }
  for (size_t k = 1; k < rs.size(); ++k) {
    ASSERT_EQ(rs[k].fractions.size(), rs[0].fractions.size());
    for (size_t i = 0; i < rs[0].fractions.size(); ++i) {
      const FractionRow& a = rs[0].fractions[i];
      const FractionRow& b = rs[k].fractions[i];
      EXPECT_LT(std::abs(a.reflected - b.reflected), 4 * std::hypot(a.reflected_se, b.reflected_se) + 1e-12)
          << k << " alpha " << a.alpha_lo_deg;
      EXPECT_LT(std::abs(a.transmitted - b.transmitted), 4 * std::hypot(a.transmitted_se, b.transmitted_se) + 1e-12)
          << k << " alpha " << a.alpha_lo_deg;
    }
  }
}

TEST(ThreadStability, ExtremeRadiiAreRejectedOrSane) {
  // Radii whose square over- or underflows (1e200 um, 1e-200 um) made R^2 - b^2 zero or NaN in
  // the beam estimator: every entry point became a grazing one, and the thread a perfect mirror
  // (no photon entered; found by this case). Now radii outside [1e-6, 1e9] um are rejected
  // naming thread.radius_um, and the bounds themselves trace normally: photons enter (~96 % after
  // the entry Fresnel) and, without absorption, R + T = 1.
  for (double R : {1e-200, 1e200, 2e9, 9e-7, std::numeric_limits<double>::max(),
                   std::numeric_limits<double>::denorm_min()}) {
    ThreadJob job = SmallJob(R, 0.0, 0.0, 0.7, 1.557, 2000);
    auto r = thread::RunThreadJob(job);
    ASSERT_FALSE(r.ok()) << R;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind("thread.radius_um: ", 0), 0u) << r.status().ToString();
  }
  for (double R : {1e-6, 1e9}) {
    ThreadJob job = SmallJob(R, 0.5 / R, 0.0, 0.7, 1.557, 4000);
    const ThreadResult r = RunOnOneAndTwoThreads(job, "radius " + std::to_string(R));
    ExpectLossless(r, "radius " + std::to_string(R));
    EXPECT_GT(r.counters.photons, r.photons_launched / 2) << R << " " << r.counters.ToString();
  }
}

TEST(ThreadStability, OpticalRadiusBeyondRoundingIsRejected) {
  // R sigma_t > 1e12: free paths below 1e-12 R do not move a photon at radius R (rounding), so it
  // would collide in place until the event cap, ~2e7 events per photon. Rejected, naming the band.
  ThreadJob job = SmallJob(1e6, 1e7, 0.0, 0.0, 1.557, 2000);
  auto r = thread::RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("bands[0].sigma_s: ", 0), 0u) << r.status().ToString();
  job = SmallJob(1e6, 1e6, 0.0, 0.0, 1.557, 16);  // optical radius 1e12: accepted
  EXPECT_TRUE(job.Validate().ok()) << job.Validate().ToString();
}

}  // namespace
}  // namespace weft::stability
