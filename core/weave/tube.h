// Tubes: yarn centre lines triangulated into closed round tubes, for export (OBJ/PLY) and tracing.
//
// Each yarn is sampled at `points_per_crossing` points per crossing; at each sample a ring of
// `ring_segments` vertices lies in the plane normal to the path, r * (cos a * n + sin a * b) from
// the centre, where (t, n, b = t x n) is a rotation-minimising (parallel-transport, no twist) frame
// built by the double-reflection method (Wang, Juettler, Zheng & Liu 2008, ACM TOG 27(1) art. 2),
// started with n = the component of +z normal to t, and closed over the period: any angle the
// transported frame gains over one period (holonomy) is spread evenly along it, so the last ring is
// the first one translated by the period vector. Triangles are wound counter-clockwise seen from
// outside, so their right-hand normals point out of the yarn; vertex normals are the outward ring
// directions (unit) and vertex tangents the path tangent (unit, direction of increasing parameter).
//
// Periodic meshes: without caps a tube over one period is open at its two end rings; the last ring
// is the first one translated by the period vector (`periodic_twin` maps it there), so the tile's
// meshes glue into one watertight surface when tiled. With caps each tube is closed by two flat
// fans and is watertight on its own.
//
// Thread safety: plain values; the functions are pure.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/weave/fabric.h"

namespace weft {

struct TubeOptions {
  int points_per_crossing = 16;  // samples along the path per crossing, >= 2
  int ring_segments = 16;        // vertices around each ring, >= 3 (multiples of 4 keep the
                                 // projected width exactly 2r at normal incidence)
  bool caps = false;             // close each tube's two ends with flat fans
  // Extra rings beyond each end of the period (for tracing: the tube then covers the whole tile
  // column even where its tilted end rings would leave a gap). 0 for export.
  int extend_rings = 0;
  std::string ToString() const;
};
Status ValidateTubeOptions(const TubeOptions& o, const std::string& field = "tube");

struct TubeMesh {
  std::vector<Vec3> positions;  // um, fabric frame
  std::vector<Vec3> normals;    // unit, outward (cap centres: +-tangent)
  std::vector<Vec3> tangents;   // unit, along the path
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<uint32_t> triangle_yarn;  // index into FabricGeometry::yarns() per triangle
  // Per vertex: the vertex it coincides with after removing the tile periodicity (itself for most;
  // the last ring of an uncapped one-period tube maps to the first ring). Empty if extend_rings > 0.
  std::vector<uint32_t> periodic_twin;
  // Per triangle: the path parameter (um) of the ring it starts at and the ring's index, so a hit
  // can be mapped back to the centre line.
  std::vector<float> triangle_s;
  std::string ToString() const;
};

// Rotation-minimising frames (t, n) along sampled points of a periodic path: tangents are given;
// returns the normals. REQUIRES: tangents unit, the first equals the last (periodic).
std::vector<Vec3> ParallelTransportNormals(const std::vector<Vec3>& points,
                                           const std::vector<Vec3>& tangents, const Vec3& n0,
                                           bool close_periodically);

TubeMesh TriangulateYarn(const FabricGeometry& g, int yarn_index, const TubeOptions& o);
TubeMesh TriangulateFabric(const FabricGeometry& g, const TubeOptions& o);
// Appends b to a (indices shifted).
void AppendMesh(TubeMesh* a, const TubeMesh& b);

}  // namespace weft
