#include "core/io/brdf_figures.h"

#include <cmath>
#include <cstdio>

#include "core/base/check.h"
#include "core/base/math.h"

namespace weft::plot {
namespace {

constexpr double kDeg = kPi / 180;

std::string Deg(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g°", v);
  return buf;
}

}  // namespace

PlaneModel TableModel(const TabulatedBrdf& table, std::vector<double> weights, std::string label, double phi_i_deg,
                      LineStyle style) {
  WEFT_CHECK(weights.size() == table.bands());
  const double phi_i = phi_i_deg * kDeg;
  PlaneModel m;
  m.label = std::move(label);
  m.style = style;
  m.f = [&table, w = std::move(weights), phi_i](double ti, double to) {
    double v = 0;
    for (size_t b = 0; b < w.size(); ++b) {
      if (w[b] != 0) v += w[b] * table.EvalInPlane(ti, phi_i, to, b);
    }
    return v;
  };
  return m;
}

StatusOr<Figure> IncidencePlaneFigure(const IncidencePlaneOptions& o, const std::vector<PlaneModel>& models) {
  if (o.incidences_deg.empty()) return InvalidArgument("incidences_deg", "needs at least one incidence angle");
  for (double t : o.incidences_deg) {
    if (!(t >= 0 && t <= 180)) return InvalidArgument("incidences_deg", "each must be in [0, 180] degrees");
  }
  if (!(o.theta_o_min_deg >= -180 && o.theta_o_max_deg <= 180 && o.theta_o_min_deg < o.theta_o_max_deg)) {
    return InvalidArgument("theta_o_min_deg", "need -180 <= min < max <= 180 degrees");
  }
  if (!(o.step_deg > 0) || (o.theta_o_max_deg - o.theta_o_min_deg) / o.step_deg > 1e5) {
    return InvalidArgument("step_deg", "must be > 0 and give at most 1e5 points");
  }
  if (models.empty()) return InvalidArgument("models", "needs at least one model");
  for (const PlaneModel& m : models) {
    if (!m.f) return InvalidArgument("models", "model \"" + m.label + "\" has no function");
  }
  Figure fig;
  fig.width = o.width, fig.height = o.height;
  fig.title = o.title;
  const int n = int(o.incidences_deg.size());
  fig.cols = int(std::ceil(std::sqrt(double(n))));
  fig.rows = (n + fig.cols - 1) / fig.cols;
  for (double inc : o.incidences_deg) {
    Panel p;
    p.title = "incidence θ_{i} = " + Deg(inc);
    p.x.title = "outgoing angle θ_{o} (°), negative: light side";
    p.y.title = "radiance factor / π (1/sr)";
    p.x.min = o.theta_o_min_deg, p.x.max = o.theta_o_max_deg;
    if (o.theta_o_max_deg - o.theta_o_min_deg >= 120) p.x.tick_step = 30;
    for (const PlaneModel& m : models) {
      Series s;
      s.label = m.label;
      s.style = m.style;
      const int k = int(std::floor((o.theta_o_max_deg - o.theta_o_min_deg) / o.step_deg + 1e-9));
      for (int j = 0; j <= k; ++j) {
        const double to = o.theta_o_min_deg + j * o.step_deg;
        s.x.push_back(to);
        s.y.push_back(m.f(inc * kDeg, to * kDeg));
      }
      p.series.push_back(std::move(s));
    }
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

StatusOr<Figure> PolarLobeFigure(const TabulatedBrdf& t, const std::vector<size_t>& bands, const PolarLobeOptions& o) {
  if (bands.empty()) return InvalidArgument("bands", "needs at least one band");
  for (size_t b : bands) {
    if (b >= t.bands()) return InvalidArgument("bands", "band " + std::to_string(b) + " out of range");
  }
  if (o.incidences_deg.empty()) return InvalidArgument("incidences_deg", "needs at least one incidence angle");
  if (!(o.step_deg > 0 && o.step_deg <= 30)) return InvalidArgument("step_deg", "must be in (0, 30]");
  const bool lower = t.grid().theta_out.hi() > 0.5 * kPi;
  Figure fig;
  fig.width = o.width, fig.height = o.height;
  fig.title = o.title;
  const int n = int(bands.size());
  fig.cols = int(std::ceil(std::sqrt(double(n))));
  fig.rows = (n + fig.cols - 1) / fig.cols;
  for (size_t b : bands) {
    Panel p;
    p.kind = Panel::Kind::kPolar;
    char buf[64];
    std::snprintf(buf, sizeof buf, "λ = %g nm", t.metadata().wavelengths_nm[b]);
    p.title = buf;
    p.y.title = lower ? "f |cos θ_{o}| (1/sr), lower half: transmission" : "f cos θ_{o} (1/sr)";
    for (size_t k = 0; k < o.incidences_deg.size(); ++k) {
      const double ti = o.incidences_deg[k] * kDeg, phi_i = o.phi_i_deg * kDeg;
      Series refl;
      refl.label = "θ_{i} = " + Deg(o.incidences_deg[k]);
      refl.color = PaletteColor(int(k)), refl.auto_color = false;
      Series trans = refl;
      trans.label.clear();
      trans.style = LineStyle::kDashed;
      for (double a = -90; a <= 90 + 1e-9; a += o.step_deg) {
        refl.x.push_back(a);
        refl.y.push_back(t.EvalInPlane(ti, phi_i, a * kDeg, b) * std::cos(a * kDeg));
      }
      p.series.push_back(std::move(refl));
      if (lower) {
        // Polar angle 180 - |a| below the horizon: plotted at 180 - a (right) or -180 - a (left).
        for (double a = 90; a <= 270 + 1e-9; a += o.step_deg) {
          const double signed_to = a <= 180 ? a : a - 360;  // in (-180, 180]
          trans.x.push_back(signed_to);
          trans.y.push_back(t.EvalInPlane(ti, phi_i, signed_to * kDeg, b) * std::abs(std::cos(a * kDeg)));
        }
        p.series.push_back(std::move(trans));
      }
    }
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

}  // namespace weft::plot
