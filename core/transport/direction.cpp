#include "core/transport/direction.h"

#include <cmath>

namespace weft::direction_internal {
namespace {

AzimuthTable Build() {
  AzimuthTable t{};
  for (int j = 0; j < kAzimuthSectors; ++j) {
    const double phi = kTwoPi * (j + 0.5) / kAzimuthSectors;
    t.c[j] = std::cos(phi);
    t.s[j] = std::sin(phi);
  }
  return t;
}

}  // namespace

const AzimuthTable& GetAzimuthTable() {
  static const AzimuthTable table = Build();
  return table;
}

}  // namespace weft::direction_internal
