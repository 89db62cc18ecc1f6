// The 4-lane slab walk: four independent photon histories stepped together in 4-wide vectors
// (AVX2 registers of four doubles where the CPU has them), each exactly as Walk (walk.h) steps
// it with SingleBandPath<InlineHgPhase, ...> in a SlabGeometry. It is not a second walk: it is a
// vector re-expression of WalkStep for the common step (a collision that scatters), and every
// other step runs WalkStep itself, per lane.
//
// One iteration, for the four lanes at once, speculatively from each lane's state before the step:
//  * the free path: one draw, the ziggurat's fast path (table gathers), s = Exp(1) / sigma_t;
//  * the slab's Contains and Exit (the wall distance t, decided by the sign of d.z), s < t;
//  * the collision of SingleBandPath::Collide: weighted, w (1 - albedo) to the photon's absorbed
//    sum and w -= that; analog, the absorption coin (one draw) against the albedo;
//  * the scattering: one draw, InlineHgPhase's cos theta, AzimuthFromBits (table gathers),
//    RotateDirection (copysign, one division, one square root).
// A lane's result is kept only if its step was that common one: the fast ziggurat path, a
// collision, no roulette (weighted: the weight stays >= the threshold), not absorbed (analog),
// below the scattering cap and the step cap. A lane whose free path (fast path) reaches a wall
// is finished in scalar code by the walk's own CrossWall (walk.h: matched-index exit, Fresnel
// reflection or refraction, total internal reflection) from its state before the step, its
// generator advanced by the one draw; when the photon ended it is tallied (Finish) and the
// lane's next photon starts (Start, the refill) at once, so all four lanes stay busy until their
// sequences run out. The common case of that, a wall of matched index when the lane's next
// photon starts without a draw (a Lane with MatchedWallRestart, e.g. collimated light), stays
// in the vectors: the lane tallies the photon as CrossWall's exit, Finish and Start would, and
// the new photon's state is selected into the new state. Every other step (the ziggurat's slow
// path and tail, roulette, analog absorption, the caps) runs from the lane's state before the
// step by StepLane (walk_pair.h), i.e. WalkStep itself, with the lane's own path and generator.
//
// Same bits: the vector code does the same IEEE operations (+, -, *, /, sqrt, compares, selects)
// in the same order on the same values as the scalar code, in every lane (the build has
// -ffp-contract=off, so no fused multiply-add in either); integer-to-double conversions are exact
// in both (values below 2^53). So each lane's photons get exactly Walk's draws, fates, weights
// and directions: tests/transport/walk_x4_test.cpp checks it photon by photon, bit for bit,
// against Walk on the same generators, for weighted and analog transport, collimated and
// Lambertian light, matched and mismatched walls, finite and semi-infinite slabs and a tiny step
// cap. A clear medium (sigma_t = 0: no free path is drawn) runs every step in scalar code.
//
// The kernel is a template written with GCC vector extensions and no intrinsics; the caller
// instantiates it in a [[gnu::target("avx2")]] function (compile it with -fno-math-errno: the
// square root then is one vector instruction, the value is the same). Compiled for the baseline
// x86-64 (SSE2) it gives the same bits too (tested) but measured 2x slower than scalar code
// (no 64-bit compares or per-lane shifts), so on CPUs without AVX2 slab_experiment.cpp runs the
// same four lanes with scalar steps instead (two WalkPairs): the lanes' photons, draws and
// per-lane tallies are the same, so the results are the same bits.
//
// A Lane is WalkPair's (walk_pair.h) with a SingleBandPath<InlineHgPhase, Sink> `path` and:
//   Photon ph;              the current photon (pos() and dir() are ph.p and ph.d)
//   double& absorbed();     the sink's running sum of this photon's OnAbsorb weights: the vector
//                           step adds w (1 - albedo) to it itself, so the sink's OnAbsorb must be
//                           exactly that sum (nothing else).
// Each lane has its own generator (rngs[i]) and traces its photons in its own fixed order, so
// each lane's results are a deterministic function of its generator; tallies kept per lane and
// merged in lane order are deterministic too.
// Thread safety: touches only its arguments.
#pragma once

#include <algorithm>
#include <bit>
#include <concepts>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/transport/direction.h"
#include "core/transport/exponential.h"
#include "core/transport/slab.h"
#include "core/transport/tracer.h"
#include "core/transport/walk_pair.h"

