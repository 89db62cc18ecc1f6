#include "core/io/png_plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/io/bitmap_font.h"

namespace weft::plot {
namespace {

constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kGridGray{222, 222, 222};
constexpr Rgb kFrameGray{90, 90, 90};
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double w() const { return x1 - x0; }
  double h() const { return y1 - y0; }
  bool Contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

// ---- raster: an RGB canvas and a coverage mask composited onto it ----

class Canvas {
 public:
  Canvas(int w, int h) : w_(w), h_(h), px_(size_t(w) * h * 3, 1.0f) {}
  int w() const { return w_; }
  int h() const { return h_; }
  void Blend(int x, int y, Rgb c, double a) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_ || a <= 0) return;
    a = std::min(a, 1.0);
    float* p = &px_[(size_t(y) * w_ + x) * 3];
    p[0] = float(p[0] + (c.r / 255.0 - p[0]) * a);
    p[1] = float(p[1] + (c.g / 255.0 - p[1]) * a);
    p[2] = float(p[2] + (c.b / 255.0 - p[2]) * a);
  }
  Image8 ToImage() const {
    Image8 im{w_, h_, std::vector<uint8_t>(px_.size())};
    for (size_t i = 0; i < px_.size(); ++i) im.rgb[i] = uint8_t(std::lround(std::clamp(px_[i], 0.0f, 1.0f) * 255));
    return im;
  }

 private:
  int w_, h_;
  std::vector<float> px_;
};

// Coverage in [0, 1] per pixel for one shape in one colour: pieces of a shape are combined (max
// for strokes, sum for tiles), then composited once, so joints and adjacent glyph cells do not
// double-blend.
class Mask {
 public:
  Mask(int w, int h) : w_(w), h_(h), cov_(size_t(w) * h, 0.0f) {}

  void SetClip(const Rect& r) { clip_ = r; }
  void ClearClip() { clip_ = {0, 0, double(w_), double(h_)}; }

  // Adds the exact area of [x0, x1] x [y0, y1] covering each pixel.
  void AddRect(double x0, double y0, double x1, double y1) {
    x0 = std::max(x0, clip_.x0), y0 = std::max(y0, clip_.y0);
    x1 = std::min(x1, clip_.x1), y1 = std::min(y1, clip_.y1);
    if (x1 <= x0 || y1 <= y0) return;
    const int ix0 = int(std::floor(x0)), ix1 = int(std::ceil(x1));
    const int iy0 = int(std::floor(y0)), iy1 = int(std::ceil(y1));
    for (int y = iy0; y < iy1; ++y) {
      const double oy = std::min(y1, y + 1.0) - std::max(y0, double(y));
      for (int x = ix0; x < ix1; ++x) {
        const double ox = std::min(x1, x + 1.0) - std::max(x0, double(x));
        Add(x, y, float(ox * oy), false);
      }
    }
  }

  // A stroke of half-width hw along segment a-b with round caps: coverage from the distance of
  // each pixel centre to the segment (a one-pixel linear ramp at the border).
  void AddCapsule(double ax, double ay, double bx, double by, double hw) {
    const double r = hw + 1;
    const int ix0 = int(std::floor(std::max(std::min(ax, bx) - r, clip_.x0)));
    const int ix1 = int(std::ceil(std::min(std::max(ax, bx) + r, clip_.x1)));
    const int iy0 = int(std::floor(std::max(std::min(ay, by) - r, clip_.y0)));
    const int iy1 = int(std::ceil(std::min(std::max(ay, by) + r, clip_.y1)));
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    const double thin = hw < 0.5 ? 2 * hw : 1.0;
    const double ehw = std::max(hw, 0.5);
    for (int y = iy0; y < iy1; ++y) {
      for (int x = ix0; x < ix1; ++x) {
        const double px = x + 0.5 - ax, py = y + 0.5 - ay;
        double t = len2 > 0 ? (px * dx + py * dy) / len2 : 0.0;
        t = std::clamp(t, 0.0, 1.0);
        const double d = std::hypot(px - t * dx, py - t * dy);
        const double c = std::clamp(ehw + 0.5 - d, 0.0, 1.0) * thin;
        if (c > 0) Add(x, y, float(c), true);
      }
    }
  }

  void AddDisk(double cx, double cy, double radius) { AddCapsule(cx, cy, cx, cy, radius); }

  void CompositeInto(Canvas* canvas, Rgb c, double alpha = 1.0) {
    if (bx1_ < bx0_) return;
    for (int y = by0_; y <= by1_; ++y) {
      for (int x = bx0_; x <= bx1_; ++x) {
        float& v = cov_[size_t(y) * w_ + x];
        if (v > 0) canvas->Blend(x, y, c, std::min(v, 1.0f) * alpha);
        v = 0;
      }
    }
    bx0_ = by0_ = 1 << 30;
    bx1_ = by1_ = -1;
  }

 private:
  void Add(int x, int y, float c, bool use_max) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    if (x + 0.5 < clip_.x0 || x + 0.5 > clip_.x1 || y + 0.5 < clip_.y0 || y + 0.5 > clip_.y1) return;
    float& v = cov_[size_t(y) * w_ + x];
    v = use_max ? std::max(v, c) : v + c;
    bx0_ = std::min(bx0_, x), bx1_ = std::max(bx1_, x);
    by0_ = std::min(by0_, y), by1_ = std::max(by1_, y);
  }

  int w_, h_;
  std::vector<float> cov_;
  Rect clip_{0, 0, 1e9, 1e9};
  int bx0_ = 1 << 30, by0_ = 1 << 30, bx1_ = -1, by1_ = -1;
};

