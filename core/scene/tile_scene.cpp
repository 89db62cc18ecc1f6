#include "core/scene/tile_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/base/math.h"

namespace weft {
namespace {

constexpr double kMarginUm = 1.0;  // extra yarn beyond the column, and slab margin
// A B-spline hit farther than this (times r) from the exact tube surface is an Embree phantom;
// genuine hits are within ~1e-5 r (float round-off).
constexpr double kPhantomTolerance = 1e-2;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Periodic part of the B-spline control points: solves (d_{k-1} + 4 d_k + d_{k+1}) / 6 = q_k
// cyclically (strictly diagonally dominant; n <= 64 so a dense solve is cheap).
std::vector<Vec3> CyclicBSplineSolve(const std::vector<Vec3>& q) {
  const int n = static_cast<int>(q.size());
  if (n == 1) return q;
  std::vector<double> a(static_cast<size_t>(n) * n, 0.0);
  std::vector<Vec3> x = q;
  for (int k = 0; k < n; ++k) {
    a[k * n + (k + n - 1) % n] += 1.0 / 6;
    a[k * n + k] += 4.0 / 6;
    a[k * n + (k + 1) % n] += 1.0 / 6;
  }
  for (int c = 0; c < n; ++c) {
    for (int r = c + 1; r < n; ++r) {
      const double f = a[r * n + c] / a[c * n + c];
      if (f == 0) continue;
      for (int k = c; k < n; ++k) a[r * n + k] -= f * a[c * n + k];
      x[r] -= x[c] * f;
    }
  }
  for (int c = n - 1; c >= 0; --c) {
    Vec3 s = x[c];
    for (int k = c + 1; k < n; ++k) s -= x[k] * a[c * n + k];
    x[c] = s / a[c * n + c];
  }
  return x;
}

double YarnSpacing(const FabricGeometry& g, const Yarn& y) {
  return y.kind == YarnKind::kWarp ? g.pick_spacing_um() : g.end_spacing_um();
}
int YarnCrossings(const FabricGeometry& g, const Yarn& y) {
  return y.kind == YarnKind::kWarp ? g.weave().picks() : g.weave().ends();
}

}  // namespace

const char* TileGeometryKindName(TileGeometryKind kind) {
  switch (kind) {
    case TileGeometryKind::kBSplineCurves: return "bspline";
    case TileGeometryKind::kTriangles: return "triangles";
    case TileGeometryKind::kLinearCurves: return "linear";
  }
  return "?";
}

const char* TraceOutcomeName(TraceOutcome o) {
  switch (o) {
    case TraceOutcome::kHit: return "hit";
    case TraceOutcome::kEscapedTop: return "escaped_top";
    case TraceOutcome::kEscapedBottom: return "escaped_bottom";
    case TraceOutcome::kWrapLimit: return "wrap_limit";
  }
  return "?";
}

std::string TileHit::ToString() const {
  return "TileHit{t=" + Num(t) + ", p=" + p.ToString() + ", cell=(" + std::to_string(cell_x) + "," +
         std::to_string(cell_y) + "), " + YarnKindName(thread.kind) + "[" + std::to_string(thread.index) +
         "], n=" + n.ToString() + ", tangent=" + tangent.ToString() + ", s=" + Num(s_um) +
         ", phi=" + Num(phi) + ", radial_error=" + Num(radial_error_um) + "}";
}

std::vector<Vec3> YarnBSplineControlPoints(const FabricGeometry& g, int yarn, int first_segment,
                                           int segments) {
  const Yarn& y = g.yarns()[yarn];
  const int n = YarnCrossings(g, y);
  const double spacing = YarnSpacing(g, y);
  const Vec3 T = y.path.period_vector();
  std::vector<Vec3> q(n);
  for (int k = 0; k < n; ++k) q[k] = y.path.Eval((k + 0.5) * spacing) - T * (static_cast<double>(k) / n);
  const std::vector<Vec3> d = CyclicBSplineSolve(q);
  std::vector<Vec3> c;
  for (int k = first_segment - 1; k <= first_segment + segments + 1; ++k) {
    const int km = ((k % n) + n) % n;
    c.push_back(d[km] + T * (static_cast<double>(k) / n));
  }
  return c;
}

StatusOr<TileScene> TileScene::Build(const FabricGeometry& geometry, const TileSceneOptions& options) {
  if (options.max_wraps < 0 || options.max_wraps > 1000000) {
    return InvalidArgument("scene.max_wraps", "must be in [0, 1e6], got " + std::to_string(options.max_wraps));
  }
  TubeOptions tube = options.tube;
  tube.caps = false;
  tube.extend_rings = 0;
  WEFT_RETURN_IF_ERROR(ValidateTubeOptions(tube, "scene.tube"));

  TileScene s;
  s.geometry_ = std::make_shared<const FabricGeometry>(geometry);
  const FabricGeometry& g = *s.geometry_;
  s.kind_ = options.kind;
  s.max_wraps_ = options.max_wraps;
  s.lx_ = g.tile_x_um();
  s.ly_ = g.tile_y_um();
  const double rmax = std::max(g.params().warp.radius_um, g.params().weft.radius_um);
  s.z_top_ = g.z_max_um() + 0.05 * rmax + kMarginUm;
  s.z_bottom_ = g.z_min_um() - 0.05 * rmax - kMarginUm;
  // Above Embree's single-precision hit error on coordinates of size ~tile, and above the radial
  // error of its curve intersector (measured <= 1e-5 r for genuine hits): spawned rays at 1e-4 r
  // still re-hit at grazing exits, at 1e-3 r they did not (see docs/fabric-geometry.md).
  // Triangles: 3e-3 r (the faceted tube is locally concave between facets at grazing exits).
  const double rel = options.kind == TileGeometryKind::kTriangles ? 3e-3 : 1e-3;
  s.spawn_offset_ = std::max(rel * rmax, 4e-6 * std::max({s.lx_, s.ly_, s.z_top_ - s.z_bottom_}));
  if (options.device) {
    s.device_ = options.device;
  } else {
    auto d = EmbreeDevice::Create();
    if (!d.ok()) return d.status();
    s.device_ = *d;
  }
  RTCDevice dev = s.device_->get();
  const int errors_before = s.device_->error_count();
  s.scene_ = EmbreeSceneHandle(rtcNewScene(dev));
  if (!s.scene_) return Status(StatusCode::kInternal, "embree: rtcNewScene failed: " + s.device_->TakeError());
  rtcSetSceneFlags(s.scene_.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(s.scene_.get(), RTC_BUILD_QUALITY_HIGH);

  for (int yi = 0; yi < static_cast<int>(g.yarns().size()); ++yi) {
    const Yarn& y = g.yarns()[yi];
    const double spacing = YarnSpacing(g, y);
    const double L = spacing * YarnCrossings(g, y);
    const double r = y.radius_um;
    YarnInfo info;
    EmbreeGeometryHandle geom;
    if (options.kind == TileGeometryKind::kBSplineCurves) {
      // Segment k spans crossings k..k+1, parameter [(k + 1/2) s, (k + 3/2) s]; cover [-r - m, L + r + m].
      const int k0 = static_cast<int>(std::floor((-r - kMarginUm) / spacing - 0.5));
      const int k1 = static_cast<int>(std::ceil((L + r + kMarginUm) / spacing - 1.5));
      const int segs = k1 - k0 + 1;
      const std::vector<Vec3> c = YarnBSplineControlPoints(g, yi, k0, segs);
      geom = EmbreeGeometryHandle(rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE));
      if (!geom) break;
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT4, 16, c.size()));
      auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_INDEX, 0,
                                                                 RTC_FORMAT_UINT, 4, segs));
      if (!v || !idx) break;
      for (size_t k = 0; k < c.size(); ++k) {
        v[4 * k + 0] = static_cast<float>(c[k].x);
        v[4 * k + 1] = static_cast<float>(c[k].y);
        v[4 * k + 2] = static_cast<float>(c[k].z);
        v[4 * k + 3] = static_cast<float>(r);
      }
      for (int k = 0; k < segs; ++k) idx[k] = static_cast<unsigned>(k);
      info.first_segment = k0;
      info.ds = spacing;
      s.primitives_ += segs;
      s.memory_bytes_ += c.size() * 16 + segs * 4;
    } else {
      const double ds = spacing / tube.points_per_crossing;
      const int E = static_cast<int>(std::ceil((r + kMarginUm) / ds)) + 1;
      info.first_segment = -E;
      info.ds = ds;
      if (options.kind == TileGeometryKind::kTriangles) {
        TubeOptions to = tube;
        to.extend_rings = E;
        const TubeMesh m = TriangulateYarn(g, yi, to);
        geom = EmbreeGeometryHandle(rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE));
        if (!geom) break;
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                              RTC_FORMAT_FLOAT3, 12, m.positions.size()));
        auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT3, 12, m.triangles.size()));
        if (!v || !idx) break;
        for (size_t k = 0; k < m.positions.size(); ++k) {
          v[3 * k + 0] = static_cast<float>(m.positions[k].x);
          v[3 * k + 1] = static_cast<float>(m.positions[k].y);
          v[3 * k + 2] = static_cast<float>(m.positions[k].z);
        }
        for (size_t f = 0; f < m.triangles.size(); ++f)
          for (int e = 0; e < 3; ++e) idx[3 * f + e] = m.triangles[f][e];
        info.triangle_s = m.triangle_s;
        s.primitives_ += m.triangles.size();
        s.memory_bytes_ += m.positions.size() * 12 + m.triangles.size() * 12;
      } else {
        const int N = YarnCrossings(g, y) * tube.points_per_crossing;
        const int npts = N + 2 * E + 1;
        geom = EmbreeGeometryHandle(rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE));
        if (!geom) break;
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                              RTC_FORMAT_FLOAT4, 16, npts));
        auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT, 4, npts - 1));
        auto* flags = static_cast<uint8_t*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_FLAGS, 0,
                                                                    RTC_FORMAT_UCHAR, 1, npts - 1));
        if (!v || !idx || !flags) break;
        for (int k = 0; k < npts; ++k) {
          const Vec3 p = y.path.Eval((k - E) * ds);
          v[4 * k + 0] = static_cast<float>(p.x);
          v[4 * k + 1] = static_cast<float>(p.y);
          v[4 * k + 2] = static_cast<float>(p.z);
          v[4 * k + 3] = static_cast<float>(r);
        }
        for (int k = 0; k + 1 < npts; ++k) {
          idx[k] = static_cast<unsigned>(k);
          // Joints between neighbouring segments are not capped by extra spheres.
          flags[k] = (k > 0 ? RTC_CURVE_FLAG_NEIGHBOR_LEFT : 0) | (k + 2 < npts ? RTC_CURVE_FLAG_NEIGHBOR_RIGHT : 0);
        }
        s.primitives_ += npts - 1;
        s.memory_bytes_ += npts * 17 + (npts - 1) * 4;
      }
    }
    rtcCommitGeometry(geom.get());
    rtcAttachGeometryByID(s.scene_.get(), geom.get(), static_cast<unsigned>(yi));
    s.yarn_info_.push_back(std::move(info));
  }
  if (s.device_->error_count() > errors_before || s.yarn_info_.size() != g.yarns().size()) {
    return Status(StatusCode::kInternal, "embree: building the tile failed: " + s.device_->TakeError());
  }
  rtcCommitScene(s.scene_.get());
  if (s.device_->error_count() > errors_before) {
    return Status(StatusCode::kInternal, "embree: committing the tile failed: " + s.device_->TakeError());
  }
  return s;
}

