// Export of tube meshes for renderers: Wavefront OBJ (positions, normals, one object per yarn) and
// ASCII PLY (positions, normals and the per-vertex thread tangent as tx ty tz; faces with the yarn
// index). Lengths in um, fabric frame (z up, x along the warp). Thread safety: pure functions.
#pragma once

#include <ostream>
#include <string>

#include "core/base/status.h"
#include "core/weave/fabric.h"
#include "core/weave/tube.h"

namespace weft {

// `g` names the yarns ("warp_3", "weft_0") in the OBJ object lines.
void WriteObj(const TubeMesh& mesh, const FabricGeometry& g, std::ostream& out);
void WritePly(const TubeMesh& mesh, std::ostream& out);
// File variants: errors are DATA_LOSS naming the path if the file cannot be written.
Status WriteObjFile(const TubeMesh& mesh, const FabricGeometry& g, const std::string& path);
Status WritePlyFile(const TubeMesh& mesh, const std::string& path);

}  // namespace weft
