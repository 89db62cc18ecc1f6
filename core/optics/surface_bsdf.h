// A Cook-Torrance lobe placed on a surface point: converts world directions to the local frame
// and back, and sanitises every sample (bsdf_sample.h), so transport code may divide by
// BsdfSample::pdf without checking. This is the interface the thread tracer calls.
//
// Frame: `frame` maps local (s, t, n) to world; n is the outward macro normal, s the axis of
// alpha_x (for a thread, the fibre tangent). Directions in and out are world-space unit vectors
// pointing away from the surface (wo to the viewer, wi to the light).
// Thread safety: immutable value type.
#pragma once

#include <optional>

#include "core/base/vec3.h"
#include "core/optics/bsdf_sample.h"
#include "core/optics/cook_torrance.h"

namespace weft {

class SurfaceBsdf {
 public:
  SurfaceBsdf(const Frame& frame, const CookTorranceLobe& lobe) : frame_(frame), lobe_(lobe) {}

  const Frame& frame() const { return frame_; }
  const CookTorranceLobe& lobe() const { return lobe_; }

  double Eval(const Vec3& wo, const Vec3& wi) const {
    return lobe_.Eval(frame_.ToLocal(wo), frame_.ToLocal(wi));
  }
  double Pdf(const Vec3& wo, const Vec3& wi) const {
    return lobe_.Pdf(frame_.ToLocal(wo), frame_.ToLocal(wi));
  }
  // A sanitised sample with wi in world space; nullopt if the lobe returned nothing usable.
  std::optional<BsdfSample> Sample(const Vec3& wo, Point2 u) const {
    std::optional<BsdfSample> s = SanitizeSample(lobe_.Sample(frame_.ToLocal(wo), u));
    if (s) s->wi = frame_.FromLocal(s->wi);
    return s;
  }
  // Reflected and entering fractions for light arriving from world direction w (cook_torrance.h).
  double Albedo(const Vec3& w) const { return lobe_.Albedo(frame_.ToLocal(w)); }
  double TransmittedFraction(const Vec3& w) const {
    return lobe_.TransmittedFraction(frame_.ToLocal(w));
  }

 private:
  Frame frame_;
  CookTorranceLobe lobe_;
};

}  // namespace weft