float TileScene::IntersectRaw(const Vec3& o, const Vec3& d, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(o.x);
  rh.ray.org_y = static_cast<float>(o.y);
  rh.ray.org_z = static_cast<float>(o.z);
  rh.ray.dir_x = static_cast<float>(d.x);
  rh.ray.dir_y = static_cast<float>(d.y);
  rh.ray.dir_z = static_cast<float>(d.z);
  rh.ray.tnear = 0;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_.get(), &ctx, &rh);
  return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? std::numeric_limits<float>::infinity() : rh.ray.tfar;
}

void TileScene::FillHit(const RTCRayHit& rh, const Vec3& p, const Vec3& dir, TileHit* hit) const {
  const int yi = static_cast<int>(rh.hit.geomID);
  const Yarn& y = geometry_->yarns()[yi];
  const YarnInfo& info = yarn_info_[yi];
  hit->yarn = yi;
  hit->thread = {y.kind, y.index};
  // Starting guess for the centre-line parameter from the primitive, then Newton on
  // g(s) = (c(s) - p) . c'(s) = 0, the foot of the perpendicular from p onto the centre line.
  const double spacing = YarnSpacing(*geometry_, y);
  double s;
  switch (kind_) {
    case TileGeometryKind::kBSplineCurves:
      s = (info.first_segment + static_cast<int>(rh.hit.primID) + 0.5 + rh.hit.u) * spacing;
      break;
    case TileGeometryKind::kTriangles:
      s = info.triangle_s[rh.hit.primID] + 0.5 * info.ds;
      break;
    default:
      s = (info.first_segment + static_cast<int>(rh.hit.primID) + rh.hit.u) * info.ds;
  }
  for (int it = 0; it < 12; ++it) {
    Vec3 c, d1, d2;
    y.path.EvalAll(s, &c, &d1, &d2);
    const double gval = Dot(c - p, d1);
    const double gder = Dot(d1, d1) + Dot(c - p, d2);
    if (!(gder > 0)) break;
    const double step = std::clamp(gval / gder, -0.25 * spacing, 0.25 * spacing);
    s -= step;
    if (std::fabs(step) < 1e-10 * spacing) break;
  }
  Vec3 c, d1, d2;
  y.path.EvalAll(s, &c, &d1, &d2);
  const Vec3 t = Normalize(d1);
  Vec3 v = p - c;
  v -= t * Dot(v, t);
  const double dist = Length(v);
  Vec3 ng = Normalize(Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
  hit->n = dist > 1e-9 * y.radius_um ? v / dist : ng;
  if (Dot(ng, hit->n) < 0) ng = -ng;
  hit->ng = ng;
  hit->tangent = t;
  hit->radial_error_um = dist - y.radius_um;
  const double L = y.path.period();
  hit->s_um = s - L * std::floor(s / L);
  if (hit->s_um >= L) hit->s_um = 0;
  // Reference "up" normal of the planar path: +z made perpendicular to the tangent.
  const Vec3 up = Normalize(Vec3(0, 0, 1) - t * t.z);
  const Vec3 b = Cross(t, up);
  hit->phi = std::atan2(Dot(hit->n, b), Dot(hit->n, up));
  (void)dir;
}

TraceResult TileScene::Trace(const Vec3& origin, const Vec3& dir_in, double tnear) const {
  TraceResult res;
  const Vec3 d = Normalize(dir_in);
  Vec3 o = origin;
  double t_acc = 0;
  // Outside the slab: advance to it, or escape at once.
  if (o.z > z_top_) {
    if (!(d.z < 0)) return {TraceOutcome::kEscapedTop, {}, 0};
    t_acc = (z_top_ - o.z) / d.z;
    o = o + d * t_acc;
    o.z = z_top_;
  } else if (o.z < z_bottom_) {
    if (!(d.z > 0)) return {TraceOutcome::kEscapedBottom, {}, 0};
    t_acc = (z_bottom_ - o.z) / d.z;
    o = o + d * t_acc;
    o.z = z_bottom_;
  }
  double tnear_rem = std::max(0.0, tnear - t_acc);
  long long cx = static_cast<long long>(std::floor(o.x / lx_));
  long long cy = static_cast<long long>(std::floor(o.y / ly_));
  Vec3 p(o.x - cx * lx_, o.y - cy * ly_, o.z);
  p.x = std::clamp(p.x, 0.0, lx_);
  p.y = std::clamp(p.y, 0.0, ly_);
  const double inf = std::numeric_limits<double>::infinity();
  int phantom_retries = 0;
  for (int wraps = 0;; ++wraps) {
    const double tx = d.x > 0 ? (lx_ - p.x) / d.x : (d.x < 0 ? -p.x / d.x : inf);
    const double ty = d.y > 0 ? (ly_ - p.y) / d.y : (d.y < 0 ? -p.y / d.y : inf);
    const double tz = d.z > 0 ? (z_top_ - p.z) / d.z : (d.z < 0 ? (z_bottom_ - p.z) / d.z : inf);
    const double texit = std::min(tx, ty);
    const double tend = std::min(texit, tz);
    if (tnear_rem < tend) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRayHit rh;
      rh.ray.org_x = static_cast<float>(p.x);
      rh.ray.org_y = static_cast<float>(p.y);
      rh.ray.org_z = static_cast<float>(p.z);
      rh.ray.dir_x = static_cast<float>(d.x);
      rh.ray.dir_y = static_cast<float>(d.y);
      rh.ray.dir_z = static_cast<float>(d.z);
      rh.ray.tnear = static_cast<float>(tnear_rem);
      rh.ray.tfar = std::isinf(tend) ? std::numeric_limits<float>::infinity() : static_cast<float>(tend);
      rh.ray.time = 0;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.id = 0;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene_.get(), &ctx, &rh);
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        TileHit& h = res.hit;
        const Vec3 q_column = p + d * static_cast<double>(rh.ray.tfar);  // in the column [0, L]
        FillHit(rh, q_column, d, &h);
        Vec3 q = q_column;
        long long hx = cx, hy = cy;
        if (q.x >= lx_) q.x -= lx_, ++hx;
        if (q.x < 0) q.x += lx_, --hx;
        if (q.y >= ly_) q.y -= ly_, ++hy;
        if (q.y < 0) q.y += ly_, --hy;
        // Embree's round B-spline intersector very rarely reports a hit off the tube (a phantom:
        // ~2 in 1e6 cosine-weighted rays, tens of um away, depending on the ray origin). The exact distance
        // to the centre line exposes it; skip past it and query the same segment again.
        const double r = geometry_->yarns()[h.yarn].radius_um;
        if (kind_ == TileGeometryKind::kBSplineCurves &&
            std::fabs(h.radial_error_um) > kPhantomTolerance * r && phantom_retries < 8) {
          phantom_hits_.fetch_add(1, std::memory_order_relaxed);
          ++phantom_retries;
          tnear_rem = static_cast<double>(rh.ray.tfar) + 1e-4 * r;
          --wraps;  // same segment again
          continue;
        }
        res.outcome = TraceOutcome::kHit;
        res.wraps = wraps;
        h.t = t_acc + rh.ray.tfar;
        h.p = q;
        h.cell_x = static_cast<int>(hx);
        h.cell_y = static_cast<int>(hy);
        h.p_world = origin + d * h.t;
        return res;
      }
    }
    if (tz <= texit) {
      res.outcome = d.z > 0 ? TraceOutcome::kEscapedTop : TraceOutcome::kEscapedBottom;
      res.wraps = wraps;
      return res;
    }
    if (wraps >= max_wraps_) {
      res.outcome = TraceOutcome::kWrapLimit;
      res.wraps = wraps;
      return res;
    }
    // Re-enter through the opposite face (both at a corner).
    t_acc += texit;
    tnear_rem = std::max(0.0, tnear_rem - texit);
    p = p + d * texit;
    if (tx <= ty) {
      if (d.x > 0) p.x = 0, ++cx; else p.x = lx_, --cx;
    } else {
      p.x = std::clamp(p.x, 0.0, lx_);
    }
    if (ty <= tx) {
      if (d.y > 0) p.y = 0, ++cy; else p.y = ly_, --cy;
    } else {
      p.y = std::clamp(p.y, 0.0, ly_);
    }
  }
}

}  // namespace weft