// ---- text ----

struct PlacedGlyph {
  int code;
  double x, y_top, s;  // relative to the origin on the baseline
};

struct TextLayout {
  std::vector<PlacedGlyph> glyphs;
  double width = 0;
  double ascent = 0;   // above the baseline (cap height of the base size)
  double descent = 0;  // below the baseline
};

// Decodes UTF-8 to glyph codes (invalid bytes become '?').
std::vector<int> DecodeUtf8(const std::string& s) {
  std::vector<int> out;
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = s[i];
    uint32_t cp = '?';
    size_t n = 1;
    if (c < 0x80) {
      cp = c;
    } else if ((c >> 5) == 6 && i + 1 < s.size()) {
      cp = ((c & 0x1Fu) << 6) | (s[i + 1] & 0x3Fu), n = 2;
    } else if ((c >> 4) == 14 && i + 2 < s.size()) {
      cp = ((c & 0x0Fu) << 12) | ((s[i + 1] & 0x3Fu) << 6) | (s[i + 2] & 0x3Fu), n = 3;
    } else if ((c >> 3) == 30) {
      n = 4;
    }
    out.push_back(GlyphForCodePoint(cp));
    i += n;
  }
  return out;
}

TextLayout Layout(const std::string& text, double s) {
  TextLayout t;
  t.ascent = kGlyphCapHeight * s;
  t.descent = (kGlyphHeight - kGlyphCapHeight) * s;
  const std::vector<int> codes = DecodeUtf8(text);
  double x = 0;
  double scale = s, shift = 0;  // shift: baseline offset (negative = up)
  int depth = 0;
  for (size_t i = 0; i < codes.size(); ++i) {
    const int c = codes[i];
    if ((c == '^' || c == '_') && i + 1 < codes.size() && codes[i + 1] == '{' && depth == 0) {
      depth = 1;
      scale = 0.7 * s;
      shift = (c == '^') ? -0.5 * kGlyphCapHeight * s : 0.3 * kGlyphCapHeight * s;
      ++i;
      continue;
    }
    if (c == '}' && depth == 1) {
      depth = 0;
      scale = s;
      shift = 0;
      continue;
    }
    t.glyphs.push_back({c, x, shift - kGlyphCapHeight * scale, scale});
    t.ascent = std::max(t.ascent, -(shift - kGlyphCapHeight * scale));
    t.descent = std::max(t.descent, shift + (kGlyphHeight - kGlyphCapHeight) * scale);
    x += kGlyphAdvance * scale;
  }
  t.width = t.glyphs.empty() ? 0 : x - (kGlyphAdvance - kGlyphWidth) * t.glyphs.back().s;
  return t;
}

enum class HAlign { kLeft, kCenter, kRight };
enum class VAlign { kTop, kMiddle, kBaseline, kBottom };  // top/bottom: of ascent/descent box

// Draws text with its anchor at (x, y); rotated draws it reading upwards (90° anticlockwise), the
// alignments then apply along and across the rotated line.
void DrawText(Canvas* cv, Mask* m, const std::string& text, double x, double y, double s, Rgb color,
              HAlign ha, VAlign va, bool rotated = false) {
  const TextLayout t = Layout(text, s);
  double u0 = ha == HAlign::kLeft ? 0 : (ha == HAlign::kCenter ? -t.width / 2 : -t.width);
  double v0 = 0;  // baseline offset from the anchor, along the "down" direction of the text
  switch (va) {
    case VAlign::kTop: v0 = t.ascent; break;
    case VAlign::kMiddle: v0 = 0.5 * kGlyphCapHeight * s; break;
    case VAlign::kBaseline: v0 = 0; break;
    case VAlign::kBottom: v0 = -t.descent; break;
  }
  // Snap the origin so that integer-scale glyphs land on whole pixels (crisp).
  const double ox = std::round(rotated ? x + v0 : x + u0), oy = std::round(rotated ? y - u0 : y + v0);
  m->ClearClip();
  for (const PlacedGlyph& g : t.glyphs) {
    for (int j = 0; j < kGlyphHeight; ++j) {
      for (int i = 0; i < kGlyphWidth; ++i) {
        if (!GlyphPixel(g.code, i, j)) continue;
        const double u = g.x + i * g.s, v = g.y_top + j * g.s;  // cell's top-left in text space
        if (!rotated) {
          m->AddRect(ox + u, oy + v, ox + u + g.s, oy + v + g.s);
        } else {
          // text right -> canvas up, text down -> canvas right
          m->AddRect(ox + v, oy - u - g.s, ox + v + g.s, oy - u);
        }
      }
    }
  }
  m->CompositeInto(cv, color);
}

// ---- axes ----

struct Scale {
  double lo = 0, hi = 1;  // data range
  bool log = false;
  double p0 = 0, p1 = 1;  // pixel positions of lo and hi
  double T(double v) const { return log ? std::log10(v) : v; }
  double Map(double v) const {
    const double a = T(lo), b = T(hi);
    return p0 + (T(v) - a) / (b - a) * (p1 - p0);
  }
  bool Valid(double v) const { return std::isfinite(v) && (!log || v > 0); }
};

struct Ticks {
  std::vector<double> major, minor;
  std::vector<std::string> labels;
};

