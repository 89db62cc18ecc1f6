// Statistical tests of the fabric Monte Carlo (label slow): reciprocity (open and dense cloth, surface
// and diffusing threads), the 90-degree symmetry of a plain weave, averaging = Monte Carlo on a
// flat layer, and the documented difference between averaging and Monte Carlo on a plain weave. Fixed seeds;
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

// The thread laws of the reciprocity tests, both reciprocal as laws of a cylinder:
//  kSurfaceLocal: Lambertian surface (albedo 0.8) as the sampler's local part: light leaves where
//    it entered (the exact model of a surface law);
//  kSurfaceTransported: the same table transported: exit drawn from the whole thread's exit
//    distribution, the entry point forgotten (the model before the local part existed);
//  kDiffuserTransported: UniformDiffuserThread (0.8), transported, which is exact for it: its exit
//    does not depend on the entry point.
enum class Law { kSurfaceLocal, kSurfaceTransported, kDiffuserTransported };

// Reciprocity z-scores over the reflection cell pairs of a twill 2/1 (no mirror symmetry that would
// make the test trivial); the table's cell values are flux-weighted in both directions, so they
// are symmetric cell by cell.
ZStats ReciprocityZ(double radius, double count, Law law, uint64_t rays_per_cell = 20000) {
  FabricGeometryParams p;
  p.weave = Weave::Twill21();
  p.warp.radius_um = p.weft.radius_um = radius;
  p.warp.count_per_cm = p.weft.count_per_cm = count;
  auto geo = FabricGeometry::Build(p).value();
  auto scene = TileScene::Build(geo).value();
  const auto table = law == Law::kDiffuserTransported ? testing::UniformDiffuserThread(0.8) : LambertianThread(0.8, 9, 36);
  ThreadSamplerOptions so;
  if (law == Law::kSurfaceLocal) so.local_part = &table;
  if (law == Law::kDiffuserTransported) so.albedo.assign(18, 0.8);
  auto s = ThreadSampler::Build(table, so).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 8);
  FabricMcOptions o;
  o.photons_per_cell = rays_per_cell;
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
  // r = 40 um at 20 per cm: the yarns hardly shadow each other. Criteria as at the top of the file.
  ReciprocityZ(40, 20, Law::kSurfaceLocal).Expect("reciprocity (twill 2/1, r 40 um, 20/cm, Lambertian surface)");
}

TEST(FabricMcStatistical, ReciprocityOfADenseCloth) {
  // r = 100 um at 20 per cm: the yarns shadow each other and light reaches part of the
  // circumference only. With the surface law leaving where it entered, reciprocity holds within
  // Monte Carlo error (measured, seed 1, 20000 rays per cell: mean z^2 = 0.96, max |z| = 3.05 over
  // 276 pairs; 0.92 and 2.7 at 40000).
  ReciprocityZ(100, 20, Law::kSurfaceLocal).Expect("reciprocity (twill 2/1, r 100 um, 20/cm, Lambertian surface)");
}

TEST(FabricMcStatistical, ReciprocityOfADenseClothWithADiffusingThread) {
  // The transported model is exact, and so reciprocal, for a thread whose exit does not depend on
  // where the light entered; the shadowing does not matter then.
  ReciprocityZ(100, 20, Law::kDiffuserTransported).Expect("reciprocity (r 100 um, uniformly diffusing thread)");
}

TEST(FabricMcStatistical, ForgettingTheEntryOfASurfaceLawBreaksReciprocity) {
  // The cause of the old dense-cloth failure, verified: the same Lambertian surface law transported
  // (exit drawn from the whole thread's exit distribution: light that entered on a lit flank may
  // leave from a shadowed one) fails the criteria (measured at 40000 rays per cell: mean z^2 = 2.18,
  // 3 pairs beyond 4 sigma, max |z| = 4.67), while the local model above passes on the same cloth. Also
  // shows the criteria have the power to detect this bias.
  const ZStats z = ReciprocityZ(100, 20, Law::kSurfaceTransported, 40000);  // enough rays for the power
  std::printf("transported surface law, dense cloth: n = %d, mean z^2 = %.3f, |z| > 4: %d, max |z| = %.2f\n", z.n,
              z.sum_z2 / z.n, z.big, z.max_abs);
  EXPECT_GT(z.sum_z2 / z.n, 1 + 5 * std::sqrt(2.0 / z.n));
}

TEST(FabricMcStatistical, ExitSplittingIsUnbiasedWithCorrectErrors) {
  // The same cloth without and with 8 exits per scattering, independent seeds: every reflection
  // and transmission cell agrees within the combined standard errors (criteria at the top of the
  // file; too small standard errors of either estimator would push mean z^2 above 1). Plain weave,
  // Lambertian surface threads (local), 2 bands of different albedo.
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  auto table = LambertianThread(0.8, 9, 36, 2);
  auto v = table.mutable_values();
  for (size_t i = 1; i < v.size(); i += 2) v[i] *= 0.5f;  // band 1: albedo 0.4
  auto s = testing::SurfaceLawSampler(table);
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 8);
  FabricMcOptions o;
  o.photons_per_cell = 8000;
  o.threads = 2;
  auto plain = RunFabricMonteCarlo(scene, s, s, g, {500, 510}, o).value();
  o.seed = 2;
  o.exit_splits = 8;
  o.photons_per_cell = 2000;
  auto split = RunFabricMonteCarlo(scene, s, s, g, {500, 510}, o).value();
  auto a = plain.ToTable({}).value(), b = split.ToTable({}).value();
  ZStats z;
  double err_a = 0, err_b = 0;
  for (size_t k = 0; k < 2; ++k) {
    for (size_t ti = 0; ti < 3; ++ti)
      for (size_t pi = 0; pi < 8; ++pi)
        for (size_t to = 0; to < 6; ++to)
          for (size_t po = 0; po < 8; ++po)
            z.Add(a.value(ti, pi, to, po, k), a.stderr_at(ti, pi, to, po, k), b.value(ti, pi, to, po, k),
                  b.stderr_at(ti, pi, to, po, k));
    err_a = std::max(err_a, a.EnergyWeightedRelativeError(k));
    err_b = std::max(err_b, b.EnergyWeightedRelativeError(k));
  }
  std::printf("exit splitting: 8000 rays x 1 exit: error %.4f in %.2f s; 2000 rays x 8 exits: error %.4f in %.2f s\n",
              err_a, plain.seconds, err_b, split.seconds);
  z.Expect("exit splitting 8 vs 1 (plain weave, 2 bands, all cells)");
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

