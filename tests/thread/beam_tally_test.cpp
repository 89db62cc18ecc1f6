// The beam estimator's tally kernels (core/thread/beam_tally.h, estimators.h): the vector
// fixed-point adds against the scalar loop (every build, every length, values near the rounding
// points and beyond the vector range), the record kernels (AddTwiceMax, ScaleBands) against
// theirs, the table-driven edge count against the binary search, and the run's error (formed in
// the pass that forms the values) against EnergyWeightedError.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/thread/beam_tally.h"
#include "core/thread/estimators.h"
#include "tests/thread/beam_test_job.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread::internal {
namespace {

constexpr double kQ1 = 268435456.0, kQ2 = 16777216.0;  // RunBeam's 2^28 and 2^24

// Band values of the kinds a tally meets: zeros, tiny, typical, exactly on a rounding point
// (v q + 0.5 an integer, or just below / above one), and beyond the vector range (v q >= 2^52).
double TallyValue(Rng& rng) {
  const double u = rng.Uniform();
  const int kind = static_cast<int>(rng.Uniform() * 8);
  switch (kind) {
    case 0: return 0.0;
    case 1: return u * 1e-12;
    case 2: return (std::floor(u * 1e6) + 0.5) / kQ1;  // v q1 + 0.5 = an integer + 1
    case 3: return std::nextafter((std::floor(u * 1e6) + 0.5) / kQ1, 0.0);
    case 4: return std::nextafter((std::floor(u * 1e6) + 0.5) / kQ1, 1.0);
    case 5: return u * 1e4 + 1e4;           // v^2 q2 beyond 2^52: the scalar fallback
    case 6: return u * 4e7;                 // v q1 beyond 2^52 as well
    default: return u * std::pow(10.0, 6 * rng.Uniform() - 4);
  }
}

TEST(BeamTally, FixedPointAddsEqualTheScalarLoopInEveryBuild) {
  std::vector<AddFixedPointFn> fns = {PortableTallyKernels().add_fixed_point, AddFixedPoint};
  if (Avx2TallyKernels()) fns.push_back(Avx2TallyKernels()->add_fixed_point);
  Rng rng(21, 0, 0);
  for (int trial = 0; trial < 4000; ++trial) {
    const size_t n = trial % 41;  // 0 .. 40 bands: every tail length
    std::vector<double> v(n);
    for (double& x : v) x = TallyValue(rng);
    std::vector<long long> a1(n), a2(n);
    for (size_t i = 0; i < n; ++i) {
      a1[i] = static_cast<long long>(rng.Uniform() * 1e15);
      a2[i] = static_cast<long long>(rng.Uniform() * 1e15);
    }
    std::vector<long long> r1 = a1, r2 = a2;
    AddFixedPointScalar(r1.data(), r2.data(), v.data(), kQ1, kQ2, n);
    for (size_t f = 0; f < fns.size(); ++f) {
      std::vector<long long> s1 = a1, s2 = a2;
      fns[f](s1.data(), s2.data(), v.data(), kQ1, kQ2, n);
      ASSERT_EQ(s1, r1) << "kernel " << f << " n " << n;
      ASSERT_EQ(s2, r2) << "kernel " << f << " n " << n;
    }
  }
  // The reference itself: round half up of the exact products.
  long long s1 = 0, s2 = 0;
  const double v = 1.5 / kQ1;
  AddFixedPointScalar(&s1, &s2, &v, kQ1, kQ2, 1);
  EXPECT_EQ(s1, 2);
  EXPECT_EQ(s2, 0);
}

// AddTwiceMax and ScaleBands: the scalar loops' sums, products and max, bit for bit.
TEST(BeamTally, RecordKernelsEqualTheScalarLoops) {
  std::vector<const TallyKernels*> ks = {&PortableTallyKernels()};
  if (Avx2TallyKernels()) ks.push_back(Avx2TallyKernels());
  Rng rng(23, 0, 0);
  for (int trial = 0; trial < 4000; ++trial) {
    const size_t n = trial % 41;
    std::vector<double> w(n), a0(n), b0(n);
    for (size_t i = 0; i < n; ++i) {
      w[i] = trial % 7 == 0 ? 0.0 : TallyValue(rng);  // all-zero records too
      a0[i] = rng.Uniform();
      b0[i] = rng.Uniform() * 1e-3;
    }
    std::vector<double> ra = a0, rb = b0, rs(n);
    double rmax = 0;
    for (size_t i = 0; i < n; ++i) {
      ra[i] += w[i];
      rb[i] += w[i];
      rmax = std::max(rmax, w[i]);
      rs[i] = 0.37 * w[i];
    }
    for (size_t f = 0; f <= ks.size(); ++f) {
      const AddTwiceMaxFn add = f < ks.size() ? ks[f]->add_twice_max : AddTwiceMax;
      const ScaleBandsFn scale = f < ks.size() ? ks[f]->scale_bands : ScaleBands;
      std::vector<double> a = a0, b = b0, s(n, -1.0);
      const double m = add(w.data(), a.data(), b.data(), n);
      scale(s.data(), w.data(), 0.37, n);
      ASSERT_EQ(0, std::memcmp(a.data(), ra.data(), n * sizeof(double))) << "kernel " << f << " n " << n;
      ASSERT_EQ(0, std::memcmp(b.data(), rb.data(), n * sizeof(double))) << "kernel " << f << " n " << n;
      ASSERT_EQ(0, std::memcmp(s.data(), rs.data(), n * sizeof(double))) << "kernel " << f << " n " << n;
      ASSERT_EQ(0, std::memcmp(&m, &rmax, sizeof m)) << "kernel " << f << " n " << n;
    }
  }
}

void ExpectSameCount(const EdgeCounter& e, double z) {
  size_t fast = 12345, exact = 54321;
  const bool sf = e.Count(z, &fast), se = e.CountExactly(z, &exact);
  ASSERT_EQ(sf, se) << "z = " << z;
  if (se) {
    ASSERT_EQ(fast, exact) << "z = " << z;
  }
}

TEST(BeamTally, EdgeCounterTableAgreesWithTheBinarySearch) {
  Rng rng(22, 0, 0);
  std::vector<std::vector<double>> lists;
  for (size_t n : {size_t{2}, size_t{10}, size_t{19}, size_t{17}, size_t{37}}) {  // cos of uniform edges
    std::vector<double> e;
    for (size_t k = 0; k < n; ++k) e.push_back(std::cos(kPi * static_cast<double>(k) / static_cast<double>(n - 1)));
    lists.push_back(e);
  }
  lists.push_back({});
  lists.push_back({0.3});
  // Values on the table's cell boundaries, and a list too long for the table (binary search only).
  lists.push_back({1.0 - 2.0 / EdgeCounter::kCells * 3, -1.0 + 2.0 / EdgeCounter::kCells * 5});
  std::vector<double> lng;
  for (int k = 0; k < 300; ++k) lng.push_back(1.0 - 2.0 * (k + 0.5) / 300);
  lists.push_back(lng);
  for (const std::vector<double>& list : lists) {
    const EdgeCounter e(list);
    for (int i = 0; i < 200000; ++i) {
      ExpectSameCount(e, 2 * rng.Uniform() - 1);
      if (HasFatalFailure()) return;
    }
    for (double v : list)
      for (double d : {0.0, 1e-13, -1e-13, 1e-11, -1e-11, 2e-10, -2e-10, 2.1e-10, -2.1e-10, 1e-9, -1e-9, 1e-6})
        ExpectSameCount(e, v + d);
    for (size_t i = 0; i <= EdgeCounter::kCells; ++i) {
      const double b = -1.0 + 2.0 * static_cast<double>(i) / EdgeCounter::kCells;
      for (double z : {b, std::nextafter(b, -2.0), std::nextafter(b, 2.0)}) ExpectSameCount(e, z);
    }
    for (double z : {-1.0, 1.0, -1.0 - 1e-13, 1.0 + 1e-13, -3.0, 3.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()})
      ExpectSameCount(e, z);
    if (HasFatalFailure()) return;
  }
}

// The run's error, formed with the values (RunBeam's finish), is EnergyWeightedError of the
// values: the last progress report (after the last round) gives the result's volume error bit for
// bit, with the error formed every round (progress) and, for a second job, only at the end.
TEST(BeamTally, RunErrorIsTheEnergyWeightedErrorOfTheTable) {
  ThreadJob job = testing::SmallForcedBeamJob(6000);  // 3 rounds
  job.threads = 2;
  std::vector<double> errors;
  job.progress = [&](const ThreadProgress& p) { errors.push_back(p.error); };
  auto with = RunThreadJob(job);
  ASSERT_TRUE(with.ok()) << with.status().ToString();
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_GT(errors.back(), 0);
  EXPECT_EQ(errors.back(), with->volume_error);
  EXPECT_EQ(errors.back(), EnergyWeightedError(with->grid, 2, with->volume, with->volume_se, nullptr));
  job.progress = nullptr;
  auto without = RunThreadJob(job);
  ASSERT_TRUE(without.ok());
  EXPECT_EQ(0, std::memcmp(with->volume.data(), without->volume.data(), with->volume.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(with->volume_se.data(), without->volume_se.data(), with->volume.size() * sizeof(double)));
}

}  // namespace
}  // namespace weft::thread::internal
