// Microfacet distributions of a rough surface: Beckmann (the source's model) and GGX
// (Trowbridge-Reitz), anisotropic, with Smith shadowing-masking and visible-normal sampling.
//
// Frame: local, z = macro-surface normal, x and y the axes of the roughnesses alpha_x, alpha_y
// (for a thread: x along the thread tangent if the caller builds the frame that way). All
// directions are unit vectors pointing away from the surface. wm is a microfacet normal.
//
// Roughness: alpha is the width of the slope distribution.
//  - Beckmann: P(slope) = exp(-(sx^2/ax^2 + sy^2/ay^2)) / (pi ax ay); isotropic alpha = m is the
//    RMS slope of Cook & Torrance (1982), sqrt(<sx^2 + sy^2>) = m (per axis m / sqrt 2).
//  - GGX: D = 1 / (pi ax ay (x^2/ax^2 + y^2/ay^2 + z^2)^2) for wm = (x, y, z) (Walter et al. 2007).
// Valid range: alpha in [kMinAlpha, kMaxAlpha] = [1e-4, 1]; every function is finite there for
// every direction (tested at both ends).
//
// Formulas (Heitz 2014, "Understanding the masking-shadowing function in microfacet-based BRDFs"):
//  - D(wm) is normalised as integral over the hemisphere of D(wm) cos theta_m dwm = 1.
//  - Lambda(w): Beckmann (erfc(a) form, exact): Lambda = (exp(-a^2) / (a sqrt(pi)) - erfc(a)) / 2,
//    GGX: Lambda = (sqrt(1 + 1/a^2) - 1) / 2, with a = 1 / (alpha_w tan theta) and alpha_w the
//    roughness projected on w's azimuth. Lambda depends on |cos theta| only (a direction below the
//    surface gets the value of its mirror image above).
//  - G1(w) = 1 / (1 + Lambda(w)); height-correlated Smith G2(wo, wi) = 1 / (1 + L(wo) + L(wi)).
//  - Visible normals: D_w(wm) = G1(w) max(0, w.wm) D(wm) / cos theta_w, a density over wm that
//    integrates to 1 for every w above the surface.
// Sampling of D_w: GGX by Heitz (2018), "Sampling the GGX distribution of visible normals";
// Beckmann by the slope-space method of Heitz & d'Eon (2014): the visible slopes of the
// stretched configuration are sampled exactly, the x slope by inverting its CDF
// (cos t sqrt(pi)/2 erfc(-x) + sin t exp(-x^2)/2) with a bracketed Halley iteration, the y slope
// as a Gaussian through an inverse erfc. Both are exact to round-off (approximations serve only
// as starting points).
//
// Thread safety: immutable value type; share freely.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/optics/sampling.h"

namespace weft {

enum class MicrofacetModel { kBeckmann, kGgx };

const char* MicrofacetModelName(MicrofacetModel model);

class MicrofacetDistribution {
 public:
  static constexpr double kMinAlpha = 1e-4;
  static constexpr double kMaxAlpha = 1.0;

  // Validating factory: alpha_x, alpha_y must be finite and in [kMinAlpha, kMaxAlpha].
  static StatusOr<MicrofacetDistribution> Create(MicrofacetModel model, double alpha_x,
                                                 double alpha_y);
  // REQUIRES: the same as Create (checked; a violation aborts: use Create for user input).
  MicrofacetDistribution(MicrofacetModel model, double alpha_x, double alpha_y);

  MicrofacetModel model() const { return model_; }
  double alpha_x() const { return alpha_x_; }
  double alpha_y() const { return alpha_y_; }

  // Normal distribution D(wm) [1/sr]; 0 for wm.z <= 0.
  double D(const Vec3& wm) const;
  // Smith Lambda(w) >= 0; +infinity at grazing (w.z == 0).
  double Lambda(const Vec3& w) const;
  // Smith masking G1(w) in [0, 1].
  double G1(const Vec3& w) const { return 1.0 / (1.0 + Lambda(w)); }
  // Height-correlated Smith shadowing-masking G2(wo, wi) in [0, 1].
  // Symmetric in its arguments bit for bit (the two Lambdas are added first).
  double G2(const Vec3& wo, const Vec3& wi) const {
    return 1.0 / (1.0 + (Lambda(wo) + Lambda(wi)));
  }
  // Density of visible normals D_w(wm) [1/sr]; 0 unless w.z > 0, wm.z > 0 and w.wm > 0.
  double VisibleD(const Vec3& w, const Vec3& wm) const;
  // Draws wm with density VisibleD(w, .) from u in [0, 1)^2. REQUIRES: w.z > 0.
  Vec3 SampleVisibleNormal(const Vec3& w, Point2 u) const;

  std::string ToString() const;

 private:
  Vec3 SampleVisibleGgx(const Vec3& w, Point2 u) const;
  Vec3 SampleVisibleBeckmann(const Vec3& w, Point2 u) const;

  MicrofacetModel model_;
  double alpha_x_, alpha_y_;
};

// Visible slopes of the standard Beckmann configuration (alpha = 1, w in the xz plane at polar
// angle theta with cos theta = cos_theta >= 0): density proportional to
// max(0, cos theta - x sin theta) exp(-x^2 - y^2). Exposed for tests.
Point2 SampleBeckmannVisibleSlopes(double cos_theta, Point2 u);

// Inverse of the complementary error function: erfc(ErfcInv(z)) == z to ~1e-13 relative for
// z in (0, 2); +infinity for z <= 0, -infinity for z >= 2.
double ErfcInv(double z);

}  // namespace weft
