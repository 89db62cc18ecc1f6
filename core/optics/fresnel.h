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

// cos^2 theta_t = 1 - (1 - cos^2 theta_i) / eta^2, written as (cos^2 theta_i + (eta-1)(eta+1)) /
// eta^2 so that it does not cancel for eta near 1 (and is exactly cos^2 theta_i at eta = 1).
// <= 0 means total internal reflection.
inline double CosThetaTransmittedSquared(double cos_theta_i, double eta) {
  return (cos_theta_i * cos_theta_i + (eta - 1.0) * (eta + 1.0)) / (eta * eta);
}

// Fresnel reflectance, the mean of the s and p reflectances. Returns 1 under total internal
// reflection. Exact (no Schlick approximation); stable at normal and grazing incidence.
inline double FresnelDielectric(double cos_theta_i, double eta) {
  cos_theta_i = Clamp(cos_theta_i, 0.0, 1.0);
  const double cos2_t = CosThetaTransmittedSquared(cos_theta_i, eta);
  if (cos2_t <= 0.0) return 1.0;
  const double cos_t = std::sqrt(cos2_t);
  const double r_par = (eta * cos_theta_i - cos_t) / (eta * cos_theta_i + cos_t);
  const double r_perp = (cos_theta_i - eta * cos_t) / (cos_theta_i + eta * cos_t);
  return 0.5 * (r_par * r_par + r_perp * r_perp);
}

// Reflectance and the cosine of the refracted direction, from one evaluation. Same conventions
// as FresnelDielectric; cos_theta_t >= 0 is measured from the normal on the far side. Under total
// internal reflection reflectance = 1, cos_theta_t = 0 and tir = true.
struct FresnelDielectricTerms {
  double reflectance = 1;
  double cos_theta_t = 0;
  bool tir = true;
};
inline FresnelDielectricTerms FresnelDielectricFull(double cos_theta_i, double eta) {
  cos_theta_i = Clamp(cos_theta_i, 0.0, 1.0);
  const double cos2_t = CosThetaTransmittedSquared(cos_theta_i, eta);
  if (cos2_t <= 0.0) return {1.0, 0.0, true};
  const double cos_t = std::sqrt(cos2_t);
  const double r_par = (eta * cos_theta_i - cos_t) / (eta * cos_theta_i + cos_t);
  const double r_perp = (cos_theta_i - eta * cos_t) / (cos_theta_i + eta * cos_t);
  return {0.5 * (r_par * r_par + r_perp * r_perp), cos_t, false};
}

// Fresnel reflectance for a cosine of either sign: cos_theta >= 0 is incidence from the side the
// normal points to (relative index eta), cos_theta < 0 from the other side (relative index 1/eta).
// eta = n_behind_normal / n_normal_side, e.g. n_fibre / n_air with the outward normal.
inline double FresnelDielectricTwoSided(double cos_theta, double eta) {
  return cos_theta >= 0 ? FresnelDielectric(cos_theta, eta)
                        : FresnelDielectric(-cos_theta, 1.0 / eta);
}

// Refracts wi (pointing away from the surface, on the side n points to) through the interface
// with relative index eta. Writes the transmitted direction (pointing away, on the other side)
// and returns false under total internal reflection.
inline bool Refract(const Vec3& wi, const Vec3& n, double eta, Vec3* wt) {
  const double cos_i = Dot(n, wi);
  const double cos2_t = CosThetaTransmittedSquared(cos_i, eta);
  if (cos2_t <= 0.0) return false;
  const double cos_t = std::sqrt(cos2_t);
  *wt = -wi / eta + n * (cos_i / eta - cos_t);
  return true;
}

// Mirror reflection of wi about n (both pointing away from the surface).
inline Vec3 Reflect(const Vec3& wi, const Vec3& n) { return -wi + n * (2.0 * Dot(wi, n)); }

}  // namespace weft
