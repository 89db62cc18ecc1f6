#include "core/io/brdf_figures.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/base/math.h"

namespace weft::plot {
namespace {

namespace fs = std::filesystem;

// The same folder as png_plot_test.cpp (one binary), which removes it at exit.
std::string FigPath(const std::string& name) {
  const char* d = std::getenv("WEFT_PLOT_DIR");
  const fs::path dir = d ? fs::path(d) : fs::temp_directory_path() / ("weft_plot_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

// A fabric-frame table: a Lambertian reflector (albedo a_r) plus a diffuse transmitter (a_t) plus
// a narrow specular-ish bump, so the plots have structure.
TabulatedBrdf FabricTable() {
  BrdfMetadata m;
  m.wavelengths_nm = {450, 550, 650};
  m.convention = kFabricConvention;
  auto t = TabulatedBrdf::Create(BrdfGrid::FabricGrid(18, 36), m);
  EXPECT_TRUE(t.ok());
  TabulatedBrdf b = std::move(t).value();
  const auto& g = b.grid();
  for (size_t ti = 0; ti < g.theta_in.bins(); ++ti)
    for (size_t pi = 0; pi < g.phi_in.bins(); ++pi)
      for (size_t to = 0; to < g.theta_out.bins(); ++to)
        for (size_t po = 0; po < g.phi_out.bins(); ++po)
          for (size_t band = 0; band < 3; ++band) {
            const Vec3 wi = b.IncidentDirection(ti, pi), wo = b.OutgoingDirection(to, po);
            const bool refl = wo.z > 0;
            const double cos_spec = Dot(Vec3{-wi.x, -wi.y, wi.z}, wo);
            double f = (refl ? 0.5 + 0.1 * band : 0.2) * kInvPi;
            if (refl) f += 0.8 * std::exp(-(1 - cos_spec) * 40.0);
            b.mutable_values()[b.Index(ti, pi, to, po, band)] = static_cast<float>(f);
          }
  return b;
}

TEST(BrdfFigures, IncidencePlaneFromTables) {
  const TabulatedBrdf t = FabricTable();
  TabulatedBrdf lambert = t;
  for (float& v : lambert.mutable_values()) v = static_cast<float>(0.5 * kInvPi);
  IncidencePlaneOptions o;
  o.title = "Fabric (synthetic table): radiance factor / π, plane of incidence";
  auto fig = IncidencePlaneFigure(
      o, {TableModel(t, {0, 1, 0}, "table, 550 nm"),
          TableModel(lambert, {1.0 / 3, 1.0 / 3, 1.0 / 3}, "Lambertian, band mean", 0, LineStyle::kDashed)});
  ASSERT_TRUE(fig.ok()) << fig.status().ToString();
  ASSERT_EQ(fig->panels.size(), 4u);
  EXPECT_EQ(fig->rows, 2);
  EXPECT_EQ(fig->cols, 2);
  const Series& flat = fig->panels[2].series[1];
  ASSERT_EQ(flat.x.size(), 181u);
  for (double y : flat.y) EXPECT_NEAR(y, 0.5 * kInvPi, 1e-7);
  // The table model reads the plane of incidence: at theta_o = +theta_i (specular side) it peaks.
  const Series& s45 = fig->panels[2].series[0];
  EXPECT_EQ(s45.x[90 + 45], 45.0);
  EXPECT_GT(s45.y[90 + 45], s45.y[90 - 45]);
  EXPECT_NEAR(s45.y[90 - 45], t.EvalInPlane(45 * kPi / 180, 0, -45 * kPi / 180, 1), 1e-12);
  ASSERT_TRUE(WriteFigurePng(*fig, FigPath("incidence_plane.png")).ok());
  IncidencePlaneOptions none;
  none.incidences_deg.clear();
  EXPECT_FALSE(IncidencePlaneFigure(none, {TableModel(t, {1, 0, 0}, "x")}).ok());
  EXPECT_FALSE(IncidencePlaneFigure(o, {}).ok());
}

TEST(BrdfFigures, PolarLobesWithTransmission) {
  const TabulatedBrdf t = FabricTable();
  PolarLobeOptions o;
  o.title = "Fabric (synthetic table): reflection and transmission lobes";
  o.width = 1300, o.height = 700;
  auto fig = PolarLobeFigure(t, {0, 2}, o);
  ASSERT_TRUE(fig.ok()) << fig.status().ToString();
  ASSERT_EQ(fig->panels.size(), 2u);
  // Each incidence: a reflection series over [-90, 90] and a transmission one beyond.
  ASSERT_EQ(fig->panels[0].series.size(), 6u);
  for (double a : fig->panels[0].series[1].x) EXPECT_GE(std::abs(a), 90.0);
  // Diffuse transmission f = 0.2/pi: radius 0.2/pi |cos| straight down.
  EXPECT_NEAR(fig->panels[0].series[1].y[90], 0.2 * kInvPi, 1e-7);
  ASSERT_TRUE(WriteFigurePng(*fig, FigPath("polar_lobes.png")).ok());
  EXPECT_FALSE(PolarLobeFigure(t, {3}, o).ok());
}

}  // namespace
}  // namespace weft::plot
