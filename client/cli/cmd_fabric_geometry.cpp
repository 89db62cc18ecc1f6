// `weft fabric geometry SPEC.json [--obj OUT.obj] [--ply OUT.ply] [--caps] [--json]`: builds the
// fabric tile's geometry (issue 4, "Geometry") from a weft.v1.FabricGeometry JSON spec, prints what
// was derived (tile, crimps, clearance, open-area fraction) and exports the yarn tubes.
// Units: um; frame: z up (the face), x along the warp (docs/fabric-geometry.md).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "client/cli/command.h"
#include "core/io/json_text.h"
#include "core/weave/mesh_io.h"
#include "core/weave/tube.h"
#include "proto/convert/fabric_convert.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "fabric geometry";

void PrintJson(const FabricGeometry& g, const TubeMesh& m) {
  namespace jt = json_text;
  std::ostringstream j;
  j << "{\"picks\":" << g.weave().picks() << ",\"ends\":" << g.weave().ends()
    << ",\"weave\":" << jt::Quote(g.weave().ToString()) << ",\"tile_x_um\":" << jt::Number(g.tile_x_um())
    << ",\"tile_y_um\":" << jt::Number(g.tile_y_um()) << ",\"end_spacing_um\":" << jt::Number(g.end_spacing_um())
    << ",\"pick_spacing_um\":" << jt::Number(g.pick_spacing_um())
    << ",\"warp_crimp_um\":" << jt::Number(g.warp_crimp_um()) << ",\"weft_crimp_um\":" << jt::Number(g.weft_crimp_um())
    << ",\"min_centerline_distance_um\":" << jt::Number(g.clearance().distance_um)
    << ",\"max_curvature_times_radius\":" << jt::Number(g.max_curvature_times_radius())
    << ",\"open_area_fraction\":" << jt::Number(g.OpenAreaFraction()) << ",\"z_min_um\":" << jt::Number(g.z_min_um())
    << ",\"z_max_um\":" << jt::Number(g.z_max_um()) << ",\"vertices\":" << m.positions.size()
    << ",\"triangles\":" << m.triangles.size() << ",\"warnings\":" << jt::StringArray(g.warnings()) << "}";
  std::cout << j.str() << "\n";
}

void PrintTable(const FabricGeometry& g, const TubeMesh& m) {
  std::printf("weave %d picks x %d ends (rows = picks, 1 = warp on top):\n", g.weave().picks(), g.weave().ends());
  std::istringstream rows(g.weave().ToString());
  for (std::string line; std::getline(rows, line);) std::printf("  %s\n", line.c_str());
  std::printf("tile %.6g x %.6g um (x along the warp); end spacing %.6g um, pick spacing %.6g um\n", g.tile_x_um(),
              g.tile_y_um(), g.end_spacing_um(), g.pick_spacing_um());
  std::printf("crimp warp %.6g um%s, weft %.6g um%s\n", g.warp_crimp_um(),
              g.params().warp.crimp_height_um ? "" : " (derived)", g.weft_crimp_um(),
              g.params().weft.crimp_height_um ? "" : " (derived)");
  std::printf("closest warp-weft centre lines %.6g um (r_warp + r_weft = %.6g um); max curvature x radius %.4g\n",
              g.clearance().distance_um, g.params().warp.radius_um + g.params().weft.radius_um,
              g.max_curvature_times_radius());
  std::printf("open-area fraction %.6g; yarns span z in [%.6g, %.6g] um\n", g.OpenAreaFraction(), g.z_min_um(),
              g.z_max_um());
  std::printf("tubes: %zu vertices, %zu triangles\n", m.positions.size(), m.triangles.size());
  for (const std::string& w : g.warnings()) std::printf("warning: %s\n", w.c_str());
}

int RunFabricGeometryCommand(const Args& args) {
  if (args.positional.size() != 1) {
    return BadInput(kName, args.positional.empty() ? "needs a SPEC.json (see `weft fabric geometry --help`)"
                                                   : "takes one SPEC.json, got " +
                                                         std::to_string(args.positional.size()) + " arguments");
  }
  const std::string path = args.positional[0];
  std::ifstream in(path, std::ios::binary);
  if (!in) return BadInput(kName, path + ": cannot read the file");
  std::stringstream buf;
  buf << in.rdbuf();
  auto msg = convert::ParseFabricGeometryJson(buf.str());
  if (!msg.ok()) return BadInput(kName, msg.status().message());
  auto spec = convert::FabricGeometryFromProto(*msg);
  if (!spec.ok()) return BadInput(kName, spec.status().message());
  if (args.Has("caps")) spec->tube.caps = true;
  auto g = convert::BuildFabricGeometry(*spec);
  if (!g.ok()) return BadInput(kName, g.status().message());
  const TubeMesh mesh = TriangulateFabric(*g, spec->tube);
  if (args.Has("obj")) {
    const Status s = WriteObjFile(mesh, *g, args.Get("obj"));
    if (!s.ok()) {
      std::cerr << "weft " << kName << ": --obj: " << s.message() << "\n";
      return kExitIo;
    }
  }
  if (args.Has("ply")) {
    const Status s = WritePlyFile(mesh, args.Get("ply"));
    if (!s.ok()) {
      std::cerr << "weft " << kName << ": --ply: " << s.message() << "\n";
      return kExitIo;
    }
  }
  if (args.Has("json")) {
    PrintJson(*g, mesh);
  } else {
    PrintTable(*g, mesh);
  }
  return kExitOk;
}

Command MakeFabricGeometryCommand() {
  Command c;
  c.name = kName;
  c.summary = "build a fabric tile's yarn geometry from a weave spec; export tubes as OBJ/PLY";
  c.usage = "weft fabric geometry SPEC.json [--obj OUT.obj] [--ply OUT.ply] [--caps] [--json]";
  c.flags = {
      {"obj", true, "write the yarn tubes as Wavefront OBJ (um, z up, x along the warp)", ""},
      {"ply", true, "write the yarn tubes as ASCII PLY with normals, tangents and yarn ids", ""},
      {"caps", false, "close each tube with flat end caps (default: open, tiles seamlessly)", ""},
      {"json", false, "print one JSON object instead of a table", ""},
  };
  c.run = RunFabricGeometryCommand;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeFabricGeometryCommand);

}  // namespace weft::cli
