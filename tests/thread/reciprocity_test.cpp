// Reciprocity (label slow). The beam-normalised table at B is not pointwise symmetric (light enters
// elsewhere than B), but the thread's scattering cross-section per unit length between directions,
// sigma(wi -> wo) = R integral dpsi_B f_beam(wi_B, wo_B) cos theta_o (both directions pointing away
// from the thread), is: sigma(wi -> wo) = sigma(wo -> wi) (Helmholtz reciprocity of the
// interfaces and the phase function). Integrated over inclination bands it is tallied by the beam
// estimator; the band matrix must be symmetric within its standard errors. A wrong inclination
// weight (e.g. sin a instead of sin^2 a) would break it.
#include <cmath>

#include <gtest/gtest.h>

#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

TEST(ThreadReciprocity, CrossSectionBetweenInclinationBandsIsSymmetric) {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {testing::HgBand(550, 0.08, 0.005, 0.6)};
  job.grid = BrdfGrid::ThreadGrid(4, 8);  // 8 inclination bands of 22.5 degrees
  job.effects.surface = false;
  job.seed = 44;
  job.threads = 2;
  job.accuracy.photons = 1'500'000;
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const size_t n = 8;
  ASSERT_EQ(r->cross_section.size(), n * n);
  int tested = 0;
  double z2 = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double a = r->cross_section[i * n + j], b = r->cross_section[j * n + i];
      const double s = std::hypot(r->cross_section_se[i * n + j], r->cross_section_se[j * n + i]);
      if (!(s > 0) || a < 10 * s) continue;  // well-measured pairs only
      const double z = (a - b) / s;
      z2 += z * z;
      ++tested;
      EXPECT_LT(std::abs(z), 4.0) << "bands " << i << "," << j << ": " << a << " vs " << b << " +- " << s;
    }
  ASSERT_GE(tested, 15);
  EXPECT_LT(z2 / tested, 1 + 5 * std::sqrt(2.0 / tested));
}

}  // namespace
}  // namespace weft::thread
