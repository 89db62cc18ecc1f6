// The thread engine (ThreadTracer, the code that computes every thread table) run in core/transport's
// SlabGeometry against the published slab references that validate core/transport's own tracer
// (tests/transport/validation_test.cpp). Same medium, same numbers: only the boundary differs.
//
// Every comparison: |ours - reference| <= 3 standard errors of ours (k = 3, SE from the per-photon
// sums) + the reference's rounding. Fixed seeds. One band (ordinary weighted transport) and three
// shared bands of the same medium (the spectral-MIS path: hero choice, ratios, balance weights).
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/rng.h"
#include "core/medium/phase.h"
#include "core/optics/fresnel.h"
#include "core/thread/tracer.h"
#include "core/transport/cylinder.h"
#include "core/transport/slab.h"

namespace weft::thread {
namespace {

// K identical HG bands, sigma_s = mus, sigma_a = mua (the slab tool's units: 1/length).
ThreadModel SlabMedium(double mus, double mua, double g, int bands) {
  ThreadModel m;
  m.radius_um = 1;  // not used by TraceIn (the geometry gives the walls)
  m.n_host = 1;
  for (int k = 0; k < bands; ++k) {
    ThreadBand b;
    b.wavelength_nm = 550 + k;
    b.sigma_s = mus;
    b.sigma_a = mua;
    b.phase = std::make_shared<HenyeyGreensteinPhase>(g);
    m.bands.push_back(b);
  }
  return m;
}

struct Estimate {
  std::vector<double> mean, se;
};

struct SlabResult {
  Estimate top, bottom;  // per band: mean and standard error of the exit weight per photon
  TraceCounters counters;
};

// Collimated normal incidence at the origin of the top face: N photons enter with weight 1 - F(0)
// and are traced by the thread engine in `slab`. Per-photon sums per face give mean and SE.
SlabResult RunThreadEngineInSlab(const ThreadModel& model, const SlabGeometry& slab, uint64_t photons,
                                 uint64_t seed, int forced_exits = 0) {
  auto tracer = ThreadTracer::Create(model, VolumeOrder::kMultiple);
  EXPECT_TRUE(tracer.ok()) << tracer.status().ToString();
  const size_t K = tracer->bands();
  const double w0 = 1.0 - FresnelDielectric(1.0, slab.n_inside() / slab.n_above());
  std::vector<double> scratch(6 * K), absorbed(K, 0.0), top(K), bottom(K);
  std::vector<double> s1t(K, 0), s2t(K, 0), s1b(K, 0), s2b(K, 0);
  SlabResult out;
  for (uint64_t i = 0; i < photons; ++i) {
    Rng rng(seed, i, 0);
    std::fill(top.begin(), top.end(), 0.0);
    std::fill(bottom.begin(), bottom.end(), 0.0);
    tracer->TraceIn(slab, Vec3(0, 0, 0), Vec3(0, 0, -1), w0, rng, scratch.data(), absorbed.data(),
                    &out.counters,
                    [&](const Vec3&, const BoundaryHit& hit, const Vec3&, const double* w, int) {
                      auto& acc = hit.surface == SlabGeometry::kTop ? top : bottom;
                      for (size_t k = 0; k < K; ++k) acc[k] += w[k];
                    },
                    forced_exits);
    for (size_t k = 0; k < K; ++k) {
      s1t[k] += top[k];
      s2t[k] += top[k] * top[k];
      s1b[k] += bottom[k];
      s2b[k] += bottom[k] * bottom[k];
    }
  }
  const double n = static_cast<double>(photons);
  auto fill = [&](const std::vector<double>& s1, const std::vector<double>& s2, Estimate* e) {
    for (size_t k = 0; k < K; ++k) {
      const double m = s1[k] / n;
      e->mean.push_back(m);
      e->se.push_back(std::sqrt(std::max(0.0, s2[k] / n - m * m) / (n - 1)));
    }
  };
  fill(s1t, s2t, &out.top);
  fill(s1b, s2b, &out.bottom);
  return out;
}

TEST(ThreadEngineInSlab, VanDeHulstSlabFromTheMcmlManual) {
  // Wang, Jacques & Zheng 1995 (MCML manual, Table 6.1), quoting van de Hulst 1980:
  // n = 1, mua = 10, mus = 90 /cm, g = 0.75, d = 0.02 cm: R_d = 0.09739, T_t = 0.66096
  // (5 decimals: rounding 5e-6). n = 1 everywhere: no specular part, R_d = all top exits,
  // T_t = all bottom exits (the unscattered beam included).
  const SlabGeometry slab(0.02, 1.0, 1.0, 1.0);
  for (int bands : {1, 3}) {
    const SlabResult r = RunThreadEngineInSlab(SlabMedium(90, 10, 0.75, bands), slab, 1000000, 11);
    EXPECT_EQ(r.counters.step_limit, 0u);
    std::printf("bands %d forced exits %d: R_d %.5f +- %.5f, T_t %.5f +- %.5f\n", bands, 0,
                r.top.mean[0], r.top.se[0], r.bottom.mean[0], r.bottom.se[0]);
    for (int k = 0; k < bands; ++k) {
      EXPECT_NEAR(r.top.mean[k], 0.09739, 3 * r.top.se[k] + 5e-6) << bands << " bands, band " << k;
      EXPECT_NEAR(r.bottom.mean[k], 0.66096, 3 * r.bottom.se[k] + 5e-6)
          << bands << " bands, band " << k;
    }
    // Identical media: the balance weights are 1 for every band, so the bands agree exactly.
    for (int k = 1; k < bands; ++k) {
      EXPECT_EQ(r.top.mean[k], r.top.mean[0]);
      EXPECT_EQ(r.bottom.mean[k], r.bottom.mean[0]);
    }
  }
}

TEST(ThreadEngineInSlab, VanDeHulstSlabWithForcedExits) {
  // The same reference (Wang, Jacques & Zheng 1995, Table 6.1; rounding 5e-6) with the thread
  // jobs' default estimator: 2 forced exits per collision towards the walls (both faces here).
  const SlabGeometry slab(0.02, 1.0, 1.0, 1.0);
  for (int bands : {1, 3}) {
    const SlabResult r =
        RunThreadEngineInSlab(SlabMedium(90, 10, 0.75, bands), slab, 400000, 13, /*forced_exits=*/2);
    EXPECT_EQ(r.counters.step_limit, 0u);
    std::printf("bands %d forced exits %d: R_d %.5f +- %.5f, T_t %.5f +- %.5f\n", bands, 2,
                r.top.mean[0], r.top.se[0], r.bottom.mean[0], r.bottom.se[0]);
    for (int k = 0; k < bands; ++k) {
      EXPECT_NEAR(r.top.mean[k], 0.09739, 3 * r.top.se[k] + 5e-6) << bands << " bands, band " << k;
      EXPECT_NEAR(r.bottom.mean[k], 0.66096, 3 * r.bottom.se[k] + 5e-6)
          << bands << " bands, band " << k;
    }
  }
}

TEST(ThreadEngineInSlab, GiovanelliSemiInfiniteWithMismatchedIndex) {
  // Semi-infinite, n = 1.5 (air above), mua = 10, mus = 90, g = 0: total reflectance (specular
  // 0.04 included) 0.2600, Giovanelli 1955 as quoted in Wang, Jacques & Zheng 1995 (MCML manual
  // Table 6.2). Four decimals: rounding 5e-5. The specular part is exact: F(0) = 0.04.
  const SlabGeometry slab(INFINITY, 1.5, 1.0, 1.0);
  const double specular = FresnelDielectric(1.0, 1.5);
  ASSERT_NEAR(specular, 0.04, 1e-15);
  for (int bands : {1, 3}) {
    const SlabResult r = RunThreadEngineInSlab(SlabMedium(90, 10, 0.0, bands), slab, 1000000, 12);
    EXPECT_EQ(r.counters.step_limit, 0u);
    std::printf("bands %d: R_total %.5f +- %.5f\n", bands, specular + r.top.mean[0], r.top.se[0]);
    for (int k = 0; k < bands; ++k) {
      EXPECT_EQ(r.bottom.mean[k], 0.0);  // no bottom face
      EXPECT_NEAR(specular + r.top.mean[k], 0.2600, 3 * r.top.se[k] + 5e-5)
          << bands << " bands, band " << k;
    }
  }
}

}  // namespace
}  // namespace weft::thread
