// SHA-256 against published vectors, and the canonical encoding that cache keys hash.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "server/cache/canonical.h"
#include "server/cache/sha256.h"

namespace weft::server {
namespace {

// FIPS 180-2 (NIST 2002), Appendix B: B.1 "abc", B.2 the 448-bit message, B.3 one million 'a'.
TEST(Sha256, Fips180_2AppendixBVectors) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // The empty message (NIST CSRC example values; also GNU coreutils `printf '' | sha256sum`).
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256, IncrementalEqualsOneShotAndHasherIsReusable) {
  const std::string msg(100003, 'q');
  Sha256Hasher h;
  for (size_t off = 0; off < msg.size(); off += 4096) h.Update(std::string_view(msg).substr(off, 4096));
  EXPECT_EQ(h.FinishHex(), Sha256Hex(msg));
  h.Update("abc");
  EXPECT_EQ(h.FinishHex(), Sha256Hex("abc"));
  EXPECT_TRUE(IsSha256Hex(Sha256Hex("x")));
  EXPECT_FALSE(IsSha256Hex(std::string(64, 'A')));
  EXPECT_FALSE(IsSha256Hex(std::string(63, 'a')));
}

std::string U64(uint64_t v) {
  std::string s;
  for (int shift = 56; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xff));
  return s;
}
std::string Str(const std::string& s) { return U64(s.size()) + s; }

// The byte format is the cache's compatibility contract: pin it exactly, built by hand from the
// format described in canonical.h.
TEST(Canonical, BytesFollowTheDocumentedFormat) {
  CanonicalEncoder enc("m1");
  enc.Int("n", -2).Double("d", 1.5).Bool("b", true).String("s", "hi").Uint("u", 0xFFFFFFFFFFFFFFFFULL);
  enc.BeginList("l").Int("", 7).BeginRecord("").Double("x", 0.0).End().End();
  auto bytes = enc.Finish();
  ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
  std::string expected = "WEFTCANON1" + Str("m1") + "r" + U64(6);
  // Fields in bytewise name order: b, d, l, n, s, u.
  expected += Str("b") + "b" + std::string(1, '\1');
  expected += Str("d") + "d" + U64(0x3FF8000000000000ULL);  // 1.5
  expected += Str("l") + "l" + U64(2) + "i" + U64(7) + "r" + U64(1) + Str("x") + "d" + U64(0);
  expected += Str("n") + "i" + U64(static_cast<uint64_t>(int64_t{-2}));
  expected += Str("s") + "s" + Str("hi");
  expected += Str("u") + "u" + U64(0xFFFFFFFFFFFFFFFFULL);
  EXPECT_EQ(*bytes, expected);
  auto key = enc.CacheKey();
  ASSERT_TRUE(key.ok());
  EXPECT_EQ(*key, Sha256Hex(expected));
}

void Build(CanonicalEncoder& e, bool reversed) {
  if (!reversed) {
    e.BeginRecord("thread").Double("radius_um", 40).Int("fibers", 12).End();
    e.BeginList("wavelengths_nm").Double("", 450).Double("", 550).End();
    e.Int("seed", 9);
  } else {
    e.Int("seed", 9);
    e.BeginList("wavelengths_nm").Double("", 450).Double("", 550).End();
    e.BeginRecord("thread").Int("fibers", 12).Double("radius_um", 40).End();
  }
}

TEST(Canonical, DeterministicAndIndependentOfFieldOrder) {
  CanonicalEncoder a("weft/1"), b("weft/1"), c("weft/1");
  Build(a, false);
  Build(b, true);
  Build(c, false);
  ASSERT_TRUE(a.Finish().ok());
  EXPECT_EQ(*a.Finish(), *c.Finish());
  EXPECT_EQ(*a.Finish(), *b.Finish()) << "field order must not change the encoding\n"
                                      << a.DebugString() << "\nvs\n" << b.DebugString();
  EXPECT_EQ(*a.CacheKey(), *b.CacheKey());
  EXPECT_EQ(a.CacheKey()->size(), 64u);
}

