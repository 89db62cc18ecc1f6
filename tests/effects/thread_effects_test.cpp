// Issue 7, "simulate only what the scene calls for", proven by counters on the thread engine:
// transmission off tallies no transmission cell, a pairs job tallies only its cells and traces only
// the inclinations of its wi's, and the RGB channels are the curve-weighted sums of the bands
// with the stated error propagation.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/thread/estimators.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::HgBand;

ThreadJob SmallJob() {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.1, 0.01, 0.6), HgBand(550, 0.08, 0.004, 0.5), HgBand(650, 0.05, 0.001, 0.3)};
  job.grid = BrdfGrid::ThreadGrid(3, 8);  // 30-degree theta bins: 6 x 8 incident, 3 x 8 outgoing
  job.accuracy.photons = 20000;
  job.photons_per_batch = 512;
  job.strata = 8;
  job.seed = 11;
  job.forced_exits = 2;
  return job;
}

// Rows (incident bins) whose theta_in lies above 90 degrees: the transmission cells.
bool TransmissionRow(const BrdfGrid& g, size_t ib) {
  return g.theta_in.edges()[ib / g.phi_in.bins()] >= 0.5 * kPi - 1e-12;
}

TEST(TransmissionEffect, OffTalliesNoTransmissionCellAndKeepsReflectionBitIdentical) {
  ThreadJob job = SmallJob();
  auto full = RunThreadJob(job);
  job.effects.transmission = false;
  auto refl = RunThreadJob(job);
  ASSERT_TRUE(full.ok() && refl.ok()) << full.status().ToString() << refl.status().ToString();
  const BrdfGrid& g = job.grid;
  const size_t n_out = g.outgoing_bins(), K = 3;
  ASSERT_EQ(refl->cell_tallies.size(), g.incident_bins() * n_out);
  uint64_t trans_full = 0, trans_off = 0, refl_full = 0, refl_off = 0;
  for (size_t c = 0; c < refl->cell_tallies.size(); ++c) {
    const bool t = TransmissionRow(g, c / n_out);
    (t ? trans_full : refl_full) += full->cell_tallies[c];
    (t ? trans_off : refl_off) += refl->cell_tallies[c];
  }
  EXPECT_GT(trans_full, 0u);        // the full job does tally light that crossed the thread
  EXPECT_EQ(trans_off, 0u);         // the counter: not one transmission tally
  EXPECT_EQ(refl_off, refl_full);   // every reflection tally is still made
  for (size_t c = 0; c < g.incident_bins() * n_out; ++c) {
    const bool t = TransmissionRow(g, c / n_out);
    EXPECT_EQ(refl->cell_selected[c], t ? 0 : 1);
    for (size_t k = 0; k < K; ++k) {
      if (t) {
        ASSERT_EQ(refl->volume[c * K + k], 0.0) << c;
      } else {
        // Same photons (the walk does not depend on the effect), same fixed-point sums.
        ASSERT_EQ(refl->volume[c * K + k], full->volume[c * K + k]) << c;
        ASSERT_EQ(refl->volume_se[c * K + k], full->volume_se[c * K + k]) << c;
      }
    }
  }
  EXPECT_EQ(refl->counters.collisions, full->counters.collisions);
  // The fractions are still reported: T of the job is what the table leaves out.
  double t_sum = 0;
  for (const FractionRow& f : refl->fractions) t_sum += f.transmitted;
  EXPECT_GT(t_sum, 0.0);
}

TEST(TransmissionEffect, RejectsTransmissionDirectionsWhenOff) {
  ThreadJob job = SmallJob();
  job.effects.transmission = false;
  job.effects.incident_directions = {DirectionFromAngles(2.0, 0.3)};  // theta 115 degrees
  auto r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("effects.incident_directions[0]"), std::string::npos) << r.status().ToString();
  job.effects.incident_directions.clear();
  job.effects.pairs = {{DirectionFromAngles(0.3, 0.1), DirectionFromAngles(0.2, 1.0)},
                       {DirectionFromAngles(1.8, 0.1), DirectionFromAngles(0.2, 1.0)}};
  r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("effects.pairs[1].wi"), std::string::npos) << r.status().ToString();
}

// Pairs with distinct wi cells and wo cells; folding off so that a tally's cell is the pair cell
// itself (with folding the canonical cell of its orbit is tallied, see the folded test below).
std::vector<ThreadEffects::Pair> ThreePairs() {
  return {{DirectionFromAngles(0.3, 0.4), DirectionFromAngles(0.8, 2.0)},
          {DirectionFromAngles(1.2, 1.0), DirectionFromAngles(0.2, 4.0)},
          {DirectionFromAngles(2.2, 5.0), DirectionFromAngles(1.3, 0.5)}};
}

