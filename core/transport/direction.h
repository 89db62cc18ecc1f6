// Direction sampling helpers for the photon tracer.
//
// RotateDirection turns a unit direction d by polar angle theta (cos theta = mu, measured from d)
// and azimuth phi about d. It builds the orthonormal frame around d with the branch-free
// construction of Duff et al. 2017 (Frame::FromNormal), so it is accurate for every d, including
// d = (0, 0, +-1) and directions a few ulps away from the poles, where the classic MCML formula
// (Wang et al. 1995, eq. 3.24) divides by sqrt(1 - uz^2) and needs a special case.
// The azimuth's zero is the frame's s axis; callers that sample phi uniformly need not care.
//
// SampleAzimuth draws (cos phi, sin phi) for phi uniform in [0, 2 pi) without trigonometry:
// a point uniform in the unit disk by rejection (acceptance pi/4, one 64-bit draw per try), then
// the double-angle map (x^2 - y^2, 2xy) / (x^2 + y^2), which is uniform on the circle
// (von Neumann 1951). Used by the thread engine (core/thread/tracer.h).
//
// AzimuthFromBits maps 32 random bits k to (cos phi, sin phi) at phi = 2 pi (k + 1/2) / 2^32 with
// no branch, loop or division (the slab path draws HG's u and the azimuth from one 64-bit
// number): the top 7 bits pick one of 128 sectors, whose centre's cos and sin come from a table
// (AzimuthTables, 2 KiB, computed at start-up with std::cos/std::sin); the offset from the
// centre, |theta| <= pi / 128, goes through the Taylor polynomials of sin (to theta^7,
// truncation error < 1e-20) and cos (to theta^6, < 4e-18); then the angle-sum formulas.
// Accurate to a few 1e-16 (tests/transport/direction_test.cpp compares it with long double
// cos/sin).
//
// Thread safety: pure functions of their arguments (and the caller's Rng).
#pragma once

#include <cstdint>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/base/vec3.h"

namespace weft {

struct CosSin {
  double c, s;
};

inline CosSin SampleAzimuth(Rng& rng) {
  for (;;) {
    // Both coordinates from one 64-bit draw: 32 bits each, cell centres of a 2^32 grid on
    // (-1, 1), so the azimuth is uniform to ~1e-9 rad (far below any tally's resolution).
    const uint64_t bits = rng.NextU64();
    // (int64 conversions: exact for these values, and one instruction each.)
    const auto hi = static_cast<int64_t>(bits >> 32), lo = static_cast<int64_t>(bits & 0xffffffffu);
    const double x = (static_cast<double>(hi) + 0.5) * 0x1.0p-31 - 1.0;
    const double y = (static_cast<double>(lo) + 0.5) * 0x1.0p-31 - 1.0;
    const double r2 = x * x + y * y;
    if (r2 < 1.0 && r2 > 1e-300) {
      const double inv = 1.0 / r2;
      return {(x * x - y * y) * inv, 2.0 * x * y * inv};
    }
  }
}

namespace direction_internal {
inline constexpr int kAzimuthSectorBits = 7;
inline constexpr int kAzimuthSectors = 1 << kAzimuthSectorBits;
struct AzimuthTable {
  double c[kAzimuthSectors], s[kAzimuthSectors];  // cos, sin of 2 pi (j + 1/2) / 128
};
const AzimuthTable& GetAzimuthTable();
}  // namespace direction_internal

// The table; fetch once and pass to AzimuthFromBits in hot loops.
inline const direction_internal::AzimuthTable& AzimuthTables() {
  return direction_internal::GetAzimuthTable();
}

inline CosSin AzimuthFromBits(uint32_t k, const direction_internal::AzimuthTable& t) {
  constexpr int kShift = 32 - direction_internal::kAzimuthSectorBits;
  const uint32_t j = k >> kShift;
  // Offset from the sector centre in units of 2 pi / 2^32: (k + 1/2) - (j + 1/2) 2^25, exact.
  const double r = static_cast<double>(static_cast<int32_t>(k & ((1u << kShift) - 1u))) -
                   (static_cast<double>(1u << (kShift - 1)) - 0.5);
  const double th = r * (kTwoPi * 0x1.0p-32);
  const double t2 = th * th;
  const double sn = th + th * t2 * (-1.0 / 6 + t2 * (1.0 / 120 + t2 * (-1.0 / 5040)));
  const double cs = 1.0 + t2 * (-0.5 + t2 * (1.0 / 24 + t2 * (-1.0 / 720)));
  const double c0 = t.c[j], s0 = t.s[j];
  return {c0 * cs - s0 * sn, s0 * cs + c0 * sn};
}

// d: unit vector. mu in [-1, 1]. (cos_phi, sin_phi) on the unit circle. Returns a unit vector
// whose cosine with d is mu. No renormalisation is needed: the frame is rebuilt from d each time
// and the norm error does not accumulate (|r|^2 - 1 stayed below 9e-16 over 1e8 chained
// rotations; tests/transport/direction_test.cpp checks 1e6).
inline Vec3 RotateDirection(const Vec3& d, double mu, double cos_phi, double sin_phi) {
  const double sin_theta = SafeSqrt(1.0 - mu * mu);
  // Frame around d (Duff et al. 2017), written out to keep it inline.
  const double sign = std::copysign(1.0, d.z);
  const double a = -1.0 / (sign + d.z);
  const double b = d.x * d.y * a;
  const Vec3 s{1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x};
  const Vec3 t{b, sign + d.y * d.y * a, -d.y};
  const double cs = sin_theta * cos_phi, ss = sin_theta * sin_phi;
  return {s.x * cs + t.x * ss + d.x * mu, s.y * cs + t.y * ss + d.y * mu,
          s.z * cs + t.z * ss + d.z * mu};
}

// RotateDirection split in two for callers that turn one d many times (the thread engine's forced
// exits: up to 64 directions per collision): the frame around d built once, then the rotation in
// it. The same operations in the same order, so RotateInFrame(FrameAround(d), mu, c, s) equals
// RotateDirection(d, mu, c, s) bit for bit (tests/thread/forced_batch_test.cpp).
struct RotationFrame {
  Vec3 s, t, d;  // s, t: the frame's axes orthogonal to d
};

inline RotationFrame FrameAround(const Vec3& d) {
  const double sign = std::copysign(1.0, d.z);
  const double a = -1.0 / (sign + d.z);
  const double b = d.x * d.y * a;
  return {{1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x}, {b, sign + d.y * d.y * a, -d.y}, d};
}

inline Vec3 RotateInFrame(const RotationFrame& f, double mu, double cos_phi, double sin_phi) {
  const double sin_theta = SafeSqrt(1.0 - mu * mu);
  const double cs = sin_theta * cos_phi, ss = sin_theta * sin_phi;
  return {f.s.x * cs + f.t.x * ss + f.d.x * mu, f.s.y * cs + f.t.y * ss + f.d.y * mu,
          f.s.z * cs + f.t.z * ss + f.d.z * mu};
}

}  // namespace weft
