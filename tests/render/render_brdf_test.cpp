// RenderBrdf: Sample/Pdf chi-square against the pdf integrated over cells, the estimator
// E[f |cos| / pdf] against the exact integral of Eval (nearest) |cos|, the shared early-outs,
// RGB of a grey table, and the in-memory EXR read against the file read.
#include "core/render/render_brdf.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "core/io/exr_brdf.h"
#include "core/spectral/spectrum.h"
#include "tests/support/stats.h"

namespace weft::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A fabric-convention table with a smooth, anisotropic, strongly peaked f (a specular-ish lobe
// around the mirror direction plus a diffuse part), some all-zero incident bins (grazing light),
// and band-dependent values.
TabulatedBrdf LobeTable(int n_theta, int n_phi, std::vector<double> wl = {450, 550, 650}) {
  BrdfMetadata m;
  m.wavelengths_nm = wl;
  m.convention = kFabricConvention;
  auto t = TabulatedBrdf::Create(BrdfGrid::FabricGrid(n_theta, n_phi), m);
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  const auto& g = t->grid();
  auto v = t->mutable_values();
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi)
      for (size_t to = 0; to < g.theta_out.bins(); ++to)
        for (size_t po = 0; po < g.phi_out.bins(); ++po) {
          const Vec3 wi = t->IncidentDirection(ti, pi), wo = t->OutgoingDirection(to, po);
          const Vec3 mirror(-wi.x, -wi.y, wi.z);
          const double c = wo.x * mirror.x + wo.y * mirror.y + wo.z * mirror.z;
          for (size_t k = 0; k < wl.size(); ++k) {
            double f = (0.1 + 0.1 * k) / kPi + 2.0 * std::pow(std::max(0.0, c), 20) * (1 + 0.5 * wi.x);
            if (ti + 1 == g.theta_in.bins()) f = 0;  // grazing incidence: no data
            v[t->Index(ti, pi, to, po, k)] = static_cast<float>(f);
          }
        }
  return std::move(*t);
}

TEST(RenderBrdf, SampleMatchesPdfChiSquare) {
  const auto rb = RenderBrdf::FromTable(LobeTable(6, 12));
  ASSERT_TRUE(rb.ok()) << rb.status().ToString();
  const auto& g = rb->table().grid();
  // Cells: each incident bin split 2 x 2 (in cos theta and phi), so every cell lies in one bin and
  // its expected probability is exactly P(bin) * Omega_cell / Omega_bin.
  const int sub = 2;
  const int n_wo = 4;
  const Vec3 wos[n_wo] = {DirectionFromAngles(0.3, 0.2), DirectionFromAngles(1.1, 2.5),
                          DirectionFromAngles(0.7, 4.0), DirectionFromAngles(2.2, 1.0)};  // last: transmission
  const double alpha = weft::testing::SidakAlpha(1e-3, n_wo);
  for (int w = 0; w < n_wo; ++w) {
    const Vec3 wo = wos[w];
    const size_t n_ti = g.theta_in.bins(), n_pi = g.phi_in.bins();
    std::vector<double> obs(n_ti * n_pi * sub * sub, 0.0), expd(obs.size(), 0.0);
    Rng rng(42, static_cast<uint64_t>(w), 0);
    const int N = 400000;
    for (int s = 0; s < N; ++s) {
      auto smp = rb->Sample(wo, {rng.Uniform(), rng.Uniform()});
      ASSERT_TRUE(smp.has_value());
      ASSERT_GT(smp->pdf, 0) << smp->ToString();
      if (s < 2000) {
        ASSERT_NEAR(smp->pdf, rb->Pdf(wo, smp->wi), 1e-9 * smp->pdf) << smp->ToString();
        ASSERT_NEAR(std::sqrt(smp->wi.x * smp->wi.x + smp->wi.y * smp->wi.y + smp->wi.z * smp->wi.z), 1.0, 1e-12);
      }
      double t, p;
      AnglesFromDirection(smp->wi, &t, &p);
      const int ti = g.theta_in.Find(t), pi = g.phi_in.Find(p);
      ASSERT_GE(ti, 0);
      ASSERT_GE(pi, 0);
      const double ca = std::cos(g.theta_in.edges()[ti]), cb = std::cos(g.theta_in.edges()[ti + 1]);
      const int ct = std::min(sub - 1, static_cast<int>((std::cos(t) - ca) / (cb - ca) * sub));
      double ph = p;
      while (ph < g.phi_in.edges()[pi]) ph += 2 * kPi;
      while (ph >= g.phi_in.edges()[pi + 1]) ph -= 2 * kPi;
      const int cp = std::clamp(static_cast<int>((ph - g.phi_in.edges()[pi]) /
                                                 (g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi]) * sub), 0, sub - 1);
      obs[((ti * n_pi + pi) * sub + ct) * sub + cp] += 1;
    }
    // Expected from Pdf at the bin centre (the pdf is constant on a bin) times the cell's solid angle.
    for (size_t ti = 0; ti < n_ti; ++ti)
      for (size_t pi = 0; pi < n_pi; ++pi) {
        const double pdf = rb->Pdf(wo, rb->table().IncidentDirection(ti, pi));
        const double omega = (std::cos(g.theta_in.edges()[ti]) - std::cos(g.theta_in.edges()[ti + 1])) *
                             (g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi]);
        for (int c = 0; c < sub * sub; ++c) expd[(ti * n_pi + pi) * sub * sub + c] = N * pdf * omega / (sub * sub);
      }
    const auto r = weft::testing::Chi2Test(obs, expd);
    EXPECT_GT(r.p_value, alpha) << "wo #" << w << ": samples do not follow Pdf: " << r.ToString();
  }
}

