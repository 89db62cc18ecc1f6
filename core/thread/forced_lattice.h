// The forced exits' directions of one collision as a randomly shifted rank-1 lattice.
//
// A collision's M forced directions (core/thread/tracer.h, "Forced exits") need the hero's phase
// sample u (in [0, 1), mapped through the inverse CDF) and an azimuth phi for each. Drawn
// independently, the M points (u, phi / 2 pi) clump and leave holes in the unit square, so which
// exit bins a collision reaches is noisier than it needs to be. Here they are the points of the
// rank-1 lattice {(i / M, i g / M mod 1)}, i = 0..M-1, shifted by one uniform random vector per
// collision (Cranley and Patterson 1976) modulo 1:
//     u_i = frac(i / M + U),   phi_i = 2 pi frac((i g mod M) / M + V).
// Each point alone is uniform on the square (a uniform shift of any fixed point is), so every
// forced exit keeps its distribution and the estimator stays unbiased whatever g; only the joint
// distribution of a collision's M points changes (they are stratified in u, one per 1/M, and
// spread evenly in both directions by a good g). The generator g is the one with the largest
// shortest vector of the lattice on the torus (the "maximin" rank-1 rule, a search over the
// generators coprime with M; for M = 64, g = 19, 0.89 of the hexagonal packing's spacing; rank-1
// lattices: Sloan and Joe 1994), smallest g on ties: a property of M alone, so the directions are
// a deterministic function of the collision's two random numbers.
//
// V enters as 32 fixed-point bits, so phi_i comes from AzimuthFromBits (direction.h): the lattice
// offsets ceil(j 2^32 / M) (in stratum j exactly) plus the shift, modulo 2^32, each exactly
// uniform on the 2^32 grid.
//
// Thread safety: LatticeGenerator's table is built once (a function-local static) and then read.
#pragma once

#include <cstdint>

namespace weft::thread {

inline constexpr int kMaxLatticePoints = 64;  // ThreadJob::forced_exits's upper limit

// The maximin generator g for M points, 1 <= M <= kMaxLatticePoints (g = 0 for M = 1).
uint32_t LatticeGenerator(int m);

// The shortest distance between two points of the rank-1 lattice (M, g) on the unit torus (the
// quantity LatticeGenerator maximises; exposed for its test).
double LatticeMinDistance(int m, uint32_t g);

// Point i of the shifted lattice: u in [0, 1) and the azimuth's 32 bits (AzimuthFromBits).
struct LatticeShift {
  double u;    // U, uniform in [0, 1)
  uint32_t v;  // V as 32 bits
};
inline void LatticePoint(int m, uint32_t g, int i, const LatticeShift& s, double* u, uint32_t* phi_bits) {
  const double x = static_cast<double>(i) / static_cast<double>(m) + s.u;
  *u = x >= 1.0 ? x - 1.0 : x;
  const uint64_t j = (static_cast<uint64_t>(i) * g) % static_cast<uint64_t>(m);
  *phi_bits = static_cast<uint32_t>(((j << 32) + static_cast<uint64_t>(m) - 1) / static_cast<uint64_t>(m)) + s.v;
}

// LatticePoint's two divisions (i / M in double, and ceil(j 2^32 / M) with j = i g mod M in 64-bit
// integers) depend on (M, i) alone: tabulated once per M (with g = LatticeGenerator(M)), so that a
// collision's points cost an addition each. LatticePointAt(LatticeOffsetsFor(m), i, s, ...) equals
// LatticePoint(m, LatticeGenerator(m), i, s, ...) bit for bit (the table holds the same quotients).
struct LatticeOffsets {
  double u[kMaxLatticePoints];      // i / M
  uint32_t phi[kMaxLatticePoints];  // ceil((i g mod M) 2^32 / M)
};
// The table for 1 <= m <= kMaxLatticePoints (built once for every m, then read).
const LatticeOffsets& LatticeOffsetsFor(int m);
inline void LatticePointAt(const LatticeOffsets& o, int i, const LatticeShift& s, double* u, uint32_t* phi_bits) {
  const double x = o.u[i] + s.u;
  *u = x >= 1.0 ? x - 1.0 : x;
  *phi_bits = o.phi[i] + s.v;
}

}  // namespace weft::thread
