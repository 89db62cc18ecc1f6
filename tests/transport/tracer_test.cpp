// Quick analytic tests of the tracer on the slab, the runner's determinism, termination and the
// rare-event accounting. Tolerances: k standard errors of the estimator (k stated per test).
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/phase.h"
#include "core/optics/fresnel.h"
#include "core/transport/runner.h"
#include "core/transport/slab.h"
#include "core/transport/slab_experiment.h"
#include "core/transport/tracer.h"
#include "core/transport/walk_pair.h"

namespace weft {
namespace {

SlabSpec Spec(double n, double mua, double mus, double g, double d, uint64_t photons,
              TransportMode mode) {
  SlabSpec s;
  s.n = n;
  s.mua = mua;
  s.mus = mus;
  s.g = g;
  s.thickness = d;
  s.photons = photons;
  s.transport.mode = mode;
  return s;
}

double Total(const SlabResult& r) {
  const SlabTally& t = r.tally;
  return r.Mean(t.r_specular) + r.Mean(t.r_diffuse) + r.Mean(t.t_unscattered) +
         r.Mean(t.t_diffuse) + r.Mean(t.absorbed) + r.Mean(t.discarded) - r.Mean(t.roulette);
}

TEST(SlabTracer, BeerLambertForTheUnscatteredBeam) {
  // Matched boundaries: T_unscattered = exp(-mut d / cos theta). Binomial standard error; 3 sigma.
  for (double theta_deg : {0.0, 60.0}) {
    for (TransportMode mode : {TransportMode::kAnalog, TransportMode::kWeighted}) {
      SlabSpec s = Spec(1.0, 0.7, 1.3, 0.5, 0.8, 200000, mode);
      s.theta = theta_deg * kPi / 180;
      const auto r = RunSlab(s);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      const double expect = std::exp(-2.0 * 0.8 / std::cos(s.theta));
      EXPECT_NEAR(r->Mean(r->tally.t_unscattered), expect, 3 * r->StdErr(r->tally.t_unscattered))
          << "theta " << theta_deg << " " << TransportModeName(mode);
    }
  }
}

TEST(SlabTracer, SpecularReflectionIsFresnel) {
  for (double theta_deg : {0.0, 45.0, 80.0}) {
    const double th = theta_deg * kPi / 180;
    const double fresnel = FresnelDielectric(std::cos(th), 1.5);
    SlabSpec s = Spec(1.5, 1, 1, 0, 1, 100000, TransportMode::kWeighted);
    s.theta = th;
    auto r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    // Deterministic split: only the rounding of summing 1e5 equal terms (~n eps) remains.
    EXPECT_NEAR(r->Mean(r->tally.r_specular), fresnel, 1e-11);
    s.transport.mode = TransportMode::kAnalog;
    r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    const double se = std::sqrt(fresnel * (1 - fresnel) / s.photons);
    EXPECT_NEAR(r->Mean(r->tally.r_specular), fresnel, 3 * se) << theta_deg;
  }
}

TEST(SlabTracer, LambertianIncidenceSpecularIsTheHemisphericalFresnelAverage) {
  // Diffuse (Lambertian) light on n = 1.4 from air: r_specular = 2 int_0^1 R(mu) mu dmu, computed
  // here by the midpoint rule (2e5 cells, error < 1e-9). 3 standard errors.
  double expect = 0;
  const int cells = 200000;
  for (int i = 0; i < cells; ++i) {
    const double mu = (i + 0.5) / cells;
    expect += 2 * FresnelDielectric(mu, 1.4) * mu / cells;
  }
  for (TransportMode mode : {TransportMode::kWeighted, TransportMode::kAnalog}) {
    SlabSpec s = Spec(1.4, 0.5, 0.5, 0.9, 1, 200000, mode);
    s.incidence = Incidence::kDiffuse;
    const auto r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->Mean(r->tally.r_specular), expect, 3 * r->StdErr(r->tally.r_specular))
        << TransportModeName(mode);
  }
}

TEST(SlabTracer, ClearAbsorbingSlabMatchesTheFresnelSeries) {
  // sigma_s = 0, n = 1.5 in air, normal incidence: with R the Fresnel reflectance and
  // x = exp(-mua d), T = (1-R)^2 x / (1 - R^2 x^2), R_total = R + (1-R)^2 R x^2 / (1 - R^2 x^2).
  const double n = 1.5, mua = 0.9, d = 1.1;
  const double R = FresnelDielectric(1.0, n), x = std::exp(-mua * d);
  const double T = (1 - R) * (1 - R) * x / (1 - R * R * x * x);
  const double Rd = (1 - R) * (1 - R) * R * x * x / (1 - R * R * x * x);
  for (TransportMode mode : {TransportMode::kAnalog, TransportMode::kWeighted}) {
    const auto r = RunSlab(Spec(n, mua, 0, 0, d, 400000, mode));
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->Mean(r->tally.t_unscattered), T, 3 * r->StdErr(r->tally.t_unscattered));
    EXPECT_NEAR(r->Mean(r->tally.r_diffuse), Rd, 3 * r->StdErr(r->tally.r_diffuse) + 1e-12);
    EXPECT_EQ(r->Mean(r->tally.t_diffuse), 0.0);
    EXPECT_NEAR(Total(*r), 1.0, 1e-12);
  }
}

