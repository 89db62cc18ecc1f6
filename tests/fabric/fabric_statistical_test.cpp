// Statistical tests of the fabric Monte Carlo (label slow): reciprocity, the 90-degree symmetry of
// a plain weave, and the documented difference between averaging and Monte Carlo. Fixed seeds;
// per-cell z = (a - b) / sqrt(se_a^2 + se_b^2); criteria: mean z^2 < 1 + 5 sqrt(2 / n) (5 sigma of
// the chi-square mean) and |z| > 4 in at most 1 % of the cells (+1).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/base/math.h"
#include "core/fabric/fabric_bsdf.h"
#include "tests/fabric/synthetic_threads.h"

namespace weft::fabric {
namespace {

using testing::LambertianThread;
using testing::PlainGeometry;

struct ZStats {
  int n = 0, big = 0;
  double sum_z2 = 0, max_abs = 0;
  void Add(double a, double sa, double b, double sb) {
    const double s = std::hypot(sa, sb);
    if (!(s > 0)) return;
    const double z = (a - b) / s;
    ++n;
    sum_z2 += z * z;
    big += std::abs(z) > 4;
    max_abs = std::max(max_abs, std::abs(z));
  }
  void Expect(const char* what) const {
    ASSERT_GT(n, 20) << what;
    const double mean = sum_z2 / n;
    std::printf("%s: n = %d, mean z^2 = %.3f, |z| > 4: %d, max |z| = %.2f\n", what, n, mean, big, max_abs);
    EXPECT_LT(mean, 1 + 5 * std::sqrt(2.0 / n)) << what;
    EXPECT_LE(big, 1 + n / 100) << what;
  }
};

// An anisotropic thread: f_beam = rho cos_i (1 + wo_x^2) / (pi (1 + 1/5)) (wo_x along the tangent).
TabulatedBrdf AnisotropicThread(double rho) {
  return testing::MakeThreadTable(9, 36, {550}, [rho](const Vec3& wi, const Vec3& wo, size_t) {
    return rho * std::max(0.0, wi.z) * (1 + wo.x * wo.x) * kInvPi / 1.2;
  });
}

ZStats ReciprocityZ(double radius, double count) {
  FabricGeometryParams p;
  p.weave = Weave::Twill21();
  p.warp.radius_um = p.weft.radius_um = radius;
  p.warp.count_per_cm = p.weft.count_per_cm = count;
  auto geo = FabricGeometry::Build(p).value();
  auto scene = TileScene::Build(geo).value();
  auto s = ThreadSampler::Build(LambertianThread(0.8, 9, 36)).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 8);
  FabricMcOptions o;
  o.photons_per_cell = 40000;
  o.threads = 2;
  auto r = RunFabricMonteCarlo(scene, s, s, g, {550}, o).value();
  auto t = r.ToTable({}).value();
  ZStats z;
  for (size_t ti = 0; ti < 3; ++ti)
    for (size_t pi = 0; pi < 8; ++pi)
      for (size_t to = 0; to < 3; ++to)
        for (size_t po = 0; po < 8; ++po) {
          if (to * 8 + po <= ti * 8 + pi) continue;  // each pair once
          z.Add(t.value(ti, pi, to, po, 0), t.stderr_at(ti, pi, to, po, 0), t.value(to, po, ti, pi, 0),
                t.stderr_at(to, po, ti, pi, 0));
        }
  return z;
}

TEST(FabricMcStatistical, ReciprocityOfAnOpenCloth) {
  // f(wi, wo) = f(wo, wi) for reflection cells (the incident and reflected theta bins coincide; the
  // table's cell values are flux-weighted in both directions, so they are symmetric cell by cell).
  // Lambertian threads (a reciprocal surface law) on a twill (no mirror symmetry that would make the
  // test trivial). Open cloth (r = 40 um at 20 per cm): the yarns hardly shadow each other, where the
  // local-cylinder model (exit drawn from the whole thread's exit distribution, thread_sampler.h) is
  // exact. Criteria as at the top of the file.
  ReciprocityZ(40, 20).Expect("reciprocity (twill 2/1, r 40 um, 20/cm, Lambertian threads)");
}

TEST(FabricMcStatistical, ReciprocityOfADenseClothIsApproximate) {
  // KNOWN LIMITATION, measured and bounded rather than asserted at 4 sigma: in a dense cloth
  // (r = 100 um at 20/cm) the yarns shadow each other, light reaches part of the circumference only,
  // and forgetting the entry point breaks reciprocity beyond Monte Carlo error. Measured (seed 1,
  // 40000 rays per cell, 276 pairs): mean z^2 = 2.18, |z| > 4 in 3 pairs, max |z| = 4.67. Asserted:
  // mean z^2 < 3 so a regression that makes it worse fails. docs/fabric.md says what would remove
  // it (sampling the exit given the entry angle, from the thread engine's VSF).
  const ZStats z = ReciprocityZ(100, 20);
  std::printf("dense cloth: n = %d, mean z^2 = %.3f, |z| > 4: %d, max |z| = %.2f\n", z.n, z.sum_z2 / z.n, z.big,
              z.max_abs);
  EXPECT_LT(z.sum_z2 / z.n, 3.0);
}

TEST(FabricMcStatistical, PlainWeaveIsSymmetricUnderQuarterTurn) {
  // Identical warp and weft in a plain weave: rotating the cloth by 90 deg about the normal maps it
  // onto itself (shifted by one spacing), so f(phi_i, phi_o) = f(phi_i + 90, phi_o + 90) in every
  // cell, reflection and transmission. Anisotropic threads so that the thread frame matters.
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  auto s = ThreadSampler::Build(AnisotropicThread(0.8)).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 8);
  FabricMcOptions o;
  o.photons_per_cell = 30000;
  o.threads = 2;
  auto r = RunFabricMonteCarlo(scene, s, s, g, {550}, o).value();
  auto t = r.ToTable({}).value();
  ZStats z, zr;
  for (size_t ti = 0; ti < 3; ++ti)
    for (size_t pi = 0; pi < 8; ++pi) {
      for (size_t to = 0; to < 6; ++to)
        for (size_t po = 0; po < 8; ++po)
          z.Add(t.value(ti, pi, to, po, 0), t.stderr_at(ti, pi, to, po, 0), t.value(ti, (pi + 2) % 8, to, (po + 2) % 8, 0),
                t.stderr_at(ti, (pi + 2) % 8, to, (po + 2) % 8, 0));
      const auto& a = r.fractions[ti * 8 + pi];
      const auto& b = r.fractions[ti * 8 + (pi + 2) % 8];
      EXPECT_NEAR(a.reflected, b.reflected, 4 * std::hypot(a.reflected_se, b.reflected_se)) << ti << " " << pi;
      EXPECT_NEAR(a.transmitted, b.transmitted, 4 * std::hypot(a.transmitted_se, b.transmitted_se)) << ti << " " << pi;
    }
  z.Expect("quarter turn (plain weave, anisotropic threads)");
}