// E[f |cos theta_i| / pdf] over the sampler is the integral of f |cos theta_i| d omega_i; with
// nearest-bin Eval that integral is exact: sum over bins of f_bin * integral of |cos| over the bin.
// Tolerance: 5 standard errors of the mean (sample variance, 2e5 samples, fixed seed).
TEST(RenderBrdf, ImportanceEstimateMatchesIntegralOfEval) {
  auto table = LobeTable(6, 12);
  const auto rb = RenderBrdf::FromTable(table, BrdfInterpolation::kNearest);
  ASSERT_TRUE(rb.ok());
  const auto& g = table.grid();
  for (const Vec3 wo : {DirectionFromAngles(0.4, 0.5), DirectionFromAngles(1.3, 3.3)}) {
    for (size_t band = 0; band < 3; ++band) {
      double exact = 0;
      for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
        for (size_t pi = 0; pi < g.phi_in.bins(); ++pi) {
          const double a = g.theta_in.edges()[ti], b = g.theta_in.edges()[ti + 1];
          const double cosint = 0.5 * (std::sin(b) * std::sin(b) - std::sin(a) * std::sin(a)) *
                                (g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi]);
          exact += rb->Eval(table.IncidentDirection(ti, pi), wo, band) * cosint;
        }
      Rng rng(7, band, 1);
      const int N = 200000;
      double sum = 0, sum2 = 0;
      for (int s = 0; s < N; ++s) {
        auto smp = rb->Sample(wo, {rng.Uniform(), rng.Uniform()});
        ASSERT_TRUE(smp.has_value());
        const double w = rb->Eval(smp->wi, wo, band) * std::fabs(smp->wi.z) / smp->pdf;
        sum += w, sum2 += w * w;
      }
      const double mean = sum / N, se = std::sqrt(std::max(0.0, sum2 / N - mean * mean) / N);
      EXPECT_NEAR(mean, exact, 5 * se + 1e-12) << "band " << band << " se " << se;
      EXPECT_GT(exact, 0);
    }
  }
}

