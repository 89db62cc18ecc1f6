// SpectralPhaseTable's guide tables only narrow its searches: sampling still inverts the table's
// CDF (checked against Henyey-Greenstein's closed-form inverse, at and around every guide point)
// and evaluation still interpolates between the right nodes.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/medium/phase.h"
#include "core/thread/spectral_phase.h"

namespace weft::thread {
namespace {

// A density that vanishes on mu in (-0.6, -0.5) and in (0.2, 0.3) (intervals of zero probability,
// whose CDF does not increase), and one that vanishes at mu = -1 (p ~ 1 + mu).
struct Gappy final : PhaseFunction {
  double Eval(double mu) const override { return (mu > -0.6 && mu < -0.5) || (mu > 0.2 && mu < 0.3) ? 0.0 : 1.0 + mu * mu; }
  double SampleCosTheta(double) const override { return 0.0; }
  double MeanCosine() const override { return 0.0; }
  std::string ToString() const override { return "Gappy"; }
};
struct Forward final : PhaseFunction {
  double Eval(double mu) const override { return (1.0 + mu) / (4 * kPi); }
  double SampleCosTheta(double) const override { return 0.0; }
  double MeanCosine() const override { return 1.0 / 3.0; }
  std::string ToString() const override { return "Forward"; }
};

TEST(SpectralPhaseGuide, SampleInvertsTheCdfAtEveryGuidePoint) {
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {std::make_shared<HenyeyGreensteinPhase>(0.85),
                                                             std::make_shared<HenyeyGreensteinPhase>(-0.3),
                                                             std::make_shared<HenyeyGreensteinPhase>(0.0)};
  auto t = SpectralPhaseTable::Build(phases);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  for (size_t b = 0; b < phases.size(); ++b) {
    double prev = -2;
    for (int j = 0; j <= 4096; ++j) {
      for (int d = -1; d <= 1; ++d) {
        double u = j / 4096.0;
        if (d < 0) u = std::nextafter(u, -1.0);
        if (d > 0) u = std::nextafter(u, 2.0);
        if (u < 0 || u >= 1) continue;
        const double mu = t->Sample(b, u);
        EXPECT_GE(mu, prev) << "band " << b << " u " << u;  // monotone across guide bins
        prev = mu;
        // The table is the piecewise-linear interpolant of the source: its inverse CDF is within
        // a small multiple of the node spacing (<= 1.6e-3 in mu) of the source's.
        EXPECT_NEAR(mu, phases[b]->SampleCosTheta(u), 2e-4) << "band " << b << " u " << u;
      }
    }
  }
}

TEST(SpectralPhaseGuide, EvalInterpolatesAtEveryGuidePoint) {
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {std::make_shared<HenyeyGreensteinPhase>(0.9),
                                                             std::make_shared<HenyeyGreensteinPhase>(0.2)};
  auto t = SpectralPhaseTable::Build(phases);
  ASSERT_TRUE(t.ok());
  double out[2];
  for (int j = 0; j <= 8192; ++j) {
    for (double mu : {-1.0 + j / 4096.0, std::nextafter(-1.0 + j / 4096.0, -2.0)}) {
      if (mu < -1 || mu > 1) continue;
      t->EvalAll(mu, out);
      for (size_t b = 0; b < 2; ++b) {
        EXPECT_EQ(out[b], t->Eval(b, mu));
        EXPECT_NEAR(out[b], phases[b]->Eval(mu), 2e-3 * phases[b]->Eval(mu)) << b << " " << mu;
      }
    }
  }
}

TEST(SpectralPhaseGuide, SampleRowsGivesTheSampleAndEvalAllBitForBit) {
  // The tracer's fused loops use SampleRows/Locate instead of Sample + EvalAll: the same mu and
  // the same interpolated densities, bit for bit (at and around the guide points and at random u).
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {std::make_shared<HenyeyGreensteinPhase>(0.95),
                                                             std::make_shared<HenyeyGreensteinPhase>(0.5),
                                                             std::make_shared<HenyeyGreensteinPhase>(-0.2)};
  auto t = SpectralPhaseTable::Build(phases);
  ASSERT_TRUE(t.ok());
  std::vector<double> us;
  for (int j = 0; j <= 8192; ++j) {
    const double u = j / 8192.0;
    for (double v : {u, std::nextafter(u, -1.0), std::nextafter(u, 2.0), u + 0.37 / 8192.0})
      if (v >= 0 && v < 1) us.push_back(v);
  }
  double out[3];
  for (size_t b = 0; b < phases.size(); ++b) {
    for (double u : us) {
      SpectralPhaseTable::Rows rows;
      const double mu = t->SampleRows(b, u, &rows);
      ASSERT_EQ(mu, t->Sample(b, u)) << b << " " << u;
      t->EvalAll(mu, out);
      const SpectralPhaseTable::Rows loc = t->Locate(mu);
      for (size_t k = 0; k < phases.size(); ++k) {
        ASSERT_EQ(rows.v0[k] * (1 - rows.t) + rows.v1[k] * rows.t, out[k]) << b << " " << u << " " << k;
        ASSERT_EQ(loc.v0[k] * (1 - loc.t) + loc.v1[k] * loc.t, out[k]);
      }
    }
  }
}

TEST(SpectralPhaseGuide, SampleBatchAndRowsAtGiveSampleRowsBitForBit) {
  // The tracer's rouletted forced exits sample first (SampleBatch: mu and its interval) and read
  // the rows only for survivors (RowsAt): the same mu and rows as SampleRows, bit for bit, for
  // batches of every size up to 16 (at and around the guide points and at random u).
  // Also every branch of the solve (done 4 per vector in SampleBatch): isotropic (the linear
  // case), and a density that vanishes on mu in (-0.6, -0.5) and in (0.2, 0.3) (intervals of zero
  // probability, whose cdf does not increase, and the quadratic at both slopes' signs).
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {std::make_shared<HenyeyGreensteinPhase>(0.95),
                                                             std::make_shared<HenyeyGreensteinPhase>(-0.2),
                                                             std::make_shared<IsotropicPhase>(),
                                                             std::make_shared<Gappy>()};
  auto t = SpectralPhaseTable::Build(phases);
  ASSERT_TRUE(t.ok());
  std::vector<double> us;
  for (int j = 0; j <= 4096; ++j) {
    const double u = j / 4096.0;
    for (double v : {u, std::nextafter(u, -1.0), std::nextafter(u, 2.0), u + 0.37 / 4096.0})
      if (v >= 0 && v < 1) us.push_back(v);
  }
  Rng rng(2, 0, 0);
  for (int i = 0; i < 20000; ++i) us.push_back(rng.Uniform());
  for (size_t b = 0; b < phases.size(); ++b) {
    for (size_t at = 0; at < us.size();) {
      const size_t count = std::min<size_t>(1 + at % 16, us.size() - at);
      double mu[16];
      uint32_t lo[16];
      t->SampleBatch(b, &us[at], count, mu, lo);
      for (size_t i = 0; i < count; ++i) {
        SpectralPhaseTable::Rows want;
        ASSERT_EQ(mu[i], t->SampleRows(b, us[at + i], &want)) << us[at + i];
        const SpectralPhaseTable::Rows got = t->RowsAt(b, mu[i], lo[i]);
        ASSERT_EQ(got.v0, want.v0);
        ASSERT_EQ(got.v1, want.v1);
        ASSERT_EQ(got.t, want.t);
      }
      at += count;
    }
  }
}

TEST(SpectralPhaseGuide, ZeroDensityAtTheFirstNodeSamplesItAtUZero) {
  // A density that vanishes at mu = -1 (p ~ 1 + mu): u = 0 lies on that node, where the solve's
  // quadratic is 0 / 0; the sample is the node itself (the lattice of forced directions can
  // give u = 0 exactly), in the scalar path and in SampleBatch's vectors.
  auto t = SpectralPhaseTable::Build({std::make_shared<Forward>()});
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->Sample(0, 0.0), -1.0);
  double u[4] = {0.0, 1e-300, 0x1.0p-53, 0.5}, mu[4];
  uint32_t lo[4];
  t->SampleBatch(0, u, 4, mu, lo);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(std::isfinite(mu[i])) << i;
    EXPECT_EQ(mu[i], t->Sample(0, u[i])) << i;
  }
  EXPECT_EQ(mu[0], -1.0);
  EXPECT_NEAR(mu[3], std::sqrt(2.0) - 1.0, 1e-3);  // CDF (1 + mu)^2 / 4 = 1/2
}


