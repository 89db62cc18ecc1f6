// A weave: which thread lies on top at each warp/weft crossing of one repeat of the pattern.
//
// Convention (docs/fabric-geometry.md): a matrix of rows x columns, rows = weft picks (index i),
// columns = warp ends (index j). Entry (i, j) = 1: the warp end j lies on top of the weft pick i at
// their crossing; 0: the weft is on top. In the fabric frame (z up, x along the warp) pick i
// crosses the warps at x = (i + 1/2) * pick spacing and end j runs at y = (j + 1/2) * end spacing.
//
// Thread safety: a Weave is an immutable value after construction.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft {

class Weave {
 public:
  // Validates and builds. Errors (INVALID_ARGUMENT naming `field`, e.g. "weave.rows[2]"):
  // empty or ragged matrix, entries other than 0/1, and a thread that never interlaces: a warp end
  // (column) or a weft pick (row) that is on top at every crossing of the repeat, or at none (a float
  // across the whole repeat, which leaves the thread lying loose on the fabric). Consequently a 1x1
  // repeat is always rejected (its single thread pair cannot interlace). At most 64 x 64 (the
  // geometry checks every crossing).
  static StatusOr<Weave> FromMatrix(const std::vector<std::vector<int>>& rows,
                                    const std::string& field = "weave");
  // Rows written as strings of '0'/'1' characters, e.g. {"10", "01"} for the plain weave.
  static StatusOr<Weave> FromStrings(const std::vector<std::string>& rows,
                                     const std::string& field = "weave");

  // Presets. Twills and satins are warp-faced as named (2/1: warp over 2 picks, under 1) and step by
  // one end per pick to the right (a Z twill seen from the face, x along the warp).
  static Weave Plain();
  static Weave Basket2x2();
  static Weave Twill21();
  static Weave Twill22();
  static Weave Twill31();
  static Weave Satin5();  // regular 5-end satin, step 2
  static Weave Satin8();  // regular 8-end satin, step 3
  // A twill warp-over `up`, under `down` picks (up, down >= 1); field names the offending input.
  static StatusOr<Weave> Twill(int up, int down, const std::string& field = "weave.twill");
  // A regular warp-faced satin of n ends with move `step`: each pick has the warp up except at the
  // end j = step * i mod n. Valid when n >= 5, 1 < step < n - 1 and gcd(step, n) = 1 (otherwise the
  // interlacings touch diagonally and the weave is a twill, or ends never interlace).
  static StatusOr<Weave> Satin(int n, int step, const std::string& field = "weave.satin");
  // By name: "plain", "basket_2x2", "twill_2_1", "twill_2_2", "twill_3_1", "satin_5", "satin_8".
  static StatusOr<Weave> Preset(const std::string& name, const std::string& field = "weave.preset");
  static const std::vector<std::string>& PresetNames();

  int picks() const { return picks_; }  // rows: weft picks in one repeat
  int ends() const { return ends_; }    // columns: warp ends in one repeat
  // True if warp end `end` lies over weft pick `pick`. Indices are taken modulo the repeat, so any
  // integer (negative too) addresses the periodic pattern.
  bool WarpUp(int pick, int end) const;
  // "10\n01\n": one line per pick.
  std::string ToString() const;
  bool operator==(const Weave& o) const = default;

 private:
  Weave(int picks, int ends, std::vector<uint8_t> cells)
      : picks_(picks), ends_(ends), cells_(std::move(cells)) {}
  int picks_ = 0, ends_ = 0;
  std::vector<uint8_t> cells_;  // row-major, picks_ x ends_
};

}  // namespace weft
