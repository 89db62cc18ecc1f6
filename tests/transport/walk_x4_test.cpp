// The 4-lane slab walk (walk_x4.h) steps each photon exactly as Walk does, and its AVX2 and
// portable builds give the same bits.
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/medium/phase.h"
#include "core/transport/slab.h"
#include "core/transport/slab_experiment.h"
#include "core/transport/tracer.h"
#include "core/transport/walk.h"
#include "core/transport/walk_pair.h"
#include "core/transport/walk_x4.h"

namespace weft {
namespace {

// One photon's end, as the sink and the path saw it.
struct Record {
  Fate fate;
  double w, exit_w, absorbed;
  int n_scatter;
  Vec3 p, d, wo;
  uint64_t events, boundary_hits, reflections;
};
struct RecordingSink : NullSink {
  double exit_w = -1, absorbed = 0;
  Vec3 wo;
  void OnExit(const Photon& ph, const Vec3& out, const BoundaryHit&) {
    exit_w = ph.w;
    wo = out;
  }
  void OnAbsorb(const Photon&, double w) { absorbed += w; }
};
using TestTracer = Tracer<SlabGeometry, InlineHgPhase>;

// A lane of `count` photons entering at the top, collimated along a fixed direction or with a
// Lambertian direction drawn from the lane's generator (as the slab source draws it).
struct RecordingLane {
  RecordingLane(const TestTracer& tracer, int count, bool lambertian)
      : path(tracer.Path(&ph, sink, &counters)), left(count), lambertian(lambertian) {}
  RecordingLane(const RecordingLane&) = delete;  // path points at ph, sink and counters
  bool Start(Rng& rng) {
    if (left == 0) return false;
    --left;
    ph = Photon{};
    if (lambertian) {
      const double cos_t = std::sqrt(rng.Uniform());
      ph.d = {SafeSqrt(1.0 - cos_t * cos_t), 0.0, -cos_t};
    } else {
      ph.d = Normalize(Vec3{0.3, 0.1, -1});
    }
    sink = RecordingSink{};
    steps = 0;
    path.Begin();
    return true;
  }
  void Finish() {
    path.Flush();
    recs.push_back({path.fate, ph.w, sink.exit_w, sink.absorbed, ph.n_scatter, ph.p, ph.d, sink.wo,
                    counters.events - c0.events, counters.boundary_hits - c0.boundary_hits,
                    counters.internal_reflections - c0.internal_reflections});
    c0 = counters;
  }
  Vec3& pos() { return ph.p; }
  Vec3& dir() { return ph.d; }
  double& absorbed() { return sink.absorbed; }
  Photon ph;
  RecordingSink sink;
  TransportCounters counters, c0;
  SingleBandPath<InlineHgPhase, RecordingSink> path;
  int64_t steps = 0;
  int left;
  bool lambertian;
  std::vector<Record> recs;
};

// The drivers of slab_experiment.cpp's two builds: the 4-lane walk for AVX2, and the same lanes
// with scalar steps (two WalkPairs) for CPUs without it; plus the 4-wide code lowered to SSE2
// (not used by RunSlabBatch, but the same code must give the same bits on any target).
void Pairs(const SlabGeometry& g, RecordingLane* const* lanes, Rng* rngs, int64_t max_steps) {
  WalkPair(g, *lanes[0], rngs[0], *lanes[1], rngs[1], max_steps);
  WalkPair(g, *lanes[2], rngs[2], *lanes[3], rngs[3], max_steps);
}
void Sse2Vectors(const SlabGeometry& g, RecordingLane* const* lanes, Rng* rngs,
                 int64_t max_steps) {
  WalkX4(g, lanes, rngs, max_steps);
}
[[gnu::target("avx2")]] void Avx2(const SlabGeometry& g, RecordingLane* const* lanes, Rng* rngs,
                                  int64_t max_steps) {
  WalkX4(g, lanes, rngs, max_steps);
}
using Driver = void (*)(const SlabGeometry&, RecordingLane* const*, Rng*, int64_t);
struct NamedDriver {
  const char* name;
  Driver run;
};

std::vector<Record> PlainWalks(const TestTracer& tracer, Rng stream, int count, bool lambertian) {
  RecordingLane lane(tracer, count, lambertian);
  while (lane.Start(stream)) {
    Walk(tracer.geometry(), lane.path, lane.ph.p, lane.ph.d, stream, tracer.max_steps());
    lane.Finish();
  }
  return lane.recs;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool SameBits(const Vec3& a, const Vec3& b) {
  return SameBits(a.x, b.x) && SameBits(a.y, b.y) && SameBits(a.z, b.z);
}

// Every photon of a lane equal, bit for bit, to Walk's; returns the number that differ.
int Differences(const std::vector<Record>& a, const std::vector<Record>& b, const std::string& what) {
  EXPECT_EQ(a.size(), b.size()) << what;
  int bad = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    const Record &x = a[i], &y = b[i];
    const bool same = x.fate == y.fate && x.n_scatter == y.n_scatter && x.events == y.events &&
                      x.boundary_hits == y.boundary_hits && x.reflections == y.reflections &&
                      SameBits(x.w, y.w) && SameBits(x.exit_w, y.exit_w) &&
                      SameBits(x.absorbed, y.absorbed) && SameBits(x.p, y.p) &&
                      SameBits(x.d, y.d) && SameBits(x.wo, y.wo);
    if (!same && bad++ < 3) {
      ADD_FAILURE() << what << " photon " << i << ": fate " << FateName(x.fate) << " vs "
                    << FateName(y.fate) << ", w " << x.w << " vs " << y.w << ", d "
                    << x.d.ToString() << " vs " << y.d.ToString();
    }
  }
  return bad;
}

struct Case {
  const char* name;
  double thickness, n, n_above, n_below, mus, mua, g;
};

// The cases: mismatched walls (Fresnel reflections at both faces, refraction, total internal
// reflection), matched walls (the benchmark's case), semi-infinite, and a clear slab (no free
// path drawn: every step scalar; the top is matched, or the walls would trap Lambertian photons
// by total internal reflection until the step cap).
constexpr int kNoCap = std::numeric_limits<int>::max();

const Case kCases[] = {
    {"mismatched", 1.0, 1.4, 1.0, 1.5, 5.0, 0.5, 0.9},
    {"matched_van_de_hulst", 0.02, 1.0, 1.0, 1.0, 90.0, 10.0, 0.75},
    {"semi_infinite_n1.5", INFINITY, 1.5, 1.0, 1.0, 9.0, 1.0, 0.5},
    {"semi_infinite_matched", INFINITY, 1.0, 1.0, 1.0, 9.0, 1.0, -0.3},
    {"clear", 1.0, 1.4, 1.4, 1.0, 0.0, 0.0, 0.0},  // top matched: no photon is trapped
    {"top_matched_bottom_not", 0.5, 1.4, 1.4, 1.0, 20.0, 2.0, 0.8},
};

TEST(WalkX4, StepsEachPhotonExactlyAsWalkDoes) {
  const int counts[4] = {120, 97, 60, 1};  // unequal: lanes run out at different times
  for (const Case& c : kCases) {
    const SlabGeometry slab(c.thickness, c.n, c.n_above, c.n_below);
    const HenyeyGreensteinPhase hg(c.g);
    const TransportMedium medium{c.mus, c.mua, &hg};
    // The caps: none, both, the scattering cap alone, the step cap alone (the 4-lane walk
    // folds the two into one bound per lane, walk_x4.h's Caps).
    for (const auto& [max_steps, max_scatterings] :
         {std::pair<int64_t, int>{100'000'000, kNoCap}, {3, 2}, {100'000'000, 2}, {4, kNoCap}}) {
      for (const TransportMode mode : {TransportMode::kWeighted, TransportMode::kAnalog}) {
        for (const bool lambertian : {false, true}) {
          for (const NamedDriver& driver : {NamedDriver{"scalar pairs", Pairs},
                                            NamedDriver{"sse2 vectors", Sse2Vectors},
                                            NamedDriver{"avx2 vectors", Avx2}}) {
            if (driver.run == Avx2 && !slab_internal::HasAvx2()) continue;
            TransportOptions opt;
            opt.mode = mode;
            opt.max_steps = max_steps;
            opt.max_scatterings = max_scatterings;
            const TestTracer tracer(slab, medium, InlineHgPhase{c.g}, opt);
            RecordingLane l0(tracer, counts[0], lambertian), l1(tracer, counts[1], lambertian),
                l2(tracer, counts[2], lambertian), l3(tracer, counts[3], lambertian);
            RecordingLane* const lanes[4] = {&l0, &l1, &l2, &l3};
            Rng rngs[4] = {Rng(9, 0, 0), Rng(9, 0, 1), Rng(9, 0, 2), Rng(9, 0, 3)};
            driver.run(slab, lanes, rngs, tracer.max_steps());
            const std::string what = std::string(c.name) + " " + TransportModeName(mode) +
                                     (lambertian ? " lambertian" : " collimated") +
                                     " max_steps " + std::to_string(max_steps) +
                                     " max_scatterings " + std::to_string(max_scatterings) +
                                     " " + driver.name;
            int top = 0, bottom = 0, reflected = 0, capped = 0;
            for (int i = 0; i < 4; ++i) {
              Rng plain_rng(9, 0, i);
              EXPECT_EQ(Differences(lanes[i]->recs,
                                    PlainWalks(tracer, plain_rng, counts[i], lambertian),
                                    what + " lane " + std::to_string(i)),
                        0);
              for (const Record& r : lanes[i]->recs) {
                if (r.fate == Fate::kExited) (r.p.z == 0 ? top : bottom)++;
                reflected += r.reflections > 0;
                capped += r.fate == Fate::kStepCap || r.fate == Fate::kScatterCap;
              }
            }
            // Not trivial: without the caps, exits at the top, at the bottom when there is one,
            // internal reflections on mismatched walls; with them (but a clear slab needs at
            // most three steps), capped photons.
            if (max_steps > 4 && max_scatterings == kNoCap) {
              EXPECT_GT(top, 0) << what;
              if (std::isfinite(c.thickness)) {
                EXPECT_GT(bottom, 0) << what;
              }
              if (c.n != c.n_above || c.n != c.n_below) {
                EXPECT_GT(reflected, 0) << what;
              }
              EXPECT_EQ(capped, 0) << what;
            } else if (c.mus > 0) {
              EXPECT_GT(capped, 0) << what;
            }
          }
        }
      }
    }
  }
}

// The generators end in the state Walk leaves them in (the lanes hand them back).
TEST(WalkX4, HandsBackTheGeneratorsWhereWalkLeavesThem) {
  const SlabGeometry slab(0.02, 1.0, 1.0, 1.0);
  const HenyeyGreensteinPhase hg(0.75);
  const TransportMedium medium{90.0, 10.0, &hg};
  const TestTracer tracer(slab, medium, InlineHgPhase{0.75}, TransportOptions{});
  RecordingLane l0(tracer, 50, false), l1(tracer, 40, false), l2(tracer, 30, false),
      l3(tracer, 20, false);
  RecordingLane* const lanes[4] = {&l0, &l1, &l2, &l3};
  Rng rngs[4] = {Rng(3, 0, 0), Rng(3, 0, 1), Rng(3, 0, 2), Rng(3, 0, 3)};
  (slab_internal::HasAvx2() ? Avx2 : Sse2Vectors)(slab, lanes, rngs, tracer.max_steps());
  const int counts[4] = {50, 40, 30, 20};
  for (int i = 0; i < 4; ++i) {
    Rng plain(3, 0, i);
    RecordingLane lane(tracer, counts[i], false);
    while (lane.Start(plain)) {
      Walk(slab, lane.path, lane.ph.p, lane.ph.d, plain, tracer.max_steps());
      lane.Finish();
    }
    EXPECT_EQ(rngs[i].NextU64(), plain.NextU64()) << "lane " << i;
  }
}

bool SameTally(const SlabTally& a, const SlabTally& b) {
  const Moments SlabTally::*m[] = {&SlabTally::r_specular, &SlabTally::r_diffuse,
                                   &SlabTally::t_unscattered, &SlabTally::t_diffuse,
                                   &SlabTally::absorbed, &SlabTally::discarded,
                                   &SlabTally::roulette};
  for (auto f : m) {
    if (!SameBits((a.*f).sum, (b.*f).sum) || !SameBits((a.*f).sum_sq, (b.*f).sum_sq)) return false;
  }
  return SameBits(a.r_cross, b.r_cross) && a.counters.events == b.counters.events &&
         a.counters.photons == b.counters.photons &&
         a.counters.scatterings == b.counters.scatterings &&
         a.counters.max_order == b.counters.max_order &&
         a.counters.internal_reflections == b.counters.internal_reflections &&
         a.counters.boundary_hits == b.counters.boundary_hits &&
         a.counters.step_cap_hits == b.counters.step_cap_hits &&
         a.counters.scatter_cap_stops == b.counters.scatter_cap_stops &&
         a.counters.roulette_kills == b.counters.roulette_kills &&
         a.counters.roulette_survivals == b.counters.roulette_survivals &&
         a.counters.order_histogram == b.counters.order_histogram;
}

// RunSlabBatch's AVX2 build and its build for CPUs without AVX2 (scalar steps): the same
// tallies, bit for bit, for a batch of every kind (a machine without AVX2 gives the numbers this
// one does).
TEST(WalkX4, Avx2AndPortableBatchesGiveTheSameBits) {
  if (!slab_internal::HasAvx2()) GTEST_SKIP() << "no AVX2 on this CPU";
  for (const Case& c : kCases) {
    for (const TransportMode mode : {TransportMode::kWeighted, TransportMode::kAnalog}) {
      for (const Incidence inc : {Incidence::kCollimated, Incidence::kDiffuse}) {
        SlabSpec s;
        s.thickness = c.thickness;
        s.n = c.n, s.n_above = c.n_above, s.n_below = c.n_below;
        s.mus = c.mus, s.mua = c.mua, s.g = c.g;
        s.incidence = inc;
        s.theta = 0.3;
        s.transport.mode = mode;
        // No caps, the scattering cap, the step cap (the restarted lanes' caps included).
        for (const auto& [max_steps, max_scatterings] :
             {std::pair<int64_t, int>{100'000'000, kNoCap}, {100'000'000, 3}, {4, kNoCap}}) {
          s.transport.max_steps = max_steps;
          s.transport.max_scatterings = max_scatterings;
          SlabTally a, b;
          Rng ra(11, 0, 4), rb(11, 0, 4);
          slab_internal::RunSlabBatchIsa(s, 2001, ra, &a, slab_internal::Isa::kAvx2);
          slab_internal::RunSlabBatchIsa(s, 2001, rb, &b, slab_internal::Isa::kPortable);
          EXPECT_TRUE(SameTally(a, b)) << c.name << " " << TransportModeName(mode) << " max_steps "
                                       << max_steps << " max_scatterings " << max_scatterings;
          EXPECT_EQ(a.counters.photons, 2001u);
          EXPECT_EQ(ra.NextU64(), rb.NextU64());
          if (max_scatterings < kNoCap && c.mus > 0) {
            EXPECT_GT(a.counters.scatter_cap_stops, 0u) << c.name;
          }
          if (max_steps < 100'000'000 && c.mus > 0) {
            EXPECT_GT(a.counters.step_cap_hits, 0u) << c.name;
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace weft
