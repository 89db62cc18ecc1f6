#include "core/optics/bsdf_sample.h"

#include <cmath>
#include <cstdio>

namespace weft {

std::string BsdfSample::ToString() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "BsdfSample{wi=(%.9g, %.9g, %.9g), f=%.9g, pdf=%.9g}", wi.x, wi.y,
                wi.z, f, pdf);
  return buf;
}

std::optional<BsdfSample> SanitizeSample(std::optional<BsdfSample> sample) {
  if (!sample) return std::nullopt;
  if (!IsFinite(sample->wi) || std::fabs(Length(sample->wi) - 1.0) > 1e-6) return std::nullopt;
  if (!std::isfinite(sample->pdf) || !(sample->pdf > 0)) return std::nullopt;
  if (!std::isfinite(sample->f) || !(sample->f >= 0)) return std::nullopt;
  return sample;
}

}  // namespace weft
