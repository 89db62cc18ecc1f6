#include "server/runner/thread_slices.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <map>

#include "server/runner/byte_codec.h"

namespace weft::server {
namespace {

constexpr char kMagic[4] = {'W', 'T', 'S', '1'};

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

bool SliceTally::operator==(const SliceTally& o) const {
  return photons == o.photons && segments == o.segments && origin == o.origin && SameBits(value, o.value) &&
         SameBits(se, o.se);
}

std::string EncodeSliceTally(const SliceTally& s) {
  ByteWriter w;
  w.Raw(kMagic, 4);
  w.U64(s.photons);
  w.U64(s.segments.size());
  for (const SliceSegment& g : s.segments) {
    w.U64(g.stream);
    w.U64(g.photons);
  }
  w.Sparse(s.value);
  w.Sparse(s.se);
  w.U64(s.origin.size());
  w.Raw(s.origin.data(), s.origin.size());
  return w.Take();
}

StatusOr<SliceTally> DecodeSliceTally(const std::string& bytes) {
  const Status bad = DataLoss("cache slice: truncated or malformed (" + std::to_string(bytes.size()) + " bytes)");
  ByteReader r(bytes);
  char magic[4];
  if (!r.Raw(magic, 4) || std::memcmp(magic, kMagic, 4) != 0) return bad;
  SliceTally s;
  uint64_t n = 0;
  if (!r.U64(&s.photons) || !r.U64(&n) || n > (1u << 20)) return bad;
  s.segments.resize(n);
  uint64_t sum = 0;
  for (SliceSegment& g : s.segments) {
    if (!r.U64(&g.stream) || !r.U64(&g.photons)) return bad;
    sum += g.photons;
  }
  if (!r.Sparse(&s.value) || !r.Sparse(&s.se) || !r.U64(&n) || n > 256) return bad;
  s.origin.resize(n);
  if (!r.Raw(s.origin.data(), n) || !r.done()) return bad;
  if (sum != s.photons || s.value.size() != s.se.size()) return bad;
  return s;
}

namespace {
constexpr char kPackMagic[4] = {'W', 'T', 'P', '1'};
}  // namespace

bool IsSlicePack(const std::string& bytes) { return bytes.size() >= 4 && std::memcmp(bytes.data(), kPackMagic, 4) == 0; }

StatusOr<std::string> EncodeSlicePack(std::vector<SlicePackItem> items) {
  std::sort(items.begin(), items.end(), [](const SlicePackItem& a, const SlicePackItem& b) { return a.cell < b.cell; });
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].cell < 0) return InvalidArgument("slice pack", "cell " + std::to_string(items[i].cell) + " is negative");
    if (i > 0 && items[i].cell == items[i - 1].cell)
      return InvalidArgument("slice pack", "cell " + std::to_string(items[i].cell) + " is listed twice");
  }
  ByteWriter w;
  w.Raw(kPackMagic, 4);
  w.U64(items.size());
  for (const SlicePackItem& it : items) {
    w.U64(static_cast<uint64_t>(it.cell));
    w.U64(it.photons);
    w.U64(it.tally.size());
  }
  for (const SlicePackItem& it : items) w.Raw(it.tally.data(), it.tally.size());
  return w.Take();
}

StatusOr<std::vector<SlicePackEntry>> DecodeSlicePackIndex(const std::string& bytes) {
  const Status bad = DataLoss("slice pack: truncated or malformed (" + std::to_string(bytes.size()) + " bytes)");
  ByteReader r(bytes);
  char magic[4];
  uint64_t n = 0;
  if (!r.Raw(magic, 4) || std::memcmp(magic, kPackMagic, 4) != 0 || !r.U64(&n) || n > bytes.size() / 24) return bad;
  std::vector<SlicePackEntry> out(n);
  size_t offset = 12 + 24 * n;
  for (SlicePackEntry& e : out) {
    uint64_t cell = 0, size = 0;
    if (!r.U64(&cell) || !r.U64(&e.photons) || !r.U64(&size) || cell > INT32_MAX || size > bytes.size()) return bad;
    e.cell = static_cast<int32_t>(cell);
    e.offset = offset;
    e.size = size;
    offset += size;
  }
  if (offset != bytes.size()) return bad;
  for (size_t i = 1; i < out.size(); ++i)
    if (out[i].cell <= out[i - 1].cell) return bad;
  return out;
}

