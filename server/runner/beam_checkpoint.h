// Checkpoints of a running thread task (kBeam): the estimator's exact round state
// (thread::BeamState) as bytes, tagged with the task's seed and budget so that a checkpoint is
// only ever resumed by the task that saved it. Integers as integers and doubles as their bit
// patterns (byte_codec.h), sparse, so resuming reproduces the uninterrupted sums bit for bit.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/thread/thread_job.h"

namespace weft::server {

std::string EncodeBeamCheckpoint(const thread::BeamState& st, uint64_t seed, uint64_t budget);
// nullopt if the bytes are not a checkpoint of (seed, budget) or are malformed.
std::optional<thread::BeamState> DecodeBeamCheckpoint(const std::string& bytes, uint64_t seed, uint64_t budget);

}  // namespace weft::server