Ticks MakeTicks(const Scale& sc, int target, double fixed_step) {
  Ticks t;
  if (!sc.log) {
    double step = fixed_step;
    if (std::isfinite(step) && step > 0 && (sc.hi - sc.lo) / step <= 200) {
      for (double k = std::ceil(sc.lo / step - 1e-9); k * step <= sc.hi + 1e-9 * step; k += 1) {
        t.major.push_back(std::abs(k * step) < 1e-12 * step ? 0.0 : k * step);
      }
    } else {
      t.major = LinearTicks(sc.lo, sc.hi, target, &step);
    }
    for (double v : t.major) t.labels.push_back(FormatTick(v, step));
    return t;
  }
  const int k0 = int(std::ceil(std::log10(sc.lo) - 1e-9)), k1 = int(std::floor(std::log10(sc.hi) + 1e-9));
  const int decades = std::max(1, k1 - k0);
  const int every = std::max(1, int(std::ceil(decades / double(std::max(target, 1)))));
  for (int k = k0; k <= k1; ++k) {
    if ((k - k0) % every) continue;
    t.major.push_back(std::pow(10.0, k));
    t.labels.push_back(k == 0 ? "1" : (k == 1 ? "10" : "10^{" + std::to_string(k) + "}"));
  }
  if (decades <= 6) {
    for (int k = k0 - 1; k <= k1; ++k) {
      for (int mlt = 2; mlt <= 9; ++mlt) {
        const double v = mlt * std::pow(10.0, k);
        if (v >= sc.lo * (1 - 1e-9) && v <= sc.hi * (1 + 1e-9)) t.minor.push_back(v);
      }
    }
  }
  return t;
}

// The data range of one coordinate over a panel's series, or false if there is none.
bool DataRange(const Panel& p, bool x, bool log, double* lo, double* hi) {
  *lo = INFINITY, *hi = -INFINITY;
  for (const Series& s : p.series) {
    for (double v : (x ? s.x : s.y)) {
      if (!std::isfinite(v) || (log && v <= 0)) continue;
      *lo = std::min(*lo, v), *hi = std::max(*hi, v);
    }
  }
  return *lo <= *hi;
}

// Resolves an axis range from the spec and the data; linear automatic ends are widened to ticks.
// `min_hi` raises an automatic top (room for a legend above the data).
void ResolveRange(const AxisSpec& a, const Panel& p, bool x, int target, Scale* sc, double min_hi = -INFINITY) {
  sc->log = a.log;
  double lo, hi;
  if (!DataRange(p, x, a.log, &lo, &hi)) lo = a.log ? 1 : 0, hi = a.log ? 10 : 1;
  hi = std::max(hi, min_hi);
  if (std::isfinite(a.min)) lo = a.min;
  if (std::isfinite(a.max)) hi = a.max;
  if (a.log) {
    if (!std::isfinite(a.min)) lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
    if (!std::isfinite(a.max)) hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
    if (hi <= lo) hi = lo * 10;
  } else {
    if (hi <= lo) {
      const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
      if (!std::isfinite(a.min)) lo -= d;
      if (!std::isfinite(a.max) || hi <= lo) hi = lo + 2 * d;
    }
    double step = a.tick_step;
    if (!(std::isfinite(step) && step > 0)) LinearTicks(lo, hi, target, &step);
    if (!std::isfinite(a.min)) lo = std::floor(lo / step + 1e-9) * step;
    if (!std::isfinite(a.max)) hi = std::ceil(hi / step - 1e-9) * step;
  }
  sc->lo = lo, sc->hi = hi;
}

// ---- strokes ----

// Liang-Barsky clip of segment a-b to r; false if nothing is left.
bool ClipSegment(const Rect& r, double* ax, double* ay, double* bx, double* by) {
  double t0 = 0, t1 = 1;
  const double dx = *bx - *ax, dy = *by - *ay;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {*ax - r.x0, r.x1 - *ax, *ay - r.y0, r.y1 - *ay};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  const double x0 = *ax + t0 * dx, y0 = *ay + t0 * dy;
  *bx = *ax + t1 * dx, *by = *ay + t1 * dy;
  *ax = x0, *ay = y0;
  return true;
}

// On/off lengths of a dash pattern, in pixels, for stroke width w (empty: solid).
std::vector<double> DashPattern(LineStyle s, double w) {
  switch (s) {
    case LineStyle::kSolid: return {};
    case LineStyle::kDashed: return {4.0 * w + 4, 2.0 * w + 3};
    case LineStyle::kDotted: return {0.01, 1.6 * w + 2};
    case LineStyle::kDashDot: return {4.0 * w + 4, 1.4 * w + 2, 0.01, 1.4 * w + 2};
  }
  return {};
}

// Strokes a polyline (pixel coordinates; NaN breaks it) into the mask, dashes continuing across
// vertices.
void StrokePolyline(Mask* m, const std::vector<std::array<double, 2>>& pts, double width, LineStyle style,
                    const Rect& clip) {
  const double hw = 0.5 * width;
  const std::vector<double> pat = DashPattern(style, width);
  size_t pi = 0;
  double left = pat.empty() ? 0 : pat[0];  // length left in the current dash element
  const Rect guard{clip.x0 - 20, clip.y0 - 20, clip.x1 + 20, clip.y1 + 20};
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    double ax = pts[i][0], ay = pts[i][1], bx = pts[i + 1][0], by = pts[i + 1][1];
    if (!std::isfinite(ax) || !std::isfinite(ay) || !std::isfinite(bx) || !std::isfinite(by)) continue;
    const double full = std::hypot(bx - ax, by - ay);
    if (pat.empty()) {
      if (ClipSegment(guard, &ax, &ay, &bx, &by)) m->AddCapsule(ax, ay, bx, by, hw);
      continue;
    }
    if (full == 0) continue;
    const double ux = (bx - ax) / full, uy = (by - ay) / full;
    double pos = 0;
    while (pos < full) {
      const double len = std::min(left, full - pos);
      if (pi % 2 == 0) {  // an "on" element
        double x0 = ax + ux * pos, y0 = ay + uy * pos, x1 = ax + ux * (pos + len), y1 = ay + uy * (pos + len);
        if (ClipSegment(guard, &x0, &y0, &x1, &y1)) m->AddCapsule(x0, y0, x1, y1, hw);
      }
      pos += len;
      left -= len;
      if (left <= 1e-12) {
        pi = (pi + 1) % pat.size();
        left = pat[pi];
      }
      if (full - pos > 1e6) break;  // guard against absurd coordinates
    }
  }
}

