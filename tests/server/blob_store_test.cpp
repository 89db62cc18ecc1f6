// LocalBlobStore: digest-named round trips, verification on read, LRU eviction under a byte cap,
// and recovery of what a crash can leave on disk.
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "server/cache/local_blob_store.h"
#include "server/cache/sha256.h"
#include "tests/server/temp_dir.h"

namespace weft::server {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

std::unique_ptr<LocalBlobStore> OpenBlobs(const std::string& dir, int64_t cap = 0) {
  auto s = LocalBlobStore::Open(dir, LocalBlobStoreOptions{cap});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return s.ok() ? std::move(*s) : nullptr;
}

std::string Blob(char c, size_t n = 100) { return std::string(n, c); }

TEST(BlobStore, PutGetRoundTripNamedBySha256) {
  TempDir dir;
  auto blobs = OpenBlobs(dir.path());
  const std::string data = std::string("result\0exr", 10) + std::string(70000, 'x');
  auto d = blobs->Put(data);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(*d, Sha256Hex(data));
  EXPECT_TRUE(fs::exists(blobs->PathOf(*d)));
  EXPECT_TRUE(fs::is_empty(dir.Sub("tmp"))) << "no temp file may be left behind";
  auto got = blobs->Get(*d);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(*got, data);
  // Same content again: same name, one copy.
  auto again = blobs->Put(data);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, *d);
  BlobStats st = blobs->Stats();
  EXPECT_EQ(st.entries, 1) << st.ToString();
  EXPECT_EQ(st.bytes, static_cast<int64_t>(data.size()));
  EXPECT_EQ(st.hits, 1);
  EXPECT_EQ(st.puts, 2);
  // The empty blob is a blob too.
  auto e = blobs->Put("");
  ASSERT_TRUE(e.ok());
  auto eg = blobs->Get(*e);
  ASSERT_TRUE(eg.ok());
  EXPECT_TRUE(eg->empty());
}

TEST(BlobStore, MissingAndMalformedDigests) {
  TempDir dir;
  auto blobs = OpenBlobs(dir.path());
  auto r = blobs->Get(Sha256Hex("never stored"));
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(blobs->Stats().misses, 1);
  auto bad = blobs->Get("../../etc/passwd");
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message().rfind("digest:", 0), 0u) << bad.status().ToString();
  EXPECT_EQ(blobs->Remove(Sha256Hex("x")).code(), StatusCode::kNotFound);
  auto c = blobs->Contains(Sha256Hex("x"));
  ASSERT_TRUE(c.ok());
  EXPECT_FALSE(*c);
}