TEST(FabricMcStatistical, AveragingVersusMonteCarlo) {
  // Where they must agree: the energy bound. A ray can leave through the top only after at least one
  // scattering, and each scattering keeps at most rho, so R_MC <= (1 - open area(theta)) * rho
  // <= rho = R_avg for Lambertian threads of albedo rho (averaging: f = rho / pi, R = rho, T = 0).
  // Where and how much they differ is printed: the cloth's gaps (transmission), the shadowing of the
  // lower parts of the threads and light lost between yarns.
  const double rho = 0.5;
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  auto thread = LambertianThread(rho, 9, 36);
  auto s = ThreadSampler::Build(thread).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 4);
  FabricMcOptions o;
  o.photons_per_cell = 30000;
  o.threads = 2;
  auto r = RunFabricMonteCarlo(scene, s, s, g, {550}, o).value();
  auto avg = AverageFabricBrdf(thread, thread, g, {}).value();
  const double open = geo.OpenAreaFraction();
  for (size_t ti = 0; ti < 3; ++ti) {
    const auto& f = r.fractions[ti * 4];
    const auto h = avg.Hemispherical(ti, 0, 0);
    std::printf("theta_i %2.0f-%2.0f deg: R_avg = %.4f  R_MC = %.4f +- %.4f  T_MC = %.4f  ratio R_MC/R_avg = %.3f\n",
                g.theta_in.edges()[ti] * 180 / kPi, g.theta_in.edges()[ti + 1] * 180 / kPi, h.reflectance,
                f.reflected, f.reflected_se, f.transmitted, f.reflected / h.reflectance);
    EXPECT_NEAR(h.reflectance, rho, 0.05 * rho);  // cell-centre evaluation of f / cos (see quick test)
    EXPECT_EQ(h.transmittance, 0.0);
    EXPECT_LE(f.reflected, rho + 4 * f.reflected_se);
    if (ti == 0) EXPECT_LE(f.reflected, (1 - open) * rho + 4 * f.reflected_se);
    EXPECT_GT(f.transmitted, 0.0);
  }
}

}  // namespace
}  // namespace weft::fabric