// The sampling as it was before the guides and the batch (a search of the whole CDF, the interval's
// coefficients by the expressions the table once stored): Sample and SampleBatch must give its mu
// bit for bit, and SampleBatch its interval.
double ReferenceSample(const SpectralPhaseTable& t, size_t b, double u, size_t* lo_out) {
  const size_t n = t.nodes();
  size_t pos = 0;
  while (pos < n && !(u < t.NodeCdf(b, pos))) ++pos;  // upper_bound over all nodes
  const size_t lo = pos == 0 ? 0 : std::min(pos - 1, n - 2);
  *lo_out = lo;
  const double c0 = t.NodeCdf(b, lo), c1 = t.NodeCdf(b, lo + 1), v0 = t.NodeDensity(b, lo);
  const double dm = t.NodeMu(lo + 1) - t.NodeMu(lo);
  const double a = 0.5 * (t.NodeDensity(b, lo + 1) - v0) / dm;
  const double target = (u - c0) / kTwoPi;
  if (!(c1 > c0)) return t.NodeMu(lo);
  double s;
  if (std::abs(a) * dm < 1e-12 * std::max(v0, 1e-300)) {
    s = target / v0;
  } else {
    const double disc = std::max(0.0, v0 * v0 + 4 * a * target);
    s = 2 * target / (v0 + std::sqrt(disc));
  }
  return Clamp(t.NodeMu(lo) + (s > 0 ? std::min(s, dm) : 0.0), -1.0, 1.0);
}

