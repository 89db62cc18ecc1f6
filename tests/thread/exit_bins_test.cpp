// The beam estimator's trigonometry-free bins (core/thread/estimators.h, ExitBins) against the
// exact ones (IncidentBin / OutgoingBin and floor(acos(z) / pi * n)), and the beam estimator's
// private per-worker tables: the same bits for 1, 2 and 3 threads.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/thread/estimators.h"
#include "tests/thread/beam_test_job.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread::internal {
namespace {

Vec3 RandomUnit(Rng& rng) {
  const double z = 2 * rng.Uniform() - 1, phi = 2 * kPi * rng.Uniform();
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// w moved by about `eps` in a random direction, renormalised.
Vec3 Perturbed(const Vec3& w, double eps, Rng& rng) { return Normalize(w + RandomUnit(rng) * eps); }

int Combined(const AxisBins& b, const BrdfAxis& phi) {
  return b.t < 0 ? -1 : b.t * static_cast<int>(phi.bins()) + b.p;
}

struct Counts {
  long sure = 0, unsure = 0;
};

// Fast answers, when sure, equal the exact functions at w and at vectors within 1e-12 of w.
void CheckDirection(const ExitBins& bins, const BrdfGrid& g, const Vec3& w, Rng& rng, Counts* n) {
  AxisBins fi, fo;
  const bool si = bins.Incident(w, &fi), so = bins.Outgoing(w, &fo);
  for (int k = 0; k < 3; ++k) {
    const Vec3 v = k == 0 ? w : Perturbed(w, 1e-12, rng);
    if (si) {
      ASSERT_EQ(Combined(fi, g.phi_in), IncidentBin(g, v)) << "incident w=" << w.ToString() << " k=" << k;
      ASSERT_EQ(Combined(bins.IncidentExact(v), g.phi_in), IncidentBin(g, v));
    }
    if (so) {
      ASSERT_EQ(Combined(fo, g.phi_out), OutgoingBin(g, v)) << "outgoing w=" << w.ToString() << " k=" << k;
      ASSERT_EQ(Combined(bins.OutgoingExact(v), g.phi_out), OutgoingBin(g, v));
    }
  }
  (si ? n->sure : n->unsure)++;
  (so ? n->sure : n->unsure)++;
}

std::vector<BrdfGrid> Grids() {
  std::vector<BrdfGrid> gs = {BrdfGrid::ThreadGrid(9, 36), BrdfGrid::ThreadGrid(3, 8)};
  // Phi bins centred on 0, a non-uniform theta axis.
  gs.push_back({BrdfAxis::UniformTheta(0, kPi, 18), BrdfAxis::UniformPhi(36, -5 * kPi / 180),
                *BrdfAxis::Theta({0, 0.1, 0.5, 1.0, 1.3, 0.5 * kPi}), BrdfAxis::UniformPhi(12, -kPi / 12)});
  return gs;
}

TEST(ExitBins, RandomDirectionsGetTheExactBins) {
  Rng rng(11, 0, 0);
  for (const BrdfGrid& g : Grids()) {
    const ExitBins bins(g, 2 * g.theta_out.bins());
    Counts n;
    for (int i = 0; i < 100000; ++i) {
      CheckDirection(bins, g, RandomUnit(rng), rng, &n);
      if (HasFatalFailure()) return;
    }
    // The fast path answers almost always (a 1e-5 atan2 guess misses near phi edges).
    EXPECT_LT(n.unsure, 2e-3 * (n.sure + n.unsure)) << g.phi_in.ToString();
  }
}

TEST(ExitBins, DirectionsAtAndNearEdgesGetTheExactBins) {
  Rng rng(12, 0, 0);
  for (const BrdfGrid& g : Grids()) {
    const ExitBins bins(g, 2 * g.theta_out.bins());
    Counts n;
    for (const BrdfAxis* theta : {&g.theta_in, &g.theta_out}) {
      for (const BrdfAxis* phi : {&g.phi_in, &g.phi_out}) {
        for (double te : theta->edges()) {
          for (double pe : phi->edges()) {
            for (double dt : {0.0, 1e-13, -1e-13, 1e-11, -1e-11, 1e-9, -1e-9, 1e-6}) {
              for (double dp : {0.0, 1e-13, -1e-13, 1e-11, -1e-11, 1e-9, -1e-9, 1e-6}) {
                CheckDirection(bins, g, DirectionFromAngles(Clamp(te + dt, 0, kPi), pe + dp), rng, &n);
                if (HasFatalFailure()) return;
              }
            }
          }
        }
      }
    }
    EXPECT_GT(n.sure, 0);
    EXPECT_GT(n.unsure, 0);  // directions on the edges do need the exact functions
  }
}

TEST(ExitBins, CrossSectionBinIsFloorOfAcos) {
  Rng rng(13, 0, 0);
  for (size_t nc : {size_t{6}, size_t{18}, size_t{36}}) {
    const ExitBins bins(BrdfGrid::ThreadGrid(9, 36), nc);
    auto check = [&](double z) {
      size_t b;
      const size_t exact = std::min(nc - 1, static_cast<size_t>(std::acos(Clamp(z, -1, 1)) / kPi * nc));
      ASSERT_EQ(bins.CrossExact(z), exact) << z;
      if (bins.Cross(z, &b)) {
        ASSERT_EQ(b, exact) << z;
        for (double e : {1e-12, -1e-12})
          ASSERT_EQ(b, std::min(nc - 1, static_cast<size_t>(std::acos(Clamp(z + e, -1, 1)) / kPi * nc))) << z;
      }
    };
    for (int i = 0; i < 100000; ++i) check(2 * rng.Uniform() - 1);
    for (size_t k = 0; k <= nc; ++k)
      for (double d : {0.0, 1e-13, -1e-13, 1e-11, -1e-11, 1e-9, -1e-9})
        check(std::cos(k * kPi / static_cast<double>(nc)) + d);
    check(1.0);
    check(-1.0);
  }
}

TEST(ExitBins, WideOrNonUniformPhiBinsFallBackToExact) {
  // Two phi bins of width pi: the cross-product check does not decide, the exact path does.
  const BrdfGrid g{BrdfAxis::UniformTheta(0, kPi, 4), BrdfAxis::UniformPhi(2), BrdfAxis::UniformTheta(0, 0.5 * kPi, 2),
                   *BrdfAxis::Phi({0, 0.1, 0.2, 3.0, 2 * kPi})};
  const ExitBins bins(g, 4);
  Rng rng(14, 0, 0);
  Counts n;
  for (int i = 0; i < 20000; ++i) {
    CheckDirection(bins, g, RandomUnit(rng), rng, &n);
    if (HasFatalFailure()) return;
  }
  EXPECT_GT(n.unsure, 0);
}

// Private per-worker tables (threads > 1) and the shared one (1 thread): the same bits, with
// forced exits and tally roulette (many records per photon, several rounds).
TEST(BeamTables, OneTwoAndThreeThreadsBitIdentical) {
  ThreadJob job = testing::SmallForcedBeamJob(12000);
  job.tally_roulette = 0.05;
  std::vector<ThreadResult> r;
  for (int threads : {1, 2, 3}) {
    job.threads = threads;
    auto res = RunThreadJob(job);
    ASSERT_TRUE(res.ok()) << res.status().ToString();
    r.push_back(*std::move(res));
  }
  for (size_t i = 1; i < r.size(); ++i) {
    ASSERT_EQ(r[0].volume.size(), r[i].volume.size());
    EXPECT_EQ(0, std::memcmp(r[0].volume.data(), r[i].volume.data(), r[0].volume.size() * sizeof(double))) << i;
    EXPECT_EQ(0, std::memcmp(r[0].volume_se.data(), r[i].volume_se.data(), r[0].volume.size() * sizeof(double)));
    EXPECT_EQ(r[0].cell_tallies, r[i].cell_tallies);
  }
  double sum = 0;
  for (double v : r[0].volume) sum += v;
  EXPECT_GT(sum, 0);
}

}  // namespace
}  // namespace weft::thread::internal