TEST(SlabTracer, EnergyIsConservedByBookkeeping) {
  for (TransportMode mode : {TransportMode::kAnalog, TransportMode::kWeighted}) {
    for (double d : {0.3, 5.0, double(INFINITY)}) {
      SlabSpec s = Spec(1.4, 0.3, 4, 0.8, d, 20000, mode);
      s.n_above = 1.0;
      s.n_below = 1.6;
      s.transport.roulette_threshold = 0.05;  // lots of roulette
      const auto r = RunSlab(s);
      ASSERT_TRUE(r.ok());
      EXPECT_NEAR(Total(*r), 1.0, 1e-12) << TransportModeName(mode) << " d=" << d;
      if (mode == TransportMode::kWeighted) {
        // Roulette is unbiased: its net weight is 0 in expectation (4 sigma).
        EXPECT_NEAR(r->Mean(r->tally.roulette), 0.0, 4 * r->StdErr(r->tally.roulette));
        // Kills are certain in the thick slabs (~12000 of 20000 photons); in d = 0.3 a photon
        // needs ~41 collisions to fall below 0.05, which happens ~0.3 times per 20000 photons
        // (35 kills in 2e6 photons), so no kill is required there.
        if (d > 1) {
          EXPECT_GT(r->tally.counters.roulette_kills, 0u);
        }
      }
    }
  }
}

TEST(SlabTracer, NonAbsorbingSlabReturnsEverything) {
  for (TransportMode mode : {TransportMode::kAnalog, TransportMode::kWeighted}) {
    SlabSpec s = Spec(1.33, 0, 10, 0.9, 2, 20000, mode);
    s.n_below = 1.5;
    s.incidence = Incidence::kDiffuse;
    const auto r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    const SlabTally& t = r->tally;
    EXPECT_EQ(r->Mean(t.absorbed), 0.0);
    EXPECT_EQ(r->Mean(t.discarded), 0.0);
    EXPECT_NEAR(r->Mean(t.r_specular) + r->Mean(t.r_diffuse) + r->Mean(t.t_unscattered) +
                    r->Mean(t.t_diffuse),
                1.0, 1e-12);
  }
}

TEST(SlabTracer, AnalogAndWeightedAgree) {
  // Same physics, two estimators: agree within 3 combined standard errors.
  SlabSpec s = Spec(1.4, 0.5, 0.5, 0.9, 1, 300000, TransportMode::kAnalog);
  const auto a = RunSlab(s);
  s.transport.mode = TransportMode::kWeighted;
  s.seed = 2;
  const auto w = RunSlab(s);
  ASSERT_TRUE(a.ok() && w.ok());
  for (auto m : {&SlabTally::r_diffuse, &SlabTally::t_diffuse, &SlabTally::absorbed,
                 &SlabTally::t_unscattered}) {
    const double se = std::hypot(a->StdErr(a->tally.*m), w->StdErr(w->tally.*m));
    EXPECT_NEAR(a->Mean(a->tally.*m), w->Mean(w->tally.*m), 3 * se);
  }
}

