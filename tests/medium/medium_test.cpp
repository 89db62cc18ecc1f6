// Medium -> per-band optics, checked against independent hand computations:
// sigma = N * Q * pi r^2 with Q from the Mie solver called directly, Bohren & Huffman's published
// example, the volume-fraction conversion, log-normal moments and the Rayleigh r^6 limit,
// mixing by sigma_s weights, direct media, band subsets (Mie call counters) and validation errors.
#include <cmath>
#include <complex>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/medium.h"
#include "core/medium/tabulated_phase.h"
#include "core/mie/lognormal.h"
#include "core/mie/mie.h"
#include "tests/medium/phase_test_util.h"

namespace weft {
namespace {

SpectralGrid Grid(std::vector<double> wl) {
  auto g = SpectralGrid::FromWavelengths(std::move(wl));
  EXPECT_TRUE(g.ok());
  return *g;
}

ParticlePopulation Mono(double n, double k, double r, double number_density) {
  ParticlePopulation p;
  p.n = Spectrum(n);
  p.k = Spectrum(k);
  p.size.kind = ParticleSize::Kind::kMonodisperse;
  p.size.radius_um = r;
  p.concentration = {Concentration::Kind::kNumberDensity, number_density};
  return p;
}

MediumOptics Compute(const MediumDescription& m, const SpectralGrid& grid, MediumComputeOptions o = {}) {
  auto r = ComputeMediumOptics(m, grid, o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : MediumOptics{};
}

TEST(Medium, MonodisperseMatchesHandComputation) {
  MediumDescription m;
  m.host_index = 1.557;
  m.host_absorption_per_um = *Spectrum::FromSamples({400, 700}, {0.02, 0.001});
  m.particles.push_back(Mono(1.9, 0.001, 0.4, 0.01));
  const SpectralGrid grid = Grid({450, 550, 650});
  const MediumOptics o = Compute(m, grid);
  ASSERT_EQ(o.bands.size(), 3u);
  for (size_t b = 0; b < 3; ++b) {
    const double wl = grid[b];
    // By hand: m = n_p / n_h, x = 2 pi n_h r / lambda, sigma = N Q pi r^2.
    const std::complex<double> rel(1.9 / 1.557, 0.001 / 1.557);
    const double x = 2 * M_PI * 1.557 * 0.4 / (wl * 1e-3);
    const auto q = mie::Compute(rel, x);
    ASSERT_TRUE(q.ok());
    const double area = M_PI * 0.4 * 0.4;
    const BandOptics& band = o.bands[b];
    EXPECT_EQ(band.band_index, b);
    EXPECT_EQ(band.wavelength_nm, wl);
    EXPECT_NEAR(band.sigma_s, 0.01 * q->qsca * area, 1e-13 * band.sigma_s);
    EXPECT_NEAR(band.sigma_a, m.host_absorption_per_um(wl) + 0.01 * q->qabs * area, 1e-13);
    EXPECT_DOUBLE_EQ(band.sigma_t, band.sigma_s + band.sigma_a);
    EXPECT_DOUBLE_EQ(band.albedo, band.sigma_s / band.sigma_t);
    EXPECT_DOUBLE_EQ(band.MeanFreePath(), 1 / band.sigma_t);
    // The tabulated phase function reproduces the Mie series g (tabulation tolerance 1e-4).
    EXPECT_NEAR(band.g, q->g, 1e-4) << band.ToString();
    EXPECT_NEAR(band.populations[0].g, q->g, 1e-14);
    // ... and Mie's p(mu) pointwise.
    const std::vector<double> mus{-0.9, -0.2, 0.3, 0.8, 0.99, 1.0};
    const auto ang = mie::ComputeAngular(rel, x, mus);
    ASSERT_TRUE(ang.ok());
    for (size_t j = 0; j < mus.size(); ++j) {
      EXPECT_NEAR(band.phase->Eval(mus[j]), ang->phase[j], 2e-3 * ang->phase[j]) << "mu=" << mus[j];
    }
  }
}

TEST(Medium, BohrenHuffmanExampleSphere) {
  // Bohren & Huffman (1983), Appendix A, BHMIE sample run: m = 1.55, radius 0.525 um,
  // wavelength 0.6328 um in a host of index 1 (x = 5.213): Q_sca = Q_ext = 3.10543.
  MediumDescription m;
  m.host_index = 1.0;
  m.particles.push_back(Mono(1.55, 0.0, 0.525, 0.002));
  const MediumOptics o = Compute(m, Grid({632.8}));
  const double expected = 0.002 * 3.10543 * M_PI * 0.525 * 0.525;
  EXPECT_NEAR(o.bands[0].sigma_s, expected, 2e-5 * expected);  // 6 printed digits
  EXPECT_EQ(o.bands[0].sigma_a, 0.0);                          // k = 0: no absorption at all
  EXPECT_EQ(o.bands[0].albedo, 1.0);
}

TEST(Medium, VolumeFractionConversion) {
  // f_v = N 4/3 pi r^3 (method.md).
  ParticleSize mono;
  mono.radius_um = 0.3;
  EXPECT_NEAR(NumberDensityFromVolumeFraction(mono, 0.05), 0.05 / (4.0 / 3.0 * M_PI * 0.027), 1e-15);
  MediumDescription a, b;
  a.particles.push_back(Mono(1.53, 0.0, 0.3, 0.05 / (4.0 / 3.0 * M_PI * 0.027)));
  b.particles.push_back(Mono(1.53, 0.0, 0.3, 1.0));
  b.particles[0].concentration = {Concentration::Kind::kVolumeFraction, 0.05};
  const SpectralGrid grid = Grid({500});
  EXPECT_NEAR(Compute(a, grid).bands[0].sigma_s, Compute(b, grid).bands[0].sigma_s,
              1e-13 * Compute(a, grid).bands[0].sigma_s);
  // Log-normal <r^3> = r_med^3 exp(4.5 ln^2 sigma_g), against an independent quadrature of the
  // number distribution in ln r.
  ParticleSize ln;
  ln.kind = ParticleSize::Kind::kLogNormal;
  ln.median_radius_um = 0.2;
  ln.sigma_g = 1.8;
  const double s = std::log(1.8);
  double m3 = 0;  // composite Simpson over t = ln(r / r_med) in [-12 s, 12 s]
  const int kN = 4000;
  const double lo = -12 * s, step = 24 * s / kN;
  for (int i = 0; i <= kN; ++i) {
    const double t = lo + i * step;
    const double f = std::pow(0.2 * std::exp(t), 3) * std::exp(-t * t / (2 * s * s)) / (std::sqrt(2 * M_PI) * s);
    m3 += f * step / 3 * (i == 0 || i == kN ? 1 : (i % 2 ? 4 : 2));
  }
  EXPECT_NEAR(MeanRadiusCubed(ln), m3, 1e-9 * m3);
}

TEST(Medium, LogNormalQuadratureConvergesAndNarrowLimitIsMonodisperse) {
  MediumDescription m;
  ParticlePopulation p = Mono(1.53, 0.002, 0.0, 0.02);
  p.size.kind = ParticleSize::Kind::kLogNormal;
  p.size.median_radius_um = 0.3;
  p.size.sigma_g = 1.5;
  m.particles.push_back(p);
  const SpectralGrid grid = Grid({450, 650});
  MediumComputeOptions coarse, fine;
  coarse.lognormal_rel_tolerance = 1e-4;
  fine.lognormal_rel_tolerance = 1e-8;
  const MediumOptics a = Compute(m, grid, coarse), b = Compute(m, grid, fine);
  for (size_t i = 0; i < 2; ++i) {
    // The doubling's stopping rule (change between levels < tol) bounds the error by ~tol.
    EXPECT_NEAR(a.bands[i].sigma_s, b.bands[i].sigma_s, 1e-4 * b.bands[i].sigma_s);
    EXPECT_NEAR(a.bands[i].sigma_a, b.bands[i].sigma_a, 1e-4 * b.bands[i].sigma_a);
    EXPECT_NEAR(a.bands[i].populations[0].g, b.bands[i].populations[0].g, 1e-4);
    EXPECT_NEAR(a.bands[i].g, b.bands[i].g, 2e-4);  // plus each table's own 1e-4
  }
  // sigma_g -> 1: the distribution collapses onto the median radius.
  MediumDescription narrow = m, mono;
  narrow.particles[0].size.sigma_g = 1.001;
  mono.particles.push_back(Mono(1.53, 0.002, 0.3, 0.02));
  const MediumOptics n = Compute(narrow, grid), o = Compute(mono, grid);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(n.bands[i].sigma_s, o.bands[i].sigma_s, 1e-3 * o.bands[i].sigma_s);
    EXPECT_NEAR(n.bands[i].g, o.bands[i].g, 1e-3);
  }
}

TEST(Medium, LogNormalRayleighLimitFollowsTheSixthMoment) {
  // Rayleigh scattering: C_sca ~ r^6, so <C_sca> = C_sca(r_med) exp(18 ln^2 sigma_g) (log-normal
  // moments, <r^n> = r_med^n exp(n^2 ln^2 sigma_g / 2)). The extinction-weighted distribution sits
  // 6 ln^2 sigma_g above the median: a quadrature cut at +5 sigma would lose ~0.5 %.
  MediumDescription ln, mono;
  ParticlePopulation p = Mono(1.6, 0.0, 0.0, 1.0);
  p.size.kind = ParticleSize::Kind::kLogNormal;
  p.size.median_radius_um = 0.001;
  p.size.sigma_g = 1.5;
  ln.particles.push_back(p);
  mono.particles.push_back(Mono(1.6, 0.0, 0.001, 1.0));
  const SpectralGrid grid = Grid({550});
  const double ratio = Compute(ln, grid).bands[0].sigma_s / Compute(mono, grid).bands[0].sigma_s;
  const double s = std::log(1.5);
  // x at the weighted peak is ~0.05: Rayleigh corrections are O(x^2) ~ 3e-3.
  EXPECT_NEAR(ratio, std::exp(18 * s * s), 5e-3 * std::exp(18 * s * s));
}

TEST(Medium, PopulationsMixBySigmaSWeights) {
  MediumDescription a, b, both;
  a.particles.push_back(Mono(1.53, 0.0, 0.5, 0.01));    // wax-like
  b.particles.push_back(Mono(1.0, 0.0, 0.8, 0.005));    // an air bubble, m = 0.64 in cotton
  both.particles = {a.particles[0], b.particles[0]};
  const SpectralGrid grid = Grid({550});
  const BandOptics ba = Compute(a, grid).bands[0], bb = Compute(b, grid).bands[0];
  const MediumOptics o = Compute(both, grid);
  const BandOptics& bm = o.bands[0];
  EXPECT_NEAR(bm.sigma_s, ba.sigma_s + bb.sigma_s, 1e-14);
  const double wa = ba.sigma_s / bm.sigma_s, wb = bb.sigma_s / bm.sigma_s;
  for (double mu : {-1.0, -0.5, 0.0, 0.5, 0.9, 0.999, 1.0}) {
    const double expected = wa * ba.phase->Eval(mu) + wb * bb.phase->Eval(mu);
    EXPECT_NEAR(bm.phase->Eval(mu), expected, 1e-12 * expected) << mu;
  }
  EXPECT_NEAR(bm.g, wa * ba.g + wb * bb.g, 1e-12);
  EXPECT_EQ(o.stats.phase_tables, 2);
  EXPECT_NEAR(testing::IntegrateOverSphere([&](double mu) { return bm.phase->Eval(mu); }), 1.0, 1e-7);
}

TEST(Medium, DirectMediumAndClearMedium) {
  MediumDescription d;
  d.host_absorption_per_um = Spectrum(0.01);
  d.direct = DirectOptics{Spectrum(2.0), Spectrum(0.05), Spectrum(0.85)};
  const BandOptics b = Compute(d, Grid({500})).bands[0];
  EXPECT_EQ(b.sigma_s, 2.0);
  EXPECT_NEAR(b.sigma_a, 0.06, 1e-15);
  EXPECT_NEAR(b.sigma_t, 2.06, 1e-15);
  EXPECT_EQ(b.g, 0.85);
  EXPECT_NEAR(b.phase->Eval(0.3), HenyeyGreensteinPhase(0.85).Eval(0.3), 1e-15);

  MediumDescription clear;  // a dyed host with nothing in it
  clear.host_absorption_per_um = Spectrum(0.1);
  const BandOptics c = Compute(clear, Grid({500})).bands[0];
  EXPECT_EQ(c.sigma_s, 0.0);
  EXPECT_EQ(c.albedo, 0.0);
  EXPECT_EQ(c.g, 0.0);
  EXPECT_NEAR(c.MeanFreePath(), 10.0, 1e-12);
  ASSERT_NE(c.phase, nullptr);
  EXPECT_TRUE(std::isinf(Compute(MediumDescription{}, Grid({500})).bands[0].MeanFreePath()));
}

TEST(Medium, BandSubsetSolvesOnlyThoseBands) {
  MediumDescription m;
  m.particles.push_back(Mono(1.53, 0.0, 0.3, 0.01));
  const SpectralGrid grid;  // 33 bands
  MediumComputeOptions three;
  three.bands = {0, 16, 32};
  const long long before = TotalMieCalls();
  const MediumOptics sub = Compute(m, grid, three);
  EXPECT_EQ(TotalMieCalls() - before, sub.stats.mie_calls);
  ASSERT_EQ(sub.bands.size(), 3u);
  EXPECT_EQ(sub.stats.phase_tables, 3);
  EXPECT_EQ(sub.bands[1].band_index, 16u);
  EXPECT_EQ(sub.bands[1].wavelength_nm, 550.0);
  const MediumOptics all = Compute(m, grid);
  EXPECT_EQ(all.stats.phase_tables, 33);
  EXPECT_GT(all.stats.mie_calls, 5 * sub.stats.mie_calls);
  // The subset's numbers are the full run's numbers for those bands.
  EXPECT_EQ(sub.bands[2].sigma_s, all.bands[32].sigma_s);
  EXPECT_EQ(sub.bands[0].g, all.bands[0].g);
}

TEST(Medium, MieTablePassesChiSquare) {
  // A strongly forward-peaked Mie table (x ~ 160, m = 1.05): samples against its CDF.
  MediumDescription m;
  m.particles.push_back(Mono(1.05 * 1.557, 0.0, 9.0, 0.001));
  const BandOptics b = Compute(m, Grid({550})).bands[0];
  const auto* t = dynamic_cast<const TabulatedPhase*>(b.phase.get());
  ASSERT_NE(t, nullptr);
  const auto q = mie::Compute({1.05, 0.0}, 2 * M_PI * 1.557 * 9.0 / 0.55);
  EXPECT_NEAR(b.g, q->g, 1e-4) << t->ToString();
  EXPECT_GT(b.g, 0.98);
  const auto c = testing::CheckSampler(*t, [&](double mu) { return t->Cdf(mu); },
                                       testing::PeakResolvingEdges(), 1000000, 31);
  EXPECT_GT(c.chi2.p_value, 1e-3) << c.chi2.ToString();
  EXPECT_NEAR(c.mean, b.g, 4 * c.stderr_mean);
}

Status Error(const MediumDescription& m, std::vector<double> wl = {500}) {
  return ComputeMediumOptics(m, Grid(std::move(wl))).status();
}

TEST(Medium, ValidationNamesTheField) {
  MediumDescription m;
  m.particles.push_back(Mono(1.5, 0.0, -1.0, 0.01));
  EXPECT_EQ(Error(m).message(), "medium.particles[0].radius_um: must be > 0, got -1");
  EXPECT_EQ(Error(m).code(), StatusCode::kInvalidArgument);

  MediumDescription ln;
  ln.particles.push_back(Mono(1.5, 0.0, 0.3, 0.01));
  ln.particles.push_back(Mono(1.5, 0.0, 0.3, 0.01));
  ln.particles[1].size.kind = ParticleSize::Kind::kLogNormal;
  ln.particles[1].size.median_radius_um = 0.3;
  ln.particles[1].size.sigma_g = 0.5;
  EXPECT_NE(Error(ln).message().find("medium.particles[1].log_normal.sigma_g: must be in (1, 4]"), std::string::npos)
      << Error(ln).message();

  MediumDescription fv;
  fv.particles.push_back(Mono(1.5, 0.0, 0.3, 0.0));
  fv.particles[0].concentration = {Concentration::Kind::kVolumeFraction, 0.9};
  EXPECT_EQ(Error(fv).message(), "medium.particles[0].volume_fraction: must be in (0, 0.74], got 0.9");
  fv.particles[0].concentration = {Concentration::Kind::kNumberDensity, 0.0};
  EXPECT_EQ(Error(fv).message(), "medium.particles[0].number_density_per_um3: must be > 0, got 0");

  MediumDescription host;
  host.host_index = 0.5;
  EXPECT_EQ(Error(host).message(), "medium.host_index: must be in [1, 4], got 0.5");

  // A spectrum that is fine at its samples but negative at a band is caught at that band.
  MediumDescription k;
  k.particles.push_back(Mono(1.5, 0.0, 0.3, 0.01));
  k.particles[0].k = *Spectrum::FromSamples({400, 500}, {0.01, -0.02});
  EXPECT_EQ(Error(k, {450, 600}).message(), "medium.particles[0].k: must be >= 0 at every band, got -0.005 at 450 nm");

  MediumDescription both;
  both.particles.push_back(Mono(1.5, 0.0, 0.3, 0.01));
  both.direct = DirectOptics{};
  EXPECT_NE(Error(both).message().find("medium.direct:"), std::string::npos);

  MediumDescription g;
  g.direct = DirectOptics{Spectrum(1.0), Spectrum(0.0), Spectrum(1.0)};
  EXPECT_EQ(Error(g).message(), "medium.direct.g: must be in (-1, 1) at every band, got 1 at 500 nm");

  MediumDescription mie_range;  // x far beyond the solver's 2e4
  mie_range.particles.push_back(Mono(1.5, 0.0, 5000.0, 1e-9));
  const Status s = Error(mie_range);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("medium.particles[0]:", 0), 0u) << s.message();

