#include "core/io/png_plot.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include <png.h>
#include <gtest/gtest.h>

#include "core/io/bitmap_font.h"

namespace weft::plot {
namespace {

namespace fs = std::filesystem;

// Where figures go: $WEFT_PLOT_DIR if set (to look at them), else a scratch folder removed at exit.
fs::path OutDir() {
  if (const char* d = std::getenv("WEFT_PLOT_DIR")) return d;
  return fs::temp_directory_path() / ("weft_plot_test_" + std::to_string(::getpid()));
}
class CleanOut : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!std::getenv("WEFT_PLOT_DIR")) {
      std::error_code ec;
      fs::remove_all(OutDir(), ec);
    }
  }
};
const auto* const kClean = ::testing::AddGlobalTestEnvironment(new CleanOut);

std::string OutPath(const std::string& name) {
  fs::create_directories(OutDir());
  return (OutDir() / name).string();
}

// Decodes a PNG with libpng's simplified API into 8-bit RGB.
bool DecodePng(const std::string& path, Image8* out) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&im, path.c_str())) return false;
  im.format = PNG_FORMAT_RGB;
  out->width = int(im.width), out->height = int(im.height);
  out->rgb.resize(PNG_IMAGE_SIZE(im));
  const bool ok = png_image_finish_read(&im, nullptr, out->rgb.data(), 0, nullptr);
  png_image_free(&im);
  return ok;
}

size_t CountColor(const Image8& im, Rgb c, int tol = 40) {
  size_t n = 0;
  for (size_t i = 0; i < im.rgb.size(); i += 3) {
    if (std::abs(im.rgb[i] - c.r) + std::abs(im.rgb[i + 1] - c.g) + std::abs(im.rgb[i + 2] - c.b) <= tol) ++n;
  }
  return n;
}

size_t CountNonWhite(const Image8& im, int x0, int y0, int x1, int y1) {
  size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const uint8_t* p = &im.rgb[(size_t(y) * im.width + x) * 3];
      if (p[0] < 200 || p[1] < 200 || p[2] < 200) ++n;
    }
  return n;
}

// Synthetic curves in the style of the source's validation figure (not physics): a Lambertian
// floor plus a specular lobe that grows with incidence, and a variant with a back-scatter bump.
double Classical(double th_i, double th_o) {
  const double spec = std::exp(-std::pow((th_o - th_i) / 12.0, 2)) * 0.02 * (1 + th_i / 20);
  return 0.20 + spec;
}
double Ours(double th_i, double th_o) {
  return 0.17 + 0.04 * std::cos(th_o * M_PI / 180) + 0.6 * (Classical(th_i, th_o) - 0.20) +
         0.02 * std::exp(-std::pow((th_o + th_i) / 25.0, 2));
}

Figure ValidationFigure() {
  Figure f;
  f.width = 1400, f.height = 1000;
  f.rows = 2, f.cols = 2;
  f.title = "Red cotton thread: radiance factor / π in the plane of incidence";
  for (double th_i : {0.0, 30.0, 45.0, 60.0}) {
    Panel p;
    p.title = "incidence θ_{i} = " + std::to_string(int(th_i)) + "°";
    p.x.title = "outgoing angle θ_{o} (°)";
    p.y.title = "radiance factor / π (1/sr)";
    p.x.min = -90, p.x.max = 90, p.x.tick_step = 30;
    Series ours, classic;
    ours.label = "Weft (surface + volume)";
    classic.label = "classical (Lambert + Cook-Torrance)";
    classic.style = LineStyle::kDashed;
    for (double th = -90; th <= 90; th += 2) {
      ours.x.push_back(th), ours.y.push_back(Ours(th_i, th));
      classic.x.push_back(th), classic.y.push_back(Classical(th_i, th));
    }
    p.series = {ours, classic};
    f.panels.push_back(p);
  }
  return f;
}