TEST(SlabTracer, SingleScatteringOnlyMatchesTheAnalyticFirstOrder) {
  // Semi-infinite, matched, isotropic, normal incidence: first-order reflectance
  // R1 = (a / 2) (1 - ln 2) (integrate e^{-tau} over depth and e^{-tau/mu} over mu in (0, 1]).
  const double a = 0.8;
  SlabSpec s = Spec(1.0, 1 - a, a, 0, INFINITY, 400000, TransportMode::kAnalog);
  s.transport.max_scatterings = 1;
  const auto r = RunSlab(s);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->Mean(r->tally.r_diffuse), a / 2 * (1 - std::log(2.0)),
              3 * r->StdErr(r->tally.r_diffuse));
  EXPECT_GT(r->tally.counters.scatter_cap_stops, 0u);
  EXPECT_EQ(r->tally.counters.max_order, 1);
  EXPECT_NEAR(Total(*r), 1.0, 1e-12);
}

TEST(SlabTracer, HighAlbedoHugeMediumTerminatesWithoutTheStepCap) {
  // Albedo 0.99999 in a semi-infinite medium: analog photons end by absorption or exit,
  // weighted ones by roulette or exit; none may reach the (default, 1e8) step cap.
  for (TransportMode mode : {TransportMode::kAnalog, TransportMode::kWeighted}) {
    SlabSpec s = Spec(1.0, 1e-5, 1 - 1e-5, 0.0, INFINITY, 2000, mode);
    const auto r = RunSlab(s);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->tally.counters.step_cap_hits, 0u);
    EXPECT_EQ(r->tally.counters.lost, 0u);
    EXPECT_NEAR(Total(*r), 1.0, 1e-9);
    EXPECT_GT(r->Mean(r->tally.r_diffuse), 0.9);
  }
}

TEST(SlabTracer, StepCapIsCountedAndReportedNotSilent) {
  SlabSpec s = Spec(1.0, 0, 10, 0, 100, 2000, TransportMode::kAnalog);
  s.transport.max_steps = 5;
  const auto r = RunSlab(s);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r->tally.counters.step_cap_hits, 0u);
  EXPECT_NEAR(r->Mean(r->tally.discarded),
              double(r->tally.counters.step_cap_hits) / s.photons, 1e-12);
  EXPECT_NEAR(Total(*r), 1.0, 1e-12);
  EXPECT_NE(r->ToString().find("step cap"), std::string::npos);
  EXPECT_NE(r->ToJson().find("\"step_cap_hits\":"), std::string::npos);
}

TEST(Runner, OneAndTwoThreadsGiveIdenticalBits) {
  SlabSpec s = Spec(1.4, 0.5, 5, 0.9, 1, 50000, TransportMode::kWeighted);
  s.batch_size = 1000;
  s.threads = 1;
  const auto one = RunSlab(s);
  s.threads = 2;
  const auto two = RunSlab(s);
  s.threads = 3;
  const auto three = RunSlab(s);
  ASSERT_TRUE(one.ok() && two.ok() && three.ok());
  for (const auto* other : {&two.value(), &three.value()}) {
    for (auto m : {&SlabTally::r_specular, &SlabTally::r_diffuse, &SlabTally::t_unscattered,
                   &SlabTally::t_diffuse, &SlabTally::absorbed, &SlabTally::roulette}) {
      const Moments& x = one->tally.*m;
      const Moments& y = other->tally.*m;
      EXPECT_EQ(std::memcmp(&x.sum, &y.sum, sizeof(double)), 0);
      EXPECT_EQ(std::memcmp(&x.sum_sq, &y.sum_sq, sizeof(double)), 0);
    }
    EXPECT_EQ(one->tally.counters.events, other->tally.counters.events);
    EXPECT_EQ(one->tally.counters.order_histogram, other->tally.counters.order_histogram);
  }
  // And a different seed gives a different answer (the test can fail).
  s.seed = 99;
  const auto other_seed = RunSlab(s);
  EXPECT_NE(one->tally.r_diffuse.sum, other_seed->tally.r_diffuse.sum);
}

