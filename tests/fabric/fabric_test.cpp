// Quick tests of the fabric BSDF: thread sampler, both algorithms on synthetic threads with known
// answers (tests/fabric/synthetic_threads.h). Tolerances: 4 standard errors of the estimator unless
// stated otherwise (fixed seeds).
#include <gtest/gtest.h>

#include <cmath>

#include "core/base/math.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "tests/fabric/synthetic_threads.h"
#include "tests/support/stats.h"

namespace weft::fabric {
namespace {

using testing::LambertianThread;
using testing::PlainGeometry;

TEST(ThreadSampler, LambertianCylinderAlbedoIsOne) {
  // Analytic: integral over psi of max(0, sin a cos psi) / (2 sin a) = 1 for a Lambertian surface
  // of albedo 1. The sampler integrates the table by 4 x 4 midpoints per bin over table cells of 5
  // degrees: within 1 % for inclinations >= 20 deg from the axis. Near the axis the table's
  // (theta_B, phi_B) cells are coarse in (a, psi) (all psi of one side share a cell near
  // theta_B = 90 deg): measured 1.57 in the first bin, 1.05 in the second (documented in
  // thread_sampler.h; fabric jobs rescale to the thread engine's R + T).
  auto table = LambertianThread(1.0, 18, 72);
  ThreadSamplerOptions o;
  o.psi_bins = 36;
  auto s = ThreadSampler::Build(table, o).value();
  for (int a = 0; a < s.alpha_bins(); ++a) {
    const double alpha_deg = (a + 0.5) * 180.0 / s.alpha_bins();
    const double from_axis = std::min(alpha_deg, 180 - alpha_deg);
    if (from_axis >= 20) EXPECT_NEAR(s.Albedo(a, 0), 1.0, 0.01) << "alpha bin " << a;
    else EXPECT_LT(std::abs(s.Albedo(a, 0) - 1.0), 0.6) << "alpha bin " << a;
  }
}

TEST(ThreadSampler, AlbedoOverrideAndChiSquareOfExitAngle) {
  // Draws follow the sampler's own distribution of the exit angle psi (relative to the light's
  // transverse direction; chi-square, p > 1e-3), which for a Lambertian cylinder is
  // max(0, cos psi) / 2: the lit half must hold all of it and the shape must match within 3 %
  // of the peak per bin (table binning, see above).
  auto table = LambertianThread(1.0, 9, 36);
  ThreadSamplerOptions o;
  o.albedo.assign(18, 0.7);
  auto s = ThreadSampler::Build(table, o).value();
  EXPECT_NEAR(s.Albedo(5, 0), 0.7, 1e-12);
  const Vec3 t(0, 0, 1);
  const double a = 1.1;
  const Vec3 wi(std::sin(a), 0, std::cos(a));
  Rng rng(7, 0, 0);
  const int nb = s.psi_bins(), n = 200000;
  std::vector<double> obs(nb, 0), expd(nb, 0);
  for (int i = 0; i < n; ++i) {
    double w = 1;
    auto sc = s.Sample(wi, t, rng, &w);
    ASSERT_FALSE(sc.absorbed);
    ASSERT_NEAR(w, 0.7, 1e-6);  // one band: the factor is the albedo exactly
    ASSERT_GT(Dot(sc.wo, sc.n_b), 0);
    ASSERT_NEAR(Dot(sc.n_b, t), 0, 1e-12);
    double psi = std::atan2(sc.n_b.y, sc.n_b.x);
    if (psi < 0) psi += 2 * kPi;
    obs[std::min(nb - 1, static_cast<int>(psi / (2 * kPi) * nb))] += 1;
  }
  const int ab = s.AlphaBin(a);
  for (int p = 0; p < nb; ++p) {
    expd[p] = n * s.ExitAngleProbability(ab, p);
    const double lo = p * 2 * kPi / nb, hi = (p + 1) * 2 * kPi / nb;
    // integral of max(0, cos psi) / 2 over the bin (the bins do not straddle +-90 deg: 36 bins).
    const double analytic = std::cos(0.5 * (lo + hi)) > 0 ? 0.5 * (std::sin(hi) - std::sin(lo)) : 0.0;
    EXPECT_NEAR(s.ExitAngleProbability(ab, p), analytic, 0.03 * (0.5 * 2 * kPi / nb)) << "psi bin " << p;
  }
  auto chi = weft::testing::Chi2Test(obs, expd);
  EXPECT_GT(chi.p_value, 1e-3) << chi.ToString();
}

TEST(ThreadSampler, LocalPartLeavesAtTheHitWithItsBrdf) {
  // A Lambertian surface law as the local part: every draw leaves at the hit point (n_b = n_hit),
  // with weight factor rho exactly (f_beam / mean cos of the incident cell = rho / pi, summed over
  // the outgoing cells' projected solid angles), and a cosine-distributed direction about n_hit:
  // sin^2 theta uniform (chi-square, p > 1e-3), azimuth uniform.
  auto table = LambertianThread(0.7, 9, 36);
  ThreadSamplerOptions o;
  o.local_part = &table;
  auto s = ThreadSampler::Build(table, o).value();
  ASSERT_TRUE(s.has_local_part());
  const Vec3 t(1, 0, 0), n_hit(0, std::sin(0.4), std::cos(0.4));
  const Vec3 wi = Normalize(Vec3(0.3, 0.2, 0.9));
  ASSERT_GT(Dot(wi, n_hit), 0);
  EXPECT_NEAR(s.LocalAlbedo(Vec3(Dot(wi, t), Dot(wi, Cross(n_hit, t)), Dot(wi, n_hit)), 0), 0.7, 1e-6);
  Rng rng(11, 0, 0);
  const int n = 100000, nb = 10;
  std::vector<double> obs_t(nb, 0), obs_p(nb, 0);
  for (int i = 0; i < n; ++i) {
    double w = 1;
    auto sc = s.Sample(wi, t, n_hit, rng, &w);
    ASSERT_FALSE(sc.absorbed);
    ASSERT_NEAR(Length(sc.n_b - n_hit), 0, 1e-12);
    ASSERT_NEAR(w, 0.7, 1e-5);
    const double c = Dot(sc.wo, n_hit);
    ASSERT_GT(c, 0);
    obs_t[std::min(nb - 1, static_cast<int>((1 - c * c) * nb))] += 1;
    double ph = std::atan2(Dot(sc.wo, Cross(n_hit, t)), Dot(sc.wo, t));
    if (ph < 0) ph += 2 * kPi;
    obs_p[std::min(nb - 1, static_cast<int>(ph / (2 * kPi) * nb))] += 1;
  }
  const std::vector<double> expd(nb, n / static_cast<double>(nb));
  auto chi_t = weft::testing::Chi2Test(obs_t, expd), chi_p = weft::testing::Chi2Test(obs_p, expd);
  EXPECT_GT(chi_t.p_value, 1e-3) << chi_t.ToString();
  EXPECT_GT(chi_p.p_value, 1e-3) << chi_p.ToString();
}

TEST(ThreadSampler, LocalAndTransportedPartsAddUp) {
  // Total table = Lambertian 0.6, local part = Lambertian 0.25, albedo override 0.9: the draws'
  // mean weight is the local albedo at the entry plus the transported albedo at the inclination
  // (rescaled to 0.9 minus the local part's full-cylinder albedo), within 4 standard errors.
  auto total = LambertianThread(0.6, 9, 36), local = LambertianThread(0.25, 9, 36);
  ThreadSamplerOptions o;
  o.local_part = &local;
  o.albedo.assign(18, 0.9);
  auto s = ThreadSampler::Build(total, o).value();
  auto local_only = ThreadSampler::Build(local).value();
  const Vec3 t(0, 0, 1), n_hit(1, 0, 0), wi = Normalize(Vec3(0.8, 0.3, 0.4));
  const int a = s.AlphaBin(std::acos(Dot(wi, t)));
  EXPECT_NEAR(s.Albedo(a, 0), 0.9 - local_only.Albedo(a, 0), 1e-9);
  const double expect = s.LocalAlbedo(Vec3(Dot(wi, t), Dot(wi, Cross(n_hit, t)), Dot(wi, n_hit)), 0) + s.Albedo(a, 0);
  EXPECT_NEAR(s.LocalAlbedo(Vec3(Dot(wi, t), Dot(wi, Cross(n_hit, t)), Dot(wi, n_hit)), 0), 0.25, 1e-6);
  Rng rng(5, 0, 0);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  int at_hit = 0;
  for (int i = 0; i < n; ++i) {
    double w = 1;
    auto sc = s.Sample(wi, t, n_hit, rng, &w);
    sum += w;
    sum2 += w * w;
    at_hit += Length(sc.n_b - n_hit) < 1e-12;
  }
  const double m = sum / n, se = std::sqrt((sum2 / n - m * m) / (n - 1));
  EXPECT_NEAR(m, expect, 4 * se + 1e-6);
  EXPECT_GT(at_hit, n / 5);  // the local part is drawn (q = 0.25 / 0.9)
}

TEST(ThreadSampler, SurfacePartIsTheThreadEnginesSurfaceTable) {
  // ThreadSurfacePart recomputes what RunThreadJob tabulates as ThreadResult::surface.
  thread::ThreadJob job;
  job.model.bands = {thread::ThreadBand{500, 0, 0.01, nullptr}, thread::ThreadBand{600, 0, 0.02, nullptr}};
  job.grid = BrdfGrid::ThreadGrid(3, 8);
  job.effects.volume = thread::VolumeEffect::kNone;
  job.accuracy.photons = 64;
  auto r = thread::RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  auto table = r->ToTable({}).value();
  auto part = ThreadSurfacePart(job, table);
  ASSERT_TRUE(part.ok()) << part.status().ToString();
  ASSERT_EQ(part->bands(), 2u);
  double max_surface = 0;
  for (size_t c = 0; c < r->surface.size(); ++c) {
    max_surface = std::max(max_surface, r->surface[c]);
    for (size_t k = 0; k < 2; ++k) ASSERT_FLOAT_EQ(part->values()[c * 2 + k], static_cast<float>(r->surface[c])) << c;
  }
  EXPECT_GT(max_surface, 0);
  job.effects.surface = false;
  EXPECT_EQ(ThreadSurfacePart(job, table)->values()[0], 0.0f);
}

TEST(ThreadSampler, RejectsWrongConvention) {
  auto table = LambertianThread(1.0, 3, 8);
  table.mutable_metadata().convention = kFabricConvention;
  auto s = ThreadSampler::Build(table);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("convention"), std::string::npos);
}

TEST(FabricMc, OpaqueBlackThreadsTransmitTheOpenArea) {
  // Normal incidence (theta_i in [0, 0.001 rad]): T = open-area fraction (1 - 2r/e)(1 - 2r/p),
  // computed from the yarn widths and spacings; binomial standard error, 4 sigma.
  for (auto [radius, count] : {std::pair{100.0, 20.0}, std::pair{120.0, 16.0}}) {
    auto geo = PlainGeometry(radius, count);
    SCOPED_TRACE(geo.ToString());
    auto scene = TileScene::Build(geo).value();
    auto black = ThreadSampler::Build(LambertianThread(0.0, 3, 8)).value();
    BrdfGrid g{BrdfAxis::Theta({0, 0.001}).value(), BrdfAxis::UniformPhi(1), BrdfAxis::UniformTheta(0, kPi, 6),
               BrdfAxis::UniformPhi(4)};
    FabricMcOptions o;
    o.photons_per_cell = 40000;
    auto r = RunFabricMonteCarlo(scene, black, black, g, {500}, o).value();
    const double spacing = 1e4 / count;
    const double open = (1 - 2 * radius / spacing) * (1 - 2 * radius / spacing);
    const auto& f = r.fractions[0];
    const double se = std::sqrt(open * (1 - open) / o.photons_per_cell);
    EXPECT_NEAR(f.transmitted, open, 4 * se) << "radius " << radius << " " << r.counters.ToString();
    EXPECT_EQ(f.reflected, 0.0);
    EXPECT_EQ(r.counters.escaped_top, 0u);
    // Black threads: all transmission is direct; the table without it is empty.
    EXPECT_NEAR(r.direct_fraction[0], f.transmitted, 1e-12);
    auto diffuse = r.ToTable({}, /*include_direct=*/false).value();
    EXPECT_NEAR(diffuse.Hemispherical(0, 0, 0).transmittance, 0.0, 1e-6);
  }
}

TEST(FabricMc, WhiteThreadsConserveEnergy) {
  // Albedo exactly 1 per scattering (override), one band: every ray carries weight 1 until it
  // escapes, so R + T = 1 for every incident cell up to rays lost to the bounce/wrap limits.
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  ThreadSamplerOptions so;
  so.albedo.assign(18, 1.0);
  auto white = ThreadSampler::Build(LambertianThread(1.0, 9, 36), so).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 4);
  FabricMcOptions o;
  o.photons_per_cell = 3000;
  o.max_bounces = 1000;
  auto r = RunFabricMonteCarlo(scene, white, white, g, {500}, o).value();
  const double lost = static_cast<double>(r.counters.lost_bounce_limit + r.counters.lost_wrap_limit);
  EXPECT_LT(lost, 1e-3 * r.counters.rays) << r.counters.ToString();
  for (size_t c = 0; c < g.incident_bins(); ++c) {
    const auto& f = r.fractions[c];
    EXPECT_NEAR(f.reflected + f.transmitted, 1.0, lost / o.photons_per_cell + 1e-12) << "cell " << c;
  }
  // The table's own quadrature gives the same R and T (each ray lands in exactly one cell).
  auto table = r.ToTable({}).value();
  for (size_t c = 0; c < g.incident_bins(); ++c) {
    auto h = table.Hemispherical(c / 4, c % 4, 0);
    EXPECT_NEAR(h.reflectance + h.transmittance, 1.0, 1e-5 + lost / o.photons_per_cell);
  }
}

