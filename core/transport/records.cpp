// ToString, Merge and Validate for the tracer's value types.
#include <cmath>
#include <cstdio>

#include "core/transport/cylinder.h"
#include "core/transport/options.h"
#include "core/transport/photon.h"
#include "core/transport/slab.h"
#include "core/transport/tally.h"

namespace weft {

const char* FateName(Fate fate) {
  switch (fate) {
    case Fate::kExited: return "exited";
    case Fate::kAbsorbed: return "absorbed";
    case Fate::kRouletteKilled: return "roulette_killed";
    case Fate::kScatterCap: return "scatter_cap";
    case Fate::kStepCap: return "step_cap";
    case Fate::kLost: return "lost";
  }
  return "?";
}

const char* TransportModeName(TransportMode mode) {
  return mode == TransportMode::kAnalog ? "analog" : "weighted";
}

std::string Photon::ToString() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, " w=%.17g n_scatter=%d", w, n_scatter);
  return "Photon(p=" + p.ToString() + " d=" + d.ToString() + buf + ")";
}

void TransportCounters::Merge(const TransportCounters& o) {
  photons += o.photons;
  events += o.events;
  scatterings += o.scatterings;
  boundary_hits += o.boundary_hits;
  internal_reflections += o.internal_reflections;
  roulette_kills += o.roulette_kills;
  roulette_survivals += o.roulette_survivals;
  step_cap_hits += o.step_cap_hits;
  lost += o.lost;
  scatter_cap_stops += o.scatter_cap_stops;
  if (o.max_order > max_order) max_order = o.max_order;
  for (int i = 0; i < kOrderBins; ++i) order_histogram[i] += o.order_histogram[i];
}

std::string TransportCounters::ToString() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "TransportCounters(photons=%llu events=%llu scatterings=%llu boundary_hits=%llu "
                "internal_reflections=%llu roulette_kills=%llu roulette_survivals=%llu "
                "step_cap_hits=%llu lost=%llu scatter_cap_stops=%llu max_order=%d)",
                (unsigned long long)photons, (unsigned long long)events,
                (unsigned long long)scatterings, (unsigned long long)boundary_hits,
                (unsigned long long)internal_reflections, (unsigned long long)roulette_kills,
                (unsigned long long)roulette_survivals, (unsigned long long)step_cap_hits,
                (unsigned long long)lost, (unsigned long long)scatter_cap_stops, max_order);
  return buf;
}

std::string Moments::ToString(uint64_t n) const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.8g +- %.3g (n=%llu)", Mean(n), StdErr(n),
                (unsigned long long)n);
  return buf;
}

namespace {
bool PositiveFinite(double v) { return std::isfinite(v) && v > 0; }
}  // namespace

Status TransportMedium::Validate(const std::string& f) const {
  if (!(std::isfinite(sigma_s) && sigma_s >= 0)) {
    return InvalidArgument(f + ".sigma_s", "must be finite and >= 0");
  }
  if (!(std::isfinite(sigma_a) && sigma_a >= 0)) {
    return InvalidArgument(f + ".sigma_a", "must be finite and >= 0");
  }
  if (sigma_s > 0 && phase == nullptr) {
    return InvalidArgument(f + ".phase", "a scattering medium needs a phase function");
  }
  return Status::Ok();
}

std::string TransportMedium::ToString() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "TransportMedium(sigma_s=%.17g sigma_a=%.17g phase=", sigma_s,
                sigma_a);
  return buf + (phase ? phase->ToString() : std::string("none")) + ")";
}

Status TransportOptions::Validate(const std::string& f) const {
  if (!(roulette_threshold >= 0 && roulette_threshold < 1)) {
    return InvalidArgument(f + ".roulette_threshold", "must be in [0, 1)");
  }
  if (!(roulette_boost > 1 && std::isfinite(roulette_boost))) {
    return InvalidArgument(f + ".roulette_boost", "must be finite and > 1");
  }
  if (max_scatterings < 0) return InvalidArgument(f + ".max_scatterings", "must be >= 0");
  if (max_steps < 1) return InvalidArgument(f + ".max_steps", "must be >= 1");
  return Status::Ok();
}

Status SlabGeometry::Validate(double thickness, double n_slab, double n_above, double n_below) {
  if (!(thickness > 0) || std::isnan(thickness)) {
    return InvalidArgument("thickness", "must be > 0 (or inf for a semi-infinite slab)");
  }
  if (!PositiveFinite(n_slab)) return InvalidArgument("n", "must be finite and > 0");
  if (!PositiveFinite(n_above)) return InvalidArgument("n-above", "must be finite and > 0");
  if (!PositiveFinite(n_below)) return InvalidArgument("n-below", "must be finite and > 0");
  return Status::Ok();
}

std::string SlabGeometry::ToString() const {
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "SlabGeometry(thickness=%.17g n=%.17g n_above=%.17g n_below=%.17g)",
                thickness_, n_, n_above_, n_below_);
  return buf;
}

Status CylinderGeometry::Validate(double radius, double n_inside, double n_outside) {
  if (!PositiveFinite(radius)) return InvalidArgument("radius", "must be finite and > 0");
  if (!PositiveFinite(n_inside)) return InvalidArgument("n_inside", "must be finite and > 0");
  if (!PositiveFinite(n_outside)) return InvalidArgument("n_outside", "must be finite and > 0");
  return Status::Ok();
}

std::string CylinderGeometry::ToString() const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "CylinderGeometry(radius=%.17g n_inside=%.17g n_outside=%.17g)",
                r_, n_in_, n_out_);
  return buf;
}

}  // namespace weft