void DrawMarker(Mask* m, Marker mk, double x, double y, double width) {
  const double r = std::max(2.5, 1.6 * width);
  if (mk == Marker::kCircle) m->AddDisk(x, y, r);
  if (mk == Marker::kSquare) m->AddRect(x - r, y - r, x + r, y + r);
}

// Draws a series given its points in pixel space.
void DrawSeries(Canvas* cv, Mask* m, const Series& s, Rgb color, const std::vector<std::array<double, 2>>& pts,
                const Rect& clip) {
  m->SetClip(clip);
  if (s.line) StrokePolyline(m, pts, s.width_px, s.style, clip);
  if (s.marker != Marker::kNone) {
    for (const auto& p : pts) {
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && clip.Contains(p[0], p[1])) {
        DrawMarker(m, s.marker, p[0], p[1], s.width_px);
      }
    }
  }
  m->CompositeInto(cv, color);
  m->ClearClip();
}

// Crisp 1-pixel lines on whole pixels.
void HLine(Canvas* cv, Mask* m, double x0, double x1, double y, Rgb c) {
  m->ClearClip();
  m->AddRect(x0, std::floor(y), x1, std::floor(y) + 1);
  m->CompositeInto(cv, c);
}
void VLine(Canvas* cv, Mask* m, double x, double y0, double y1, Rgb c) {
  m->ClearClip();
  m->AddRect(std::floor(x), y0, std::floor(x) + 1, y1);
  m->CompositeInto(cv, c);
}

// ---- legend ----

struct LegendGeom {
  std::vector<size_t> entries;  // series with labels
  double w = 0, h = 0, pad = 0, sample_w = 0, entry_h = 0;
};

LegendGeom MeasureLegend(const Panel& p, double s) {
  LegendGeom g;
  if (p.legend == LegendPlace::kNone) return g;
  double text_w = 0;
  for (size_t i = 0; i < p.series.size(); ++i) {
    if (p.series[i].label.empty()) continue;
    g.entries.push_back(i);
    text_w = std::max(text_w, Layout(p.series[i].label, s).width);
  }
  if (g.entries.empty()) return g;
  g.pad = 2 * s + 4, g.sample_w = 14 * s + 8, g.entry_h = kGlyphHeight * s + 2 * s + 2;
  g.w = g.pad + g.sample_w + 3 * s + text_w + g.pad;
  g.h = 2 * g.pad - 2 * s + g.entry_h * g.entries.size();
  return g;
}

constexpr double kLegendMargin = 8;

// Samples along the drawn lines (every ~3 px) that fall in r.
long CountHits(const Rect& r, const std::vector<std::vector<std::array<double, 2>>>& pix) {
  long hits = 0;
  for (const auto& pts : pix) {
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      const double dx = pts[i + 1][0] - pts[i][0], dy = pts[i + 1][1] - pts[i][1];
      if (!std::isfinite(dx) || !std::isfinite(dy)) continue;
      const int n = std::clamp(int(std::hypot(dx, dy) / 3) + 1, 1, 2000);
      for (int k = 0; k <= n; ++k) hits += r.Contains(pts[i][0] + dx * k / n, pts[i][1] + dy * k / n);
    }
    if (pts.size() == 1) hits += r.Contains(pts[0][0], pts[0][1]);
  }
  return hits;
}

// The legend box inside `area`: the requested corner, or for kAuto the corner covering the fewest
// line samples (ties: upper right, upper left, lower right, lower left). *hits gets that count.
Rect PlaceLegend(const Panel& p, const LegendGeom& g, const Rect& area,
                 const std::vector<std::vector<std::array<double, 2>>>& pix, long* hits) {
  const double m = kLegendMargin;
  const Rect corners[4] = {
      {area.x1 - m - g.w, area.y0 + m, area.x1 - m, area.y0 + m + g.h},
      {area.x0 + m, area.y0 + m, area.x0 + m + g.w, area.y0 + m + g.h},
      {area.x1 - m - g.w, area.y1 - m - g.h, area.x1 - m, area.y1 - m},
      {area.x0 + m, area.y1 - m - g.h, area.x0 + m + g.w, area.y1 - m},
  };
  int pick = 0;
  long best = -1;
  for (int c = 0; c < 4; ++c) {
    const bool fixed = p.legend != LegendPlace::kAuto;
    if (fixed && c != int(p.legend) - int(LegendPlace::kUpperRight)) continue;
    const Rect& b = corners[c];
    const long h = CountHits({b.x0 - 4, b.y0 - 4, b.x1 + 4, b.y1 + 4}, pix);
    if (best < 0 || h < best) best = h, pick = c;
  }
  *hits = best;
  return corners[pick];
}