TEST(BitmapFont, EveryGlyphHasInkAndIsDistinct) {
  std::set<std::vector<bool>> seen;
  for (int c = 33; c <= kGlyphLast; ++c) {
    std::vector<bool> bits;
    int ink = 0;
    for (int y = 0; y < kGlyphHeight; ++y)
      for (int x = 0; x < kGlyphWidth; ++x) {
        bits.push_back(GlyphPixel(c, x, y));
        ink += bits.back();
      }
    EXPECT_GT(ink, 0) << "glyph " << c;
    // '0'/'O' and 'l'/'1'-style pairs differ in our design too.
    EXPECT_TRUE(seen.insert(bits).second) << "glyph " << c << " duplicates another";
  }
  for (int y = 0; y < kGlyphHeight; ++y)
    for (int x = 0; x < kGlyphWidth; ++x) EXPECT_FALSE(GlyphPixel(' ', x, y));
  EXPECT_EQ(GlyphForCodePoint(0x03B8), kGlyphTheta);
  EXPECT_EQ(GlyphForCodePoint(0x4E2D), '?');
}

TEST(PlotTicks, NiceSteps) {
  double step;
  std::vector<double> t = LinearTicks(0, 1, 5, &step);
  EXPECT_DOUBLE_EQ(step, 0.2);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_NEAR(t.back(), 1.0, 1e-12);
  t = LinearTicks(-90, 90, 6, &step);
  EXPECT_EQ(step, 50.0);  // 30 is not a 1-2-2.5-5 step: callers wanting 30 set tick_step
  t = LinearTicks(0.17, 0.31, 5, &step);
  EXPECT_NEAR(step, 0.05, 1e-15);
  EXPECT_NEAR(t.front(), 0.2, 1e-12);
  EXPECT_EQ(FormatTick(0.25, 0.25), "0.25");
  EXPECT_EQ(FormatTick(-1e-17, 0.1), "0");
  EXPECT_EQ(FormatTick(30, 10), "30");
  EXPECT_EQ(FormatTick(0.3, 0.05), "0.30");
  EXPECT_EQ(FormatTick(2.5e-6, 1e-6), "2.5e-06");
}

TEST(PngPlot, ValidationFigureWritesAndDecodes) {
  const Figure f = ValidationFigure();
  const std::string path = OutPath("validation_figure.png");
  const Status st = WriteFigurePng(f, path);
  ASSERT_TRUE(st.ok()) << st.ToString();
  Image8 im;
  ASSERT_TRUE(DecodePng(path, &im));
  EXPECT_EQ(im.width, 1400);
  EXPECT_EQ(im.height, 1000);
  // Both series colours are present in quantity (each panel has two long curves), and the title
  // band holds text.
  EXPECT_GT(CountColor(im, PaletteColor(0)), 2000u);
  EXPECT_GT(CountColor(im, PaletteColor(1)), 1000u);
  EXPECT_GT(CountNonWhite(im, 0, 0, im.width, 30), 500u);
  // The dashed series has fewer inked pixels than the solid one over the same span.
  EXPECT_LT(CountColor(im, PaletteColor(1)), CountColor(im, PaletteColor(0)));
}

