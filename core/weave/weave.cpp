#include "core/weave/weave.h"

#include <numeric>

namespace weft {
namespace {

constexpr size_t kMaxRepeat = 64;

int Mod(int a, int n) {
  const int r = a % n;
  return r < 0 ? r + n : r;
}

// Builds without validation; presets are valid by construction (the tests check it).
Weave MustBuild(const std::vector<std::vector<int>>& rows) {
  auto w = Weave::FromMatrix(rows);
  return std::move(w).value();
}

std::vector<std::vector<int>> TwillRows(int up, int down) {
  const int n = up + down;
  std::vector<std::vector<int>> rows(n, std::vector<int>(n, 0));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) rows[i][j] = Mod(j - i, n) < up ? 1 : 0;
  return rows;
}

std::vector<std::vector<int>> SatinRows(int n, int step) {
  std::vector<std::vector<int>> rows(n, std::vector<int>(n, 1));
  for (int i = 0; i < n; ++i) rows[i][Mod(step * i, n)] = 0;
  return rows;
}

}  // namespace

StatusOr<Weave> Weave::FromMatrix(const std::vector<std::vector<int>>& rows,
                                  const std::string& field) {
  if (rows.empty()) return InvalidArgument(field, "the weave matrix is empty (no picks)");
  const size_t ends = rows[0].size();
  if (ends == 0) return InvalidArgument(field + ".rows[0]", "the weave matrix has no ends (empty row)");
  std::vector<uint8_t> cells;
  cells.reserve(rows.size() * ends);
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string row_field = field + ".rows[" + std::to_string(i) + "]";
    if (rows[i].size() != ends) {
      return InvalidArgument(row_field, "ragged matrix: " + std::to_string(rows[i].size()) +
                                            " crossings, but rows[0] has " + std::to_string(ends));
    }
    for (size_t j = 0; j < ends; ++j) {
      const int v = rows[i][j];
      if (v != 0 && v != 1) {
        return InvalidArgument(row_field + "[" + std::to_string(j) + "]",
                               "entries must be 0 (weft on top) or 1 (warp on top), got " +
                                   std::to_string(v));
      }
      cells.push_back(static_cast<uint8_t>(v));
    }
  }
  if (rows.size() > kMaxRepeat || ends > kMaxRepeat) {
    return InvalidArgument(field, "at most " + std::to_string(kMaxRepeat) + " picks and " +
                                      std::to_string(kMaxRepeat) + " ends per repeat, got " +
                                      std::to_string(rows.size()) + " x " + std::to_string(ends));
  }
  const int picks = static_cast<int>(rows.size());
  const int n_ends = static_cast<int>(ends);
  if (picks == 1 && n_ends == 1) {
    return InvalidArgument(field, "a 1x1 repeat cannot interlace: its one warp end would lie on top "
                                  "(or below) at every crossing; the smallest interlacing repeat is "
                                  "2x2 (plain weave)");
  }
  // A thread that never changes sides floats across the whole repeat and is not held by the cloth.
  for (int i = 0; i < picks; ++i) {
    int up = 0;
    for (int j = 0; j < n_ends; ++j) up += cells[i * n_ends + j];
    if (up == 0 || up == n_ends) {
      return InvalidArgument(field + ".rows[" + std::to_string(i) + "]",
                             std::string("weft pick ") + std::to_string(i) + " is " +
                                 (up == 0 ? "on top at every crossing" : "under every warp end") +
                                 " of the repeat: it never interlaces (a float across the whole repeat)");
    }
  }
  for (int j = 0; j < n_ends; ++j) {
    int up = 0;
    for (int i = 0; i < picks; ++i) up += cells[i * n_ends + j];
    if (up == 0 || up == picks) {
      return InvalidArgument(field + ".columns[" + std::to_string(j) + "]",
                             std::string("warp end ") + std::to_string(j) + " is " +
                                 (up == picks ? "on top at every crossing" : "under every weft pick") +
                                 " of the repeat: it never interlaces (a float across the whole repeat)");
    }
  }
  return Weave(picks, n_ends, std::move(cells));
}

