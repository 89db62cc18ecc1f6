#include "core/base/vec3.h"

#include <cstdio>

namespace weft {

std::string Vec3::ToString() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.17g, %.17g, %.17g)", x, y, z);
  return buf;
}

Frame Frame::FromNormal(const Vec3& n) {
  const double sign = std::copysign(1.0, n.z);
  const double a = -1.0 / (sign + n.z);
  const double b = n.x * n.y * a;
  Frame f;
  f.s = {1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
  f.t = {b, sign + n.y * n.y * a, -n.y};
  f.n = n;
  return f;
}

}  // namespace weft
