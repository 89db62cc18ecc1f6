// Slices of a thread result (issue 7: the cache works per incident direction and band). A slice is
// the volume part of the BRDF table for one incident cell of the output grid and one band: the
// value and standard error of every outgoing bin, the photons behind them, and the random streams
// that produced them. Slices are what the slice cache (slice_cache.h) stores and merges.
//
// Merging is the photon-weighted mean of independent unbiased estimates, as MergeThreadTallies
// does for tasks: value = (N_a v_a + N_b v_b) / (N_a + N_b), se = sqrt((N_a se_a)^2 + (N_b se_b)^2)
// / (N_a + N_b). It is only valid for estimates from different random streams; the segments record
// the streams (SliceSegment::stream is the photon offset at which the segment's run started, which
// keys its random streams, thread_runner.cpp) so that a continuation never reuses one.
//
// Encoding (version "WTS1"): little-endian fixed-width integers and IEEE-754 doubles as their
// bits, like ThreadTally's (thread_tally.h). Thread safety: values; pure functions.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft::server {

struct SliceSegment {
  uint64_t stream = 0;   // photon offset of the run that traced it (keys its random streams)
  uint64_t photons = 0;  // photons it traced
  friend bool operator==(const SliceSegment&, const SliceSegment&) = default;
};

struct SliceTally {
  uint64_t photons = 0;                // total over segments
  std::vector<double> value, se;       // per outgoing bin of the grid
  std::vector<SliceSegment> segments;  // in the order they were merged
  // Cache key of the job that produced (or last continued) it: a resubmit of that very job whose
  // result blobs were lost is recomputed in full rather than assembled (slice_cache.h).
  std::string origin;
  bool operator==(const SliceTally& o) const;  // bit for bit
};

std::string EncodeSliceTally(const SliceTally& s);
// DataLoss on a truncated or malformed encoding (or one whose segments do not add up).
StatusOr<SliceTally> DecodeSliceTally(const std::string& bytes);

// Merges b into a (see the file comment); the result has b's origin. InvalidArgument if the layouts differ or if a stream of
// b was already used by a (the estimates would not be independent).
StatusOr<SliceTally> MergeSliceTallies(const SliceTally& a, const SliceTally& b);

// A slice pack (version "WTP1"): the slices of one slice key (one band) that one job stored, one
// blob for all its cells, so that a full-size job costs one blob and one index row per band
// instead of one per slot (slice_cache.h). Layout: magic, count, then per slice its cell, photons
// and the size of its encoded SliceTally, cells ascending, then the tallies concatenated; the index
// (cell, photons, where) is read without decoding the tallies, so a lookup decodes only the slices it takes.
struct SlicePackEntry {
  int32_t cell = 0;
  uint64_t photons = 0;
  size_t offset = 0, size = 0;  // of the entry's EncodeSliceTally bytes within the pack
};
bool IsSlicePack(const std::string& bytes);
struct SlicePackItem {
  int32_t cell = 0;
  uint64_t photons = 0;
  std::string tally;  // EncodeSliceTally of a tally with `photons` photons
};
// Sorts the items by cell. InvalidArgument if a cell is negative or listed twice.
StatusOr<std::string> EncodeSlicePack(std::vector<SlicePackItem> items);
// DataLoss on a truncated or malformed pack.
StatusOr<std::vector<SlicePackEntry>> DecodeSlicePackIndex(const std::string& bytes);
// The slice of `cell` in a pack (NotFound if absent, DataLoss if it does not decode or its photon
// count disagrees with the index).
StatusOr<SliceTally> SliceFromPack(const std::string& bytes, int32_t cell);

// A rectangle of slices computed by one run: incident cells x bands (indices into the job's band
// list), `photons` more photons each, random streams keyed by `stream`.
struct SliceRun {
  std::vector<int32_t> cells;
  std::vector<int32_t> bands;
  uint64_t photons = 0;
  uint64_t stream = 0;
  friend bool operator==(const SliceRun&, const SliceRun&) = default;
};

// Groups the slots cells x [0, bands) that need photons into rectangles: `have(cell_index, band)`
// gives the photons already cached for a slot (0: missing); a slot with have >= target needs
// nothing, any other needs target - have more photons, continuing at stream `have`. Slots with the
// same `have` and, per cell, the same band set, share a run. Deterministic: runs ordered by have,
// then by first cell; cells and bands ascending as given.
std::vector<SliceRun> GroupSliceRuns(const std::vector<int32_t>& cells, int32_t bands, uint64_t target,
                                     const std::function<uint64_t(size_t cell_index, int32_t band)>& have);

}  // namespace weft::server
