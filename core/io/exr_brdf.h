// A TabulatedBrdf as a self-describing OpenEXR file (docs/format.md has the full layout).
//
// One scanline image, width = n_theta_out * n_phi_out, height = n_theta_in * n_phi_in:
//   pixel (x, y) with y = ti * n_phi_in + pi, x = to * n_phi_out + po holds bin (ti, pi, to, po).
// Two FLOAT (32-bit) channels per band: "f.<wl>nm" (the BRDF, value units) and "err.<wl>nm" (its
// standard error), <wl> the band centre in nm with '.' written as '_' ("f.552_5nm"). ZIP
// compression (lossless). String attributes "weft.*" carry the grid edges (radians), bands,
// convention, units, job spec, model version, photon counts and error estimates; numbers in them are
// decimal with 17 significant digits, so doubles survive exactly. The table holds float values, so a
// write then read gives back the same bits for values, errors, edges, bands and metadata.
//
// Errors: no exceptions leave these functions (OpenEXR's are caught). A missing file is NOT_FOUND,
// a file that is not OpenEXR or not ours is INVALID_ARGUMENT, a Weft file with a missing or bad
// attribute or channel, or truncated pixels, is DATA_LOSS; messages name the path and the item.
// Thread safety: independent calls on different paths may run concurrently.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/brdf/tabulated_brdf.h"

namespace weft {

inline constexpr char kBrdfExrFormat[] = "weft-brdf";
inline constexpr int kBrdfExrFormatVersion = 1;

// Writes `brdf` (validated first) to `path`, through a temporary file renamed into place so a
// reader never sees a partial file.
Status WriteBrdfExr(const TabulatedBrdf& brdf, const std::string& path);

// Reads a file written by WriteBrdfExr (any later writer of format version 1).
StatusOr<TabulatedBrdf> ReadBrdfExr(const std::string& path);

// The same from the bytes of such a file held in memory (e.g. downloaded from weftd);
// `label` names the source in error messages. Same error codes as ReadBrdfExr (no NOT_FOUND).
StatusOr<TabulatedBrdf> ReadBrdfExrFromMemory(const std::string& bytes, const std::string& label);

// Channel name of one band: "f.550nm" (values) or "err.550nm" (standard errors).
std::string BrdfChannelName(double wavelength_nm, bool error);

}  // namespace weft