void DrawLegendAt(Canvas* cv, Mask* m, const Panel& p, const LegendGeom& g, const std::vector<Rgb>& colors,
                  const Rect& b, double s) {
  if (g.entries.empty()) return;
  m->ClearClip();
  m->AddRect(b.x0, b.y0, b.x1, b.y1);
  m->CompositeInto(cv, kWhite, 0.9);
  const double X0 = std::floor(b.x0), X1 = std::floor(b.x1), Y0 = std::floor(b.y0), Y1 = std::floor(b.y1);
  HLine(cv, m, X0, X1 + 1, Y0, kFrameGray);
  HLine(cv, m, X0, X1 + 1, Y1, kFrameGray);
  VLine(cv, m, X0, Y0, Y1, kFrameGray);
  VLine(cv, m, X1, Y0, Y1, kFrameGray);
  for (size_t k = 0; k < g.entries.size(); ++k) {
    const Series& sr = p.series[g.entries[k]];
    const double cy = b.y0 + g.pad - s + g.entry_h * (k + 0.5);
    const double lx0 = b.x0 + g.pad, lx1 = lx0 + g.sample_w;
    m->SetClip(b);
    if (sr.line) StrokePolyline(m, {{lx0, cy}, {lx1, cy}}, sr.width_px, sr.style, b);
    if (sr.marker != Marker::kNone) DrawMarker(m, sr.marker, 0.5 * (lx0 + lx1), cy, sr.width_px);
    m->CompositeInto(cv, colors[g.entries[k]]);
    DrawText(cv, m, sr.label, lx1 + 3 * s, cy, s, kBlack, HAlign::kLeft, VAlign::kMiddle);
  }
}

// ---- panels ----

std::vector<Rgb> SeriesColors(const Panel& p) {
  std::vector<Rgb> c;
  for (size_t i = 0; i < p.series.size(); ++i) {
    c.push_back(p.series[i].auto_color ? PaletteColor(int(i)) : p.series[i].color);
  }
  return c;
}

void DrawCartesian(Canvas* cv, Mask* m, const Panel& p, const Rect& cell, double s) {
  const double pad = 4 * s, tick = 3 * s, gap = 3 * s;
  const double lab_h = kGlyphCapHeight * s;
  double top = cell.y0 + pad;
  if (!p.title.empty()) {
    DrawText(cv, m, p.title, 0.5 * (cell.x0 + cell.x1), top, 1.2 * s, kBlack, HAlign::kCenter, VAlign::kTop);
    top += Layout(p.title, 1.2 * s).ascent + Layout(p.title, 1.2 * s).descent + 2 * gap;
  } else {
    top += lab_h / 2;
  }
  const double xlab_gap = 2 * gap;  // x tick labels sit lower than y ones so corner labels never touch
  const double bottom = cell.y1 - pad -
                        (p.x.title.empty() ? 0 : lab_h + (kGlyphHeight - kGlyphCapHeight) * s + 2 * gap) - lab_h -
                        xlab_gap - gap;
  const LegendGeom lg = MeasureLegend(p, s);
  const std::vector<Rgb> colors = SeriesColors(p);

  // Layout, then, if an automatic legend would cover data, raise an automatic y top and redo.
  Scale ys, xs;
  Ticks yt, xt;
  Rect area, legend_box;
  std::vector<std::vector<std::array<double, 2>>> pix;
  double min_hi = -INFINITY;
  for (int iter = 0; iter < 4; ++iter) {
    const int ytarget = std::clamp(int((bottom - top) / (18 * s)), 2, 8);
    ResolveRange(p.y, p, false, ytarget, &ys, min_hi);
    ys.p0 = bottom, ys.p1 = top;
    yt = MakeTicks(ys, ytarget, p.y.tick_step);
    double ylab_w = 0;
    for (const auto& l : yt.labels) ylab_w = std::max(ylab_w, Layout(l, s).width);
    const double left = cell.x0 + pad + (p.y.title.empty() ? 0 : lab_h + 3 * gap) + ylab_w + gap;
    // X ticks: fewer until neighbouring labels keep a gap between them.
    double right = cell.x1 - pad;
    for (int xtarget = std::clamp(int((cell.x1 - left) / (40 * s)), 2, 10); xtarget >= 1; --xtarget) {
      ResolveRange(p.x, p, true, xtarget, &xs);
      xt = MakeTicks(xs, xtarget, p.x.tick_step);
      const double last_w = xt.labels.empty() ? 0 : Layout(xt.labels.back(), s).width;
      right = cell.x1 - std::max(pad, 0.5 * last_w + 2);
      xs.p0 = left, xs.p1 = right;
      bool fits = true;
      for (size_t k = 0; k + 1 < xt.major.size(); ++k) {
        const double room = xs.Map(xt.major[k + 1]) - xs.Map(xt.major[k]);
        const double need = 0.5 * (Layout(xt.labels[k], s).width + Layout(xt.labels[k + 1], s).width) + 2 * gap;
        fits = fits && room >= need;
      }
      if (fits || std::isfinite(p.x.tick_step)) break;
    }
    area = {std::floor(left), std::floor(top), std::floor(right), std::floor(bottom)};
    pix.assign(p.series.size(), {});
    for (size_t i = 0; i < p.series.size(); ++i) {
      const Series& sr = p.series[i];
      for (size_t k = 0; k < sr.x.size(); ++k) {
        const bool ok = xs.Valid(sr.x[k]) && ys.Valid(sr.y[k]);
        pix[i].push_back({ok ? xs.Map(sr.x[k]) : NAN, ok ? ys.Map(sr.y[k]) : NAN});
      }
    }
    if (lg.entries.empty()) break;
    long hits = 0;
    legend_box = PlaceLegend(p, lg, area, pix, &hits);
    if (hits == 0 || p.legend != LegendPlace::kAuto || std::isfinite(p.y.max)) break;
    // Make the data's top land below an upper legend: the top must grow by the legend's share.
    double dlo, dhi;
    if (!DataRange(p, false, ys.log, &dlo, &dhi)) break;
    const double f = std::min(0.6, (lg.h + 2 * kLegendMargin + 6) / area.h());
    const double a = ys.T(ys.lo), d = ys.T(dhi);
    const double need = a + (d - a) / (1 - f);
    min_hi = ys.log ? std::pow(10.0, need) : need;
  }

  // Grid, data, frame, ticks, labels, legend.
  if (p.grid) {
    for (double v : xt.major) VLine(cv, m, xs.Map(v), area.y0, area.y1, kGridGray);
    for (double v : yt.major) HLine(cv, m, area.x0, area.x1, ys.Map(v), kGridGray);
  }
  for (size_t i = 0; i < p.series.size(); ++i) DrawSeries(cv, m, p.series[i], colors[i], pix[i], area);
  HLine(cv, m, area.x0, area.x1 + 1, area.y0, kBlack);
  HLine(cv, m, area.x0, area.x1 + 1, area.y1, kBlack);
  VLine(cv, m, area.x0, area.y0, area.y1 + 1, kBlack);
  VLine(cv, m, area.x1, area.y0, area.y1 + 1, kBlack);
  for (size_t k = 0; k < xt.major.size(); ++k) {
    const double x = xs.Map(xt.major[k]);
    VLine(cv, m, x, area.y1 - tick, area.y1, kBlack);
    VLine(cv, m, x, area.y0, area.y0 + tick, kBlack);
    DrawText(cv, m, xt.labels[k], std::floor(x) + 0.5, area.y1 + xlab_gap, s, kBlack, HAlign::kCenter, VAlign::kTop);
  }
  for (double v : xt.minor) VLine(cv, m, xs.Map(v), area.y1 - 0.5 * tick, area.y1, kBlack);
  for (size_t k = 0; k < yt.major.size(); ++k) {
    const double y = ys.Map(yt.major[k]);
    HLine(cv, m, area.x0, area.x0 + tick, y, kBlack);
    HLine(cv, m, area.x1 - tick, area.x1, y, kBlack);
    DrawText(cv, m, yt.labels[k], area.x0 - gap, std::floor(y) + 0.5, s, kBlack, HAlign::kRight, VAlign::kMiddle);
  }
  for (double v : yt.minor) HLine(cv, m, area.x0, area.x0 + 0.5 * tick, ys.Map(v), kBlack);
  if (!p.x.title.empty()) {
    DrawText(cv, m, p.x.title, 0.5 * (area.x0 + area.x1), cell.y1 - pad, s, kBlack, HAlign::kCenter, VAlign::kBottom);
  }
  if (!p.y.title.empty()) {
    DrawText(cv, m, p.y.title, cell.x0 + pad, 0.5 * (area.y0 + area.y1), s, kBlack, HAlign::kCenter, VAlign::kTop,
             true);
  }
  DrawLegendAt(cv, m, p, lg, colors, legend_box, s);
}

