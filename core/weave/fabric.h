// Fabric geometry of one periodic tile: the weave, warp and weft yarn parameters, and the yarn
// centre lines (periodic C2 cubic splines through one control point per crossing).
//
// Fabric frame (docs/fabric-geometry.md): z is the outward normal of the cloth (the face), x runs
// along the warp, y along the weft. Lengths in micrometres (um). The tile is
// [0, tile_x) x [0, tile_y) with tile_x = picks * pick_spacing, tile_y = ends * end_spacing.
// Warp end j lies in the plane y = (j + 1/2) * end_spacing and is parameterised by x; weft pick i
// lies in the plane x = (i + 1/2) * pick_spacing and is parameterised by y. At crossing (i, j) the
// upper yarn's centre line is at +crimp of that yarn, the lower one's at -crimp of its own.
//
// Thread safety: FabricGeometry is immutable after Build; all const methods may run concurrently.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/weave/spline.h"
#include "core/weave/weave.h"

namespace weft {

enum class YarnKind { kWarp = 0, kWeft = 1 };
const char* YarnKindName(YarnKind kind);  // "warp" / "weft"

// One yarn system (all warp ends, or all weft picks).
struct YarnParams {
  double radius_um = 100;      // > 0: the yarn is a round tube of this radius around its centre line
  double count_per_cm = 20;    // > 0: ends per cm (warp) or picks per cm (weft); spacing = 1e4 / count um
  // Height of the centre line above (yarn on top) or below (yarn underneath) the mid-plane z = 0 at
  // a crossing, um, >= 0. Unset: derived so that warp and weft do not touch (see Build).
  std::optional<double> crimp_height_um;
  // Opaque reference to the thread spec that gives this yarn its optics (thread engine); carried
  // through, not interpreted by the geometry.
  std::string thread_ref;
  std::string ToString() const;
};

struct FabricGeometryParams {
  Weave weave = Weave::Plain();
  YarnParams warp;
  YarnParams weft;
  // If false (default), user crimp heights that make warp and weft centre lines come closer than
  // r_warp + r_weft are an error; if true they are accepted with a warning in warnings().
  bool allow_interpenetration = false;
};

struct Yarn {
  YarnKind kind = YarnKind::kWarp;
  int index = 0;               // end j (warp) or pick i (weft) within the repeat
  double radius_um = 0;
  // Centre line. Parameter = x (warp) or y (weft) in um; period = tile side along the yarn,
  // period vector (tile_x, 0, 0) or (0, tile_y, 0).
  PeriodicSpline3 path;
  std::string ToString() const;
};

// Closest approach of a warp and a weft centre line (at crossing (pick, end) of the repeat).
struct Clearance {
  double distance_um = 0;  // minimum centre-line distance
  int pick = 0, end = 0;
  double x_um = 0, y_um = 0;  // warp parameter (x) and weft parameter (y) at the minimum
  std::string ToString() const;
};

class FabricGeometry {
 public:
  // Validates and builds. Errors (INVALID_ARGUMENT naming the field): radius or count <= 0 or not
  // finite; neighbouring ends (or picks) closer than the yarn diameter ("warp.count_per_cm");
  // crimp < 0; user crimps that make warp and weft interpenetrate (unless allow_interpenetration);
  // a yarn bent more tightly than its radius (the tube would fold onto itself).
  // Default crimp: h_warp = s * D * p^2 / (p^2 + e^2), h_weft = s * D * e^2 / (p^2 + e^2) with
  // D = r_warp + r_weft, p the pick spacing, e the end spacing (equal curvature of both systems
  // for a plain weave), s >= 1 the smallest factor, found by bisection, that leaves a clearance of
  // 1 % of D between the centre lines everywhere. If one crimp is given, only the other is derived.
  static StatusOr<FabricGeometry> Build(const FabricGeometryParams& params);
  // One flat layer of straight, parallel warp ends at z = 0 and no weft: the configuration in which
  // the averaging model's assumptions can hold (no crimp; no gaps when the ends touch, spacing = 2r,
  // which `warp.count_per_cm` may give). The tile is 2 ends x 2 end spacings (a plain repeat that
  // only sets the tile; params().weft copies the warp's numbers, weft() must not be called).
  // warp.crimp_height_um must be unset or 0. Errors as Build's for the warp.
  static StatusOr<FabricGeometry> ParallelLayer(const YarnParams& warp);
  bool is_layer() const { return layer_; }

  const FabricGeometryParams& params() const { return params_; }
  const Weave& weave() const { return params_.weave; }
  double end_spacing_um() const { return end_spacing_; }    // between warp ends (along y)
  double pick_spacing_um() const { return pick_spacing_; }  // between weft picks (along x)
  double tile_x_um() const { return pick_spacing_ * weave().picks(); }
  double tile_y_um() const { return end_spacing_ * weave().ends(); }
  double warp_crimp_um() const { return warp_crimp_; }
  double weft_crimp_um() const { return weft_crimp_; }
  // All yarns: warp ends 0..ends-1 first, then weft picks 0..picks-1.
  const std::vector<Yarn>& yarns() const { return yarns_; }
  const Yarn& warp(int end) const { return yarns_[end]; }
  const Yarn& weft(int pick) const { return yarns_[weave().ends() + pick]; }
  // Closest approach of warp and weft centre lines over the tile (computed in Build).
  const Clearance& clearance() const { return clearance_; }
  // Largest curvature * radius over all yarns (< 1 means no tube folds onto itself).
  double max_curvature_times_radius() const { return max_kr_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  // Highest and lowest z reached by any yarn surface (centre line +- radius), um.
  double z_max_um() const { return z_max_; }
  double z_min_um() const { return z_min_; }

  // Fraction of the tile not covered by yarns seen straight down the z axis. Exact for these
  // yarns: each centre line lies in a vertical plane, so its tube (a swept sphere of radius r)
  // projects onto a band of width 2r; hence (1 - 2 r_warp / e) (1 - 2 r_weft / p); a layer:
  // 1 - 2 r_warp / e.
  double OpenAreaFraction() const;

  // Centre-line points of one yarn at `points_per_crossing` samples per crossing over one period,
  // parameters s_k = s_0 + k * spacing / points_per_crossing, k = 0..n (the last repeats the first
  // translated by the period vector). s_0 = 0: the tile face.
  std::vector<Vec3> SamplePath(const Yarn& yarn, int points_per_crossing) const;

  std::string ToString() const;

 private:
  FabricGeometryParams params_;
  double end_spacing_ = 0, pick_spacing_ = 0;
  double warp_crimp_ = 0, weft_crimp_ = 0;
  std::vector<Yarn> yarns_;
  Clearance clearance_;
  double max_kr_ = 0;
  double z_max_ = 0, z_min_ = 0;
  bool layer_ = false;
  std::vector<std::string> warnings_;
};

// The minimum distance between warp and weft centre lines for a weave with the given spacings
// and crimp heights (um), over every crossing of the repeat: a coarse grid over the window
// |x - x_i|, |y - y_j| <= r_warp + r_weft (farther points are farther apart than that anyway)
// refined by pattern search. Used by Build; exposed for tests.
Clearance MinCenterlineDistance(const Weave& weave, double end_spacing_um, double pick_spacing_um,
                                double warp_crimp_um, double weft_crimp_um, double window_um);

}  // namespace weft