TEST(BlobStore, CorruptFileIsDroppedAsDataLossNeverServed) {
  TempDir dir;
  auto blobs = OpenBlobs(dir.path());
  const std::string data = Blob('r', 4096);
  auto d = blobs->Put(data);
  ASSERT_TRUE(d.ok());
  {
    // Flip one byte in place (same size: only the digest can catch it).
    std::fstream f(blobs->PathOf(*d), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(1234);
    f.put('R');
  }
  auto r = blobs->Get(*d);
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << r.status().ToString();
  EXPECT_FALSE(fs::exists(blobs->PathOf(*d))) << "the corrupt file must be deleted";
  auto c = blobs->Contains(*d);
  ASSERT_TRUE(c.ok());
  EXPECT_FALSE(*c);
  BlobStats st = blobs->Stats();
  EXPECT_EQ(st.corrupt_drops, 1) << st.ToString();
  EXPECT_EQ(st.entries, 0);
  EXPECT_EQ(st.bytes, 0);
  EXPECT_EQ(st.hits, 0);
  EXPECT_EQ(blobs->Get(*d).status().code(), StatusCode::kNotFound);
  // Recompute and store again: served normally.
  ASSERT_TRUE(blobs->Put(data).ok());
  auto fresh = blobs->Get(*d);
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ(*fresh, data);

  // A truncated file is caught the same way.
  fs::resize_file(blobs->PathOf(*d), 10);
  EXPECT_EQ(blobs->Get(*d).status().code(), StatusCode::kDataLoss);
  // A file deleted behind the store's back is a miss, and the index forgets it.
  ASSERT_TRUE(blobs->Put(data).ok());
  fs::remove(blobs->PathOf(*d));
  EXPECT_EQ(blobs->Get(*d).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(blobs->Stats().entries, 0);
}

TEST(BlobStore, EvictionKeepsBytesUnderCapInLruOrder) {
  TempDir dir;
  auto blobs = OpenBlobs(dir.path(), /*cap=*/300);
  auto a = blobs->Put(Blob('a'));
  auto b = blobs->Put(Blob('b'));
  auto c = blobs->Put(Blob('c'));
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(blobs->Stats().bytes, 300);
  EXPECT_EQ(blobs->Stats().evictions, 0);
  ASSERT_TRUE(blobs->Get(*a).ok());  // a is now more recent than b and c
  auto d = blobs->Put(Blob('d'));
  ASSERT_TRUE(d.ok());
  auto present = [&](const std::string& digest) { return *blobs->Contains(digest); };
  EXPECT_TRUE(present(*a));
  EXPECT_FALSE(present(*b)) << "b was the least recently used";
  EXPECT_TRUE(present(*c));
  EXPECT_TRUE(present(*d));
  ASSERT_TRUE(blobs->Put(Blob('a')).ok());  // re-put refreshes a too
  auto e = blobs->Put(Blob('e', 150));      // needs 150 bytes: evicts c, then d
  ASSERT_TRUE(e.ok());
  EXPECT_TRUE(present(*a));
  EXPECT_FALSE(present(*c));
  EXPECT_FALSE(present(*d));
  EXPECT_TRUE(present(*e));
  BlobStats st = blobs->Stats();
  EXPECT_EQ(st.evictions, 3) << st.ToString();
  EXPECT_EQ(st.bytes, 250);
  EXPECT_LE(st.bytes, st.capacity_bytes);
  EXPECT_EQ(st.entries, 2);
  // Larger than the whole cache: refused, nothing evicted.
  auto huge = blobs->Put(Blob('h', 301));
  EXPECT_EQ(huge.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(blobs->Stats().entries, 2);
  // A blob exactly the capacity evicts everything else.
  auto full = blobs->Put(Blob('f', 300));
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(blobs->Stats().entries, 1);
  EXPECT_TRUE(present(*full));
}

TEST(BlobStore, RecencyAndContentSurviveReopenAndLowerCapEvicts) {
  TempDir dir;
  std::string a, b, c;
  {
    auto blobs = OpenBlobs(dir.path(), 1000);
    a = *blobs->Put(Blob('a'));
    b = *blobs->Put(Blob('b'));
    c = *blobs->Put(Blob('c'));
    ASSERT_TRUE(blobs->Get(a).ok());  // order now (old -> new): b, c, a
  }
  auto blobs = OpenBlobs(dir.path(), 200);  // lower cap: evicts b on open
  ASSERT_NE(blobs, nullptr);
  EXPECT_FALSE(*blobs->Contains(b));
  EXPECT_TRUE(*blobs->Contains(c));
  EXPECT_TRUE(*blobs->Contains(a));
  EXPECT_EQ(blobs->Stats().bytes, 200);
  auto got = blobs->Get(c);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(*got, Blob('c'));
  ASSERT_TRUE(blobs->Put(Blob('d')).ok());  // evicts a (c was just read)
  EXPECT_FALSE(*blobs->Contains(a));
  EXPECT_TRUE(*blobs->Contains(c));
}

TEST(BlobStore, OpenRecoversFromWhatACrashLeaves) {
  TempDir dir;
  std::string kept, lost;
  {
    auto blobs = OpenBlobs(dir.path());
    kept = *blobs->Put(Blob('k'));
    lost = *blobs->Put(Blob('l'));
  }
  // A Put interrupted before its rename, an object renamed but not yet indexed, and an indexed
  // object whose file vanished.
  std::ofstream(dir.Sub("tmp/123.0")) << "half a blob";
  const std::string orphan = Blob('o', 50);
  const std::string od = Sha256Hex(orphan);
  fs::create_directories(dir.Sub("objects/" + od.substr(0, 2)));
  std::ofstream(dir.Sub("objects/" + od.substr(0, 2) + "/" + od), std::ios::binary) << orphan;
  fs::remove(dir.Sub("objects/" + lost.substr(0, 2) + "/" + lost));

  auto blobs = OpenBlobs(dir.path());
  EXPECT_TRUE(fs::is_empty(dir.Sub("tmp")));
  EXPECT_TRUE(*blobs->Contains(kept));
  EXPECT_FALSE(*blobs->Contains(lost));
  EXPECT_TRUE(*blobs->Contains(od));
  auto got = blobs->Get(od);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(*got, orphan);
  BlobStats st = blobs->Stats();
  EXPECT_EQ(st.entries, 2) << st.ToString();
  EXPECT_EQ(st.bytes, 150);
}

TEST(BlobStore, ConcurrentPutsAndGetsStayConsistent) {
  TempDir dir;
  auto blobs = OpenBlobs(dir.path(), /*cap=*/20 * 1000);
  constexpr int kThreads = 4, kPerThread = 60;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        // Threads overlap on content (i % 30) so the same blob is written concurrently.
        const std::string data = std::to_string(i % 30) + std::string(1000, static_cast<char>('a' + i % 26));
        auto d = blobs->Put(data);
        if (!d.ok()) {
          ++failures;
          continue;
        }
        auto g = blobs->Get(*d);
        // It may have been evicted by another thread meanwhile; it must never be wrong.
        if (g.ok() && *g != data) ++failures;
        if (!g.ok() && g.status().code() != StatusCode::kNotFound) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  BlobStats st = blobs->Stats();
  EXPECT_LE(st.bytes, st.capacity_bytes) << st.ToString();
  EXPECT_EQ(st.corrupt_drops, 0);
  // The in-memory totals match what is on disk.
  int64_t files = 0, bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir.Sub("objects"))) {
    if (!e.is_regular_file()) continue;
    ++files;
    bytes += static_cast<int64_t>(e.file_size());
  }
  EXPECT_EQ(files, st.entries);
  EXPECT_EQ(bytes, st.bytes);
}

}  // namespace
}  // namespace weft::server
