// The thread engine's wall (ThreadWall) as a TransportGeometry, and the engine being generic over
// the geometry: run in core/transport's CylinderGeometry (the same cylinder, computed differently)
// it gives the same walks as in ThreadWall, photon by photon, up to rounding.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "core/thread/cylinder.h"
#include "core/thread/tracer.h"
#include "core/transport/cylinder.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

TEST(ThreadWall, ExitNormalIsTheSnappedHitOverTheRadius) {
  const double R = 7.5;
  const ThreadWall wall(R, 1.5);
  Rng rng(5);
  for (int i = 0; i < 2000; ++i) {
    const double a = 6.283185307179586 * rng.Uniform(), r = R * std::sqrt(rng.Uniform());
    const Vec3 p(r * std::cos(a), r * std::sin(a), 3.0);
    const double ct = 2 * rng.Uniform() - 1, ph = 6.283185307179586 * rng.Uniform();
    const double st = std::sqrt(1 - ct * ct);
    const Vec3 d(st * std::cos(ph), st * std::sin(ph), ct);
    ASSERT_TRUE(wall.Contains(p));
    const BoundaryHit h = wall.Exit(p, d);
    ASSERT_TRUE(std::isfinite(h.t) && h.t >= 0);
    const Vec3 q = wall.Snap(p + d * h.t, h);
    EXPECT_EQ(h.n.x, q.x / R);
    EXPECT_EQ(h.n.y, q.y / R);
    EXPECT_EQ(h.n.z, 0.0);
    EXPECT_EQ(q.z, p.z + d.z * h.t);  // z carried along
    EXPECT_NEAR(std::hypot(q.x, q.y), R, 1e-14 * R);
    EXPECT_GE(Dot(d, h.n), -1e-12);  // leaving
    EXPECT_EQ(h.n_outside, 1.0);
    // Agrees with core/transport's cylinder.
    const CylinderGeometry cyl(R, 1.5, 1.0);
    const BoundaryHit c = cyl.Exit(p, d);
    EXPECT_NEAR(c.t, h.t, 1e-12 * (1 + h.t));
  }
  // Along the axis: never meets the wall.
  EXPECT_FALSE(std::isfinite(wall.Exit(Vec3(1, 0, 0), Vec3(0, 0, 1)).t));
}

TEST(ThreadTracer, SameWalksInThreadWallAndTransportCylinder) {
  // R = 10 um, sigma_s = 1, sigma_a = 0.1 /um, g = 0.5, n = 1.5: ~20 collisions and several wall
  // reflections per photon. Same seed per photon in both geometries: the walks may part only
  // where rounding flips a decision (probability ~1e-15 per event), so nearly every photon must
  // leave at the same place with the same weight and order.
  auto tracer = ThreadTracer::Create(testing::OneBandModel(10, 1.0, 0.1, 0.5, 1.5), VolumeOrder::kMultiple);
  ASSERT_TRUE(tracer.ok());
  const CylinderGeometry cyl(10, 1.5, 1.0);
  const int n = 2000;
  int same = 0, exited = 0;
  std::vector<double> scratch(6), absorbed(1);
  const Vec3 d0 = Normalize(Vec3(-0.8, 0.3, 0.5));
  for (int i = 0; i < n; ++i) {
    struct Exit { double psi = -1, w = 0; int order = -1; } a, b;
    TraceCounters ca, cb;
    Rng ra(21, i, 0), rb(21, i, 0);
    tracer->Trace(10, 0, d0, 0.9, ra, scratch.data(), absorbed.data(), &ca,
                  [&](double psi, const Vec3&, const double* w, int order) { a = {psi, w[0], order}; });
    tracer->TraceIn(cyl, Vec3(10, 0, 0), d0, 0.9, rb, scratch.data(), absorbed.data(), &cb,
                    [&](const Vec3& p, const BoundaryHit&, const Vec3&, const double* w, int order) {
                      b = {AngleOf(p.x, p.y), w[0], order};
                    });
    exited += a.order >= 0;
    same += a.order == b.order && std::abs(a.psi - b.psi) < 1e-9 && std::abs(a.w - b.w) < 1e-12;
  }
  EXPECT_GT(exited, n / 4);
  EXPECT_GE(same, n - 5) << "exited " << exited;
}

}  // namespace
}  // namespace weft::thread
