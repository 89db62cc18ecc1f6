// weft.v1.Spectrum / SpectralGrid <-> core Spectrum / SpectralGrid.
// `field` is the JSON path of the message, used in errors ("medium.particles[0].n.values: ...").
// Thread safety: pure functions.
#pragma once

#include <string>

#include "core/base/status.h"
#include "core/spectral/spectrum.h"
#include "weft/v1/spectral.pb.h"

namespace weft::convert {

// A Spectrum message: either one value and no wavelengths (a constant), or equal-length
// wavelengths_nm and values (a spline). Empty values is an error.
StatusOr<Spectrum> SpectrumFromProto(const weft::v1::Spectrum& msg, const std::string& field);

// No wavelengths: the default 33-band grid.
StatusOr<SpectralGrid> SpectralGridFromProto(const weft::v1::SpectralGrid& msg, const std::string& field);

}  // namespace weft::convert
