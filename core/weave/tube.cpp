#include "core/weave/tube.h"

#include <cmath>

#include "core/base/math.h"

namespace weft {
namespace {

// Rotates v (perpendicular to the unit axis a) by angle about a.
Vec3 RotateAbout(const Vec3& v, const Vec3& a, double angle) {
  return v * std::cos(angle) + Cross(a, v) * std::sin(angle);
}

Vec3 OrthoUnit(const Vec3& v, const Vec3& t, const Vec3& fallback) {
  const Vec3 o = v - t * Dot(v, t);
  const double l = Length(o);
  return l > 1e-12 ? o / l : fallback;
}

}  // namespace

std::string TubeOptions::ToString() const {
  return "{points_per_crossing=" + std::to_string(points_per_crossing) + ", ring_segments=" +
         std::to_string(ring_segments) + ", caps=" + (caps ? "true" : "false") +
         ", extend_rings=" + std::to_string(extend_rings) + "}";
}

std::string TubeMesh::ToString() const {
  return "TubeMesh{" + std::to_string(positions.size()) + " vertices, " +
         std::to_string(triangles.size()) + " triangles}";
}

Status ValidateTubeOptions(const TubeOptions& o, const std::string& field) {
  if (o.points_per_crossing < 2 || o.points_per_crossing > 1024) {
    return InvalidArgument(field + ".points_per_crossing",
                           "must be in [2, 1024], got " + std::to_string(o.points_per_crossing));
  }
  if (o.ring_segments < 3 || o.ring_segments > 1024) {
    return InvalidArgument(field + ".ring_segments",
                           "must be in [3, 1024], got " + std::to_string(o.ring_segments));
  }
  if (o.extend_rings < 0 || o.extend_rings > 4096) {
    return InvalidArgument(field + ".extend_rings", "must be in [0, 4096], got " + std::to_string(o.extend_rings));
  }
  if (o.caps && o.extend_rings > 0) {
    return InvalidArgument(field + ".caps", "caps close one period; they cannot be combined with extend_rings");
  }
  return Status::Ok();
}

std::vector<Vec3> ParallelTransportNormals(const std::vector<Vec3>& x, const std::vector<Vec3>& t,
                                           const Vec3& n0, bool close_periodically) {
  const size_t n = x.size();
  std::vector<Vec3> r(n);
  if (n == 0) return r;
  const Vec3 fallback0 = Frame::FromNormal(t[0]).s;
  r[0] = OrthoUnit(n0, t[0], fallback0);
  for (size_t i = 0; i + 1 < n; ++i) {
    // Double reflection: reflect (r, t) in the bisector plane of the chord, then in the plane that
    // maps the reflected tangent onto the next tangent. Zero chords or tangent steps skip a step.
    Vec3 rl = r[i], tl = t[i];
    const Vec3 v1 = x[i + 1] - x[i];
    const double c1 = Dot(v1, v1);
    if (c1 > 0) {
      rl = r[i] - v1 * (2 / c1 * Dot(v1, r[i]));
      tl = t[i] - v1 * (2 / c1 * Dot(v1, t[i]));
    }
    const Vec3 v2 = t[i + 1] - tl;
    const double c2 = Dot(v2, v2);
    Vec3 next = c2 > 0 ? rl - v2 * (2 / c2 * Dot(v2, rl)) : rl;
    r[i + 1] = OrthoUnit(next, t[i + 1], r[i]);
  }
  if (close_periodically && n > 1) {
    // Holonomy: the angle that takes the transported last normal back onto the first one, spread
    // evenly so the frame closes. The last tangent equals the first.
    const double phi = std::atan2(Dot(Cross(r[n - 1], r[0]), t[0]), Dot(r[n - 1], r[0]));
    for (size_t i = 1; i < n; ++i) {
      r[i] = OrthoUnit(RotateAbout(r[i], t[i], phi * static_cast<double>(i) / (n - 1)), t[i], r[i]);
    }
    r[n - 1] = r[0];
  }
  return r;
}

TubeMesh TriangulateYarn(const FabricGeometry& g, int yarn_index, const TubeOptions& o) {
  const Yarn& y = g.yarns()[yarn_index];
  const bool warp = y.kind == YarnKind::kWarp;
  const int crossings = warp ? g.weave().picks() : g.weave().ends();
  const double spacing = warp ? g.pick_spacing_um() : g.end_spacing_um();
  const int N = crossings * o.points_per_crossing;
  const double ds = spacing / o.points_per_crossing;
  const int M = o.ring_segments, E = o.extend_rings;
  const Vec3 T = y.path.period_vector();

  // One period of samples, k = 0..N (N repeats 0 shifted by T).
  std::vector<Vec3> c(N + 1), t(N + 1);
  for (int k = 0; k <= N; ++k) {
    c[k] = y.path.Eval(k * ds);
    const Vec3 d = y.path.Derivative(k * ds);
    const double l = Length(d);
    t[k] = l > 0 ? d / l : (k > 0 ? t[k - 1] : Vec3(warp ? 1 : 0, warp ? 0 : 1, 0));
  }
  c[N] = c[0] + T;
  t[N] = t[0];
  const std::vector<Vec3> nrm = ParallelTransportNormals(c, t, {0, 0, 1}, /*close_periodically=*/true);

  TubeMesh m;
  const int rings = N + 1 + 2 * E;
  m.positions.reserve(rings * M + 2);
  for (int ring = 0; ring < rings; ++ring) {
    const int k = ring - E;  // sample index, may lie outside [0, N]
    const int base = ((k % N) + N) % N;
    const int shift = (k - base) / N;  // periods to translate by
    const int kk = (k == N) ? N : base;
    const Vec3 centre = (k == N) ? c[N] : c[base] + T * shift;
    const Vec3 tk = t[kk], nk = nrm[kk], bk = Cross(tk, nk);
    for (int j = 0; j < M; ++j) {
      const double a = kTwoPi * j / M;
      const Vec3 out = nk * std::cos(a) + bk * std::sin(a);
      m.positions.push_back(centre + out * y.radius_um);
      m.normals.push_back(out);
      m.tangents.push_back(tk);
    }
  }
  if (E == 0) {
    // Exact periodic copy: the last ring is the first translated by T.
    for (int j = 0; j < M; ++j) {
      m.positions[N * M + j] = m.positions[j] + T;
      m.normals[N * M + j] = m.normals[j];
    }
  }
  auto vid = [M](int ring, int j) { return static_cast<uint32_t>(ring * M + ((j % M) + M) % M); };
  for (int ring = 0; ring + 1 < rings; ++ring) {
    for (int j = 0; j < M; ++j) {
      const uint32_t a = vid(ring, j), b = vid(ring, j + 1), cc = vid(ring + 1, j), d = vid(ring + 1, j + 1);
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, cc});
      const float s = static_cast<float>((ring - E) * ds);
      m.triangle_s.push_back(s);
      m.triangle_s.push_back(s);
    }
  }
  if (o.caps) {
    const uint32_t c0 = static_cast<uint32_t>(m.positions.size());
    m.positions.push_back(c[0]);
    m.normals.push_back(-t[0]);
    m.tangents.push_back(t[0]);
    const uint32_t c1 = c0 + 1;
    m.positions.push_back(c[N]);
    m.normals.push_back(t[N]);
    m.tangents.push_back(t[N]);
    for (int j = 0; j < M; ++j) {
      m.triangles.push_back({c0, vid(0, j + 1), vid(0, j)});
      m.triangle_s.push_back(0.0f);
      m.triangles.push_back({c1, vid(N, j), vid(N, j + 1)});
      m.triangle_s.push_back(static_cast<float>((N - 1) * ds));
    }
  }
  m.triangle_yarn.assign(m.triangles.size(), static_cast<uint32_t>(yarn_index));
  if (E == 0) {
    m.periodic_twin.resize(m.positions.size());
    for (uint32_t v = 0; v < m.positions.size(); ++v) m.periodic_twin[v] = v;
    for (int j = 0; j < M; ++j) m.periodic_twin[N * M + j] = j;
  }
  return m;
}

void AppendMesh(TubeMesh* a, const TubeMesh& b) {
  const uint32_t off = static_cast<uint32_t>(a->positions.size());
  a->positions.insert(a->positions.end(), b.positions.begin(), b.positions.end());
  a->normals.insert(a->normals.end(), b.normals.begin(), b.normals.end());
  a->tangents.insert(a->tangents.end(), b.tangents.begin(), b.tangents.end());
  for (const auto& tri : b.triangles) a->triangles.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
  a->triangle_yarn.insert(a->triangle_yarn.end(), b.triangle_yarn.begin(), b.triangle_yarn.end());
  a->triangle_s.insert(a->triangle_s.end(), b.triangle_s.begin(), b.triangle_s.end());
  if (!b.periodic_twin.empty()) {
    for (uint32_t v : b.periodic_twin) a->periodic_twin.push_back(v + off);
  }
}

TubeMesh TriangulateFabric(const FabricGeometry& g, const TubeOptions& o) {
  TubeMesh all;
  for (int i = 0; i < static_cast<int>(g.yarns().size()); ++i) AppendMesh(&all, TriangulateYarn(g, i, o));
  return all;
}

}  // namespace weft
