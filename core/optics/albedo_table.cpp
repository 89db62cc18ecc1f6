#include "core/optics/albedo_table.h"

#include <cmath>

#include "core/base/check.h"
#include "core/base/math.h"

namespace weft {
namespace {

Vec3 FromAngles(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

}  // namespace

AlbedoTable::AlbedoTable(const CookTorranceLobe& lobe, int theta_nodes, int phi_nodes,
                         int resolution)
    : theta_nodes_(theta_nodes),
      phi_nodes_(lobe.distribution().alpha_x() == lobe.distribution().alpha_y() ? 1 : phi_nodes) {
  WEFT_CHECK(theta_nodes >= 2 && phi_nodes >= 2);
  rho_.resize(static_cast<size_t>(theta_nodes_) * phi_nodes_);
  for (int it = 0; it < theta_nodes_; ++it) {
    // Node it at cos theta = 1 - it / (n - 1); the last one, at grazing, uses cos = 1e-9 (the
    // limit; Albedo is 0 at cos = 0 exactly).
    const double cos_theta = std::fmax(1e-9, 1.0 - static_cast<double>(it) / (theta_nodes_ - 1));
    const double theta = std::acos(cos_theta);
    for (int ip = 0; ip < phi_nodes_; ++ip) {
      // Node ip at cos^2 phi = 1 - ip / (n - 1): the projected roughness
      // alpha_phi^2 = cos^2 phi alpha_x^2 + sin^2 phi alpha_y^2 is linear in it.
      const double phi =
          phi_nodes_ == 1 ? 0.0
                          : std::acos(std::sqrt(1.0 - static_cast<double>(ip) / (phi_nodes_ - 1)));
      rho_[it * phi_nodes_ + ip] = lobe.Albedo(FromAngles(theta, phi), resolution);
    }
  }
}

double AlbedoTable::Albedo(const Vec3& wo) const {
  if (!(wo.z > 0)) return 0.0;
  const double t = Clamp((1.0 - wo.z) * (theta_nodes_ - 1), 0.0, theta_nodes_ - 1.0);
  const int it = std::min(static_cast<int>(t), theta_nodes_ - 2);
  const double ft = t - it;
  if (phi_nodes_ == 1) return (1 - ft) * At(it, 0) + ft * At(it + 1, 0);
  // sin^2 phi folds the four quadrants together (D is symmetric under x -> -x and y -> -y).
  const double r2 = wo.x * wo.x + wo.y * wo.y;
  const double sin2_phi = r2 > 0 ? wo.y * wo.y / r2 : 0.0;
  const double p = Clamp(sin2_phi * (phi_nodes_ - 1), 0.0, phi_nodes_ - 1.0);
  const int ip = std::min(static_cast<int>(p), phi_nodes_ - 2);
  const double fp = p - ip;
  return (1 - ft) * ((1 - fp) * At(it, ip) + fp * At(it, ip + 1)) +
         ft * ((1 - fp) * At(it + 1, ip) + fp * At(it + 1, ip + 1));
}

}  // namespace weft
