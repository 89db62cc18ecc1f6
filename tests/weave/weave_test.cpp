// Weave matrices: presets against their textbook definitions, and validation errors.
#include "core/weave/weave.h"

#include <gtest/gtest.h>

namespace weft {
namespace {

std::vector<std::string> Rows(const Weave& w) {
  std::vector<std::string> rows;
  for (int i = 0; i < w.picks(); ++i) {
    std::string r;
    for (int j = 0; j < w.ends(); ++j) r += w.WarpUp(i, j) ? '1' : '0';
    rows.push_back(r);
  }
  return rows;
}

TEST(Weave, PresetMatrices) {
  // Hand-written matrices, rows = picks, 1 = warp up (docs/fabric-geometry.md).
  EXPECT_EQ(Rows(Weave::Plain()), (std::vector<std::string>{"10", "01"}));
  EXPECT_EQ(Rows(Weave::Basket2x2()), (std::vector<std::string>{"1100", "1100", "0011", "0011"}));
  EXPECT_EQ(Rows(Weave::Twill21()), (std::vector<std::string>{"110", "011", "101"}));
  EXPECT_EQ(Rows(Weave::Twill22()), (std::vector<std::string>{"1100", "0110", "0011", "1001"}));
  EXPECT_EQ(Rows(Weave::Twill31()), (std::vector<std::string>{"1110", "0111", "1011", "1101"}));
  EXPECT_EQ(Rows(Weave::Satin5()), (std::vector<std::string>{"01111", "11011", "11110", "10111", "11101"}));
}

// A regular satin: every pick and every end interlaces exactly once per repeat, and no two
// interlacings touch (not even diagonally), which is what distinguishes it from a twill.
void ExpectRegularSatin(const Weave& w, int n) {
  ASSERT_EQ(w.picks(), n);
  ASSERT_EQ(w.ends(), n);
  for (int i = 0; i < n; ++i) {
    int down_row = 0, down_col = 0;
    for (int j = 0; j < n; ++j) {
      down_row += !w.WarpUp(i, j);
      down_col += !w.WarpUp(j, i);
      if (!w.WarpUp(i, j)) {
        for (int di = -1; di <= 1; ++di) {
          for (int dj = -1; dj <= 1; ++dj) {
            if (di || dj) {
              EXPECT_TRUE(w.WarpUp(i + di, j + dj)) << "touching interlacings at " << i << "," << j;
            }
          }
        }
      }
    }
    EXPECT_EQ(down_row, 1) << "pick " << i;
    EXPECT_EQ(down_col, 1) << "end " << i;
  }
}

TEST(Weave, SatinsAreRegular) {
  ExpectRegularSatin(Weave::Satin5(), 5);
  ExpectRegularSatin(Weave::Satin8(), 8);
  ExpectRegularSatin(*Weave::Satin(7, 3), 7);
}

TEST(Weave, PresetByNameMatchesFunctions) {
  EXPECT_EQ(*Weave::Preset("plain"), Weave::Plain());
  EXPECT_EQ(*Weave::Preset("basket_2x2"), Weave::Basket2x2());
  EXPECT_EQ(*Weave::Preset("twill_2_1"), Weave::Twill21());
  EXPECT_EQ(*Weave::Preset("twill_2_2"), Weave::Twill22());
  EXPECT_EQ(*Weave::Preset("twill_3_1"), Weave::Twill31());
  EXPECT_EQ(*Weave::Preset("satin_5"), Weave::Satin5());
  EXPECT_EQ(*Weave::Preset("satin_8"), Weave::Satin8());
  EXPECT_EQ(*Weave::Twill(2, 1), Weave::Twill21());
  const auto bad = Weave::Preset("hopsack");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("weave.preset: unknown weave 'hopsack'"), std::string::npos)
      << bad.status().ToString();
}

TEST(Weave, WarpUpIsPeriodic) {
  const Weave w = Weave::Twill21();
  for (int i = -6; i < 6; ++i)
    for (int j = -6; j < 6; ++j) EXPECT_EQ(w.WarpUp(i, j), w.WarpUp(i + 3, j - 3));
}

void ExpectError(const StatusOr<Weave>& w, const std::string& field_and_why) {
  ASSERT_FALSE(w.ok()) << "expected an error containing '" << field_and_why << "'";
  EXPECT_EQ(w.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(w.status().message().find(field_and_why), std::string::npos) << w.status().ToString();
}

TEST(Weave, ValidationErrorsNameTheField) {
  ExpectError(Weave::FromMatrix({}), "weave: the weave matrix is empty");
  ExpectError(Weave::FromMatrix({{}}), "weave.rows[0]: the weave matrix has no ends");
  ExpectError(Weave::FromMatrix({{1, 0}, {0}}), "weave.rows[1]: ragged matrix");
  ExpectError(Weave::FromMatrix({{1, 0}, {0, 2}}), "weave.rows[1][1]: entries must be 0");
  ExpectError(Weave::FromStrings({"10", "0x"}), "weave.rows[1]: characters must be '0'");
  // Row 0 all warp-up: the weft pick lies under every end.
  ExpectError(Weave::FromMatrix({{1, 1}, {0, 1}}), "weave.rows[0]: weft pick 0 is under every warp end");
  // Column 0 is warp-up at every pick: a warp float across the whole repeat.
  ExpectError(Weave::FromMatrix({{1, 0}, {1, 0}, {1, 1}, {1, 0}}),
              "weave.rows[2]: weft pick 2 is under every warp end");
  ExpectError(Weave::FromMatrix({{1, 0, 1}, {1, 1, 0}}), "weave.columns[0]: warp end 0 is on top at every crossing");
  ExpectError(Weave::FromMatrix({{0, 1, 0}, {0, 0, 1}}), "weave.columns[0]: warp end 0 is under every weft pick");
}

TEST(Weave, RepeatSizeIsBounded) {
  std::vector<std::vector<int>> big(65, std::vector<int>(2));
  for (int i = 0; i < 65; ++i) big[i] = {i % 2, 1 - i % 2};
  ExpectError(Weave::FromMatrix(big), "weave: at most 64 picks and 64 ends per repeat, got 65 x 2");
  big.resize(64);
  EXPECT_TRUE(Weave::FromMatrix(big).ok());
}

TEST(Weave, OneByOneIsRejected) {
  // Decision: a 1x1 repeat is rejected, with its own message (it cannot interlace).
  ExpectError(Weave::FromMatrix({{1}}), "weave: a 1x1 repeat cannot interlace");
  ExpectError(Weave::FromMatrix({{0}}), "weave: a 1x1 repeat cannot interlace");
  // 1xN and Nx1 repeats have a thread that never interlaces either.
  ExpectError(Weave::FromMatrix({{1, 0}}), "weave.columns[0]");
  ExpectError(Weave::FromMatrix({{1}, {0}}), "weave.rows[0]");
}

TEST(Weave, SatinAndTwillParameters) {
  ExpectError(Weave::Satin(4, 3), "weave.satin.n: a regular satin needs 5 to 64 ends");
  ExpectError(Weave::Satin(5, 1), "weave.satin.step: must satisfy 1 < step < n - 1");
  ExpectError(Weave::Satin(5, 4), "weave.satin.step: must satisfy 1 < step < n - 1");
  ExpectError(Weave::Satin(8, 2), "weave.satin.step: must be coprime with n = 8");
  ExpectError(Weave::Satin(6, 2), "weave.satin.step: must be coprime");
  ExpectError(Weave::Satin(6, 3), "weave.satin.step: must be coprime");
  ExpectError(Weave::Twill(0, 2), "weave.twill.up: must be >= 1");
  ExpectError(Weave::Twill(2, 0), "weave.twill.down: must be >= 1");
  EXPECT_TRUE(Weave::Satin(8, 5).ok());
}

}  // namespace
}  // namespace weft