void DrawCircleArc(Mask* m, double cx, double cy, double r, double a0_deg, double a1_deg, double width,
                   LineStyle style, const Rect& clip) {
  std::vector<std::array<double, 2>> pts;
  const int n = std::max(16, int(std::abs(a1_deg - a0_deg) / 360 * r * 0.8));
  for (int k = 0; k <= n; ++k) {
    const double a = (a0_deg + (a1_deg - a0_deg) * k / n) * kDegToRad;
    pts.push_back({cx + r * std::sin(a), cy - r * std::cos(a)});
  }
  StrokePolyline(m, pts, width, style, clip);
}

// Text on a translucent white patch, readable over grid and data.
void DrawHaloText(Canvas* cv, Mask* m, const std::string& text, double x, double y, double s, HAlign ha, VAlign va) {
  const TextLayout t = Layout(text, s);
  const double x0 = ha == HAlign::kLeft ? x : (ha == HAlign::kCenter ? x - t.width / 2 : x - t.width);
  const double y0 = va == VAlign::kTop ? y : y - t.ascent;
  m->ClearClip();
  m->AddRect(x0 - 2, y0 - 2, x0 + t.width + 2, y0 + t.ascent + 2);
  m->CompositeInto(cv, kWhite, 0.8);
  DrawText(cv, m, text, x, y, s, kBlack, ha, va);
}

