// The periodic fabric tile as an Embree scene, and closest-hit queries with periodic re-entry.
//
// Frame and units: the fabric frame of core/weave/fabric.h (z = outward normal of the cloth, x along
// the warp), micrometres. The tile covers [0, tile_x) x [0, tile_y) in x, y and the slab
// [z_bottom, z_top] in z (yarn extent plus a margin); the cloth repeats without end in x and y.
//
// Periodicity (docs/fabric-geometry.md, "The tile"): each yarn is put into the scene over more than
// one period (its tube or curve continues a little beyond both tile faces it crosses), so every
// piece of yarn surface inside the tile's column [0, tile_x] x [0, tile_y] x R is present. Trace()
// then intersects only inside that column (the ray's tfar is the distance to the column's side);
// if nothing is hit there and the ray leaves through a side face, it is moved to the opposite face
// (the wrap) and continues, at most `max_wraps` times. Wrapping the ray, rather than copying the
// tile into its eight neighbours, keeps one copy of the geometry and keeps coordinates small
// (Embree works in single precision); the integer cell offsets are tracked apart.
//
// Geometry: kBSplineCurves (default) puts each yarn in as Embree's native round B-spline curve; the
// yarn centre line is a uniform periodic C2 cubic spline through one control point per crossing,
// which is exactly a uniform cubic B-spline, so the curve IS the path (no resolution parameter)
// and the surface is the exact round tube (a swept sphere). kTriangles puts in the triangulated
// tubes of core/weave/tube.h; kLinearCurves round linear segments through the sampled path.
// bench/README.md ("scene") has the measurements behind the default.
//
// Thread safety: a built TileScene is immutable; Trace() may be called from any number of threads
// concurrently (each call uses its own RTCIntersectContext). Ownership: the scene keeps a copy of
// the FabricGeometry and a shared reference to its Embree device.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/scene/embree_handles.h"
#include "core/weave/fabric.h"
#include "core/weave/tube.h"

namespace weft {

enum class TileGeometryKind { kBSplineCurves = 0, kTriangles = 1, kLinearCurves = 2 };
const char* TileGeometryKindName(TileGeometryKind kind);  // "bspline", "triangles", "linear"

struct TileSceneOptions {
  TileGeometryKind kind = TileGeometryKind::kBSplineCurves;
  // Resolution for kTriangles (points_per_crossing, ring_segments) and kLinearCurves
  // (points_per_crossing); caps and extend_rings are set by the scene.
  TubeOptions tube;
  int max_wraps = 256;  // side-face re-entries per Trace before giving up (grazing rays)
  std::shared_ptr<EmbreeDevice> device;  // optional: share one device between scenes
};

struct ThreadId {
  YarnKind kind = YarnKind::kWarp;
  int index = 0;  // warp end j or weft pick i within the repeat
  bool operator==(const ThreadId&) const = default;
};

struct TileHit {
  double t = 0;       // distance travelled along the unit direction from the ray's origin, um
  Vec3 p;             // hit point reduced into the tile: x in [0, tile_x), y in [0, tile_y)
  Vec3 p_world;       // the same point unwrapped: origin + t * dir (up to round-off)
  int cell_x = 0, cell_y = 0;  // p_world = p + (cell_x * tile_x, cell_y * tile_y, 0)
  int yarn = 0;       // index into FabricGeometry::yarns()
  ThreadId thread;
  Vec3 ng;            // geometric normal of the primitive that was hit, unit, oriented outward
  Vec3 n;             // normal of the exact round tube at p, from the centre line: unit, outward
  Vec3 tangent;       // unit thread tangent (increasing x for warp, y for weft), perpendicular to n
  double s_um = 0;    // centre-line parameter of the point closest to p (x for warp, y for weft),
                      // reduced into [0, tile side)
  // Angle around the yarn, radians in (-pi, pi]: 0 where the outward normal is the path's own
  // "up" normal (perpendicular to the tangent, in the yarn's vertical plane, z > 0), increasing
  // towards tangent x up.
  double phi = 0;
  // Signed distance of p from the centre line minus the radius, um (0 for the exact curves up to
  // float round-off; between -r (1 - cos(pi / ring_segments)) and 0 for triangles).
  double radial_error_um = 0;
  // The thread engine's local frame at the hit: z = n (outward), x = tangent, y = z x x.
  Frame ThreadFrame() const { return Frame::FromNormalTangent(n, tangent); }
  std::string ToString() const;
};

enum class TraceOutcome { kHit, kEscapedTop, kEscapedBottom, kWrapLimit };
const char* TraceOutcomeName(TraceOutcome o);

struct TraceResult {
  TraceOutcome outcome = TraceOutcome::kEscapedTop;
  TileHit hit;    // valid for kHit
  int wraps = 0;  // side-face re-entries used
};

class TileScene {
 public:
  static StatusOr<TileScene> Build(const FabricGeometry& geometry, const TileSceneOptions& options = {});