TEST(FabricMc, WhiteThreadsConserveEnergyWithExitSplitting) {
  // With 4 exits per scattering a ray's tallied weight is no longer exactly 1 (each escaping split
  // carries 1/4), but its expectation is: R + T = 1 within 4 standard errors (se_R + se_T bounds
  // the error of the sum), in every incident cell. Local (surface) Lambertian law of albedo 1.
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  const auto table = LambertianThread(1.0, 9, 36);
  auto white = testing::SurfaceLawSampler(table);
  const BrdfGrid g = BrdfGrid::FabricGrid(3, 4);
  FabricMcOptions o;
  o.photons_per_cell = 2000;
  o.max_bounces = 1000;
  o.exit_splits = 4;
  o.roulette_threshold = 0;
  auto r = RunFabricMonteCarlo(scene, white, white, g, {500}, o).value();
  EXPECT_LT(r.counters.lost_bounce_limit + r.counters.lost_wrap_limit, 1e-3 * r.counters.rays) << r.counters.ToString();
  for (size_t c = 0; c < g.incident_bins(); ++c) {
    const auto& f = r.fractions[c];
    EXPECT_NEAR(f.reflected + f.transmitted, 1.0, 4 * (f.reflected_se + f.transmitted_se) + 1e-3) << "cell " << c;
    EXPECT_GT(f.reflected_se, 0);
  }
  o.exit_splits = 0;
  EXPECT_FALSE(RunFabricMonteCarlo(scene, white, white, g, {500}, o).ok());
}

