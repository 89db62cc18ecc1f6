// A thread of radius much larger than the diffusion length approaches the semi-infinite slab
// (label slow). Reference: core/transport's slab experiment (RunSlab, validated there against van
// de Hulst / MCML, Giovanelli and Prahl), an independent tracer.
//
// For a beam at inclination a on a cylinder of radius R >> 1/mu_eff, the light entering at impact
// parameter b = R sin beta meets a locally flat surface at cos theta_loc = sin a cos beta, and
// the diffusely reflected fraction is the slab's r_diffuse(theta_loc). Averaged over the beam
// (b uniform, a with density ~ sin^2 a in the bin) the thread's volume reflection must match
//   E[r_diffuse(theta_loc)],
// with r_diffuse from slab runs on 17 nodes of cos theta, interpolated linearly. Tolerance:
// 4 sigma of the combined MC error, plus the interpolation error (estimated as the change when
// every other node is dropped) plus the curvature correction, bounded by 5 delta/R with
// delta = 1/mu_eff (diffusion theory: relative corrections O(delta/R)).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/transport/slab_experiment.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

TEST(ThreadSlabLimit, LargeRadiusApproachesSemiInfiniteSlab) {
  const double n = 1.5, mus = 1.0, mua = 0.1, g = 0.5, R = 2000;
  const double mu_eff = std::sqrt(3 * mua * (mua + mus * (1 - g)));
  // Slab reference on cos theta nodes.
  const int nodes = 17;
  std::vector<double> c(nodes), rd(nodes), rd_se(nodes);
  for (int i = 0; i < nodes; ++i) {
    c[i] = static_cast<double>(i) / (nodes - 1);
    if (i == 0) { rd[i] = 0; rd_se[i] = 0; continue; }  // grazing: all specular
    SlabSpec s;
    s.n = n; s.mua = mua; s.mus = mus; s.g = g; s.thickness = INFINITY;
    s.theta = std::acos(c[i]);
    s.photons = 200000;
    s.seed = 100 + i;
    s.threads = 2;
    auto r = RunSlab(s);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    rd[i] = r->Mean(r->tally.r_diffuse);
    rd_se[i] = r->StdErr(r->tally.r_diffuse);
  }
  auto interp = [&](double x, int stride) {
    const int last = nodes - 1;
    int i = static_cast<int>(x * last / stride) * stride;
    i = std::min(i, last - stride);
    const double t = (x - c[i]) / (c[i + stride] - c[i]);
    return std::make_pair(i, t);
  };

  ThreadJob job;
  job.model = testing::OneBandModel(R, mus, mua, g, n);
  job.grid = BrdfGrid::ThreadGrid(9, 36);
  job.effects.surface = false;
  job.threads = 2;
  job.seed = 3;
  job.accuracy.photons = 400000;
  auto res = RunThreadJob(job);
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  int checked = 0;
  for (const FractionRow& f : res->fractions) {
    if (f.alpha_lo_deg < 40) continue;  // near-axial beams hit at grazing angles: little signal
    const int na = 40, nb = 400;
    double e = 0, e_coarse = 0, wsum = 0;
    std::vector<double> coef(nodes, 0.0);
    for (int i = 0; i < na; ++i) {
      const double a = (f.alpha_lo_deg + (f.alpha_hi_deg - f.alpha_lo_deg) * (i + 0.5) / na) * kPi / 180;
      const double wa = std::sin(a) * std::sin(a);
      for (int j = 0; j < nb; ++j) {
        const double beta = std::asin(-1 + (j + 0.5) * 2.0 / nb);  // b uniform
        const double x = std::sin(a) * std::cos(beta);
        auto [k, t] = interp(x, 1);
        e += wa * ((1 - t) * rd[k] + t * rd[k + 1]);
        coef[k] += wa * (1 - t);
        coef[k + 1] += wa * t;
        auto [k2, t2] = interp(x, 2);
        e_coarse += wa * ((1 - t2) * rd[k2] + t2 * rd[k2 + 2]);
        wsum += wa;
      }
    }
    e /= wsum;
    e_coarse /= wsum;
    double var_slab = 0;
    for (int k = 0; k < nodes; ++k) var_slab += Sqr(coef[k] / wsum * rd_se[k]);
    const double vol = f.reflected - f.reflected_specular;
    const double sigma = std::sqrt(Sqr(f.reflected_se) + var_slab);
    const double allowance = 4 * sigma + std::abs(e - e_coarse) + 5 / (mu_eff * R) * e;
    EXPECT_LT(std::abs(vol - e), allowance)
        << f.alpha_lo_deg << "-" << f.alpha_hi_deg << " deg: thread " << vol << " +- " << f.reflected_se
        << ", slab " << e << " +- " << std::sqrt(var_slab) << " (interp change " << std::abs(e - e_coarse) << ")";
    std::printf("alpha %g-%g: thread %.5f +- %.5f, slab %.5f +- %.5f, interp %.1e, allowance %.5f\n",
                f.alpha_lo_deg, f.alpha_hi_deg, vol, f.reflected_se, e, std::sqrt(var_slab), std::abs(e - e_coarse),
                allowance);
    ++checked;
  }
  EXPECT_EQ(checked, 5);
}

}  // namespace
}  // namespace weft::thread