  // Closest hit along origin + t * dir for t > tnear (um). dir need not be unit (it is normalised;
  // t is reported for the unit direction). The origin may be anywhere; a ray that starts above the
  // slab going down (or below it going up) is first advanced to the slab. To leave a surface,
  // offset the origin along the outward normal by SpawnOffset() (or pass tnear > 0).
  // REQUIRES: origin and dir finite, dir != 0.
  TraceResult Trace(const Vec3& origin, const Vec3& dir, double tnear = 0) const;

  // One bare rtcIntersect1 in tile coordinates without wrapping or hit post-processing (for
  // benchmarks: Embree's own throughput). Returns the hit distance or +inf.
  float IntersectRaw(const Vec3& origin, const Vec3& dir, float tfar) const;

  const FabricGeometry& geometry() const { return *geometry_; }
  TileGeometryKind kind() const { return kind_; }
  double tile_x() const { return lx_; }
  double tile_y() const { return ly_; }
  double z_top() const { return z_top_; }
  double z_bottom() const { return z_bottom_; }
  // Recommended origin offset along the outward normal for rays leaving a yarn surface, um:
  // 1e-3 r (curves) or 3e-3 r (triangles), at least 4e-6 of the tile size.
  double SpawnOffset() const { return spawn_offset_; }
  size_t primitive_count() const { return primitives_; }
  size_t memory_bytes() const { return memory_bytes_; }  // our vertex/index buffers
  // Rare events: B-spline hits rejected as off the tube (Embree phantoms), summed over all calls.
  uint64_t phantom_hits() const { return phantom_hits_.load(std::memory_order_relaxed); }

 private:
  struct YarnInfo {
    int first_segment;  // parameter offset of primitive 0 (in segments of `ds`)
    double ds;          // parameter step per segment (um)
    std::vector<float> triangle_s;  // kTriangles: parameter per triangle
  };
  void FillHit(const RTCRayHit& rh, const Vec3& local_origin, const Vec3& dir, TileHit* hit) const;

  std::shared_ptr<EmbreeDevice> device_;
  EmbreeSceneHandle scene_;
  std::shared_ptr<const FabricGeometry> geometry_;
  TileGeometryKind kind_ = TileGeometryKind::kBSplineCurves;
  std::vector<YarnInfo> yarn_info_;
  double lx_ = 0, ly_ = 0, z_top_ = 0, z_bottom_ = 0, spawn_offset_ = 0;
  int max_wraps_ = 256;
  size_t primitives_ = 0, memory_bytes_ = 0;
  // Counter only (relaxed atomic): does not affect results. Reset to 0 by moves.
  struct Counter {
    mutable std::atomic<uint64_t> v{0};
    Counter() = default;
    Counter(Counter&&) noexcept {}
    Counter& operator=(Counter&&) noexcept { v = 0; return *this; }
    uint64_t load(std::memory_order o) const { return v.load(o); }
    void fetch_add(uint64_t n, std::memory_order o) const { v.fetch_add(n, o); }
  };
  Counter phantom_hits_;
};

// Uniform cubic B-spline control points of a yarn's centre line over segments
// [first_segment, first_segment + segments): control point k + 1 starts segment k (Embree's
// convention: segment k uses points k..k+3). Exposed for tests.
std::vector<Vec3> YarnBSplineControlPoints(const FabricGeometry& g, int yarn, int first_segment,
                                           int segments);

}  // namespace weft