void DrawPolar(Canvas* cv, Mask* m, const Panel& p, const Rect& cell, double s) {
  const double pad = 4 * s, gap = 3 * s;
  const double lab_h = kGlyphCapHeight * s, line_h = kGlyphHeight * s;
  double top = cell.y0 + pad;
  if (!p.title.empty()) {
    DrawText(cv, m, p.title, 0.5 * (cell.x0 + cell.x1), top, 1.2 * s, kBlack, HAlign::kCenter, VAlign::kTop);
    top += Layout(p.title, 1.2 * s).ascent + Layout(p.title, 1.2 * s).descent + 2 * gap;
  }
  bool half = true;
  for (const Series& sr : p.series) {
    for (double a : sr.x) half = half && (!std::isfinite(a) || (a >= -90 && a <= 90));
  }
  // Below the plot: (half view) the radius labels, then the radius title, then the legend.
  const LegendGeom lg = MeasureLegend(p, s);
  const double side = Layout("-150°", s).width + 2 * gap;
  const double below = (half ? line_h + 2 * gap : 0) + (p.y.title.empty() ? 0 : line_h + 2 * gap) +
                       (lg.entries.empty() ? 0 : lg.h + 2 * gap);
  const double ring = lab_h + 2 * gap;  // room for the angle labels
  const double avail_w = cell.w() - 2 * pad - 2 * side;
  const double avail_h = cell.y1 - pad - below - top - (half ? ring : 2 * ring);
  const double R = std::max(10.0, half ? std::min(avail_w / 2, avail_h) : std::min(avail_w, avail_h) / 2);
  const double used = half ? R : 2 * R;
  const double cx = 0.5 * (cell.x0 + cell.x1);
  const double cy = top + ring + 0.5 * (avail_h - used) + (half ? R : R);
  const double plot_bottom = half ? cy : cy + R + ring;

  // Radius scale: as many ticks as fit without the labels touching.
  Scale rs;
  AxisSpec ra = p.y;
  ra.log = false;
  if (!std::isfinite(ra.min)) ra.min = 0;
  Ticks rt;
  for (int target = 5; target >= 1; --target) {
    ResolveRange(ra, p, false, target, &rs);
    rs.p0 = 0, rs.p1 = R;
    rt = MakeTicks(rs, target, ra.tick_step);
    double widest = 0;
    for (const auto& l : rt.labels) widest = std::max(widest, Layout(l, s).width);
    const double spacing = rt.major.size() > 1 ? rs.Map(rt.major[1]) - rs.Map(rt.major[0]) : 1e9;
    if (spacing >= widest + 2 * gap) break;
  }
  const double a0 = half ? -90 : -180, a1 = half ? 90 : 180;
  const Rect all{0, 0, double(cv->w()), double(cv->h())};
  const Rect area{cx - R - 2, cy - R - 2, cx + R + 2, half ? cy + 2 : cy + R + 2};
  // Grid: circles at the radius ticks, spokes every 30°.
  if (p.grid) {
    m->SetClip(all);
    for (double v : rt.major) {
      if (v > rs.lo && v < rs.hi) DrawCircleArc(m, cx, cy, rs.Map(v), a0, a1, 1.0, LineStyle::kSolid, all);
    }
    for (int a = int(a0); a <= int(a1); a += 30) {
      const double ar = a * kDegToRad;
      StrokePolyline(m, {{cx, cy}, {cx + R * std::sin(ar), cy - R * std::cos(ar)}}, 1.0, LineStyle::kSolid, all);
    }
    m->CompositeInto(cv, kGridGray);
  }
  // Data.
  const std::vector<Rgb> colors = SeriesColors(p);
  for (size_t i = 0; i < p.series.size(); ++i) {
    const Series& sr = p.series[i];
    std::vector<std::array<double, 2>> pix;
    for (size_t k = 0; k < sr.x.size(); ++k) {
      const double a = sr.x[k] * kDegToRad, r = sr.y[k];
      const bool ok = std::isfinite(a) && std::isfinite(r) && r >= 0;
      const double rp = ok ? std::min(rs.Map(r), R * 1.5) : NAN;
      pix.push_back({ok ? cx + rp * std::sin(a) : NAN, ok ? cy - rp * std::cos(a) : NAN});
    }
    DrawSeries(cv, m, sr, colors[i], pix, area);
  }
  // Frame: the outer circle and, for the half view, the horizon line.
  m->SetClip(all);
  DrawCircleArc(m, cx, cy, R, a0, a1, 1.2, LineStyle::kSolid, all);
  if (half) StrokePolyline(m, {{cx - R, cy}, {cx + R, cy}}, 1.2, LineStyle::kSolid, all);
  m->CompositeInto(cv, kBlack);
  // Angle labels outside the circle.
  for (int a = int(a0); a <= int(a1); a += 30) {
    if (!half && a == -180) continue;
    const double ar = a * kDegToRad;
    const double lx = cx + (R + gap) * std::sin(ar), ly = cy - (R + gap) * std::cos(ar);
    const HAlign ha = a > 5 && a < 175 ? HAlign::kLeft : (a < -5 && a > -175 ? HAlign::kRight : HAlign::kCenter);
    VAlign va = std::abs(a) < 60 ? VAlign::kBottom : (std::abs(a) > 120 ? VAlign::kTop : VAlign::kMiddle);
    if (std::abs(a) == 90) va = VAlign::kBottom;  // above the horizon, clear of the radius labels
    DrawText(cv, m, std::to_string(a) + "°", lx, ly, s, kBlack, ha, va);
  }
  // Radius labels: below the horizon (half view) or on it, over a halo (full view).
  for (size_t k = 0; k < rt.major.size(); ++k) {
    const double x = cx + rs.Map(rt.major[k]);
    if (half) {
      DrawText(cv, m, rt.labels[k], x, cy + gap, s, kBlack, HAlign::kCenter, VAlign::kTop);
    } else if (rt.major[k] > rs.lo) {
      DrawHaloText(cv, m, rt.labels[k], x, cy + gap, s, HAlign::kCenter, VAlign::kTop);
    }
  }
  double y = half ? cy + gap + line_h + gap : plot_bottom;
  if (!p.y.title.empty()) {
    const std::string t = half ? p.y.title : "radius: " + p.y.title;
    DrawText(cv, m, t, half ? cx + 0.5 * R : cx, y, s, kBlack, HAlign::kCenter, VAlign::kTop);
    y += line_h + 2 * gap;
  }
  if (!lg.entries.empty()) {
    const double x0 = std::floor(cx - 0.5 * lg.w);
    DrawLegendAt(cv, m, p, lg, colors, Rect{x0, std::floor(y), x0 + lg.w, std::floor(y) + lg.h}, s);
  }
}

