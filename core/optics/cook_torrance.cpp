#include "core/optics/cook_torrance.h"

#include <cmath>
#include <cstdio>

#include "core/base/check.h"
#include "core/optics/fresnel.h"

namespace weft {

StatusOr<CookTorranceLobe> CookTorranceLobe::Create(const MicrofacetDistribution& distribution,
                                                    double eta, FresnelMode mode) {
  if (!std::isfinite(eta) || !(eta > 0)) {
    char why[96];
    std::snprintf(why, sizeof why, "must be finite and > 0, got %g", eta);
    return InvalidArgument("eta", why);
  }
  return CookTorranceLobe(distribution, eta, mode);
}

CookTorranceLobe::CookTorranceLobe(const MicrofacetDistribution& distribution, double eta,
                                   FresnelMode mode)
    : distribution_(distribution), eta_(eta), mode_(mode) {
  WEFT_CHECK(std::isfinite(eta) && eta > 0);
}

bool CookTorranceLobe::ReflectionHalfVector(const Vec3& wo, const Vec3& wi, Vec3* wh) {
  if (!(wo.z > 0) || !(wi.z > 0)) return false;
  const Vec3 sum = wo + wi;
  const double len = Length(sum);
  if (!(len > 0) || !std::isfinite(len)) return false;
  *wh = sum / len;
  return true;
}

double CookTorranceLobe::Fresnel(double cos_theta_h) const {
  return mode_ == FresnelMode::kUnit ? 1.0 : FresnelDielectric(cos_theta_h, eta_);
}

double CookTorranceLobe::Eval(const Vec3& wo, const Vec3& wi) const {
  Vec3 wh;
  if (!ReflectionHalfVector(wo, wi, &wh)) return 0.0;
  // wo.wh == wi.wh in exact arithmetic; the symmetric mean, and products and sums formed in an
  // order that does not depend on which argument is which, keep Eval reciprocal bit for bit.
  const double cos_h = 0.5 * (Dot(wo, wh) + Dot(wi, wh));
  return distribution_.D(wh) * Fresnel(cos_h) * distribution_.G2(wo, wi) / (4.0 * (wo.z * wi.z));
}

double CookTorranceLobe::Pdf(const Vec3& wo, const Vec3& wi) const {
  Vec3 wh;
  if (!ReflectionHalfVector(wo, wi, &wh)) return 0.0;
  const double cos_h = Dot(wo, wh);
  if (!(cos_h > 0)) return 0.0;
  // Jacobian of the reflection map wm -> wi: dwm / dwi = 1 / (4 wo.wm).
  return distribution_.VisibleD(wo, wh) / (4.0 * cos_h);
}

std::optional<BsdfSample> CookTorranceLobe::Sample(const Vec3& wo, Point2 u) const {
  if (!(wo.z > 0)) return std::nullopt;
  const Vec3 wm = distribution_.SampleVisibleNormal(wo, u);
  const Vec3 wi = Normalize(-wo + wm * (2.0 * Dot(wo, wm)));
  // The same early-outs as Eval and Pdf: both are evaluated on the drawn direction.
  BsdfSample s{wi, Eval(wo, wi), Pdf(wo, wi)};
  if (!(s.pdf > 0)) return std::nullopt;
  return s;
}

double CookTorranceLobe::Albedo(const Vec3& wo, int resolution) const {
  if (!(wo.z > 0) || resolution < 1) return 0.0;
  // rho = E over visible normals wm of F(wo.wm) G2(wo, wi) / G1(wo) [wi above]: with wm drawn from
  // D_wo, f cos_i / pdf = F G2 / G1. The expectation is an integral over the sample square.
  const double g1 = distribution_.G1(wo);
  if (!(g1 > 0)) return 0.0;
  const double inv = 1.0 / resolution;
  double sum = 0;
  for (int i = 0; i < resolution; ++i) {
    for (int j = 0; j < resolution; ++j) {
      const Point2 u{(i + 0.5) * inv, (j + 0.5) * inv};
      const Vec3 wm = distribution_.SampleVisibleNormal(wo, u);
      const double cos_m = Dot(wo, wm);
      const Vec3 wi = Normalize(-wo + wm * (2.0 * cos_m));
      if (!(wi.z > 0) || !(cos_m > 0)) continue;
      sum += Fresnel(cos_m) * distribution_.G2(wo, wi);
    }
  }
  return sum * inv * inv / g1;
}

double CookTorranceLobe::SmoothTransmittance(double cos_theta_o) const {
  return 1.0 - Fresnel(cos_theta_o);
}

std::string CookTorranceLobe::ToString() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "CookTorranceLobe{%s, eta=%.6g, fresnel=%s}",
                distribution_.ToString().c_str(), eta_,
                mode_ == FresnelMode::kUnit ? "unit" : "dielectric");
  return buf;
}

}  // namespace weft
