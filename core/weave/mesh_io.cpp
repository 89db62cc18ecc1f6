#include "core/weave/mesh_io.h"

#include <cstdio>
#include <fstream>

namespace weft {
namespace {

std::string F(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

void WriteObj(const TubeMesh& mesh, const FabricGeometry& g, std::ostream& out) {
  out << "# weft fabric geometry: " << mesh.positions.size() << " vertices, " << mesh.triangles.size()
      << " triangles; um, z up, x along the warp\n";
  for (const Vec3& p : mesh.positions) out << "v " << F(p.x) << ' ' << F(p.y) << ' ' << F(p.z) << '\n';
  for (const Vec3& n : mesh.normals) out << "vn " << F(n.x) << ' ' << F(n.y) << ' ' << F(n.z) << '\n';
  uint32_t current = UINT32_MAX;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const uint32_t yarn = f < mesh.triangle_yarn.size() ? mesh.triangle_yarn[f] : 0;
    if (yarn != current && yarn < g.yarns().size()) {
      const Yarn& y = g.yarns()[yarn];
      out << "o " << YarnKindName(y.kind) << '_' << y.index << '\n';
      current = yarn;
    }
    out << 'f';
    for (uint32_t v : mesh.triangles[f]) out << ' ' << v + 1 << "//" << v + 1;
    out << '\n';
  }
}

void WritePly(const TubeMesh& mesh, std::ostream& out) {
  out << "ply\nformat ascii 1.0\ncomment weft fabric geometry; um, z up, x along the warp\n"
      << "element vertex " << mesh.positions.size() << '\n'
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float nx\nproperty float ny\nproperty float nz\n"
      << "property float tx\nproperty float ty\nproperty float tz\n"
      << "element face " << mesh.triangles.size() << '\n'
      << "property list uchar uint vertex_indices\nproperty uint yarn\nend_header\n";
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3 &p = mesh.positions[v], &n = mesh.normals[v], &t = mesh.tangents[v];
    out << F(p.x) << ' ' << F(p.y) << ' ' << F(p.z) << ' ' << F(n.x) << ' ' << F(n.y) << ' ' << F(n.z)
        << ' ' << F(t.x) << ' ' << F(t.y) << ' ' << F(t.z) << '\n';
  }
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& tri = mesh.triangles[f];
    out << "3 " << tri[0] << ' ' << tri[1] << ' ' << tri[2] << ' '
        << (f < mesh.triangle_yarn.size() ? mesh.triangle_yarn[f] : 0) << '\n';
  }
}

Status WriteObjFile(const TubeMesh& mesh, const FabricGeometry& g, const std::string& path) {
  std::ofstream out(path);
  if (!out) return DataLoss(path + ": cannot open for writing");
  WriteObj(mesh, g, out);
  out.flush();
  if (!out) return DataLoss(path + ": write failed");
  return Status::Ok();
}

Status WritePlyFile(const TubeMesh& mesh, const std::string& path) {
  std::ofstream out(path);
  if (!out) return DataLoss(path + ": cannot open for writing");
  WritePly(mesh, out);
  out.flush();
  if (!out) return DataLoss(path + ": write failed");
  return Status::Ok();
}

}  // namespace weft
