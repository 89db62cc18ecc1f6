// The result of sampling a BSDF lobe, and the one place where samples are sanitised.
//
// Frame: wi is in the frame the lobe was sampled in (local z = normal for a lobe, world for
// SurfaceBsdf); it points away from the surface, towards the light. f is the BSDF value
// f(wo, wi) [1/sr] (cosine not included); pdf is the solid-angle density of wi [1/sr].
// Thread safety: value types and pure functions.
#pragma once

#include <optional>
#include <string>

#include "core/base/vec3.h"

namespace weft {

struct BsdfSample {
  Vec3 wi;
  double f = 0;
  double pdf = 0;

  std::string ToString() const;
};

// Drops samples a tracer must not use: a non-finite or non-unit wi, a pdf that is not finite
// and > 0, or an f that is not finite and >= 0. Every sample handed to transport code passes
// through here, so callers may divide by pdf without checking.
std::optional<BsdfSample> SanitizeSample(std::optional<BsdfSample> sample);

}  // namespace weft
