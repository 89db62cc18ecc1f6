#include "core/thread/forced_lattice.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace weft::thread {

double LatticeMinDistance(int m, uint32_t g) {
  double best = HUGE_VAL;
  for (int i = 1; i < m; ++i) {
    const double x = static_cast<double>(i) / m;
    const double y = static_cast<double>((static_cast<uint64_t>(i) * g) % static_cast<uint64_t>(m)) / m;
    const double dx = std::min(x, 1.0 - x), dy = std::min(y, 1.0 - y);
    best = std::min(best, std::sqrt(dx * dx + dy * dy));
  }
  return best;
}

uint32_t LatticeGenerator(int m) {
  static const std::array<uint32_t, kMaxLatticePoints + 1> table = [] {
    std::array<uint32_t, kMaxLatticePoints + 1> t{};
    for (int n = 2; n <= kMaxLatticePoints; ++n) {
      double best = -1;
      for (int g = 1; g < n; ++g) {
        if (std::gcd(g, n) != 1) continue;
        const double d = LatticeMinDistance(n, static_cast<uint32_t>(g));
        if (d > best * (1 + 1e-12)) {
          best = d;
          t[n] = static_cast<uint32_t>(g);
        }
      }
    }
    return t;
  }();
  return (m >= 1 && m <= kMaxLatticePoints) ? table[m] : 0u;
}

const LatticeOffsets& LatticeOffsetsFor(int m) {
  static const std::array<LatticeOffsets, kMaxLatticePoints + 1> tables = [] {
    std::array<LatticeOffsets, kMaxLatticePoints + 1> t{};
    for (int n = 1; n <= kMaxLatticePoints; ++n) {
      const uint32_t g = LatticeGenerator(n);
      for (int i = 0; i < n; ++i) {
        double u;
        LatticePoint(n, g, i, LatticeShift{0.0, 0u}, &u, &t[n].phi[i]);
        t[n].u[i] = static_cast<double>(i) / static_cast<double>(n);
      }
    }
    return t;
  }();
  return tables[static_cast<size_t>(std::clamp(m, 1, kMaxLatticePoints))];
}

}  // namespace weft::thread
