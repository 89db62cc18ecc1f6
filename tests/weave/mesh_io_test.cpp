// OBJ and PLY export: counts, indices and values survive a parse of the text.
#include "core/weave/mesh_io.h"

#include <gtest/gtest.h>

#include <sstream>

namespace weft {
namespace {

TEST(MeshIo, ObjHasEveryVertexNormalAndFace) {
  const FabricGeometry g = *FabricGeometry::Build({});
  TubeOptions o;
  o.points_per_crossing = 4;
  o.ring_segments = 8;
  o.caps = true;
  const TubeMesh m = TriangulateFabric(g, o);
  std::ostringstream os;
  WriteObj(m, g, os);
  std::istringstream is(os.str());
  std::string line;
  size_t v = 0, vn = 0, f = 0, objects = 0;
  std::vector<Vec3> pos;
  while (std::getline(is, line)) {
    if (line.rfind("v ", 0) == 0) {
      Vec3 p;
      std::istringstream(line.substr(2)) >> p.x >> p.y >> p.z;
      pos.push_back(p);
      ++v;
    } else if (line.rfind("vn ", 0) == 0) {
      ++vn;
    } else if (line.rfind("f ", 0) == 0) {
      unsigned a, b, c, a2, b2, c2;
      char s;
      std::istringstream ls(line.substr(2));
      ls >> a >> s >> s >> a2 >> b >> s >> s >> b2 >> c >> s >> s >> c2;
      ASSERT_EQ(a, m.triangles[f][0] + 1);
      ASSERT_EQ(c2, m.triangles[f][2] + 1);
      ++f;
    } else if (line.rfind("o ", 0) == 0) {
      ++objects;
    }
  }
  EXPECT_EQ(v, m.positions.size());
  EXPECT_EQ(vn, m.normals.size());
  EXPECT_EQ(f, m.triangles.size());
  EXPECT_EQ(objects, g.yarns().size());
  for (size_t i = 0; i < pos.size(); ++i) ASSERT_LT(Length(pos[i] - m.positions[i]), 1e-5);
  EXPECT_NE(os.str().find("o warp_1"), std::string::npos);
  EXPECT_NE(os.str().find("o weft_0"), std::string::npos);
}

TEST(MeshIo, PlyHeaderAndBody) {
  const FabricGeometry g = *FabricGeometry::Build({});
  TubeOptions o;
  o.points_per_crossing = 4;
  o.ring_segments = 8;
  const TubeMesh m = TriangulateFabric(g, o);
  std::ostringstream os;
  WritePly(m, os);
  std::istringstream is(os.str());
  std::string line;
  size_t nv = 0, nf = 0;
  while (std::getline(is, line) && line != "end_header") {
    std::istringstream ls(line);
    std::string a, b;
    ls >> a >> b;
    if (a == "element" && b == "vertex") ls >> nv;
    if (a == "element" && b == "face") ls >> nf;
  }
  EXPECT_EQ(nv, m.positions.size());
  EXPECT_EQ(nf, m.triangles.size());
  for (size_t i = 0; i < nv; ++i) {
    Vec3 p, n, t;
    is >> p.x >> p.y >> p.z >> n.x >> n.y >> n.z >> t.x >> t.y >> t.z;
    ASSERT_LT(Length(p - m.positions[i]), 1e-5);
    ASSERT_LT(Length(n - m.normals[i]), 1e-6);
    ASSERT_LT(Length(t - m.tangents[i]), 1e-6);
  }
  for (size_t f = 0; f < nf; ++f) {
    unsigned k, a, b, c, yarn;
    is >> k >> a >> b >> c >> yarn;
    ASSERT_EQ(k, 3u);
    ASSERT_EQ(a, m.triangles[f][0]);
    ASSERT_EQ(c, m.triangles[f][2]);
    ASSERT_EQ(yarn, m.triangle_yarn[f]);
  }
  EXPECT_TRUE(is.good());
}

TEST(MeshIo, UnwritablePathIsDataLoss) {
  const FabricGeometry g = *FabricGeometry::Build({});
  const TubeMesh m = TriangulateFabric(g, {});
  const Status s = WritePlyFile(m, "/nonexistent-dir/x.ply");
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("/nonexistent-dir/x.ply"), std::string::npos);
}

}  // namespace
}  // namespace weft