TEST(FabricMc, DeterministicForAnyThreadCount) {
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  auto s = ThreadSampler::Build(LambertianThread(0.8, 6, 12, 2)).value();
  const BrdfGrid g = BrdfGrid::FabricGrid(2, 4);
  FabricMcOptions o;
  o.photons_per_cell = 500;
  auto a = RunFabricMonteCarlo(scene, s, s, g, {500, 510}, o).value();
  o.threads = 2;
  auto b = RunFabricMonteCarlo(scene, s, s, g, {500, 510}, o).value();
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.se, b.se);
  o.exit_splits = 3;
  auto c = RunFabricMonteCarlo(scene, s, s, g, {500, 510}, o).value();
  o.threads = 1;
  auto d = RunFabricMonteCarlo(scene, s, s, g, {500, 510}, o).value();
  EXPECT_EQ(c.value, d.value);
  EXPECT_EQ(c.se, d.se);
}

TEST(FabricMc, ValidatesInputs) {
  auto geo = PlainGeometry(100, 20);
  auto scene = TileScene::Build(geo).value();
  auto s = ThreadSampler::Build(LambertianThread(0.8, 3, 8)).value();
  FabricMcOptions o;
  o.photons_per_cell = 1;
  auto r = RunFabricMonteCarlo(scene, s, s, BrdfGrid::FabricGrid(2, 4), {500}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("photons_per_cell"), std::string::npos);
  o.photons_per_cell = 10;
  r = RunFabricMonteCarlo(scene, s, s, BrdfGrid::FabricGrid(2, 4), {500, 600}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("bands"), std::string::npos);
}

