// CIE colorimetric data: the CIE 1931 2-degree standard observer and the standard illuminants the
// colour pipeline supports (CIE D65 and the equal-energy illuminant E).
//
// Sources (transcribed, one table row per wavelength, in cie_data.cpp):
//  - Colour-matching functions xbar, ybar, zbar of the CIE 1931 standard colorimetric observer,
//    360-830 nm at 1 nm, 7 significant figures: CIE 015:2018 "Colorimetry", 4th ed., and the CIE
//    dataset "CIE_xyz_1931_2deg" (doi:10.25039/CIE.DS.xvudnb9b); the same digits are the CVRL
//    table "ciexyz31_1" (cvrl.ioo.ucl.ac.uk). The published 1 nm check sums are
//    sum xbar = 106.865469..., sum ybar = 106.856917..., sum zbar = 106.892251... (tested).
//  - CIE standard illuminant D65, relative spectral power distribution, 300-830 nm at 5 nm,
//    normalised to 100 at 560 nm: CIE 015:2004 Table T.1 (= CIE 15.2-1986 Table 1.1 part 2;
//    ISO 11664-2:2007 / CIE S 014-2). The 5 nm values between the 10 nm ones are, by the
//    standard's own construction, linear interpolations (CIE 015:2004 Table T.1 note 5), so D65 is
//    read between table rows by linear interpolation; this reproduces the CIE's 1 nm D65 table.
//  - Illuminant E: equal energy, S(lambda) = 1 at every wavelength (CIE 015:2018 section 4).
//
// Units: wavelengths in nm; CMF values dimensionless with max ybar = 1 (at 555 nm); D65 relative.
// Thread safety: the tables are immutable static data; every function here is pure.
#pragma once

#include <span>
#include <string>

#include "core/base/status.h"

namespace weft {

// One row of the CIE 1931 2-degree observer table.
struct CmfRow {
  double wavelength_nm;
  double xbar, ybar, zbar;
};

// 471 rows, 360..830 nm in 1 nm steps, increasing wavelength.
inline constexpr double kCmfFirstNm = 360.0;
inline constexpr double kCmfLastNm = 830.0;
std::span<const CmfRow> Cie1931Observer2Deg();

// One row of a tabulated relative spectral power distribution.
struct SpdRow {
  double wavelength_nm;
  double value;
};

// CIE D65, 107 rows, 300..830 nm in 5 nm steps (value 100 at 560 nm).
std::span<const SpdRow> CieD65Table();

// D65 at any wavelength: linear interpolation between table rows (see the header note);
// 0 outside [300, 830] nm, where the standard defines nothing.
double CieD65(double wavelength_nm);

enum class Illuminant {
  kE,    // equal energy: S = 1
  kD65,  // CIE standard illuminant D65 (average daylight, CCT about 6504 K); sRGB's white
};

// "E" or "D65".
const char* IlluminantName(Illuminant illuminant);
// Parses "E" or "D65" (case-insensitive); `field` names the input in errors.
StatusOr<Illuminant> ParseIlluminant(const std::string& name, const std::string& field = "illuminant");

// The illuminant's relative spectral power at `wavelength_nm` (E: 1; D65: CieD65).
double IlluminantSpd(Illuminant illuminant, double wavelength_nm);

}  // namespace weft