Status ValidateFigure(const Figure& f) {
  if (f.width < 64 || f.width > 8192) return InvalidArgument("figure.width", "must be in 64..8192");
  if (f.height < 64 || f.height > 8192) return InvalidArgument("figure.height", "must be in 64..8192");
  if (f.rows < 1 || f.cols < 1) return InvalidArgument("figure.rows", "rows and cols must be >= 1");
  if (f.panels.empty()) return InvalidArgument("figure.panels", "needs at least one panel");
  if (f.panels.size() > size_t(f.rows) * f.cols) {
    return InvalidArgument("figure.panels", "more panels than rows * cols");
  }
  if (!(f.font_scale >= 1 && f.font_scale <= 8)) return InvalidArgument("figure.font_scale", "must be in [1, 8]");
  for (size_t i = 0; i < f.panels.size(); ++i) {
    const Panel& p = f.panels[i];
    const std::string pf = "figure.panels[" + std::to_string(i) + "]";
    for (const auto* ax : {&p.x, &p.y}) {
      const std::string af = pf + (ax == &p.x ? ".x" : ".y");
      if (std::isfinite(ax->min) && std::isfinite(ax->max) && !(ax->min < ax->max)) {
        return InvalidArgument(af, "min must be < max");
      }
      if (ax->log && ((std::isfinite(ax->min) && ax->min <= 0) || (std::isfinite(ax->max) && ax->max <= 0))) {
        return InvalidArgument(af, "log axis limits must be > 0");
      }
    }
    for (size_t k = 0; k < p.series.size(); ++k) {
      const Series& s = p.series[k];
      const std::string sf = pf + ".series[" + std::to_string(k) + "]";
      if (s.x.size() != s.y.size()) {
        return InvalidArgument(sf, "x and y lengths differ (" + std::to_string(s.x.size()) + " vs " +
                                       std::to_string(s.y.size()) + ")");
      }
      if (!(s.width_px > 0 && s.width_px <= 50)) return InvalidArgument(sf + ".width_px", "must be in (0, 50]");
    }
  }
  return Status::Ok();
}

}  // namespace

Rgb PaletteColor(int i) {
  static constexpr Rgb kPalette[] = {{0, 114, 178},  {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
                                     {230, 159, 0},  {86, 180, 233}, {0, 0, 0},     {240, 228, 66}};
  const int n = int(sizeof(kPalette) / sizeof(kPalette[0]));
  return kPalette[((i % n) + n) % n];
}

std::vector<double> LinearTicks(double lo, double hi, int target, double* step_out) {
  target = std::max(target, 1);
  const double span = hi - lo;
  double step = 1;
  if (span > 0 && std::isfinite(span)) {
    const double raw = span / target;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    step = 10 * mag;
    for (double c : {1.0, 2.0, 2.5, 5.0, 10.0}) {
      if (c * mag >= raw * (1 - 1e-9)) {
        step = c * mag;
        break;
      }
    }
  }
  *step_out = step;
  std::vector<double> t;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step && t.size() < 1000; k += 1) {
    t.push_back(std::abs(k) < 0.5 ? 0.0 : k * step);
  }
  return t;
}

std::string FormatTick(double v, double step) {
  char buf[48];
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (a >= 1e6 || step < 1e-5) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
  }
  int d = 0;
  while (d < 8 && std::abs(step * std::pow(10.0, d) - std::round(step * std::pow(10.0, d))) > 1e-6 * std::pow(10.0, d) * step) {
    ++d;
  }
  std::snprintf(buf, sizeof buf, "%.*f", d, v);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos) return "0";
  return s;
}

StatusOr<Image8> RenderFigure(const Figure& f) {
  WEFT_RETURN_IF_ERROR(ValidateFigure(f));
  Canvas cv(f.width, f.height);
  Mask m(f.width, f.height);
  const double s = f.font_scale;
  double top = 0;
  if (!f.title.empty()) {
    const double ts = 1.5 * s;
    DrawText(&cv, &m, f.title, 0.5 * f.width, 4 * s, ts, kBlack, HAlign::kCenter, VAlign::kTop);
    top = 4 * s + Layout(f.title, ts).ascent + Layout(f.title, ts).descent + 2 * s;
  }
  const double cw = double(f.width) / f.cols, ch = (f.height - top) / f.rows;
  for (size_t i = 0; i < f.panels.size(); ++i) {
    const int r = int(i) / f.cols, c = int(i) % f.cols;
    const Rect cell{c * cw, top + r * ch, (c + 1) * cw, top + (r + 1) * ch};
    if (f.panels[i].kind == Panel::Kind::kPolar) {
      DrawPolar(&cv, &m, f.panels[i], cell, s);
    } else {
      DrawCartesian(&cv, &m, f.panels[i], cell, s);
    }
  }
  return cv.ToImage();
}

Status WriteFigurePng(const Figure& f, const std::string& path) {
  auto im = RenderFigure(f);
  if (!im.ok()) return im.status();
  return WritePng(*im, path);
}

}  // namespace weft::plot
