// The Cook-Torrance reflection lobe of a rough dielectric surface (the surface part of the thread
// BRDF, docs/optics.md):
//
//   f(wo, wi) = D(wh) F(wo.wh) G2(wo, wi) / (4 cos theta_o cos theta_i),  wh = (wo+wi) / |wo+wi|
//
// Frame: local, z = outward macro-surface normal (pointing into the air around the fibre); x, y
// the axes of the distribution's roughnesses. wo points towards the viewer, wi towards the light,
// both away from the surface. Reflection only: any direction with z <= 0 gives 0.
// eta = n_fibre / n_outside (> 0; the source uses 1.5). F is the exact unpolarised dielectric
// Fresnel reflectance for light arriving from outside; FresnelMode::kUnit sets F = 1 (a lossless
// mirror microsurface, used by the energy tests).
// G2 is the height-correlated Smith term; sampling draws visible normals of wo (microfacet.h).
//
// Eval, Pdf and Sample share one set of early-outs (ReflectionHalfVector): whatever Sample cannot
// return (wo or wi below the surface, a degenerate half vector, zero density) gets 0 from Eval
// and Pdf. Sample returns exactly Eval(wo, wi) and Pdf(wo, wi) of the direction it draws.
//
// Energy: Albedo(wo) is the reflected fraction rho(wo) = integral of f cos theta_i dwi. The
// fraction that enters the fibre is modelled as TransmittedFraction(wo) = 1 - rho(wo): the energy
// the rough lobe does not reflect enters the fibre (including what single-scattering microfacet
// theory loses to shadowing), and inside it travels along the smooth-interface Snell direction
// used by the thread tracer. As alpha -> 0 this tends to the smooth Fresnel transmittance
// 1 - F(cos theta_o), which SmoothTransmittance() gives for comparison.
//
// Thread safety: immutable value type; share freely.
#pragma once

#include <optional>
#include <string>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/optics/bsdf_sample.h"
#include "core/optics/microfacet.h"
#include "core/optics/sampling.h"

namespace weft {

enum class FresnelMode { kDielectric, kUnit };

class CookTorranceLobe {
 public:
  // Quadrature resolution (per axis of the sample square) of Albedo().
  static constexpr int kAlbedoResolution = 96;

  // Validating factory: eta must be finite and > 0.
  static StatusOr<CookTorranceLobe> Create(const MicrofacetDistribution& distribution, double eta,
                                           FresnelMode mode = FresnelMode::kDielectric);
  // REQUIRES: eta finite and > 0 (checked).
  CookTorranceLobe(const MicrofacetDistribution& distribution, double eta,
                   FresnelMode mode = FresnelMode::kDielectric);

  const MicrofacetDistribution& distribution() const { return distribution_; }
  double eta() const { return eta_; }
  FresnelMode fresnel_mode() const { return mode_; }

  // f(wo, wi) [1/sr]; symmetric in its arguments (reciprocal), bit for bit.
  double Eval(const Vec3& wo, const Vec3& wi) const;
  // Solid-angle density of Sample's wi [1/sr]: D_wo(wh) / (4 wo . wh).
  double Pdf(const Vec3& wo, const Vec3& wi) const;
  // Draws wi by reflecting wo about a visible normal; nullopt when the reflected direction falls
  // below the surface (or another early-out applies). u in [0, 1)^2.
  std::optional<BsdfSample> Sample(const Vec3& wo, Point2 u) const;

  // Fresnel factor at microfacet cosine cos_theta_h (from outside).
  double Fresnel(double cos_theta_h) const;

  // rho(wo) in [0, 1]: integral over the upper hemisphere of f(wo, wi) cos theta_i. Computed
  // deterministically as the mean of F(wo.wm) G2 / G1(wo) over a resolution^2 midpoint grid of
  // the visible-normal sample square (0 where the reflection leaves the hemisphere); quadrature
  // error below 1e-3 at the default resolution (tested against Monte Carlo). 0 if wo.z <= 0.
  double Albedo(const Vec3& wo, int resolution = kAlbedoResolution) const;
  // 1 - Albedo(wo): the fraction of the flux arriving from wo that enters the fibre.
  double TransmittedFraction(const Vec3& wo, int resolution = kAlbedoResolution) const {
    return 1.0 - Albedo(wo, resolution);
  }
  // 1 - F(cos theta_o) of the smooth interface, the alpha -> 0 limit of TransmittedFraction.
  double SmoothTransmittance(double cos_theta_o) const;

  std::string ToString() const;

 private:
  // The shared early-outs: false if wo or wi is not strictly above the surface or the half
  // vector is degenerate; otherwise writes the unit half vector.
  static bool ReflectionHalfVector(const Vec3& wo, const Vec3& wi, Vec3* wh);

  MicrofacetDistribution distribution_;
  double eta_;
  FresnelMode mode_;
};

}  // namespace weft