// The pair driver (walk_pair.h) steps each photon exactly as Walk does: two lanes with their own
// streams and different photon counts (so one runs on alone at the end), on a mismatched slab
// (reflections, both faces), with the default and with a tiny step cap; every photon's fate,
// weight, order, final position and direction, event count and exit weight must equal, bit for
// bit, a plain Walk of the same lane's photons in the same order with the same stream.
struct WalkRecord {
  Fate fate;
  double w, exit_w;
  int n_scatter;
  Vec3 p, d;
  uint64_t events;
};
struct RecordingSink : NullSink {
  double exit_w = -1;
  void OnExit(const Photon& ph, const Vec3&, const BoundaryHit&) { exit_w = ph.w; }
};
using TestTracer = Tracer<SlabGeometry, InlineHgPhase>;
struct RecordingLane {
  RecordingLane(const TestTracer& tracer, int count)
      : path(tracer.Path(&ph, sink, &counters)), left(count) {}
  bool Start(Rng&) {
    if (left == 0) return false;
    --left;
    ph = Photon{};
    ph.d = Normalize(Vec3{0.3, 0.1, -1});
    sink = RecordingSink{};
    steps = 0;
    path.Begin();
    return true;
  }
  void Finish() {
    path.Flush();
    recs.push_back({path.fate, ph.w, sink.exit_w, ph.n_scatter, ph.p, ph.d,
                    counters.events - events0});
    events0 = counters.events;
  }
  Vec3& pos() { return ph.p; }
  Vec3& dir() { return ph.d; }
  Photon ph;
  RecordingSink sink;
  TransportCounters counters;
  uint64_t events0 = 0;
  SingleBandPath<InlineHgPhase, RecordingSink> path;
  int64_t steps = 0;
  int left;
  std::vector<WalkRecord> recs;
};

std::vector<WalkRecord> PlainWalks(const TestTracer& tracer, Rng stream, int count) {
  RecordingLane lane(tracer, count);
  while (lane.Start(stream)) {
    Walk(tracer.geometry(), lane.path, lane.ph.p, lane.ph.d, stream, tracer.max_steps());
    lane.Finish();
  }
  return lane.recs;
}

void ExpectSameWalks(const std::vector<WalkRecord>& a, const std::vector<WalkRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].fate, b[i].fate) << i;
    EXPECT_EQ(a[i].n_scatter, b[i].n_scatter) << i;
    EXPECT_EQ(a[i].events, b[i].events) << i;
    for (auto m : {&WalkRecord::w, &WalkRecord::exit_w}) {
      EXPECT_EQ(std::memcmp(&(a[i].*m), &(b[i].*m), sizeof(double)), 0) << i;
    }
    EXPECT_EQ(std::memcmp(&a[i].p, &b[i].p, sizeof(Vec3)), 0) << i;
    EXPECT_EQ(std::memcmp(&a[i].d, &b[i].d, sizeof(Vec3)), 0) << i;
  }
}

TEST(WalkPair, StepsEachPhotonExactlyAsWalkDoes) {
  const SlabGeometry slab(1.0, 1.4, 1.0, 1.5);
  const HenyeyGreensteinPhase hg(0.9);
  const TransportMedium medium{5.0, 0.5, &hg};
  for (const int64_t max_steps : {int64_t{100'000'000}, int64_t{3}}) {
    for (const TransportMode mode : {TransportMode::kWeighted, TransportMode::kAnalog}) {
      TransportOptions opt;
      opt.mode = mode;
      opt.max_steps = max_steps;
      const TestTracer tracer(slab, medium, InlineHgPhase{0.9}, opt);
      RecordingLane a(tracer, 700), b(tracer, 400);
      Rng rng_a(5, 0, 1), rng_b(5, 0, 2);
      WalkPair(slab, a, rng_a, b, rng_b, tracer.max_steps());
      ExpectSameWalks(a.recs, PlainWalks(tracer, Rng(5, 0, 1), 700));
      ExpectSameWalks(b.recs, PlainWalks(tracer, Rng(5, 0, 2), 400));
      // The case is not trivial: exits at both faces, and step-capped walks with the tiny cap.
      int top = 0, bottom = 0, capped = 0;
      for (const WalkRecord& r : a.recs) {
        if (r.fate == Fate::kExited) (r.p.z == 0 ? top : bottom)++;
        if (r.fate == Fate::kStepCap) ++capped;
      }
      EXPECT_GT(top, 0);
      EXPECT_GT(bottom, 0);
      EXPECT_EQ(capped > 0, max_steps == 3);
    }
  }
}

