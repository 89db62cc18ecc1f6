// A small plotting library for figures in PNG: line plots with several series, linear or log axes
// with ticks and numeric labels, axis titles, legends, titles, solid/dashed/dotted lines in distinct
// colours, several panels per image, and polar plots (reflection/transmission lobes). Lines and
// text are anti-aliased; text uses the project's bitmap font (bitmap_font.h).
//
// Text: UTF-8; printable ASCII plus the symbols ° θ φ π µ λ. Markup: "^{...}" superscript,
// "_{...}" subscript (e.g. "f_{r} cos θ_{o}", "10^{-3}").
// Polar panels: x values are angles in degrees measured from the up direction (the surface
// normal), positive clockwise (to the right, the specular side in the plane of incidence when the
// light comes from the left); y values are radii >= 0. Angles beyond +-90° are the lower half
// (transmission). The panel shows the half-plane [-90, 90] if every angle lies in it, else the
// full circle.
// Data: NaN in x or y breaks a line; points outside the axis ranges are clipped at the plot frame;
// log axes ignore values <= 0.
// Thread safety: pure functions of their arguments.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/io/png_image.h"

namespace weft::plot {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

// Distinct colours for series i = 0, 1, ... (Okabe & Ito 2008 colour-blind-safe set, then repeats).
Rgb PaletteColor(int i);

enum class LineStyle { kSolid, kDashed, kDotted, kDashDot };
enum class Marker { kNone, kCircle, kSquare };

struct Series {
  std::string label;  // legend text; empty keeps the series out of the legend
  std::vector<double> x, y;
  Rgb color;
  bool auto_color = true;  // true: PaletteColor(index in panel), ignoring `color`
  LineStyle style = LineStyle::kSolid;
  double width_px = 2.5;
  Marker marker = Marker::kNone;
  bool line = true;  // false: markers only
};

struct AxisSpec {
  std::string title;
  bool log = false;
  double min = std::numeric_limits<double>::quiet_NaN();  // NaN: from the data, widened to ticks
  double max = std::numeric_limits<double>::quiet_NaN();
  double tick_step = std::numeric_limits<double>::quiet_NaN();  // linear axes; NaN: automatic
};

enum class LegendPlace { kNone, kAuto, kUpperRight, kUpperLeft, kLowerRight, kLowerLeft };

struct Panel {
  enum class Kind { kCartesian, kPolar };
  Kind kind = Kind::kCartesian;
  std::string title;
  AxisSpec x, y;  // polar: x = angle (degrees, see above), y = radius (x.title unused)
  std::vector<Series> series;
  LegendPlace legend = LegendPlace::kAuto;  // kAuto: the corner covering the fewest data points
  bool grid = true;
};

struct Figure {
  int width = 1200, height = 900;  // pixels, each in [64, 8192]
  std::string title;               // empty: none
  int rows = 1, cols = 1;          // panel grid, filled row by row
  std::vector<Panel> panels;       // at most rows * cols
  double font_scale = 2.0;         // font pixels per glyph cell for labels (titles 1.4x)
};

// Validates (sizes, series lengths, at least one panel) and draws.
StatusOr<Image8> RenderFigure(const Figure& figure);
Status WriteFigurePng(const Figure& figure, const std::string& path);

// Tick positions for a linear axis over [lo, hi] with about `target` intervals, steps of
// 1, 2, 2.5 or 5 x 10^k; exposed for tests.
std::vector<double> LinearTicks(double lo, double hi, int target, double* step);
// Formats a tick value for a given step: "0.25", "-10", "1.5e-05" (no "-0").
std::string FormatTick(double v, double step);

}  // namespace weft::plot
