// The albedo table against direct evaluation of the lobe's albedo.
#include "core/optics/albedo_table.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/rng.h"
#include "core/optics/sampling.h"

namespace weft {
namespace {

TEST(AlbedoTable, InterpolatesTheLobeAlbedo) {
  // Lookups at random directions against direct evaluation at the same quadrature resolution
  // (32, to keep the test fast). The documented bounds: 1e-3 for isotropic lobes (measured
  // 2e-4), 5e-3 for anisotropic ones (measured 4.5e-3; at resolution 32 part of it is the
  // quadrature's own jitter between neighbouring directions).
  Rng rng(41);
  for (MicrofacetModel m : {MicrofacetModel::kBeckmann, MicrofacetModel::kGgx}) {
    for (auto [ax, ay] : {std::pair{0.05, 0.05}, {0.3, 0.3}, {1.0, 1.0}, {0.1, 0.5}}) {
      const CookTorranceLobe lobe(MicrofacetDistribution(m, ax, ay), 1.5);
      const int res = 32;
      const AlbedoTable table(lobe, 91, 10, res);
      EXPECT_EQ(table.phi_nodes(), ax == ay ? 1 : 10);
      for (int i = 0; i < 40; ++i) {
        const Vec3 wo = SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
        const double direct = lobe.Albedo(wo, res);
        const double tol = ax == ay ? 1e-3 : 5e-3;
        EXPECT_NEAR(table.Albedo(wo), direct, tol) << lobe.ToString() << " wo = " << wo.ToString();
        EXPECT_NEAR(table.TransmittedFraction(wo), 1 - table.Albedo(wo), 1e-15);
      }
      // Nodes are exact.
      const Vec3 normal(0, 0, 1);
      EXPECT_NEAR(table.Albedo(normal), lobe.Albedo(normal, res), 1e-15);
      EXPECT_EQ(table.Albedo(Vec3(0, 0, -1)), 0.0);
      EXPECT_EQ(table.TransmittedFraction(Vec3(0.6, 0, -0.8)), 0.0);
    }
  }
}

}  // namespace
}  // namespace weft
