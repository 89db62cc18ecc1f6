// Warps from the unit square to directions and points, each with its pdf and its inverse.
//
// Conventions: u is a point of [0, 1)^2; directions are unit vectors in a local frame whose z axis
// is the surface normal (or, for the cone, the cone axis). Pdfs are per steradian for directions
// and per unit area for the disk. Each Invert*() maps a point of the warp's image back to the u
// that produces it (up to round-off), so Invert(Sample(u)) == u; the round trip is tested.
// Thread safety: pure functions.
#pragma once

#include "core/base/math.h"
#include "core/base/vec3.h"

namespace weft {

// A point of the plane (or of the unit square of random numbers).
struct Point2 {
  double x = 0, y = 0;
};

// Uniform on the unit sphere: z = 1 - 2 u.x, phi = 2 pi u.y. pdf = 1 / (4 pi).
Vec3 SampleUniformSphere(Point2 u);
inline double UniformSpherePdf() { return 1.0 / kFourPi; }
Point2 InvertUniformSphereSample(const Vec3& w);

// Uniform on the upper hemisphere (z >= 0): z = u.x, phi = 2 pi u.y. pdf = 1 / (2 pi) for z >= 0.
Vec3 SampleUniformHemisphere(Point2 u);
inline double UniformHemispherePdf() { return 1.0 / kTwoPi; }
Point2 InvertUniformHemisphereSample(const Vec3& w);

// Shirley & Chiu (1997) concentric map of the square onto the unit disk (area-preserving up to a
// constant, continuous, low distortion). pdf = 1 / pi per unit area.
Point2 SampleUniformDiskConcentric(Point2 u);
inline double UniformDiskPdf() { return kInvPi; }
Point2 InvertUniformDiskConcentric(Point2 p);

// Cosine-weighted upper hemisphere (Malley's method on the concentric disk). pdf = cos theta / pi.
Vec3 SampleCosineHemisphere(Point2 u);
inline double CosineHemispherePdf(double cos_theta) {
  return cos_theta > 0 ? cos_theta * kInvPi : 0.0;
}
Point2 InvertCosineHemisphereSample(const Vec3& w);

// Uniform in the cone of directions around +z with cos theta >= cos_theta_max, cos_theta_max in
// [-1, 1). cos theta = 1 - u.x (1 - cos_theta_max), phi = 2 pi u.y.
// pdf = 1 / (2 pi (1 - cos_theta_max)) inside the cone, 0 outside.
Vec3 SampleUniformCone(Point2 u, double cos_theta_max);
inline double UniformConePdf(double cos_theta_max) {
  return 1.0 / (kTwoPi * (1.0 - cos_theta_max));
}
Point2 InvertUniformConeSample(const Vec3& w, double cos_theta_max);

// phi = atan2(y, x) wrapped to [0, 2 pi).
double AzimuthOf(double x, double y);

}  // namespace weft
