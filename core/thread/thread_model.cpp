#include "core/thread/thread_model.h"

#include <cmath>
#include <sstream>

namespace weft::thread {
namespace {

std::string Format(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

Status ThreadModel::Validate() const {
  if (!(std::isfinite(radius_um) && radius_um > 0))
    return InvalidArgument("thread.radius_um", "must be a finite number > 0, got " + std::to_string(radius_um));
  // The estimators work with R^2 - b^2 in um^2: beyond this range R^2 over- or underflows and
  // every entry becomes a grazing one (tests/stability: ExtremeRadiiAreRejectedOrSane).
  if (!(radius_um >= 1e-6 && radius_um <= 1e9))
    return InvalidArgument("thread.radius_um", "must be in [1e-6, 1e9] um, got " + Format(radius_um));
  if (!(std::isfinite(n_host) && n_host >= 1.0 && n_host <= 4.0))
    return InvalidArgument("thread.medium.host_index", "must be in [1, 4], got " + std::to_string(n_host));
  if (bands.empty()) return InvalidArgument("spectral_grid", "at least one band is required");
  for (size_t i = 0; i < bands.size(); ++i) {
    const ThreadBand& b = bands[i];
    const std::string f = "bands[" + std::to_string(i) + "]";
    if (!(std::isfinite(b.sigma_s) && b.sigma_s >= 0))
      return InvalidArgument(f + ".sigma_s", "must be finite and >= 0");
    if (!(std::isfinite(b.sigma_a) && b.sigma_a >= 0))
      return InvalidArgument(f + ".sigma_a", "must be finite and >= 0");
    if (b.sigma_s > 0 && !b.phase) return InvalidArgument(f + ".phase", "required when sigma_s > 0");
    // Free paths below ~1e-12 R no longer move a photon at radius R (rounding): it would collide
    // in place until the event cap. Beyond 1e12 the thread is a semi-infinite medium anyway.
    if (!(b.sigma_t() * radius_um <= 1e12))
      return InvalidArgument(f + ".sigma_s", "optical radius R (sigma_s + sigma_a) must be <= 1e12, got " +
                                                 Format(b.sigma_t() * radius_um));
    if (i > 0 && !(b.wavelength_nm > bands[i - 1].wavelength_nm))
      return InvalidArgument(f + ".wavelength_nm", "wavelengths must be strictly increasing");
  }
  if (!(surface.roughness >= MicrofacetDistribution::kMinAlpha &&
        surface.roughness <= MicrofacetDistribution::kMaxAlpha))
    return InvalidArgument("thread.surface.roughness", "must be in [1e-4, 1], got " + std::to_string(surface.roughness));
  if (!(std::isfinite(surface.index) && surface.index >= 1.0 && surface.index <= 4.0))
    return InvalidArgument("thread.surface.index", "must be in [1, 4], got " + std::to_string(surface.index));
  return Status::Ok();
}

std::string ThreadModel::ToString() const {
  std::ostringstream s;
  s << "ThreadModel{radius_um=" << radius_um << " n_host=" << n_host << " bands=" << bands.size();
  if (!bands.empty()) {
    s << " [" << bands.front().wavelength_nm << " nm: sigma_s=" << bands.front().sigma_s
      << " sigma_a=" << bands.front().sigma_a << " ...]";
  }
  s << " surface=" << MicrofacetModelName(surface.model) << "/" << surface.roughness << "}";
  return s.str();
}

}  // namespace weft::thread