TEST(FabricMcStatistical, AveragingAgreesWithMonteCarloOnAFlatLayer) {
  // The configuration where the averaging model's assumptions hold: one flat layer of straight,
  // parallel, touching yarns (no gaps, no crimp), at most one thread interaction per ray
  // (max_bounces = 1: no inter-yarn bounces), a thread whose top point represents its whole
  // circumference (UniformDiffuserThread: the same Lambertian radiance everywhere), and incidence
  // within 3 degrees of the normal, where touching yarns do not shadow each other (each intercepts
  // its full width 2r). Then every visible point emits L = rho E cos theta_i / pi^2 and the visible
  // surface covers the tile once from any direction, so the Monte Carlo reflection (and
  // transmission) is f = rho / pi^2 in every cell, and the averaging (top point, f_beam / cos theta_i
  // = rho sin a / (pi^2 cos theta_i)) equals it up to O(theta_i^2) = 0.1 %.
  // At oblique incidence the prediction f = rho / pi^2 still holds for the Monte Carlo (the layer
  // intercepts E cos theta_i per unit area whatever the direction), while the averaging, which
  // ignores the neighbours' shadow, is larger by sin a / cos theta_i: printed, and the Monte Carlo
  // is checked against rho / pi^2 there too.
  const double rho = 0.8, f_exact = rho * kInvPi * kInvPi;
  YarnParams y;
  y.radius_um = 100;
  y.count_per_cm = 50;  // spacing 200 um = 2r: touching
  auto geo = FabricGeometry::ParallelLayer(y).value();
  ASSERT_NEAR(geo.OpenAreaFraction(), 0.0, 1e-12);
  auto scene = TileScene::Build(geo).value();
  const auto thread = testing::UniformDiffuserThread(rho);
  ThreadSamplerOptions so;
  so.albedo.assign(18, rho);  // exact albedo per inclination (the table's quadrature is within 1 %)
  auto s = ThreadSampler::Build(thread, so).value();
  const BrdfGrid g{BrdfAxis::Theta({0, 3 * kPi / 180, kPi / 6, kPi / 3, 0.5 * kPi}).value(), BrdfAxis::UniformPhi(4),
                   BrdfAxis::UniformTheta(0, kPi, 6), BrdfAxis::UniformPhi(8)};
  FabricMcOptions o;
  o.photons_per_cell = 40000;
  o.threads = 2;
  o.max_bounces = 1;
  auto r = RunFabricMonteCarlo(scene, s, s, g, {550}, o).value();
  auto mc = r.ToTable({}).value();
  auto avg = AverageFabricBrdf(thread, thread, g, {}).value();
  ZStats agree, exact;
  for (size_t ti = 0; ti < 4; ++ti) {
    double ratio_sum = 0, expected_sum = 0;
    int n = 0;
    for (size_t pi = 0; pi < 4; ++pi)
      for (size_t to = 0; to < 6; ++to)
        for (size_t po = 0; po < 8; ++po) {
          const double v = mc.value(ti, pi, to, po, 0), e = mc.stderr_at(ti, pi, to, po, 0);
          exact.Add(v, e, f_exact, 0);
          if (to >= 3) continue;
          const double a = avg.value(ti, pi, to, po, 0);
          if (ti == 0) agree.Add(v, e, a, avg.stderr_at(ti, pi, to, po, 0));
          const Vec3 wi = mc.IncidentDirection(ti, pi);
          ratio_sum += a / v;
          expected_sum += 0.5 * (std::sqrt(1 - wi.x * wi.x) + std::sqrt(1 - wi.y * wi.y)) / wi.z;
          ++n;
        }
    std::printf("flat layer, theta_i %4.1f-%4.1f deg: f_avg / f_MC = %.3f (shadowing ignored by the averaging: "
                "mean of sin a / cos theta_i = %.3f); R_MC = %.4f +- %.4f, T_MC = %.4f (rho / pi = %.4f)\n",
                g.theta_in.edges()[ti] * 180 / kPi, g.theta_in.edges()[ti + 1] * 180 / kPi, ratio_sum / n,
                expected_sum / n, r.fractions[ti * 4].reflected, r.fractions[ti * 4].reflected_se,
                r.fractions[ti * 4].transmitted, rho * kInvPi);
    EXPECT_NEAR(r.fractions[ti * 4].reflected, rho * kInvPi, 4 * r.fractions[ti * 4].reflected_se);
  }
  agree.Expect("averaging = Monte Carlo, flat layer, theta_i < 3 deg, reflection cells");
  exact.Expect("Monte Carlo = rho / pi^2, flat layer, every cell");
  EXPECT_LT(r.counters.escaped_top + r.counters.escaped_bottom, r.counters.rays);  // bounce limit reached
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
  auto s = testing::SurfaceLawSampler(thread);  // a surface law: light leaves where it entered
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