StatusOr<Weave> Weave::FromStrings(const std::vector<std::string>& rows, const std::string& field) {
  std::vector<std::vector<int>> m;
  m.reserve(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    std::vector<int> row;
    for (size_t j = 0; j < rows[i].size(); ++j) {
      const char c = rows[i][j];
      if (c != '0' && c != '1') {
        return InvalidArgument(field + ".rows[" + std::to_string(i) + "]",
                               "characters must be '0' (weft on top) or '1' (warp on top), got '" +
                                   std::string(1, c) + "' at position " + std::to_string(j));
      }
      row.push_back(c - '0');
    }
    m.push_back(std::move(row));
  }
  return FromMatrix(m, field);
}

Weave Weave::Plain() { return MustBuild({{1, 0}, {0, 1}}); }
Weave Weave::Basket2x2() {
  return MustBuild({{1, 1, 0, 0}, {1, 1, 0, 0}, {0, 0, 1, 1}, {0, 0, 1, 1}});
}
Weave Weave::Twill21() { return MustBuild(TwillRows(2, 1)); }
Weave Weave::Twill22() { return MustBuild(TwillRows(2, 2)); }
Weave Weave::Twill31() { return MustBuild(TwillRows(3, 1)); }
Weave Weave::Satin5() { return MustBuild(SatinRows(5, 2)); }
Weave Weave::Satin8() { return MustBuild(SatinRows(8, 3)); }

StatusOr<Weave> Weave::Twill(int up, int down, const std::string& field) {
  if (up < 1) return InvalidArgument(field + ".up", "must be >= 1, got " + std::to_string(up));
  if (down < 1) return InvalidArgument(field + ".down", "must be >= 1, got " + std::to_string(down));
  if (up + down > 64) return InvalidArgument(field, "repeat up + down must be <= 64");
  return FromMatrix(TwillRows(up, down), field);
}

StatusOr<Weave> Weave::Satin(int n, int step, const std::string& field) {
  if (n < 5 || n > 64) {
    return InvalidArgument(field + ".n", "a regular satin needs 5 to 64 ends, got " + std::to_string(n));
  }
  if (step <= 1 || step >= n - 1) {
    return InvalidArgument(field + ".step", "must satisfy 1 < step < n - 1 (step 1 or n - 1 is a twill), got " +
                                                std::to_string(step));
  }
  if (std::gcd(step, n) != 1) {
    return InvalidArgument(field + ".step", "must be coprime with n = " + std::to_string(n) +
                                                " or some ends never interlace, got " +
                                                std::to_string(step));
  }
  return FromMatrix(SatinRows(n, step), field);
}

const std::vector<std::string>& Weave::PresetNames() {
  static const std::vector<std::string> kNames = {"plain",     "basket_2x2", "twill_2_1", "twill_2_2",
                                                  "twill_3_1", "satin_5",    "satin_8"};
  return kNames;
}

StatusOr<Weave> Weave::Preset(const std::string& name, const std::string& field) {
  if (name == "plain") return Plain();
  if (name == "basket_2x2") return Basket2x2();
  if (name == "twill_2_1") return Twill21();
  if (name == "twill_2_2") return Twill22();
  if (name == "twill_3_1") return Twill31();
  if (name == "satin_5") return Satin5();
  if (name == "satin_8") return Satin8();
  std::string known;
  for (const auto& n : PresetNames()) known += (known.empty() ? "" : ", ") + n;
  return InvalidArgument(field, "unknown weave '" + name + "'; known: " + known);
}

bool Weave::WarpUp(int pick, int end) const {
  return cells_[Mod(pick, picks_) * ends_ + Mod(end, ends_)] != 0;
}

std::string Weave::ToString() const {
  std::string s;
  for (int i = 0; i < picks_; ++i) {
    for (int j = 0; j < ends_; ++j) s += cells_[i * ends_ + j] ? '1' : '0';
    s += '\n';
  }
  return s;
}

}  // namespace weft