StatusOr<SliceTally> SliceFromPack(const std::string& bytes, int32_t cell) {
  auto index = DecodeSlicePackIndex(bytes);
  if (!index.ok()) return index.status();
  auto it = std::lower_bound(index->begin(), index->end(), cell,
                             [](const SlicePackEntry& e, int32_t c) { return e.cell < c; });
  if (it == index->end() || it->cell != cell) return NotFound("slice pack: no slice of cell " + std::to_string(cell));
  auto t = DecodeSliceTally(bytes.substr(it->offset, it->size));
  if (!t.ok()) return t.status();
  if (t->photons != it->photons) return DataLoss("slice pack: cell " + std::to_string(cell) + ": photon count mismatch");
  return t;
}

StatusOr<SliceTally> MergeSliceTallies(const SliceTally& a, const SliceTally& b) {
  if (a.value.size() != b.value.size() || a.se.size() != b.se.size() || a.value.size() != a.se.size())
    return InvalidArgument("slice", "tallies of different layouts (" + std::to_string(a.value.size()) + " and " +
                                        std::to_string(b.value.size()) + " bins)");
  for (const SliceSegment& x : a.segments)
    for (const SliceSegment& y : b.segments)
      if (x.stream == y.stream)
        return InvalidArgument("slice", "random stream " + std::to_string(x.stream) +
                                            " is in both tallies: they are not independent");
  SliceTally m;
  m.photons = a.photons + b.photons;
  m.segments = a.segments;
  m.segments.insert(m.segments.end(), b.segments.begin(), b.segments.end());
  m.origin = b.origin;
  const double wa = static_cast<double>(a.photons), wb = static_cast<double>(b.photons);
  const double N = static_cast<double>(m.photons);
  m.value.resize(a.value.size());
  m.se.resize(a.se.size());
  for (size_t i = 0; i < a.value.size(); ++i) {
    m.value[i] = (wa * a.value[i] + wb * b.value[i]) / N;
    m.se[i] = std::sqrt((wa * a.se[i]) * (wa * a.se[i]) + (wb * b.se[i]) * (wb * b.se[i])) / N;
  }
  return m;
}

std::vector<SliceRun> GroupSliceRuns(const std::vector<int32_t>& cells, int32_t bands, uint64_t target,
                                     const std::function<uint64_t(size_t, int32_t)>& have) {
  // have -> (band set -> cells), all ordered.
  std::map<uint64_t, std::map<std::vector<int32_t>, std::vector<int32_t>>> groups;
  for (size_t c = 0; c < cells.size(); ++c) {
    std::map<uint64_t, std::vector<int32_t>> by_have;
    for (int32_t b = 0; b < bands; ++b) {
      const uint64_t h = have(c, b);
      if (h < target) by_have[h].push_back(b);
    }
    for (auto& [h, bs] : by_have) groups[h][bs].push_back(cells[c]);
  }
  std::vector<SliceRun> runs;
  for (auto& [h, by_bands] : groups) {
    std::vector<SliceRun> level;
    for (auto& [bs, cs] : by_bands) level.push_back(SliceRun{cs, bs, target - h, h});
    std::sort(level.begin(), level.end(), [](const SliceRun& x, const SliceRun& y) { return x.cells < y.cells; });
    runs.insert(runs.end(), level.begin(), level.end());
  }
  return runs;
}

}  // namespace weft::server
