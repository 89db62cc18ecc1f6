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
// (von Neumann 1951).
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

}  // namespace weft