TEST(RenderBrdf, EarlyOutsAgree) {
  // Thread convention: outgoing upper hemisphere only; wo below it has no sample, Pdf 0, Eval 0.
  BrdfMetadata m;
  m.wavelengths_nm = {550};
  m.convention = kThreadConvention;
  auto t = TabulatedBrdf::Create(BrdfGrid::ThreadGrid(4, 8), m);
  ASSERT_TRUE(t.ok());
  for (auto& v : t->mutable_values()) v = 0.3f;
  auto rb = RenderBrdf::FromTable(std::move(*t));
  ASSERT_TRUE(rb.ok());
  const Vec3 below = DirectionFromAngles(2.0, 1.0), wi = DirectionFromAngles(0.5, 0.5);
  EXPECT_FALSE(rb->Sample(below, {0.5, 0.5}).has_value());
  EXPECT_EQ(rb->Pdf(below, wi), 0.0);
  EXPECT_EQ(rb->Eval(wi, below, 0), 0.0);
  // An outgoing bin whose incident row is all zero: no sample, Pdf 0, Eval 0.
  auto z = TabulatedBrdf::Create(BrdfGrid::FabricGrid(4, 8), m);
  ASSERT_TRUE(z.ok());
  auto rz = RenderBrdf::FromTable(std::move(*z));
  ASSERT_TRUE(rz.ok());
  const Vec3 up = DirectionFromAngles(0.5, 0.5);
  EXPECT_FALSE(rz->Sample(up, {0.3, 0.7}).has_value());
  EXPECT_EQ(rz->Pdf(up, wi), 0.0);
  EXPECT_EQ(rz->Eval(wi, up, 0), 0.0);
  // Sampled directions never leave the incident range (fabric: upper hemisphere).
  auto rl = RenderBrdf::FromTable(LobeTable(6, 12));
  ASSERT_TRUE(rl.ok());
  Rng rng(3);
  for (int s = 0; s < 10000; ++s) {
    auto smp = rl->Sample(up, {rng.Uniform(), rng.Uniform()});
    ASSERT_TRUE(smp.has_value());
    EXPECT_GE(smp->wi.z, -1e-12);
  }
}

// A spectrally flat table (the default 33-band grid) is grey in linear sRGB: f (1, 1, 1) within
// the 2e-4 of the D65 table white against the sRGB matrix white (docs/colour.md).
TEST(RenderBrdf, FlatSpectrumIsGrey) {
  BrdfMetadata m;
  m.wavelengths_nm = SpectralGrid().wavelengths();
  m.convention = kFabricConvention;
  auto t = TabulatedBrdf::Create(BrdfGrid::FabricGrid(3, 6), m);
  ASSERT_TRUE(t.ok());
  for (auto& v : t->mutable_values()) v = static_cast<float>(1 / kPi);
  auto rb = RenderBrdf::FromTable(std::move(*t));
  ASSERT_TRUE(rb.ok());
  const Rgb c = rb->EvalRgb(DirectionFromAngles(0.3, 0.1), DirectionFromAngles(0.6, 2.0));
  const double f = static_cast<float>(1 / kPi);
  EXPECT_NEAR(c.r, f, 2e-4 * f) << c.ToString();
  EXPECT_NEAR(c.g, f, 2e-4 * f) << c.ToString();
  EXPECT_NEAR(c.b, f, 2e-4 * f) << c.ToString();
}

TEST(RenderBrdf, LoadsFileAndMemoryIdentically) {
  const auto table = LobeTable(3, 6);
  const std::string path = ::testing::TempDir() + "/render_brdf_test.exr";
  ASSERT_TRUE(WriteBrdfExr(table, path).ok());
  auto from_file = RenderBrdf::Load(path);
  ASSERT_TRUE(from_file.ok()) << from_file.status().ToString();
  std::ifstream in(path, std::ios::binary);
  std::stringstream buf;
  buf << in.rdbuf();
  auto mem = ReadBrdfExrFromMemory(buf.str(), "memory");
  ASSERT_TRUE(mem.ok()) << mem.status().ToString();
  EXPECT_TRUE(std::equal(mem->values().begin(), mem->values().end(), table.values().begin()));
  EXPECT_EQ(mem->grid(), table.grid());
  EXPECT_EQ(mem->metadata(), table.metadata());
  // Truncated bytes are an error, not a crash.
  auto bad = ReadBrdfExrFromMemory(buf.str().substr(0, buf.str().size() / 2), "half");
  EXPECT_FALSE(bad.ok());
  auto junk = ReadBrdfExrFromMemory("not an exr", "junk");
  EXPECT_EQ(junk.status().code(), StatusCode::kInvalidArgument);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace weft::render
