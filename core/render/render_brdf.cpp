#include "core/render/render_brdf.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/io/exr_brdf.h"
#include "core/spectral/spectrum.h"

namespace weft::render {

std::string BrdfSample::ToString() const {
  std::ostringstream s;
  s << "BrdfSample{wi=(" << wi.x << ", " << wi.y << ", " << wi.z << "), pdf=" << pdf << "}";
  return s.str();
}

StatusOr<RenderBrdf> RenderBrdf::FromTable(TabulatedBrdf table, BrdfInterpolation interpolation) {
  WEFT_RETURN_IF_ERROR(table.Validate());
  RenderBrdf r;
  r.interpolation_ = interpolation;
  const BrdfGrid& g = table.grid();
  const size_t n_ti = g.theta_in.bins(), n_pi = g.phi_in.bins();
  const size_t n_to = g.theta_out.bins(), n_po = g.phi_out.bins();
  const size_t n_in = n_ti * n_pi, n_out = n_to * n_po, K = table.bands();

  // Incident bins: solid angle and solid-angle weighted |cos| (the exact integral of |cos| d omega).
  r.in_solid_angle_.resize(n_in);
  std::vector<double> in_cos_weight(n_in);
  for (size_t ti = 0; ti < n_ti; ++ti) {
    const double a = g.theta_in.edges()[ti], b = g.theta_in.edges()[ti + 1];
    // Integral of |cos| sin over [a, b], split at pi/2.
    auto int_abs_cos = [](double lo, double hi) {
      auto part = [](double x, double y) { return 0.5 * std::fabs(std::sin(y) * std::sin(y) - std::sin(x) * std::sin(x)); };
      const double h = 0.5 * 3.14159265358979323846;
      if (hi <= h || lo >= h) return part(lo, hi);
      return part(lo, h) + part(h, hi);
    };
    for (size_t pi = 0; pi < n_pi; ++pi) {
      const double dphi = g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi];
      r.in_solid_angle_[ti * n_pi + pi] = (std::cos(a) - std::cos(b)) * dphi;
      in_cos_weight[ti * n_pi + pi] = int_abs_cos(a, b) * dphi;
    }
  }
  // Per outgoing bin, the CDF over incident bins.
  r.cdf_.assign(n_out * n_in, 0.0);
  r.row_ok_.assign(n_out, 0);
  const auto values = table.values();
  for (size_t o = 0; o < n_out; ++o) {
    const size_t to = o / n_po, po = o % n_po;
    double acc = 0;
    for (size_t i = 0; i < n_in; ++i) {
      const size_t ti = i / n_pi, pi = i % n_pi;
      double fbar = 0;
      const size_t base = table.Index(ti, pi, to, po, 0);
      for (size_t k = 0; k < K; ++k) fbar += values[base + k];
      fbar /= static_cast<double>(K);
      acc += fbar * in_cos_weight[i];
      r.cdf_[o * n_in + i] = acc;
    }
    if (acc > 0) {
      r.row_ok_[o] = 1;
      for (size_t i = 0; i < n_in; ++i) r.cdf_[o * n_in + i] /= acc;
      r.cdf_[o * n_in + n_in - 1] = 1.0;
    }
  }
  // RGB weights: linear sRGB of a unit value in band k, through the CIE integrator under D65.
  const auto& wl = table.metadata().wavelengths_nm;
  auto grid = SpectralGrid::FromWavelengths(wl);
  if (grid.ok()) {
    XyzIntegrator integ(*grid, Illuminant::kD65);
    r.rgb_weights_.assign(3 * K, 0.0);
    std::vector<double> unit(K, 0.0);
    for (size_t k = 0; k < K; ++k) {
      unit[k] = 1.0;
      const Rgb c = XyzToLinearSrgb(integ.Apply(unit));
      unit[k] = 0.0;
      r.rgb_weights_[k] = c.r, r.rgb_weights_[K + k] = c.g, r.rgb_weights_[2 * K + k] = c.b;
    }
    r.has_rgb_ = true;
  }
  r.table_ = std::move(table);
  return r;
}

StatusOr<RenderBrdf> RenderBrdf::Load(const std::string& path, BrdfInterpolation interpolation) {
  auto t = ReadBrdfExr(path);
  if (!t.ok()) return t.status();
  return FromTable(std::move(*t), interpolation);
}

double RenderBrdf::Eval(const Vec3& wi, const Vec3& wo, size_t band) const {
  return table_.Eval(wi, wo, band, interpolation_);
}

Rgb RenderBrdf::EvalRgb(const Vec3& wi, const Vec3& wo) const {
  Rgb c;
  if (!has_rgb_) return c;
  const size_t K = bands();
  for (size_t k = 0; k < K; ++k) {
    const double f = Eval(wi, wo, k);
    if (f == 0) continue;
    c.r += rgb_weights_[k] * f, c.g += rgb_weights_[K + k] * f, c.b += rgb_weights_[2 * K + k] * f;
  }
  return c;
}

int RenderBrdf::OutgoingBin(const Vec3& wo) const {
  double t, p;
  AnglesFromDirection(wo, &t, &p);
  const int to = table_.grid().theta_out.Find(t), po = table_.grid().phi_out.Find(p);
  if (to < 0 || po < 0) return -1;
  return to * static_cast<int>(table_.grid().phi_out.bins()) + po;
}

std::optional<BrdfSample> RenderBrdf::Sample(const Vec3& wo, std::array<double, 2> u) const {
  const int o = OutgoingBin(wo);
  if (o < 0 || !row_ok_[o]) return std::nullopt;  // Pdf and Eval are 0 here too (header note)
  const size_t n_in = in_solid_angle_.size();
  const double* cdf = &cdf_[static_cast<size_t>(o) * n_in];
  const size_t i = std::min<size_t>(std::upper_bound(cdf, cdf + n_in, u[0]) - cdf, n_in - 1);
  const double lo = i ? cdf[i - 1] : 0.0, p_bin = cdf[i] - lo;
  if (!(p_bin > 0)) return std::nullopt;  // u[0] == 1 exactly; not reachable for u in [0, 1)
  const double v = std::clamp((u[0] - lo) / p_bin, 0.0, 1.0);
  const BrdfGrid& g = table_.grid();
  const size_t n_pi = g.phi_in.bins(), ti = i / n_pi, pi = i % n_pi;
  const double ca = std::cos(g.theta_in.edges()[ti]), cb = std::cos(g.theta_in.edges()[ti + 1]);
  const double cos_t = std::clamp(ca + (cb - ca) * v, -1.0, 1.0);
  const double phi = g.phi_in.edges()[pi] + (g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi]) * u[1];
  const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
  BrdfSample s;
  s.wi = Vec3(sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t);
  s.pdf = p_bin / in_solid_angle_[i];
  return s;
}

double RenderBrdf::Pdf(const Vec3& wo, const Vec3& wi) const {
  const int o = OutgoingBin(wo);
  if (o < 0 || !row_ok_[o]) return 0.0;
  double t, p;
  AnglesFromDirection(wi, &t, &p);
  const int ti = table_.grid().theta_in.Find(t), pi = table_.grid().phi_in.Find(p);
  if (ti < 0 || pi < 0) return 0.0;
  const size_t n_in = in_solid_angle_.size();
  const size_t i = static_cast<size_t>(ti) * table_.grid().phi_in.bins() + static_cast<size_t>(pi);
  const double* cdf = &cdf_[static_cast<size_t>(o) * n_in];
  const double p_bin = cdf[i] - (i ? cdf[i - 1] : 0.0);
  return p_bin / in_solid_angle_[i];
}

}  // namespace weft::render
