// ThreadTally: the output of one task of a thread job, serialisable exactly (checkpoints in the
// JobStore) and mergeable in a fixed order (the result of a job is the merge of its tasks in task
// order, whatever order they ran in).
//
// Each task is an independent run of the thread engine (core/thread RunThreadJob) with its own
// photon budget and random streams, so the merge is the photon-weighted mean of the tasks'
// unbiased estimates: value = sum_t N_t v_t / N, se = sqrt(sum_t (N_t se_t)^2) / N (the standard
// error of a mean of independent estimates), with N_t the photons of task t (per inclination bin
// for the fractions). A merge of one tally is that tally unchanged, so a one-task job equals
// RunThreadJob bit for bit.
//
// Encoding (version "WTT1"): little-endian fixed-width integers and IEEE-754 doubles as their bit
// patterns, so doubles survive exactly; vectors sparse (index, value) for non-zero entries.
// Thread safety: values; pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/thread/thread_job.h"

namespace weft::server {

struct ThreadTally {
  uint64_t photons = 0;
  std::vector<double> volume, volume_se;        // ThreadResult layout
  std::vector<double> cross, cross_se;          // ThreadResult::cross_section layout (kBeam)
  std::vector<thread::FractionRow> fractions;   // ThreadResult layout (kBeam)
  std::vector<uint8_t> incident_selected;
  int32_t alpha_bins = 0;
  thread::TraceCounters counters;
  double volume_error = 0;

  static ThreadTally FromResult(const thread::ThreadResult& r);
  bool operator==(const ThreadTally& o) const;
  std::string ToString() const;  // sizes and counts
};

std::string EncodeThreadTally(const ThreadTally& t);
// DataLoss on a truncated or malformed encoding.
StatusOr<ThreadTally> DecodeThreadTally(const std::string& bytes);

// Merges in the given order (see the file comment). REQUIRES: non-empty, equal layouts (else
// Internal).
StatusOr<ThreadTally> MergeThreadTallies(const std::vector<ThreadTally>& tallies);

}  // namespace weft::server
