#include "core/io/json_text.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "core/base/rng.h"

namespace weft::json_text {
namespace {

TEST(JsonText, DoublesRoundTripBitExact) {
  Rng rng(1);
  std::vector<double> v = {0.0, -0.0, 1e-308, 5e-324, 1.7976931348623157e308, 0.1, 1.0 / 3.0};
  for (int i = 0; i < 2000; ++i) {
    uint64_t bits = rng.NextU64();
    double d;
    std::memcpy(&d, &bits, sizeof d);
    if (std::isfinite(d)) v.push_back(d);
  }
  std::vector<double> back;
  ASSERT_TRUE(ParseDoubleArray(DoubleArray(v), &back));
  ASSERT_EQ(back.size(), v.size());
  EXPECT_EQ(std::memcmp(back.data(), v.data(), v.size() * sizeof(double)), 0);
}

TEST(JsonText, StringsAndObjects) {
  const std::vector<std::string> s = {"", "plain", "q\"uote", "back\\slash", "nl\nctl\x01", "\xc2\xb5m"};
  std::vector<std::string> back;
  ASSERT_TRUE(ParseStringArray(StringArray(s), &back));
  EXPECT_EQ(back, s);
  ASSERT_TRUE(ParseStringArray("[\"\\u00b5\\/\"]", &back));
  EXPECT_EQ(back[0], "\xc2\xb5/");
  std::map<std::string, double> m = {{"a", 1.5}, {"b c", -2e-9}}, mb;
  ASSERT_TRUE(ParseNumberObject(NumberObject(m), &mb));
  EXPECT_EQ(mb, m);
  ASSERT_TRUE(ParseNumberObject("{}", &mb));
  EXPECT_TRUE(mb.empty());
  std::vector<uint64_t> u = {0, 18446744073709551615ull}, ub;
  ASSERT_TRUE(ParseUintArray(UintArray(u), &ub));
  EXPECT_EQ(ub, u);
}

TEST(JsonText, RejectsMalformed) {
  std::vector<double> d;
  for (const char* bad : {"", "[", "[1,]", "[1 2]", "[01]", "[1.]", "[.5]", "[1e]", "[nan]", "[1e999]", "[1] x",
                          "{\"a\": 1}", "[[1]]", "[\"1\"]"}) {
    EXPECT_FALSE(ParseDoubleArray(bad, &d)) << bad;
  }
  std::vector<uint64_t> u;
  EXPECT_FALSE(ParseUintArray("[-1]", &u));
  EXPECT_FALSE(ParseUintArray("[1.5]", &u));
  EXPECT_FALSE(ParseUintArray("[18446744073709551616]", &u));
  std::vector<std::string> s;
  EXPECT_FALSE(ParseStringArray("[\"open]", &s));
  EXPECT_FALSE(ParseStringArray("[\"bad \\x escape\"]", &s));
  EXPECT_FALSE(ParseStringArray("[\"raw\nnewline\"]", &s));
  std::map<std::string, double> m;
  EXPECT_FALSE(ParseNumberObject("{\"a\" 1}", &m));
  EXPECT_FALSE(ParseNumberObject("{\"a\": 1, \"a\": 1}", &m));
  EXPECT_FALSE(ParseNumberObject("{a: 1}", &m));
}

}  // namespace
}  // namespace weft::json_text
