// A precomputed table of a Cook-Torrance lobe's directional albedo rho(wo) and of the fraction
// 1 - rho(wo) that enters the fibre (cook_torrance.h explains the model), for tracers that need
// it per photon: CookTorranceLobe::Albedo costs resolution^2 lobe samples, a lookup costs a
// bilinear interpolation.
//
// Frame: the lobe's local frame (z = outward normal, x = the alpha_x axis). Nodes are uniform in
// cos theta_o over [0, 1] (rho is close to linear in cos theta_o near grazing, where it changes
// fastest) and, for anisotropic lobes, uniform in sin^2 phi_o over [0, 1] (the projected
// roughness is linear in it); the other quadrants follow from the distribution's symmetry under
// x -> -x and y -> -y. Isotropic lobes store one phi column.
// Accuracy: the lobe's quadrature error (< 1e-3) plus the interpolation error at the default
// 91 x 10 nodes: < 1e-3 for isotropic lobes, < 5e-3 for anisotropic ones near grazing (tested).
// Directions with z <= 0 give rho = 0.
// Thread safety: immutable after construction; share freely. Construction costs
// theta_nodes x phi_nodes x resolution^2 lobe samples (about 0.1-1 s for an isotropic lobe).
#pragma once

#include <vector>

#include "core/base/vec3.h"
#include "core/optics/cook_torrance.h"

namespace weft {

class AlbedoTable {
 public:
  // REQUIRES: theta_nodes >= 2, phi_nodes >= 2 (phi_nodes is ignored for isotropic lobes).
  explicit AlbedoTable(const CookTorranceLobe& lobe, int theta_nodes = 91, int phi_nodes = 10,
                       int resolution = CookTorranceLobe::kAlbedoResolution);

  // rho(wo), interpolated; 0 for wo.z <= 0.
  double Albedo(const Vec3& wo) const;
  // 1 - rho(wo): the fraction entering the fibre; 0 for wo.z <= 0 (no light arrives from there).
  double TransmittedFraction(const Vec3& wo) const { return wo.z > 0 ? 1.0 - Albedo(wo) : 0.0; }

  int theta_nodes() const { return theta_nodes_; }
  int phi_nodes() const { return phi_nodes_; }

 private:
  double At(int it, int ip) const { return rho_[it * phi_nodes_ + ip]; }

  int theta_nodes_;
  int phi_nodes_;  // 1 for isotropic lobes
  std::vector<double> rho_;
};

}  // namespace weft
