// Synthetic thread tables for the fabric tests (kThreadConvention, beam-normalised): independent of
// the thread engine, so the fabric algorithms are tested on scattering laws with known answers.
#pragma once

#include <cmath>
#include <algorithm>
#include <functional>
#include <memory>

#include "core/base/math.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/fabric/fabric_bsdf.h"
#include "core/fabric/thread_sampler.h"
#include "core/scene/tile_scene.h"
#include "core/weave/fabric.h"

namespace weft::fabric::testing {

// f_beam(wi_B, wo_B, band) evaluated at the cell centres of a thread grid.
inline TabulatedBrdf MakeThreadTable(int n_theta_hemi, int n_phi, std::vector<double> wavelengths,
                                     const std::function<double(const Vec3&, const Vec3&, size_t)>& f) {
  BrdfMetadata m;
  m.wavelengths_nm = std::move(wavelengths);
  m.convention = kThreadConvention;
  auto t = TabulatedBrdf::Create(BrdfGrid::ThreadGrid(n_theta_hemi, n_phi), m).value();
  const BrdfGrid& g = t.grid();
  auto v = t.mutable_values();
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi)
      for (size_t to = 0; to < g.theta_out.bins(); ++to)
        for (size_t po = 0; po < g.phi_out.bins(); ++po)
          for (size_t k = 0; k < t.bands(); ++k)
            v[t.Index(ti, pi, to, po, k)] =
                static_cast<float>(f(t.IncidentDirection(ti, pi), t.OutgoingDirection(to, po), k));
  return t;
}

// A Lambertian surface of albedo rho on the thread: f_beam = rho max(0, cos theta_i) / pi, stored
// as exact cell averages over the incident cell (uniform in solid angle), as the thread engine's
// tables are: mean of max(0, cos) over [t0, t1] = (sin^2 t1' - sin^2 t0) / (2 (cos t0 - cos t1))
// with t1' = min(t1, pi/2).
inline TabulatedBrdf LambertianThread(double rho, int n_theta_hemi = 9, int n_phi = 36, size_t bands = 1) {
  std::vector<double> wl;
  for (size_t k = 0; k < bands; ++k) wl.push_back(500.0 + 10.0 * k);
  const double dt = kPi / (2 * n_theta_hemi);
  return MakeThreadTable(n_theta_hemi, n_phi, wl, [rho, dt](const Vec3& wi, const Vec3&, size_t) {
    const double th = std::acos(std::clamp(wi.z, -1.0, 1.0));
    const double t0 = std::floor(th / dt) * dt, t1 = t0 + dt;
    if (t0 >= 0.5 * kPi - 1e-12) return 0.0;
    const double t1c = std::min(t1, 0.5 * kPi);
    const double mean_cos = (Sqr(std::sin(t1c)) - Sqr(std::sin(t0))) / (2 * (std::cos(t0) - std::cos(t1)));
    return rho * mean_cos * kInvPi;
  });
}

// A uniformly diffusing thread: every point of the circumference emits the same Lambertian
// radiance, proportional to the power the thread intercepts per unit length (2 R E sin a, a the
// light's inclination to the axis): f_beam = rho sin a / pi^2 for wi over the whole sphere of B,
// sin a = sqrt(1 - wi_x^2) in B's frame. Albedo rho at every inclination (the exits integrate to
// rho E 2R sin a per unit length). The thread whose top point represents its whole circumference,
// as the averaging model assumes.
inline TabulatedBrdf UniformDiffuserThread(double rho, int n_theta_hemi = 9, int n_phi = 36) {
  return MakeThreadTable(n_theta_hemi, n_phi, {550}, [rho](const Vec3& wi, const Vec3&, size_t) {
    return rho * std::sqrt(std::max(0.0, 1 - wi.x * wi.x)) * kInvPi * kInvPi;
  });
}

// A sampler for a surface law: the whole table is its local part (light leaves where it entered).
inline ThreadSampler SurfaceLawSampler(const TabulatedBrdf& table, ThreadSamplerOptions options = {}) {
  options.local_part = &table;
  return ThreadSampler::Build(table, options).value();
}

inline FabricGeometry PlainGeometry(double radius = 100, double count = 20) {
  FabricGeometryParams p;
  p.weave = Weave::Plain();
  p.warp.radius_um = p.weft.radius_um = radius;
  p.warp.count_per_cm = p.weft.count_per_cm = count;
  return FabricGeometry::Build(p).value();
}

}  // namespace weft::fabric::testing