TEST(SlabTally, DerivedTotalsAreThePerPhotonSums) {
  // r_total and t_total are derived from the parts (one exit per history, and the cross term
  // r_specular * r_diffuse). A one-photon run's moments are that photon's values, so sum_sq of
  // the total must be the square of the total: checked over many seeds, for diffuse incidence in
  // weighted mode (r_specular differs per photon and enters with the rest) and analog mode.
  for (TransportMode mode : {TransportMode::kWeighted, TransportMode::kAnalog}) {
    SlabSpec s = Spec(1.4, 0.5, 5, 0.9, 0.5, 1, mode);
    s.incidence = Incidence::kDiffuse;
    int top_and_specular = 0;
    for (uint64_t seed = 1; seed <= 300; ++seed) {
      s.seed = seed;
      const auto r = RunSlab(s);
      ASSERT_TRUE(r.ok());
      const SlabTally& t = r->tally;
      const double rt = t.r_specular.sum + t.r_diffuse.sum;
      const double tt = t.t_unscattered.sum + t.t_diffuse.sum;
      EXPECT_EQ(t.r_total.sum, rt);
      EXPECT_NEAR(t.r_total.sum_sq, rt * rt, 1e-15) << "seed " << seed;
      EXPECT_EQ(t.t_total.sum, tt);
      EXPECT_NEAR(t.t_total.sum_sq, tt * tt, 1e-15) << "seed " << seed;
      top_and_specular += t.r_specular.sum > 0 && t.r_diffuse.sum > 0;
    }
    // The cross term was exercised (weighted mode: every photon has a specular part).
    if (mode == TransportMode::kWeighted) {
      EXPECT_GT(top_and_specular, 5);
    }
  }
}

TEST(Runner, CancelStopsBetweenBatches) {
  std::atomic<bool> cancel{true};
  RunOptions opt;
  opt.photons = 1000;
  opt.batch_size = 10;
  opt.cancel = &cancel;
  struct T {
    int n = 0;
    void Merge(const T& o) { n += o.n; }
  };
  const auto r = RunBatches<T>(opt, [] { return T{}; },
                               [](uint64_t, uint64_t, Rng&, T* t) { ++t->n; });
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
}

TEST(InlineHgPhase, GivesTheSameBitsAsTheMediumsSampler) {
  for (double g : {-0.7, 0.0, 0.3, 0.75, 0.99}) {
    const HenyeyGreensteinPhase hg(g);
    const InlineHgPhase inline_hg{g};
    Rng rng(51);
    for (int i = 0; i < 100000; ++i) {
      const double u = rng.Uniform();
      ASSERT_EQ(inline_hg(u), hg.SampleCosTheta(u)) << "g " << g << " u " << u;
    }
  }
}

TEST(SlabSpec, BadInputNamesTheField) {
  SlabSpec s;
  s.g = 1.0;
  EXPECT_EQ(s.Validate().message().rfind("g:", 0), 0u);
  s = SlabSpec();
  s.mua = -1;
  EXPECT_EQ(s.Validate().message().rfind("mua:", 0), 0u);
  s = SlabSpec();
  s.thickness = INFINITY;
  EXPECT_EQ(s.Validate().message().rfind("thickness:", 0), 0u);  // clear and semi-infinite
  s = SlabSpec();
  s.theta = kPi / 2;
  EXPECT_EQ(s.Validate().message().rfind("theta:", 0), 0u);
}

}  // namespace
}  // namespace weft