TEST(Averaging, LambertianThreadsGiveLambertianFabric) {
  // f_beam = rho cos theta_i / pi at the top of both threads -> f_fabric = rho / pi in reflection,
  // 0 in transmission (exact up to the float tables).
  auto t = LambertianThread(0.6, 9, 36);
  auto f = AverageFabricBrdf(t, t, BrdfGrid::FabricGrid(3, 8), {}).value();
  for (size_t ti = 0; ti < 3; ++ti)
    for (size_t to = 0; to < 6; ++to) {
      const double want = to < 3 ? 0.6 * kInvPi : 0.0;
      // cos theta_i of the table cell holding wi differs from the fabric cell centre's: the thread
      // table holds cell-centre values, so f / cos varies by the ratio of the two cosines.
      const double ratio_tol = 0.6 * kInvPi * 0.1;
      EXPECT_NEAR(f.value(ti, 1, to, 3, 0), want, to < 3 ? ratio_tol : 0.0) << ti << " " << to;
    }
}

TEST(Averaging, WeftIsTheWarpRotated) {
  // A thread with an anisotropic (tangent-dependent) law: f_beam = cos_i (1 + wo_x^2) / pi. The
  // averaged fabric must be symmetric under a 90-degree rotation about the normal.
  auto t = testing::MakeThreadTable(9, 36, {500}, [](const Vec3& wi, const Vec3& wo, size_t) {
    return std::max(0.0, wi.z) * (1 + wo.x * wo.x) * kInvPi;
  });
  auto f = AverageFabricBrdf(t, t, BrdfGrid::FabricGrid(3, 8), {}).value();
  for (size_t ti = 0; ti < 3; ++ti)
    for (size_t pi = 0; pi < 8; ++pi)
      for (size_t to = 0; to < 3; ++to)
        for (size_t po = 0; po < 8; ++po)
          EXPECT_NEAR(f.value(ti, pi, to, po, 0), f.value(ti, (pi + 2) % 8, to, (po + 2) % 8, 0), 1e-5);
}

}  // namespace
}  // namespace weft::fabric
