// ResultCache: per-(direction, band) entries so that subset and overlapping requests reuse them.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "server/cache/local_blob_store.h"
#include "server/cache/result_cache.h"
#include "server/cache/sha256.h"
#include "tests/server/temp_dir.h"

namespace weft::server {
namespace {

using testing::TempDir;

std::string Payload(int d, int b, int64_t photons) {
  return "tally d" + std::to_string(d) + " b" + std::to_string(b) + " n" + std::to_string(photons);
}

class ResultCacheTest : public ::testing::Test {
 protected:
  void SetUp() override { Reopen(); }
  void Reopen() {
    cache_.reset();
    blobs_.reset();
    auto b = LocalBlobStore::Open(dir_.Sub("blobs"));
    ASSERT_TRUE(b.ok()) << b.status().ToString();
    blobs_ = std::move(*b);
    auto c = ResultCache::Open(dir_.Sub("results"), blobs_.get());
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    cache_ = std::move(*c);
  }
  // Stores directions 0..4 x bands 0..2 with `photons` each.
  void StoreFull(int64_t photons) {
    for (int d = 0; d < 5; ++d) {
      for (int b = 0; b < 3; ++b) ASSERT_TRUE(cache_->Store(key_, {d, b}, photons, Payload(d, b, photons)).ok());
    }
  }

  TempDir dir_;
  std::unique_ptr<LocalBlobStore> blobs_;
  std::unique_ptr<ResultCache> cache_;
  const std::string key_ = Sha256Hex("the full spec");
};

TEST_F(ResultCacheTest, SubsetOfACachedResultIsServedEntirely) {
  StoreFull(1000);
  const int32_t dirs[] = {3, 1};
  const int32_t bands[] = {0, 2};
  auto r = cache_->Lookup(key_, dirs, bands, /*min_photons=*/1000);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->missing.empty()) << r->ToString();
  EXPECT_TRUE(r->partial.empty());
  ASSERT_EQ(r->hits.size(), 4u);
  const ResultSlot expected[] = {{3, 0}, {3, 2}, {1, 0}, {1, 2}};  // request order
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r->hits[i].slot, expected[i]) << r->ToString();
    EXPECT_EQ(r->hits[i].payload, Payload(expected[i].direction, expected[i].band, 1000));
    EXPECT_EQ(r->hits[i].photons, 1000);
    EXPECT_EQ(r->hits[i].digest, Sha256Hex(r->hits[i].payload));
  }
  EXPECT_EQ(cache_->Stats().slot_hits, 4);
}

TEST_F(ResultCacheTest, OverlappingRequestComputesOnlyWhatIsMissing) {
  StoreFull(1000);
  const int32_t dirs[] = {3, 4, 5, 6};
  const int32_t bands[] = {1, 3};
  auto r = cache_->Lookup(key_, dirs, bands);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->hits.size(), 2u) << r->ToString();
  EXPECT_EQ(r->hits[0].slot, (ResultSlot{3, 1}));
  EXPECT_EQ(r->hits[1].slot, (ResultSlot{4, 1}));
  const std::vector<ResultSlot> missing = {{3, 3}, {4, 3}, {5, 1}, {5, 3}, {6, 1}, {6, 3}};
  EXPECT_EQ(r->missing, missing) << r->ToString();
  // After computing the missing slots, the same request is all hits.
  for (const ResultSlot& s : missing) ASSERT_TRUE(cache_->Store(key_, s, 1000, Payload(s.direction, s.band, 1000)).ok());
  auto again = cache_->Lookup(key_, dirs, bands);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->hits.size(), 8u);
  EXPECT_TRUE(again->missing.empty());
}