// The 32-byte vector types are only passed between always-inlined helpers (no ABI crossing);
// g++ reports the ABI note at the end of the including file, so it stays off there.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace weft {
namespace x4_internal {

typedef double D4 __attribute__((vector_size(32)));
typedef int64_t I4 __attribute__((vector_size(32)));  // also the type of D4 comparisons
typedef uint64_t U4 __attribute__((vector_size(32)));

[[gnu::always_inline]] inline D4 Splat(double x) { return D4{x, x, x, x}; }
[[gnu::always_inline]] inline I4 SplatI(int64_t x) { return I4{x, x, x, x}; }
// Bit i set iff lane i of mask a is set, bit 4 + i iff lane i of b is: per-lane shifts and one
// horizontal OR (extracting four flags one by one costs several times more).
[[gnu::always_inline]] inline unsigned Bits(const I4& a, const I4& b) {
  const U4 v = (std::bit_cast<U4>(a) >> 63) << U4{0, 1, 2, 3} |
               (std::bit_cast<U4>(b) >> 63) << U4{4, 5, 6, 7};
  const U4 h = v | __builtin_shufflevector(v, v, 2, 3, 0, 1);
  return static_cast<unsigned>(h[0] | h[1]);
}

// Exact conversions of unsigned integers to double (AVX2 has no 64-bit integer conversion): a
// value below 2^52 OR-ed into the significand of 2^52, minus 2^52. The scalar code converts the
// same values exactly, so the results are the same doubles.
[[gnu::always_inline]] inline D4 Below52ToDouble(const U4& x) {
  constexpr uint64_t kTwo52Bits = 0x4330000000000000ull;
  return std::bit_cast<D4>(x | kTwo52Bits) - Splat(0x1.0p52);
}
// x < 2^53: high and low 32-bit halves converted exactly, hi 2^32 + lo is exact (< 2^53).
[[gnu::always_inline]] inline D4 Below53ToDouble(const U4& x) {
  return Below52ToDouble(x >> 32) * Splat(0x1.0p32) + Below52ToDouble(x & 0xffffffffull);
}

[[gnu::always_inline]] inline D4 Gather(const double* t, const U4& i) {
  return D4{t[i[0]], t[i[1]], t[i[2]], t[i[3]]};
}
[[gnu::always_inline]] inline D4 Sqrt(const D4& x) {
  return D4{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
}

// Four xoshiro256** generators (Rng, core/base/rng.h), word k of lane i in s[k][i]; multiplies
// by 5 and 9 as shift-and-add (AVX2 has no 64-bit multiply), rotations as two shifts.
struct Rng4 {
  U4 s0, s1, s2, s3;
};
[[gnu::always_inline]] inline U4 Rotl(const U4& x, int k) { return (x << k) | (x >> (64 - k)); }
[[gnu::always_inline]] inline U4 Next(Rng4& r) {
  const U4 x5 = (r.s1 << 2) + r.s1;
  const U4 rot = Rotl(x5, 7);
  const U4 result = (rot << 3) + rot;
  const U4 t = r.s1 << 17;
  r.s2 ^= r.s0;
  r.s3 ^= r.s1;
  r.s1 ^= r.s2;
  r.s0 ^= r.s3;
  r.s2 ^= t;
  r.s3 = Rotl(r.s3, 45);
  return result;
}

// Rng is four 64-bit words (trivially copyable): moved in and out of the vectors by memcpy.
static_assert(std::is_trivially_copyable_v<Rng> && sizeof(Rng) == 4 * sizeof(uint64_t));

// a where the mask m is set (all ones), else b (m all zeros): GCC's vector ?:, one vblendvpd
// under AVX2 (the bitwise (a & m) | (b & ~m) it replaces was three instructions; same bits).
template <class V>
[[gnu::always_inline]] inline V Select(const I4& m, const V& a, const V& b) {
  return m ? a : b;
}

// The lanes' step cap and scattering cap as one bound on n_scatter: a vector step adds one to
// both a lane's step count and its n_scatter, so steps - n_scatter stays fixed while the lane
// is in the vectors, and "steps < max_steps and n_scatter < max_scatterings" is
// "n_scatter < limit" there. Set whenever a lane's state goes into the vectors (one buffer:
// the vector step leaves it unchanged). A lane at its scattering cap also takes its wall steps
// in scalar code then (WalkStep: the same step).
struct Caps {
  I4 limit;   // a vector step (or a wall in vector code) iff n_scatter < limit; INT64_MIN: ended
  I4 offset;  // steps - n_scatter
  I4 left;    // photons the lane has left to start (lanes with MatchedWallRestart)
  int64_t max_scatterings, max_steps;

  // Lane i at n scatterings after `steps` steps.
  [[gnu::always_inline]] void Set(int i, int64_t n, int64_t steps) {
    offset[i] = steps - n;
    const int64_t left = max_steps - steps;  // steps before the cap (n < 2^31: no overflow)
    limit[i] = left >= max_scatterings ? max_scatterings : std::min(max_scatterings, n + left);
  }
  [[gnu::always_inline]] void End(int i) { limit[i] = INT64_MIN; }
};

// The four lanes' walk state, lane i in element i of every vector (their step counts are
// n_scatter + Caps::offset).
struct State {
  D4 px, py, pz, dx, dy, dz, w, absorbed;
  I4 n_scatter;
  U4 s0, s1, s2, s3;  // the generators' words

  // (Always inlined, as everything the walk calls per step: its four kernels make the function
  // big enough for GCC to leave calls otherwise.)
  template <class Lane>
  [[gnu::always_inline]] void Put(int i, Lane& lane, const Rng& rng, Caps& caps) {
    const Photon& ph = lane.ph;
    px[i] = ph.p.x, py[i] = ph.p.y, pz[i] = ph.p.z;
    dx[i] = ph.d.x, dy[i] = ph.d.y, dz[i] = ph.d.z;
    w[i] = ph.w;
    absorbed[i] = lane.absorbed();
    n_scatter[i] = ph.n_scatter;
    caps.Set(i, ph.n_scatter, lane.steps);
    if constexpr (requires { lane.photons_left(); }) {
      caps.left[i] = static_cast<int64_t>(lane.photons_left());
    }
    uint64_t words[4];
    std::memcpy(words, &rng, sizeof(words));
    s0[i] = words[0], s1[i] = words[1], s2[i] = words[2], s3[i] = words[3];
  }
  [[gnu::always_inline]] Rng GetRng(int i) const {
    struct Words {
      uint64_t w[4];
    };
    return std::bit_cast<Rng>(Words{{s0[i], s1[i], s2[i], s3[i]}});
  }
  // Lane i's state back into the lane; returns its generator.
  template <class Lane>
  [[gnu::always_inline]] Rng Get(int i, Lane& lane, const Caps& caps) const {
    Photon& ph = lane.ph;
    ph.p = {px[i], py[i], pz[i]};
    ph.d = {dx[i], dy[i], dz[i]};
    ph.w = w[i];
    lane.absorbed() = absorbed[i];
    ph.n_scatter = static_cast<int>(n_scatter[i]);
    lane.steps = n_scatter[i] + caps.offset[i];
    return GetRng(i);
  }
};

}  // namespace x4_internal

// A lane that can end a photon at a matched wall and start its next one without leaving the
// vector state (the slab's SlabLane): RestartAtMatchedWall(top, w, n_scatter, absorbed) tallies
// the photon that leaves through the top (or bottom) wall of matched index with that weight,
// scattering count and absorbed sum exactly as CrossWall's exit, Finish and Start would, and
// starts the next photon, when that photon starts without a draw as *restart_photon() (nullptr:
// never). The walk calls it only while photons_left() (the photons Start would still start) is
// positive. The walk holds the new photon's state (the lane's ph, absorbed() and steps are the
// walk's to set: it puts them back before any scalar step of the lane).
template <class Lane>
concept MatchedWallRestart = requires(Lane& l, bool top, double w, int n, double ab) {
  l.RestartAtMatchedWall(top, w, n, ab);
  { l.restart_photon() } -> std::same_as<const Photon*>;
  { l.photons_left() } -> std::same_as<uint64_t>;
};

namespace x4_internal {

// The common steps of WalkX4 (below) in vector code, every other step per lane in scalar code,
// until every lane has run out of photons. kAnalog: the path's mode; kRestart: the lanes end and
// restart photons at matched walls in the vectors (MatchedWallRestart with a restart photon).
// The two are loop invariants made template parameters: no branch on them in the loop, and
// without restarts no selects of a restarted lane's state.
template <bool kAnalog, bool kRestart, class Lane>
[[gnu::always_inline]] inline void VectorSteps(const SlabGeometry& geom, Lane* const* lanes,
                                               Rng* rngs, int64_t max_steps, State* st, State* nx,
                                               Caps& caps, unsigned live) {
  const auto& path = lanes[0]->path;
  const ziggurat_internal::Tables& zt = path.exp_tables();
  const direction_internal::AzimuthTable& az = path.azimuth();
  const InlineHgPhase hg = path.phase();
  const D4 zero = Splat(0.0), one = Splat(1.0), inf = Splat(HUGE_VAL);
  const D4 bottom = Splat(-geom.thickness());
  const D4 inv_sigma_t = Splat(path.inv_sigma_t()), albedo = Splat(path.albedo());
  const D4 one_minus_albedo = Splat(1.0 - path.albedo());
  const D4 threshold = Splat(path.roulette_threshold());

  // Matched-index walls whose photons the lanes end and restart in place (see WalkX4).
  const Photon* fresh = nullptr;
  if constexpr (kRestart) fresh = lanes[0]->restart_photon();
  // All ones where a lane heading up (down) meets a wall of matched index.
  const I4 matched_up = SplatI(geom.n_above() == geom.n_inside() ? -1 : 0);
  const I4 matched_down = SplatI(geom.n_below() == geom.n_inside() ? -1 : 0);
  const I4 zero_i = SplatI(0);
  const D4 fresh_dx = Splat(fresh ? fresh->d.x : 0.0), fresh_dy = Splat(fresh ? fresh->d.y : 0.0);
  const D4 fresh_dz = Splat(fresh ? fresh->d.z : 0.0), fresh_w = Splat(fresh ? fresh->w : 0.0);
  // A restarted lane's caps (its new photon: no step, no scattering yet).
  Caps fresh_caps = caps;
  fresh_caps.Set(0, 0, 0);
  const I4 fresh_limit = SplatI(fresh_caps.limit[0]);

  while (live) {
    const D4 px = st->px, py = st->py, pz = st->pz, dx = st->dx, dy = st->dy, dz = st->dz;
    const D4 w = st->w, ab = st->absorbed;
    const I4 n_scatter = st->n_scatter;
    const I4 capped = ~(caps.limit > n_scatter);  // the lanes that end or take no vector step
    const Rng4 r0{st->s0, st->s1, st->s2, st->s3};
    Rng4 r = r0;
    // Free path (SampleExponential's fast path) and the slab's walls (SlabGeometry).
    const U4 b1 = Next(r);
    const Rng4 r1 = r;  // the generators after the free path's draw (a wall lane's)
    const U4 layer = b1 & 0xffull;
    const D4 u = Below53ToDouble(b1 >> 11) * Splat(0x1.0p-53);
    const I4 fast = u < Gather(zt.ratio, layer);
    const D4 s = u * Gather(zt.x, layer) * inv_sigma_t;
    const D4 qx = px + dx * s, qy = py + dy * s, qz = pz + dz * s;
    const I4 inside = (s < inf) & (qz <= zero) & (qz >= bottom);
    const D4 plane = Select(dz > zero, zero, bottom);
    D4 t = (plane - pz) / dz;
    t = Select(t < zero, zero, t);
    t = Select(dz != zero, t, inf);
    const I4 collides = inside | (s < t);
    I4 ok = fast & collides & ~capped;
    // The lanes at a wall: the free path (the fast ziggurat path) ends beyond it; of those, the
    // ones that restart in the vectors (a matched wall, a photon left to start).
    const I4 wall = fast & ~collides & (t < inf) & ~capped;
    I4 q = zero_i;
    if constexpr (kRestart) q = wall & Select(dz > zero, matched_up, matched_down) &
                                (caps.left > zero_i);
    // The collision (SingleBandPath::Collide).
    D4 w_new = w, ab_new = ab;
    if constexpr (kAnalog) {
      const U4 b2 = Next(r);
      const D4 u2 = Below53ToDouble(b2 >> 11) * Splat(0x1.0p-53);
      ok &= ~(u2 >= albedo);
    } else {
      const D4 absorbed = w * one_minus_albedo;
      ab_new = Select(absorbed > zero, ab + absorbed, ab);
      w_new = w - absorbed;
      ok &= ~(w_new < threshold);
    }
    // The scattering: InlineHgPhase, AzimuthFromBits, RotateDirection.
    const U4 b3 = Next(r);
    const D4 uh = Below52ToDouble(b3 >> 32) * Splat(0x1.0p-32);
    const D4 ht = Splat(hg.a) + Splat(hg.b) * uh;
    const D4 num = Splat(hg.c) * uh * (Splat(hg.a) + Splat(hg.g) * uh) - Splat(hg.a2);
    const D4 v = num / (ht * ht);
    const D4 lo = Select(v < Splat(-1.0), Splat(-1.0), v);
    const D4 mu = Select(lo > one, one, lo);
    const U4 k = b3 & 0xffffffffull;
    constexpr int kShift = 32 - direction_internal::kAzimuthSectorBits;
    const D4 rr = Below52ToDouble(k & ((1ull << kShift) - 1)) -
                  Splat(static_cast<double>(1u << (kShift - 1)) - 0.5);
    const D4 th = rr * Splat(kTwoPi * 0x1.0p-32);
    const D4 t2 = th * th;
    const D4 sn =
        th + th * t2 * (Splat(-1.0 / 6) + t2 * (Splat(1.0 / 120) + t2 * Splat(-1.0 / 5040)));
    const D4 cs = one + t2 * (Splat(-0.5) + t2 * (Splat(1.0 / 24) + t2 * Splat(-1.0 / 720)));
    const U4 j = k >> kShift;
    const D4 c0 = Gather(az.c, j), s0 = Gather(az.s, j);
    const D4 cos_phi = c0 * cs - s0 * sn, sin_phi = s0 * cs + c0 * sn;
    const D4 st2 = one - mu * mu;
    const D4 sin_theta = Sqrt(Select(st2 > zero, st2, zero));
    const D4 sign = std::bit_cast<D4>((std::bit_cast<U4>(dz) & (1ull << 63)) |
                                      std::bit_cast<uint64_t>(1.0));
    const D4 a = Splat(-1.0) / (sign + dz);
    const D4 b = dx * dy * a;
    const D4 sx = one + sign * dx * dx * a, sy = sign * b, sz = -sign * dx;
    const D4 tx = b, ty = sign + dy * dy * a, tz = -dy;
    const D4 c = sin_theta * cos_phi, ss = sin_theta * sin_phi;
    const D4 ndx = sx * c + tx * ss + dx * mu, ndy = sy * c + ty * ss + dy * mu,
             ndz = sz * c + tz * ss + dz * mu;
    // Bits 0-3: ok or restarted, 4-7: at a wall (ok and wall are disjoint, q is in wall).
    const unsigned bits = Bits(ok | q, wall);
    const unsigned restarted = bits & bits >> 4;
    unsigned at_wall = bits >> 4 & ~bits;
    unsigned scalar = live & ~(bits | bits >> 4) & 15u;
    // At a matched wall, when the lane's next photon starts without a draw: the photon
    // leaves unchanged (CrossWall's first case; the slab's tally needs neither the exit point
    // nor the direction), the lane tallies it and restarts, and the new photon's state goes
    // into the vectors, its generator advanced by the free path's one draw.
    if constexpr (kRestart) {
      for (unsigned m = restarted; m; m &= m - 1) {
        const int i = __builtin_ctz(m);
        // (The lane's pre-step values read from *st: indexing the registers would store
        // them.)
        lanes[i]->RestartAtMatchedWall(st->dz[i] > 0, st->w[i],
                                       static_cast<int>(st->n_scatter[i]), st->absorbed[i]);
      }
      caps.limit = Select(q, fresh_limit, caps.limit);
      caps.offset = Select(q, zero_i, caps.offset);
      caps.left += q;  // (q is -1 where set)
      // Every lane's new state (a restarted lane's new photon); the lanes whose step was not
      // the common one are put back from *st and stepped in scalar code below.
      *nx = State{Select(q, zero, qx),          Select(q, zero, qy),
                  Select(q, zero, qz),          Select(q, fresh_dx, ndx),
                  Select(q, fresh_dy, ndy),     Select(q, fresh_dz, ndz),
                  Select(q, fresh_w, w_new),    Select(q, zero, ab_new),
                  Select(q, zero_i, n_scatter + 1),
                  Select(q, r1.s0, r.s0),       Select(q, r1.s1, r.s1),
                  Select(q, r1.s2, r.s2),       Select(q, r1.s3, r.s3)};
    } else {
      *nx = State{qx, qy, qz, ndx, ndy, ndz, w_new, ab_new, n_scatter + 1, r.s0, r.s1, r.s2, r.s3};
    }
    // Other walls: exit (matched index, refraction) or reflection, per lane by the walk's
    // CrossWall (walk.h); an ended photon is tallied and the lane's next one starts.
    while (at_wall) {
      const int i = __builtin_ctz(at_wall);
      at_wall &= at_wall - 1;
      Lane& lane = *lanes[i];
      Rng rng = st->Get(i, lane, caps);
      rng.NextU64();  // the step's free-path draw (one: the fast path)
      const BoundaryHit hit = geom.Exit(lane.ph.p, lane.ph.d);
      bool more = true;
      if (CrossWall(geom, lane.path, lane.ph.p, lane.ph.d, hit, rng)) {
        ++lane.steps;
      } else {
        lane.Finish();
        more = lane.Start(rng);
      }
      nx->Put(i, lane, rng, caps);
      if (!more) live &= ~(1u << i), caps.End(i), rngs[i] = rng;
    }
    // The other steps: WalkStep per lane (StepLane: also the end of a history and the
    // refill).
    while (scalar) {
      const int i = __builtin_ctz(scalar);
      scalar &= scalar - 1;
      Lane& lane = *lanes[i];
      Rng rng = st->Get(i, lane, caps);
      const bool more = StepLane(geom, lane, rng, max_steps);
      nx->Put(i, lane, rng, caps);
      if (!more) live &= ~(1u << i), caps.End(i), rngs[i] = rng;
    }
    std::swap(st, nx);
  }
}

}  // namespace x4_internal

// Runs every photon of the four lanes (lanes[0..3], generators rngs[0..3], updated at the end).
// All lanes share one slab, medium and options (their paths are built by one Tracer).
template <class Lane>
[[gnu::always_inline]] inline void WalkX4(const SlabGeometry& geom, Lane* const* lanes, Rng* rngs,
                                          int64_t max_steps) {
  using namespace x4_internal;
  const auto& path = lanes[0]->path;
  Caps caps{};
  caps.max_scatterings = path.max_scatterings();
  caps.max_steps = max_steps;
  // The state before the step (*st) and after it (*nx), swapped after every step.
  State states[2];
  State* st = &states[0];
  State* nx = &states[1];
  unsigned live = 0;
  for (int i = 0; i < 4; ++i) {  // (a lane's generator goes back to rngs[i] when it ends)
    const bool started = lanes[i]->Start(rngs[i]);
    st->Put(i, *lanes[i], rngs[i], caps);
    if (started) live |= 1u << i; else caps.End(i);
  }
  if (!(path.sigma_t() > 0)) {  // a clear medium draws no free path: WalkStep per lane
    while (live) {
      for (int i = 0; i < 4; ++i) {
        if (!(live >> i & 1)) continue;
        Lane& lane = *lanes[i];
        Rng rng = st->Get(i, lane, caps);
        const bool more = StepLane(geom, lane, rng, max_steps);
        st->Put(i, lane, rng, caps);
        if (!more) live &= ~(1u << i), caps.End(i), rngs[i] = rng;
      }
    }
    return;
  }
  if constexpr (MatchedWallRestart<Lane>) {
    if (lanes[0]->restart_photon() != nullptr &&
        (geom.n_above() == geom.n_inside() || geom.n_below() == geom.n_inside())) {
      if (path.analog()) {
        VectorSteps<true, true>(geom, lanes, rngs, max_steps, st, nx, caps, live);
      } else {
        VectorSteps<false, true>(geom, lanes, rngs, max_steps, st, nx, caps, live);
      }
      return;
    }
  }
  if (path.analog()) {
    VectorSteps<true, false>(geom, lanes, rngs, max_steps, st, nx, caps, live);
  } else {
    VectorSteps<false, false>(geom, lanes, rngs, max_steps, st, nx, caps, live);
  }
}

}  // namespace weft