TEST(PairsEffect, TalliesOnlyThePairCellsAndTracesOnlyTheirInclinations) {
  ThreadJob job = SmallJob();
  job.fold_symmetries = false;
  job.effects.pairs = ThreePairs();
  auto pairs = RunThreadJob(job);
  ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
  // The rows of the same wi's, every outgoing cell: the same photons (same inclination domain).
  ThreadJob rows = job;
  rows.effects.pairs.clear();
  for (const auto& p : job.effects.pairs) rows.effects.incident_directions.push_back(p.wi);
  auto row = RunThreadJob(rows);
  ASSERT_TRUE(row.ok());
  const BrdfGrid& g = job.grid;
  const size_t n_out = g.outgoing_bins(), K = 3;
  std::vector<uint8_t> want(g.incident_bins() * n_out, 0);
  for (const auto& p : job.effects.pairs)
    want[internal::IncidentBin(g, p.wi) * n_out + internal::OutgoingBin(g, p.wo)] = 1;
  int pair_cells = 0;
  uint64_t row_tallies = 0, pair_tallies = 0;
  for (size_t c = 0; c < want.size(); ++c) {
    pair_cells += want[c];
    EXPECT_EQ(pairs->cell_selected[c], want[c]) << c;
    row_tallies += row->cell_tallies[c];
    pair_tallies += pairs->cell_tallies[c];
    if (!want[c]) {
      ASSERT_EQ(pairs->cell_tallies[c], 0u) << "tally outside the pairs, cell " << c;
    } else {
      EXPECT_GT(pairs->cell_tallies[c], 0u) << c;
      EXPECT_EQ(pairs->cell_tallies[c], row->cell_tallies[c]) << c;
    }
    for (size_t k = 0; k < K; ++k) {
      ASSERT_EQ(pairs->volume[c * K + k], want[c] ? row->volume[c * K + k] : 0.0) << c;
      ASSERT_EQ(pairs->surface[c], want[c] ? row->surface[c] : 0.0) << c;
    }
  }
  EXPECT_EQ(pair_cells, 3);
  EXPECT_LT(pair_tallies * 5, row_tallies);  // 3 cells of 3 rows x 24: far fewer tallies
  EXPECT_EQ(pairs->counters.collisions, row->counters.collisions);
  int rows_selected = 0;
  for (uint8_t s : pairs->incident_selected) rows_selected += s;
  EXPECT_EQ(rows_selected, 3);
}

TEST(PairsEffect, FoldedPairCellsEqualTheRowJobAndOthersAreZero) {
  ThreadJob job = SmallJob();
  job.effects.pairs = ThreePairs();
  ThreadJob rows = job;
  rows.effects.pairs.clear();
  for (const auto& p : job.effects.pairs) rows.effects.incident_directions.push_back(p.wi);
  auto pairs = RunThreadJob(job);
  auto row = RunThreadJob(rows);
  ASSERT_TRUE(pairs.ok() && row.ok());
  const size_t n_out = job.grid.outgoing_bins(), K = 3;
  uint64_t pair_tallies = 0, row_tallies = 0;
  for (size_t c = 0; c < pairs->cell_selected.size(); ++c) {
    pair_tallies += pairs->cell_tallies[c];
    row_tallies += row->cell_tallies[c];
    for (size_t k = 0; k < K; ++k)
      ASSERT_EQ(pairs->volume[c * K + k], pairs->cell_selected[c] ? row->volume[c * K + k] : 0.0) << c;
  }
  EXPECT_GT(pair_tallies, 0u);
  EXPECT_LT(pair_tallies * 5, row_tallies);
  (void)n_out;
}

TEST(PairsEffect, ValidationNamesThePair) {
  ThreadJob job = SmallJob();
  job.effects.pairs = ThreePairs();
  job.effects.pairs[2].wo = Vec3(0, 0, -1);
  auto r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("effects.pairs[2].wo"), std::string::npos) << r.status().ToString();
}

TEST(PairsEffect, VsfOutputsOnlyThePairCells) {
  ThreadJob job = SmallJob();
  job.estimator = Estimator::kVsf;
  job.forced_exits = 0;
  job.accuracy.photons = 24 * 512;
  job.effects.pairs = ThreePairs();
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const size_t K = 3;
  int nonzero = 0;
  for (size_t c = 0; c < r->cell_selected.size(); ++c) {
    double s = 0;
    for (size_t k = 0; k < K; ++k) s += r->volume[c * K + k];
    if (!r->cell_selected[c]) ASSERT_EQ(s, 0.0) << c;
    else nonzero += s > 0;
  }
  EXPECT_EQ(nonzero, 3);
}