  MediumComputeOptions opt;
  opt.bands = {0, 40};
  auto bands = ComputeMediumOptics(MediumDescription{}, SpectralGrid(), opt);
  ASSERT_FALSE(bands.ok());
  EXPECT_NE(bands.status().message().find("bands: index 40"), std::string::npos);
  opt.bands = {3, 3};
  EXPECT_FALSE(ComputeMediumOptics(MediumDescription{}, SpectralGrid(), opt).ok());
  opt.bands = {};
  opt.field = "job.medium";
  EXPECT_EQ(ComputeMediumOptics(m, SpectralGrid(), opt).status().message(),
            "job.medium.particles[0].radius_um: must be > 0, got -1");
}

}  // namespace
}  // namespace weft

namespace weft {
namespace {

TEST(Medium, LogNormalAgreesWithTheMieModulesIndependentQuadrature) {
  // core/mie's ComputeLogNormal (trapezoid with interval doubling to 1e-6, its own range rule) is
  // an implementation independent of the medium's fixed-spacing quadrature.
  struct Case {
    double n, k, r_med, sigma_g, wl;
  };
  for (const Case& c : {Case{1.0, 0.0, 0.5, 1.5, 550}, Case{2.6, 0.0, 0.12, 1.4, 450},
                        Case{1.6, 1e-3, 0.3, 1.6, 650}, Case{1.53, 0.0, 0.01, 1.8, 400}}) {
    MediumDescription m;
    ParticlePopulation p = Mono(c.n, c.k, 0.0, 1.0);
    p.size.kind = ParticleSize::Kind::kLogNormal;
    p.size.median_radius_um = c.r_med;
    p.size.sigma_g = c.sigma_g;
    m.particles.push_back(p);
    const BandOptics b = Compute(m, Grid({c.wl})).bands[0];
    mie::LogNormal dist;
    dist.median_radius_um = c.r_med;
    dist.geometric_sd = c.sigma_g;
    const std::vector<double> mus{-0.5, 0.0, 0.5, 0.9};
    auto ref = mie::ComputeLogNormal(dist, {c.n / m.host_index, c.k / m.host_index}, c.wl, m.host_index, mus);
    ASSERT_TRUE(ref.ok()) << ref.status().ToString();
    EXPECT_NEAR(b.sigma_s, ref->csca_um2, 1e-5 * ref->csca_um2) << c.n << " " << c.r_med;
    EXPECT_NEAR(b.sigma_a, ref->cabs_um2, 1e-5 * ref->cabs_um2 + 1e-300) << c.n << " " << c.r_med;
    EXPECT_NEAR(b.populations[0].g, ref->g, 1e-5) << c.n << " " << c.r_med;
    EXPECT_NEAR(b.g, ref->g, 1e-4) << c.n << " " << c.r_med;  // the tabulated g
    for (size_t j = 0; j < mus.size(); ++j) {
      EXPECT_NEAR(b.phase->Eval(mus[j]), ref->phase[j], 1e-3 * ref->phase[j]) << "mu=" << mus[j];
    }
  }
}

}  // namespace
}  // namespace weft