TEST(PngPlot, LogLogAndPolar) {
  Figure f;
  f.width = 1200, f.height = 520;
  f.cols = 2;
  Panel ll;
  ll.title = "error vs time";
  ll.x.title = "wall time (s)", ll.y.title = "relative error";
  ll.x.log = ll.y.log = true;
  Series a, b;
  a.label = "estimator A";
  b.label = "estimator B";
  b.style = LineStyle::kDashDot;
  b.marker = Marker::kCircle;
  for (double t = 0.1; t <= 1000; t *= 1.5) {
    a.x.push_back(t), a.y.push_back(0.3 / std::sqrt(t));
    b.x.push_back(t), b.y.push_back(0.1 / std::sqrt(t));
  }
  ll.series = {a, b};
  Panel po;
  po.kind = Panel::Kind::kPolar;
  po.title = "reflection and transmission lobes";
  po.y.title = "f cos θ_{o}";
  Series refl, trans;
  refl.label = "reflection";
  trans.label = "transmission";
  trans.style = LineStyle::kDotted;
  for (int a_deg = -180; a_deg <= 180; a_deg += 2) {
    const double ar = a_deg * M_PI / 180;
    if (std::abs(a_deg) <= 90) {
      refl.x.push_back(a_deg), refl.y.push_back(0.3 * std::cos(ar) + 0.5 * std::exp(-std::pow((a_deg - 40) / 10.0, 2)));
    } else {
      trans.x.push_back(a_deg), trans.y.push_back(-0.2 * std::cos(ar));
    }
  }
  po.series = {refl, trans};
  f.panels = {ll, po};
  const std::string path = OutPath("loglog_polar.png");
  ASSERT_TRUE(WriteFigurePng(f, path).ok());
  Image8 im;
  ASSERT_TRUE(DecodePng(path, &im));
  EXPECT_EQ(im.width, 1200);
  EXPECT_EQ(im.height, 520);
  EXPECT_GT(CountColor(im, PaletteColor(0)), 1000u);
  EXPECT_GT(CountColor(im, PaletteColor(1)), 300u);
  // Polar half-plane only: upper lobes.
  Figure h = f;
  h.panels = {po};
  h.panels[0].series = {refl};
  h.panels[0].title = "reflection lobe";
  h.width = 700, h.height = 520;
  h.cols = 1;
  ASSERT_TRUE(WriteFigurePng(h, OutPath("polar_half.png")).ok());
}

TEST(PngPlot, DegenerateDataStillDraws) {
  // Empty, all-NaN, single-point, constant and huge-valued series; a log axis with non-positive
  // values; a polar panel with no data. None may crash or hang, and each panel gets its frame.
  Figure f;
  f.width = 900, f.height = 600;
  f.rows = 2, f.cols = 3;
  auto panel = [](std::vector<double> x, std::vector<double> y, bool log = false) {
    Panel p;
    Series s;
    s.label = "s";
    s.x = std::move(x), s.y = std::move(y);
    s.marker = Marker::kSquare;
    p.series = {s};
    p.y.log = log;
    return p;
  };
  f.panels = {panel({}, {}), panel({NAN, NAN}, {NAN, 1}), panel({3}, {7}), panel({0, 1, 2}, {5, 5, 5}),
              panel({0, 1e300, -1e300}, {1e300, -1e300, 0}), panel({1, 2, 3}, {-1, 0, 10}, true)};
  auto im = RenderFigure(f);
  ASSERT_TRUE(im.ok()) << im.status().ToString();
  EXPECT_EQ(im->width, 900);
  ASSERT_TRUE(WritePng(*im, OutPath("degenerate.png")).ok());
  // Every panel cell has ink (at least its frame and tick labels).
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_GT(CountNonWhite(*im, c * 300, r * 300, (c + 1) * 300, (r + 1) * 300), 500u);
  Figure pf;
  pf.panels.resize(1);
  pf.panels[0].kind = Panel::Kind::kPolar;
  EXPECT_TRUE(RenderFigure(pf).ok());
}

TEST(PngPlot, RejectsBadFigures) {
  Figure f = ValidationFigure();
  f.panels[1].series[0].y.pop_back();
  Status s = RenderFigure(f).status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("figure.panels[1].series[0]"), std::string::npos) << s.ToString();
  f = ValidationFigure();
  f.panels.push_back(f.panels[0]);  // 5 panels in a 2 x 2 grid
  EXPECT_FALSE(RenderFigure(f).ok());
  f = ValidationFigure();
  f.panels[0].y.log = true;
  f.panels[0].y.min = -1;
  EXPECT_FALSE(RenderFigure(f).ok());
  f = ValidationFigure();
  f.width = 10;
  EXPECT_FALSE(RenderFigure(f).ok());
  EXPECT_EQ(WriteFigurePng(ValidationFigure(), "/nonexistent_dir/x.png").code(), StatusCode::kUnavailable);
}

}  // namespace
}  // namespace weft::plot
