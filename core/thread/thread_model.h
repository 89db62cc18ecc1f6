// The thread as the engine sees it: an infinite smooth circular cylinder of radius R filled with a
// homogeneous scattering medium, one set of optical coefficients per spectral band, and the
// Cook-Torrance parameters of its surface.
//
// Units: radius in micrometres (um); sigma_s, sigma_a in 1/um; wavelengths in nm.
// Geometry (world frame of the tracer): the axis is world z; a point of the surface at angular
// position psi (radians, measured from world +x towards +y) has outward normal (cos psi, sin psi, 0).
// The local frame of that point is the *thread frame* of docs/thread.md:
//   x = thread tangent = world +z, z = outward normal, y = z cross x = (sin psi, -cos psi, 0).
// The host index n_host does not depend on wavelength (only sigma_s, sigma_a and the phase function
// do); this is what lets one sampled path serve every band (spectral MIS, see tracer.h).
// Thread safety: immutable values after construction; the phase functions are shared read-only.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/medium/phase.h"
#include "core/optics/microfacet.h"

namespace weft::thread {

// The medium inside the thread for one band.
struct ThreadBand {
  double wavelength_nm = 550;
  double sigma_s = 0;  // scattering coefficient, 1/um, >= 0
  double sigma_a = 0;  // absorption coefficient (particles + dye in the host), 1/um, >= 0
  std::shared_ptr<const PhaseFunction> phase;  // normalised over 4 pi sr; required if sigma_s > 0
  double sigma_t() const { return sigma_s + sigma_a; }
  double albedo() const { return sigma_t() > 0 ? sigma_s / sigma_t() : 0.0; }
};

// Cook-Torrance surface part: f = D(h) F(wi.h) G2(wi, wo) / (4 cos_i cos_o), in the thread frame.
struct ThreadSurface {
  MicrofacetModel model = MicrofacetModel::kBeckmann;
  double roughness = 0.3;  // alpha (Beckmann: RMS slope m), in [1e-4, 1]
  double index = 1.557;    // refractive index in the Fresnel term (usually = n_host)
};

struct ThreadModel {
  double radius_um = 100;  // > 0
  double n_host = 1.557;   // host refractive index (real), in [1, 4]
  std::vector<ThreadBand> bands;  // one per simulated band, wavelengths strictly increasing
  ThreadSurface surface;

  // Names the offending field: "thread.radius_um: must be > 0, got -1".
  Status Validate() const;
  std::string ToString() const;
};

// Frame of the surface point at angular position psi (see the file comment).
inline Frame SurfaceFrame(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  return Frame{Vec3(0, 0, 1), Vec3(s, -c, 0), Vec3(c, s, 0)};
}

}  // namespace weft::thread