namespace weft {
namespace {

TEST(Medium, ThreadsGiveIdenticalResults) {
  MediumDescription m;
  m.particles.push_back(Mono(1.53, 0.001, 0.3, 0.01));
  ParticlePopulation ln = Mono(1.0, 0.0, 0.0, 0.005);
  ln.size.kind = ParticleSize::Kind::kLogNormal;
  ln.size.median_radius_um = 0.2;
  ln.size.sigma_g = 1.4;
  m.particles.push_back(ln);
  const SpectralGrid grid = Grid({400, 450, 500, 550, 600, 650, 700});
  MediumComputeOptions one, two;
  two.threads = 2;
  const MediumOptics a = Compute(m, grid, one), b = Compute(m, grid, two);
  ASSERT_EQ(a.bands.size(), b.bands.size());
  EXPECT_EQ(a.stats.mie_calls, b.stats.mie_calls);
  EXPECT_EQ(a.stats.mie_angles, b.stats.mie_angles);
  for (size_t i = 0; i < a.bands.size(); ++i) {
    EXPECT_EQ(a.bands[i].band_index, b.bands[i].band_index);
    EXPECT_EQ(a.bands[i].sigma_s, b.bands[i].sigma_s);
    EXPECT_EQ(a.bands[i].sigma_a, b.bands[i].sigma_a);
    EXPECT_EQ(a.bands[i].g, b.bands[i].g);
    for (double mu : {-1.0, 0.0, 0.77, 1.0}) EXPECT_EQ(a.bands[i].phase->Eval(mu), b.bands[i].phase->Eval(mu));
    EXPECT_EQ(a.bands[i].phase->SampleCosTheta(0.123), b.bands[i].phase->SampleCosTheta(0.123));
  }
  // An error is reported the same way (the first failing band in order) whatever the threads.
  MediumDescription bad = m;
  bad.particles[0].k = *Spectrum::FromSamples({400, 700}, {0.01, -0.01});
  const Status e1 = ComputeMediumOptics(bad, grid, one).status(), e2 = ComputeMediumOptics(bad, grid, two).status();
  EXPECT_FALSE(e1.ok());
  EXPECT_EQ(e1.message(), e2.message());
  two.threads = 0;
  EXPECT_EQ(ComputeMediumOptics(m, grid, two).status().message(), "threads: must be in [1, 256], got 0");
}

}  // namespace
}  // namespace weft
