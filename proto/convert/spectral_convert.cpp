#include "proto/convert/spectral_convert.h"

#include <vector>

namespace weft::convert {

StatusOr<Spectrum> SpectrumFromProto(const weft::v1::Spectrum& msg, const std::string& field) {
  std::vector<double> wl(msg.wavelengths_nm().begin(), msg.wavelengths_nm().end());
  std::vector<double> v(msg.values().begin(), msg.values().end());
  if (v.empty()) return InvalidArgument(field + ".values", "must have at least one value");
  if (wl.empty()) {
    if (v.size() != 1) {
      return InvalidArgument(field + ".wavelengths_nm",
                             "is required when there is more than one value (got " +
                                 std::to_string(v.size()) + " values)");
    }
    return Spectrum::FromSamples({550.0}, std::move(v), field);  // one sample: constant
  }
  return Spectrum::FromSamples(std::move(wl), std::move(v), field);
}

StatusOr<SpectralGrid> SpectralGridFromProto(const weft::v1::SpectralGrid& msg, const std::string& field) {
  if (msg.wavelengths_nm().empty()) return SpectralGrid();
  return SpectralGrid::FromWavelengths({msg.wavelengths_nm().begin(), msg.wavelengths_nm().end()},
                                       field + ".wavelengths_nm");
}

}  // namespace weft::convert
