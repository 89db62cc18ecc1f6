// Smooth dielectric interfaces for unpolarised light.
//
// eta = n_transmitted / n_incident (the index on the far side over the index on the near side).
// cos_theta_i is the cosine between the incident direction (pointing away from the surface, on the
// near side) and the normal on the near side; it is in [0, 1].
// Thread safety: pure functions.
#pragma once

#include <cmath>

#include "core/base/math.h"
#include "core/base/vec3.h"

namespace weft {

// Fresnel reflectance, the mean of the s and p reflectances. Returns 1 under total internal
// reflection. Exact (no Schlick approximation); stable at normal and grazing incidence.
inline double FresnelDielectric(double cos_theta_i, double eta) {
  cos_theta_i = Clamp(cos_theta_i, 0.0, 1.0);
  const double sin2_t = (1.0 - cos_theta_i * cos_theta_i) / (eta * eta);
  if (sin2_t >= 1.0) return 1.0;
  const double cos_t = SafeSqrt(1.0 - sin2_t);
  const double r_par = (eta * cos_theta_i - cos_t) / (eta * cos_theta_i + cos_t);
  const double r_perp = (cos_theta_i - eta * cos_t) / (cos_theta_i + eta * cos_t);
  return 0.5 * (r_par * r_par + r_perp * r_perp);
}

// Refracts wi (pointing away from the surface, on the side n points to) through the interface
// with relative index eta. Writes the transmitted direction (pointing away, on the other side)
// and returns false under total internal reflection.
inline bool Refract(const Vec3& wi, const Vec3& n, double eta, Vec3* wt) {
  const double cos_i = Dot(n, wi);
  const double sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1.0) return false;
  const double cos_t = SafeSqrt(1.0 - sin2_t);
  *wt = -wi / eta + n * (cos_i / eta - cos_t);
  return true;
}

// Mirror reflection of wi about n (both pointing away from the surface).
inline Vec3 Reflect(const Vec3& wi, const Vec3& n) { return -wi + n * (2.0 * Dot(wi, n)); }

}  // namespace weft
