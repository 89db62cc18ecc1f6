#include "proto/convert/estimate_convert.h"

#include <algorithm>
#include <cmath>

namespace weft::convert {
namespace {

uint64_t Photons(double n) { return static_cast<uint64_t>(std::ceil(std::min(n, 1.8e19))); }

}  // namespace

weft::v1::EstimateResponse EstimateToProto(const accuracy::PilotResult& pilot, const accuracy::Prediction& p,
                                           double target, int workers, double prepare_s,
                                           uint64_t photons_per_task) {
  weft::v1::EstimateResponse out;
  out.set_target_error(target);
  out.set_photons(Photons(p.photons));
  out.set_seconds(prepare_s + p.seconds);
  out.set_workers(workers);
  out.set_error_constant(pilot.model.error_constant);
  out.set_seconds_per_photon(pilot.model.seconds_per_photon);
  out.set_setup_s(pilot.model.setup_s);
  out.set_prepare_s(prepare_s);
  if (photons_per_task > 0) out.set_photons_per_task(photons_per_task);
  out.set_pilot_photons(pilot.photons);
  out.set_pilot_seconds(pilot.seconds);
  out.set_pilot_error(pilot.error);
  out.set_fitted_exponent(pilot.model.fitted_exponent);
  out.set_photons_upper(Photons(p.photons_upper));
  out.set_seconds_upper(prepare_s + p.seconds_upper);
  return out;
}

}  // namespace weft::convert
