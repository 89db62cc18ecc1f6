// Standard figures of BRDF tables, built on png_plot.h:
//  - IncidencePlaneFigure: the source's validation figure, f (= radiance factor / pi) against the
//    signed outgoing angle in the plane of incidence (negative: the light's side), one panel per
//    incidence angle, several models per panel (e.g. ours beside the classical Lambert +
//    Cook-Torrance model).
//  - PolarLobeFigure: polar plots of f |cos theta_o| in the plane of incidence, reflection in the
//    upper half and, for tables with a lower hemisphere, transmission in the lower half.
// Angles at this edge are in degrees (field names say so). Thread safety: pure functions; the
// models' callables must be safe to call from the calling thread.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/brdf/tabulated_brdf.h"
#include "core/io/png_plot.h"

namespace weft::plot {

// One curve family: f(theta_i, theta_o_signed), both in radians, in the plane of incidence.
struct PlaneModel {
  std::string label;
  std::function<double(double theta_i, double theta_o_signed)> f;
  LineStyle style = LineStyle::kSolid;
};

// A model read from a table at azimuth phi_i_deg of the plane of incidence, as the weighted sum
// over bands sum_b w_b f_b (one weight per band; e.g. {1} for a single band, 1/n each for the
// band mean). REQUIRES: weights.size() == table.bands(); the table outlives the model.
PlaneModel TableModel(const TabulatedBrdf& table, std::vector<double> weights, std::string label,
                      double phi_i_deg = 0.0, LineStyle style = LineStyle::kSolid);

struct IncidencePlaneOptions {
  std::string title;
  std::vector<double> incidences_deg = {0, 30, 45, 60};  // one panel each
  double theta_o_min_deg = -90, theta_o_max_deg = 90, step_deg = 1;
  int width = 1400, height = 1000;
};

// Panels in a grid of ceil(sqrt(n)) columns. Validates the options (InvalidArgument naming them).
StatusOr<Figure> IncidencePlaneFigure(const IncidencePlaneOptions& options, const std::vector<PlaneModel>& models);

struct PolarLobeOptions {
  std::string title;
  std::vector<double> incidences_deg = {0, 30, 60};  // one series each
  double phi_i_deg = 0;
  double step_deg = 1;
  int width = 800, height = 800;
};

// One polar panel per band listed in `bands`, series per incidence.
StatusOr<Figure> PolarLobeFigure(const TabulatedBrdf& table, const std::vector<size_t>& bands,
                                 const PolarLobeOptions& options);

}  // namespace weft::plot