TEST(SpectralPhaseGuide, SampleAndSampleBatchMatchTheWholeTableSearch) {
  // Bands whose CDF guide bins hold no node, one, or hundreds (HG 0.999's forward peak puts most
  // nodes in a few bins), zero-density intervals and a zero density at the first node.
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {
      std::make_shared<HenyeyGreensteinPhase>(0.999), std::make_shared<HenyeyGreensteinPhase>(0.9),
      std::make_shared<HenyeyGreensteinPhase>(-0.5),  std::make_shared<IsotropicPhase>(),
      std::make_shared<Gappy>(),                      std::make_shared<Forward>()};
  auto t = SpectralPhaseTable::Build(phases);
  ASSERT_TRUE(t.ok());
  for (size_t b = 0; b < phases.size(); ++b) {
    std::vector<double> us = {0.0, 1e-300, 0x1.0p-53, std::nextafter(1.0, 0.0), 0.5, -0.25, 1.0, 1.5};
    for (size_t i = 0; i < t->nodes(); ++i) {  // every node's CDF value and its neighbours
      const double c = t->NodeCdf(b, i);
      for (double v : {c, std::nextafter(c, -1.0), std::nextafter(c, 2.0)})
        if (v >= 0 && v < 1) us.push_back(v);
    }
    for (int j = 0; j <= 4096; ++j) {  // the guide points and their neighbours
      const double g = j / 4096.0;
      for (double v : {g, std::nextafter(g, -1.0), std::nextafter(g, 2.0)})
        if (v >= 0 && v < 1) us.push_back(v);
    }
    Rng rng(11, b, 0);
    for (int i = 0; i < 20000; ++i) us.push_back(rng.Uniform());
    for (int c = 0; c < 200; ++c) {  // the forced directions' lattice: frac(i / 64 + U), in order
      const double shift = rng.Uniform();
      for (int i = 0; i < 64; ++i) {
        const double v = i / 64.0 + shift;
        us.push_back(v >= 1.0 ? v - 1.0 : v);
      }
    }
    for (size_t at = 0; at < us.size();) {
      const size_t count = std::min<size_t>(at % 3 == 0 ? 16 : 1 + at % 16, us.size() - at);
      double mu[16];
      uint32_t lo[16];
      t->SampleBatch(b, &us[at], count, mu, lo);
      for (size_t i = 0; i < count; ++i) {
        const double u = us[at + i];
        size_t want_lo;
        const double want = ReferenceSample(*t, b, u, &want_lo);
        ASSERT_EQ(std::bit_cast<uint64_t>(t->Sample(b, u)), std::bit_cast<uint64_t>(want)) << b << " " << u;
        ASSERT_EQ(std::bit_cast<uint64_t>(mu[i]), std::bit_cast<uint64_t>(want)) << b << " " << u;
        ASSERT_EQ(lo[i], want_lo) << b << " " << u;
      }
      at += count;
    }
  }
}

TEST(SpectralPhaseGuide, LargeTablesSearchEveryBinAndStillMatch) {
  // More than 2^14 + 1 nodes: the batch guide's 14-bit intervals do not fit, every bin is searched.
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {std::make_shared<HenyeyGreensteinPhase>(0.99),
                                                             std::make_shared<HenyeyGreensteinPhase>(0.3)};
  auto t = SpectralPhaseTable::Build(phases, 20000);
  ASSERT_TRUE(t.ok());
  ASSERT_GT(t->nodes(), (size_t{1} << 14) + 1);
  for (size_t b = 0; b < phases.size(); ++b) {
    std::vector<double> us = {0.0, std::nextafter(1.0, 0.0), 1.0};
    for (size_t i = 0; i < t->nodes(); i += 37) us.push_back(t->NodeCdf(b, i));
    Rng rng(12, b, 0);
    for (int i = 0; i < 1000; ++i) us.push_back(rng.Uniform());
    for (size_t at = 0; at < us.size(); at += 16) {
      const size_t count = std::min<size_t>(16, us.size() - at);
      double mu[16];
      uint32_t lo[16];
      t->SampleBatch(b, &us[at], count, mu, lo);
      for (size_t i = 0; i < count; ++i) {
        size_t want_lo;
        const double want = ReferenceSample(*t, b, us[at + i], &want_lo);
        ASSERT_EQ(std::bit_cast<uint64_t>(mu[i]), std::bit_cast<uint64_t>(want)) << b << " " << us[at + i];
        ASSERT_EQ(std::bit_cast<uint64_t>(t->Sample(b, us[at + i])), std::bit_cast<uint64_t>(want));
        ASSERT_EQ(lo[i], want_lo);
      }
    }
  }
}

}  // namespace
}  // namespace weft::thread