TEST(Canonical, DifferentContentGivesDifferentKeys) {
  auto key = [](auto fill, const char* version = "v") {
    CanonicalEncoder e(version);
    fill(e);
    auto k = e.CacheKey();
    EXPECT_TRUE(k.ok()) << k.status().ToString();
    return k.ok() ? *k : std::string();
  };
  // List order is meaningful.
  EXPECT_NE(key([](auto& e) { e.BeginList("l").Int("", 1).Int("", 2).End(); }),
            key([](auto& e) { e.BeginList("l").Int("", 2).Int("", 1).End(); }));
  // Field boundaries are unambiguous.
  EXPECT_NE(key([](auto& e) { e.String("a", "bc"); }), key([](auto& e) { e.String("ab", "c"); }));
  // Types are tagged: an int and a double with the same bits differ; so do empty list and record.
  EXPECT_NE(key([](auto& e) { e.Int("x", 0); }), key([](auto& e) { e.Double("x", 0.0); }));
  EXPECT_NE(key([](auto& e) { e.Int("x", -1); }), key([](auto& e) { e.Uint("x", ~uint64_t{0}); }));
  EXPECT_NE(key([](auto& e) { e.BeginList("x").End(); }), key([](auto& e) { e.BeginRecord("x").End(); }));
  // Nesting matters.
  EXPECT_NE(key([](auto& e) { e.BeginRecord("a").Int("b", 1).End(); }), key([](auto& e) { e.Int("b", 1); }));
  // The smallest change to a double changes the key.
  EXPECT_NE(key([](auto& e) { e.Double("r", 1.0); }),
            key([](auto& e) { e.Double("r", std::nextafter(1.0, 2.0)); }));
  // The model version is part of the key.
  EXPECT_NE(key([](auto& e) { e.Int("x", 1); }, "engine/1"), key([](auto& e) { e.Int("x", 1); }, "engine/2"));
  // Infinity is a legal, distinct value.
  EXPECT_NE(key([](auto& e) { e.Double("t", std::numeric_limits<double>::infinity()); }),
            key([](auto& e) { e.Double("t", -std::numeric_limits<double>::infinity()); }));
}

TEST(Canonical, NegativeZeroAndNaNAreRejectedNamingTheField) {
  {
    CanonicalEncoder e("v");
    e.BeginRecord("thread").Double("radius_um", -0.0).End();
    auto r = e.Finish();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind("thread.radius_um:", 0), 0u) << r.status().ToString();
    EXPECT_EQ(e.CacheKey().status().code(), StatusCode::kInvalidArgument);
  }
  {
    CanonicalEncoder e("v");
    e.BeginList("wavelengths_nm").Double("", 450).Double("", std::nan("")).End();
    auto r = e.Finish();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message().rfind("wavelengths_nm[1]:", 0), 0u) << r.status().ToString();
  }
  {
    CanonicalEncoder e("v");
    e.BeginRecord("fabric").BeginList("yarns");
    e.BeginRecord("").Double("n", 1.5).End();
    e.BeginRecord("").Double("n", 1.5).End();
    e.BeginRecord("").Double("n", -std::numeric_limits<double>::quiet_NaN()).End();
    e.End().End();
    auto r = e.Finish();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message().rfind("fabric.yarns[2].n:", 0), 0u) << r.status().ToString();
  }
  // +0.0 is fine.
  CanonicalEncoder ok("v");
  ok.Double("x", 0.0);
  EXPECT_TRUE(ok.Finish().ok());
}

TEST(Canonical, MisuseIsReported) {
  {
    CanonicalEncoder e("v");
    e.Int("a", 1).Int("a", 2);
    auto r = e.Finish();
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind("a:", 0), 0u) << r.status().ToString();
  }
  {
    CanonicalEncoder e("v");
    e.BeginRecord("open");
    EXPECT_EQ(e.Finish().status().code(), StatusCode::kInternal);
  }
  {
    CanonicalEncoder e("v");
    e.End();
    EXPECT_EQ(e.Finish().status().code(), StatusCode::kInternal);
  }
  {
    CanonicalEncoder e("v");
    e.BeginList("l").Int("named", 1).End();
    EXPECT_EQ(e.Finish().status().code(), StatusCode::kInternal);
  }
  {
    CanonicalEncoder e("v");
    e.Int("", 1);
    EXPECT_EQ(e.Finish().status().code(), StatusCode::kInternal);
  }
  EXPECT_EQ(CanonicalEncoder("").Finish().status().code(), StatusCode::kInvalidArgument);
  // The first error sticks: later valid calls do not clear it.
  CanonicalEncoder e("v");
  e.Double("x", std::nan("")).Int("y", 1);
  auto r = e.Finish();
  EXPECT_EQ(r.status().message().rfind("x:", 0), 0u) << r.status().ToString();
}

TEST(Canonical, DebugStringShowsCanonicalOrder) {
  CanonicalEncoder e("v");
  e.Int("z", 1).Int("a", 2);
  const std::string s = e.DebugString();
  EXPECT_LT(s.find("a: 2"), s.find("z: 1")) << s;
}

}  // namespace
}  // namespace weft::server