// RGB: channel = sum_k W_jk f_k per cell, with sum |W| se (shared paths) or the quadrature sum
// (independent bands) as its error.
RgbBandWeights TestWeights() {
  RgbBandWeights w;
  w.names = {"r", "g", "b"};
  w.bands = 3;
  w.weights = {0.0, 0.25, 0.75, 0.1, 0.8, 0.1, 0.9, 0.2, -0.1};
  return w;
}

TEST(RgbEffect, ChannelsAreTheWeightedBandSums) {
  for (SpectralMode mode : {SpectralMode::kShared, SpectralMode::kIndependent}) {
    ThreadJob job = SmallJob();
    job.spectral = mode;
    job.effects.rgb = TestWeights();
    auto r = RunThreadJob(job);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_TRUE(r->rgb.has_value());
    const size_t K = 3;
    const auto& w = *job.effects.rgb;
    int checked = 0;
    for (size_t c = 0; c < r->surface.size(); ++c) {
      for (size_t j = 0; j < 3; ++j) {
        double v = 0, e1 = 0, e2 = 0, ws = 0;
        for (size_t k = 0; k < K; ++k) {
          v += w(j, k) * r->volume[c * K + k];
          e1 += std::abs(w(j, k)) * r->volume_se[c * K + k];
          e2 += Sqr(w(j, k) * r->volume_se[c * K + k]);
          ws += w(j, k);
        }
        const double e = mode == SpectralMode::kShared ? e1 : std::sqrt(e2);
        ASSERT_NEAR(r->rgb->volume[c * 3 + j], v, 1e-12 * (1 + std::abs(v)));
        ASSERT_NEAR(r->rgb->volume_se[c * 3 + j], e, 1e-12 * (1 + e));
        ASSERT_NEAR(r->rgb->surface[c * 3 + j], ws * r->surface[c], 1e-12 * (1 + r->surface[c]));
        checked += v != 0;
      }
    }
    EXPECT_GT(checked, 100);
    auto t = r->ToRgbTable(BrdfMetadata{});
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    EXPECT_EQ(t->bands(), 3u);
    // The table stores the channels, negative ones (the blue channel's -0.1 weight) as 0, counted.
    size_t negative = 0;
    for (size_t i = 0; i < r->rgb->volume.size(); ++i) {
      const float want = static_cast<float>(r->rgb->volume[i] + r->rgb->surface[i]);
      negative += want < 0;
      ASSERT_EQ(t->values()[i], want < 0 ? 0.0f : want) << i;
    }
    const std::string note = std::to_string(negative) + " negative channel values stored as 0";
    EXPECT_EQ(t->metadata().model_version.find(note) != std::string::npos, negative > 0)
        << t->metadata().model_version;
  }
}

// The shared-path bound sum |W| se must cover the actual scatter of the channel: over several
// seeds, the spread of a channel in well-sampled cells stays within the bound (on average).
TEST(RgbEffect, SharedErrorBoundCoversTheScatterOverSeeds) {
  ThreadJob job = SmallJob();
  job.accuracy.photons = 8000;
  job.effects.rgb = TestWeights();
  const int seeds = 8;
  std::vector<std::vector<double>> vals;
  std::vector<double> bound;
  for (int s = 0; s < seeds; ++s) {
    job.seed = 100 + s;
    auto r = RunThreadJob(job);
    ASSERT_TRUE(r.ok());
    vals.push_back(r->rgb->volume);
    if (s == 0) bound = r->rgb->volume_se;
  }
  // Pooled over cells whose relative bound is below 20 %: mean (sample var / bound^2) <= ~1.
  double acc = 0;
  int n = 0;
  for (size_t i = 0; i < bound.size(); ++i) {
    if (!(bound[i] > 0) || bound[i] > 0.2 * std::abs(vals[0][i])) continue;
    double m = 0;
    for (int s = 0; s < seeds; ++s) m += vals[s][i] / seeds;
    double v = 0;
    for (int s = 0; s < seeds; ++s) v += Sqr(vals[s][i] - m) / (seeds - 1);
    acc += v / Sqr(bound[i]);
    ++n;
  }
  ASSERT_GT(n, 50);
  const double ratio = acc / n;
  // An upper bound: the ratio is <= 1 up to the noise of 7-dof variance estimates pooled over n
  // cells (relative sd sqrt(2/7/n)) and the noise of the seed-0 bound itself (~ a few %).
  EXPECT_LT(ratio, 1.0 + 5 * std::sqrt(2.0 / 7 / n) + 0.1) << "n=" << n;
  EXPECT_GT(ratio, 0.2) << "the bound should not be wildly loose for positively correlated bands";
}

TEST(RgbEffect, WeightsMustMatchTheBands) {
  ThreadJob job = SmallJob();
  RgbBandWeights w = TestWeights();
  w.bands = 2;
  w.weights.resize(6);
  job.effects.rgb = w;
  auto r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("effects.rgb"), std::string::npos);
}

}  // namespace
}  // namespace weft::thread