TEST_F(ResultCacheTest, MoreAccuracyThanCachedReturnsPartialTalliesToContinueFrom) {
  StoreFull(1000);
  const int32_t dirs[] = {0, 1};
  const int32_t bands[] = {0};
  auto r = cache_->Lookup(key_, dirs, bands, /*min_photons=*/4000);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->hits.empty()) << r->ToString();
  EXPECT_TRUE(r->missing.empty());
  ASSERT_EQ(r->partial.size(), 2u);
  EXPECT_EQ(r->partial[0].photons, 1000);
  EXPECT_EQ(r->partial[0].payload, Payload(0, 0, 1000));
  // The continued (merged) entry replaces the cached one ...
  ASSERT_TRUE(cache_->Store(key_, {0, 0}, 4000, Payload(0, 0, 4000)).ok());
  // ... and a late, less accurate store does not replace the better entry.
  ASSERT_TRUE(cache_->Store(key_, {0, 0}, 2000, Payload(0, 0, 2000)).ok());
  auto after = cache_->Lookup(key_, dirs, bands, 4000);
  ASSERT_TRUE(after.ok());
  ASSERT_EQ(after->hits.size(), 1u) << after->ToString();
  EXPECT_EQ(after->hits[0].slot, (ResultSlot{0, 0}));
  EXPECT_EQ(after->hits[0].payload, Payload(0, 0, 4000));
  ASSERT_EQ(after->partial.size(), 1u);
  EXPECT_EQ(after->partial[0].slot, (ResultSlot{1, 0}));
}

TEST_F(ResultCacheTest, OtherKeysShareNothing) {
  StoreFull(1000);
  const int32_t dirs[] = {0};
  const int32_t bands[] = {0};
  auto r = cache_->Lookup(Sha256Hex("another spec"), dirs, bands);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->missing.size(), 1u);
  EXPECT_TRUE(r->hits.empty());
}

TEST_F(ResultCacheTest, EvictedOrCorruptBlobsAreMissingNeverServed) {
  StoreFull(1000);
  const std::string evicted = Sha256Hex(Payload(2, 0, 1000));
  const std::string corrupt = Sha256Hex(Payload(2, 1, 1000));
  ASSERT_TRUE(blobs_->Remove(evicted).ok());
  std::ofstream(blobs_->PathOf(corrupt), std::ios::binary | std::ios::trunc) << "garbage of some length";
  const int32_t dirs[] = {2};
  const int32_t bands[] = {0, 1, 2};
  auto r = cache_->Lookup(key_, dirs, bands);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const std::vector<ResultSlot> missing = {{2, 0}, {2, 1}};
  EXPECT_EQ(r->missing, missing) << r->ToString();
  ASSERT_EQ(r->hits.size(), 1u);
  EXPECT_EQ(r->hits[0].payload, Payload(2, 2, 1000));
  EXPECT_EQ(blobs_->Stats().corrupt_drops, 1);
  ResultCacheStats st = cache_->Stats();
  EXPECT_EQ(st.dropped, 2) << st.ToString();
  EXPECT_EQ(st.entries, 13);
}

TEST_F(ResultCacheTest, EntriesSurviveReopenAndIdenticalPayloadsAreStoredOnce) {
  ASSERT_TRUE(cache_->Store(key_, {0, 0}, 10, "same").ok());
  ASSERT_TRUE(cache_->Store(key_, {0, 1}, 10, "same").ok());
  EXPECT_EQ(blobs_->Stats().entries, 1);
  Reopen();
  EXPECT_EQ(cache_->Stats().entries, 2);
  const int32_t dirs[] = {0};
  const int32_t bands[] = {0, 1};
  auto r = cache_->Lookup(key_, dirs, bands);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->hits.size(), 2u);
  EXPECT_EQ(r->hits[1].payload, "same");
}

TEST_F(ResultCacheTest, BadArgumentsNameTheField) {
  const int32_t ok[] = {0};
  const int32_t dup[] = {1, 2, 1};
  const int32_t neg[] = {-1};
  auto field = [](const Status& s) { return s.message().substr(0, s.message().find(':')); };
  EXPECT_EQ(field(cache_->Lookup(key_, dup, ok).status()), "directions");
  EXPECT_EQ(field(cache_->Lookup(key_, ok, neg).status()), "bands");
  EXPECT_EQ(field(cache_->Lookup(key_, {}, ok).status()), "directions");
  EXPECT_EQ(field(cache_->Lookup("nothex", ok, ok).status()), "cache_key");
  EXPECT_EQ(field(cache_->Lookup(key_, ok, ok, -1).status()), "min_photons");
  EXPECT_EQ(field(cache_->Store(key_, {0, 0}, 0, "x")), "photons");
  EXPECT_EQ(field(cache_->Store(key_, {-2, 0}, 5, "x")), "slot.direction");
  EXPECT_EQ(cache_->Lookup(key_, dup, ok).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace weft::server
