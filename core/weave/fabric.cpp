#include "core/weave/fabric.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

namespace weft {
namespace {

constexpr double kDefaultClearance = 0.01;    // of r_warp + r_weft, for derived crimps
constexpr double kInterpenetrationTol = 1e-3;  // of r_warp + r_weft, for user crimps
constexpr double kMaxCrimpFactor = 8.0;        // search bound for derived crimps, in units of D

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

PeriodicSpline3 WarpPath(const Weave& w, int end, double e, double p, double h) {
  std::vector<double> knots;
  std::vector<Vec3> pts;
  for (int i = 0; i < w.picks(); ++i) {
    knots.push_back((i + 0.5) * p);
    pts.push_back({(i + 0.5) * p, (end + 0.5) * e, w.WarpUp(i, end) ? h : -h});
  }
  auto s = PeriodicSpline3::Create(knots, pts, w.picks() * p, {w.picks() * p, 0, 0});
  return std::move(s).value();  // valid by construction: increasing knots, finite values
}

PeriodicSpline3 WeftPath(const Weave& w, int pick, double e, double p, double h) {
  std::vector<double> knots;
  std::vector<Vec3> pts;
  for (int j = 0; j < w.ends(); ++j) {
    knots.push_back((j + 0.5) * e);
    pts.push_back({(pick + 0.5) * p, (j + 0.5) * e, w.WarpUp(pick, j) ? -h : h});
  }
  auto s = PeriodicSpline3::Create(knots, pts, w.ends() * e, {0, w.ends() * e, 0});
  return std::move(s).value();
}

double Curvature(const PeriodicSpline3& c, double t) {
  const Vec3 d = c.Derivative(t), dd = c.SecondDerivative(t);
  const double l = Length(d);
  return Length(Cross(d, dd)) / (l * l * l);
}

Status CheckYarnParams(const YarnParams& y, const std::string& f) {
  if (!(y.radius_um > 0) || !std::isfinite(y.radius_um)) {
    return InvalidArgument(f + ".radius_um", "must be finite and > 0, got " + Num(y.radius_um));
  }
  if (!(y.count_per_cm > 0) || !std::isfinite(y.count_per_cm)) {
    return InvalidArgument(f + ".count_per_cm", "must be finite and > 0, got " + Num(y.count_per_cm));
  }
  if (y.crimp_height_um && (!(*y.crimp_height_um >= 0) || !std::isfinite(*y.crimp_height_um))) {
    return InvalidArgument(f + ".crimp_height_um", "must be finite and >= 0, got " + Num(*y.crimp_height_um));
  }
  const double spacing = 1e4 / y.count_per_cm;
  if (spacing < 2 * y.radius_um * (1 - 1e-12)) {
    return InvalidArgument(f + ".count_per_cm",
                           std::string(f == "warp" ? "ends" : "picks") + " are " + Num(spacing) +
                               " um apart, closer than the yarn diameter 2 * radius_um = " +
                               Num(2 * y.radius_um) + " um: neighbours would overlap");
  }
  return Status::Ok();
}

}  // namespace

const char* YarnKindName(YarnKind kind) { return kind == YarnKind::kWarp ? "warp" : "weft"; }

std::string YarnParams::ToString() const {
  return "{radius_um=" + Num(radius_um) + ", count_per_cm=" + Num(count_per_cm) + ", crimp_height_um=" +
         (crimp_height_um ? Num(*crimp_height_um) : std::string("derived")) + ", thread_ref='" +
         thread_ref + "'}";
}

std::string Yarn::ToString() const {
  return std::string(YarnKindName(kind)) + "[" + std::to_string(index) + "] r=" + Num(radius_um) + " um";
}

std::string Clearance::ToString() const {
  return "{distance_um=" + Num(distance_um) + " at pick " + std::to_string(pick) + ", end " +
         std::to_string(end) + ", x=" + Num(x_um) + ", y=" + Num(y_um) + "}";
}

Clearance MinCenterlineDistance(const Weave& weave, double e, double p, double hw, double hf,
                                double window) {
  std::vector<PeriodicSpline3> warps, wefts;
  for (int j = 0; j < weave.ends(); ++j) warps.push_back(WarpPath(weave, j, e, p, hw));
  for (int i = 0; i < weave.picks(); ++i) wefts.push_back(WeftPath(weave, i, e, p, hf));
  Clearance best;
  best.distance_um = INFINITY;
  constexpr int kGrid = 16;
  for (int i = 0; i < weave.picks(); ++i) {
    for (int j = 0; j < weave.ends(); ++j) {
      const double xc = (i + 0.5) * p, yc = (j + 0.5) * e;
      auto dist = [&](double x, double y) { return Length(warps[j].Eval(x) - wefts[i].Eval(y)); };
      // Coarse grid over the window.
      double bx = xc, by = yc, bd = dist(xc, yc);
      for (int a = 0; a <= kGrid; ++a) {
        for (int b = 0; b <= kGrid; ++b) {
          const double x = xc - window + 2 * window * a / kGrid;
          const double y = yc - window + 2 * window * b / kGrid;
          const double d = dist(x, y);
          if (d < bd) bd = d, bx = x, by = y;
        }
      }
      // Pattern search: try the 8 neighbours at the current step, halve the step when none is better.
      double step = 2 * window / kGrid;
      while (step > 1e-9 * window) {
        bool moved = false;
        for (int dx = -1; dx <= 1; ++dx) {
          for (int dy = -1; dy <= 1; ++dy) {
            if (dx == 0 && dy == 0) continue;
            const double x = std::clamp(bx + dx * step, xc - window, xc + window);
            const double y = std::clamp(by + dy * step, yc - window, yc + window);
            const double d = dist(x, y);
            if (d < bd) bd = d, bx = x, by = y, moved = true;
          }
        }
        if (!moved) step *= 0.5;
      }
      if (bd < best.distance_um) best = {bd, i, j, bx, by};
    }
  }
  return best;
}

StatusOr<FabricGeometry> FabricGeometry::Build(const FabricGeometryParams& params) {
  WEFT_RETURN_IF_ERROR(CheckYarnParams(params.warp, "warp"));
  WEFT_RETURN_IF_ERROR(CheckYarnParams(params.weft, "weft"));
  FabricGeometry g;
  g.params_ = params;
  g.end_spacing_ = 1e4 / params.warp.count_per_cm;
  g.pick_spacing_ = 1e4 / params.weft.count_per_cm;
  const double e = g.end_spacing_, p = g.pick_spacing_;
  const double D = params.warp.radius_um + params.weft.radius_um;
  const Weave& w = params.weave;
  auto clearance_at = [&](double hw, double hf) { return MinCenterlineDistance(w, e, p, hw, hf, D); };

  // Crimp heights: given, or derived by bisection on the smallest value that keeps the clearance.
  const auto& cw = params.warp.crimp_height_um;
  const auto& cf = params.weft.crimp_height_um;
  const double target = D * (1 + kDefaultClearance);
  if (cw && cf) {
    g.warp_crimp_ = *cw;
    g.weft_crimp_ = *cf;
  } else {
    const double ww = p * p / (p * p + e * e), wf = e * e / (p * p + e * e);
    // crimps(s) for the search variable s (a factor of D when both are derived, else the other's um).
    auto crimps = [&](double s) -> std::pair<double, double> {
      if (!cw && !cf) return {s * D * ww, s * D * wf};
      if (cw) return {*cw, s * D};
      return {s * D, *cf};
    };
    double lo = (!cw && !cf) ? 1.0 : 0.0, hi = kMaxCrimpFactor;
    {
      const auto [hw, hf] = crimps(hi);
      if (clearance_at(hw, hf).distance_um < target) {
        return InvalidArgument(cw ? "weft.crimp_height_um" : "warp.crimp_height_um",
                               "no crimp up to " + Num(kMaxCrimpFactor) +
                                   " * (r_warp + r_weft) keeps warp and weft apart at these spacings; "
                                   "set the crimp heights explicitly or loosen the fabric");
      }
    }
    const auto [hw0, hf0] = crimps(lo);
    if (clearance_at(hw0, hf0).distance_um >= target) {
      hi = lo;
    } else {
      for (int it = 0; it < 24; ++it) {
        const double mid = 0.5 * (lo + hi);
        const auto [hw, hf] = crimps(mid);
        (clearance_at(hw, hf).distance_um >= target ? hi : lo) = mid;
      }
    }
    std::tie(g.warp_crimp_, g.weft_crimp_) = crimps(hi);
  }

  g.clearance_ = clearance_at(g.warp_crimp_, g.weft_crimp_);
  if (g.clearance_.distance_um < D * (1 - kInterpenetrationTol)) {
    const std::string msg = "warp and weft centre lines come within " + Num(g.clearance_.distance_um) +
                            " um of each other near crossing (pick " + std::to_string(g.clearance_.pick) +
                            ", end " + std::to_string(g.clearance_.end) + ") but r_warp + r_weft = " +
                            Num(D) + " um: the yarns interpenetrate";
    if (!params.allow_interpenetration) {
      return InvalidArgument(cw ? "warp.crimp_height_um" : "weft.crimp_height_um",
                             msg + "; raise the crimp heights, leave them unset for the default, or "
                                   "set allow_interpenetration");
    }
    g.warnings_.push_back(msg);
  }

  for (int j = 0; j < w.ends(); ++j) {
    g.yarns_.push_back({YarnKind::kWarp, j, params.warp.radius_um, WarpPath(w, j, e, p, g.warp_crimp_)});
  }
  for (int i = 0; i < w.picks(); ++i) {
    g.yarns_.push_back({YarnKind::kWeft, i, params.weft.radius_um, WeftPath(w, i, e, p, g.weft_crimp_)});
  }

  // Curvature (the tube must not fold) and vertical extent, sampled finely along every yarn.
  constexpr int kSamples = 64;  // per crossing
  g.z_max_ = -INFINITY;
  g.z_min_ = INFINITY;
  for (const Yarn& y : g.yarns_) {
    const double spacing = y.kind == YarnKind::kWarp ? p : e;
    const int crossings = y.kind == YarnKind::kWarp ? w.picks() : w.ends();
    double kr = 0;
    for (int k = 0; k < crossings * kSamples; ++k) {
      const double t = k * spacing / kSamples;
      kr = std::max(kr, Curvature(y.path, t) * y.radius_um);
      const double z = y.path.Eval(t).z;
      g.z_max_ = std::max(g.z_max_, z + y.radius_um);
      g.z_min_ = std::min(g.z_min_, z - y.radius_um);
    }
    g.max_kr_ = std::max(g.max_kr_, kr);
    if (kr >= 1) {
      const bool user = y.kind == YarnKind::kWarp ? bool(cw) : bool(cf);
      const std::string f = YarnKindName(y.kind);
      return InvalidArgument(user ? f + ".crimp_height_um" : f + ".radius_um",
                             "the " + f + " centre line bends with a radius of curvature of " +
                                 Num(y.radius_um / kr) + " um, less than the yarn radius " +
                                 Num(y.radius_um) + " um, so its tube would fold onto itself; " +
                                 "lower the crimp or the radius, or space the crossing yarns wider");
    }
  }
  return g;
}

StatusOr<FabricGeometry> FabricGeometry::ParallelLayer(const YarnParams& warp) {
  WEFT_RETURN_IF_ERROR(CheckYarnParams(warp, "warp"));
  if (warp.crimp_height_um && *warp.crimp_height_um != 0)
    return InvalidArgument("warp.crimp_height_um", "a flat layer has no crimp: leave it unset or 0, got " +
                                                       Num(*warp.crimp_height_um));
  FabricGeometry g;
  g.params_.weave = Weave::Plain();
  g.params_.warp = warp;
  g.params_.warp.crimp_height_um = 0.0;
  g.params_.weft = g.params_.warp;
  g.end_spacing_ = g.pick_spacing_ = 1e4 / warp.count_per_cm;
  g.layer_ = true;
  g.clearance_ = {INFINITY, 0, 0, 0, 0};
  for (int j = 0; j < g.weave().ends(); ++j)
    g.yarns_.push_back({YarnKind::kWarp, j, warp.radius_um, WarpPath(g.weave(), j, g.end_spacing_, g.pick_spacing_, 0)});
  g.z_max_ = warp.radius_um;
  g.z_min_ = -warp.radius_um;
  return g;
}

double FabricGeometry::OpenAreaFraction() const {
  if (layer_) return 1 - 2 * params_.warp.radius_um / end_spacing_;
  return (1 - 2 * params_.warp.radius_um / end_spacing_) * (1 - 2 * params_.weft.radius_um / pick_spacing_);
}

std::vector<Vec3> FabricGeometry::SamplePath(const Yarn& yarn, int points_per_crossing) const {
  const bool warp = yarn.kind == YarnKind::kWarp;
  const double spacing = warp ? pick_spacing_ : end_spacing_;
  const int n = (warp ? weave().picks() : weave().ends()) * points_per_crossing;
  std::vector<Vec3> pts;
  pts.reserve(n + 1);
  for (int k = 0; k <= n; ++k) pts.push_back(yarn.path.Eval(k * spacing / points_per_crossing));
  return pts;
}

std::string FabricGeometry::ToString() const {
  if (layer_)
    return "FabricGeometry{layer of " + std::to_string(weave().ends()) + " parallel warp ends, warp " +
           params_.warp.ToString() + ", tile " + Num(tile_x_um()) + " x " + Num(tile_y_um()) + " um}";
  return "FabricGeometry{" + std::to_string(weave().picks()) + "x" + std::to_string(weave().ends()) +
         " weave, warp " + params_.warp.ToString() + ", weft " + params_.weft.ToString() +
         ", crimp warp " + Num(warp_crimp_) + " um / weft " + Num(weft_crimp_) + " um, tile " +
         Num(tile_x_um()) + " x " + Num(tile_y_um()) + " um, clearance " + clearance_.ToString() + "}";
}

}  // namespace weft
