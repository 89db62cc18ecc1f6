// Fabric without inter-yarn bounces (issue 7; docs/effects.md): the fabric Monte Carlo with at
// most one thread scattering per ray (max_bounces = 1, what FabricJobSpec.effects.inter_yarn_bounces
// = false asks for) never follows a ray past its first thread interaction. Proven by counters:
// every ray that is not transmitted directly through a gap scatters exactly once.
#include <cmath>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "tests/fabric/synthetic_threads.h"

namespace weft::fabric {
namespace {

using testing::LambertianThread;
using testing::PlainGeometry;

TEST(InterYarnBounces, OffScattersEveryRayAtMostOnce) {
  // White Lambertian threads (albedo exactly 1), roulette off: a ray ends only by escaping, at the
  // bounce limit or at the wrap limit, so the counters close exactly.
  auto scene = TileScene::Build(PlainGeometry(100, 20)).value();
  ThreadSamplerOptions so;
  so.albedo.assign(18, 1.0);
  auto white = ThreadSampler::Build(LambertianThread(1.0, 9, 36), so).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 4);
  FabricMcOptions o;
  o.photons_per_cell = 3000;
  o.roulette_threshold = 0;
  o.max_bounces = 1;
  auto one = RunFabricMonteCarlo(scene, white, white, g, {500}, o);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  const FabricMcCounters& c = one->counters;
  // Rays that reach no yarn: the direct transmission (weight 1 each, so its fraction times the
  // rays is a count).
  double direct = 0;
  for (double f : one->direct_fraction) direct += f * static_cast<double>(o.photons_per_cell);
  const uint64_t direct_rays = static_cast<uint64_t>(std::llround(direct));
  ASSERT_EQ(c.lost_wrap_limit, 0u) << c.ToString();
  // Every other ray scattered once and only once: hits = rays - direct.
  EXPECT_EQ(c.hits, c.rays - direct_rays) << c.ToString();
  EXPECT_LE(c.max_bounces, 1u);
  EXPECT_GT(c.lost_bounce_limit, 0u) << "some scattered rays meet a second yarn (and are stopped there)";
  EXPECT_EQ(c.escaped_top + c.escaped_bottom + c.lost_bounce_limit + c.absorbed, c.rays) << c.ToString();
  // Energy: R + T = 1 - (stopped rays) / N per cell, summed over the cells (white threads).
  double rt = 0;
  for (const FabricFractions& f : one->fractions) rt += (f.reflected + f.transmitted) * o.photons_per_cell;
  EXPECT_NEAR(rt + static_cast<double>(c.lost_bounce_limit), static_cast<double>(c.rays), 1e-6 * c.rays);

  // With inter-yarn bounces the same fabric does scatter rays several times.
  o.max_bounces = 256;
  auto many = RunFabricMonteCarlo(scene, white, white, g, {500}, o);
  ASSERT_TRUE(many.ok());
  EXPECT_GT(many->counters.max_bounces, 1u);
  EXPECT_GT(many->counters.hits, c.hits);
}

}  // namespace
}  // namespace weft::fabric
