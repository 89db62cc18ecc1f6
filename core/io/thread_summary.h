// summary.json of a thread result (schema in docs/thread.md): the one writer used by `weft run`
// and by weftd, so a file from either has the same fields.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/thread/thread_job.h"

namespace weft {

// A field written as `"name": value`, value already JSON text (a number, "\"string\"", an object).
using JsonField = std::pair<std::string, std::string>;

// `header` goes after "convention" (e.g. model_version, cache_key), `run` after "photons" (e.g.
// threads, seconds, stopped_by; tasks). The rest comes from the job and the result.
std::string ThreadSummaryJson(const thread::ThreadJob& job, const thread::ThreadResult& r,
                              const std::vector<JsonField>& header, const std::vector<JsonField>& run);

// A finite double as JSON (shortest round-trip form), "null" otherwise.
std::string JsonNumberOrNull(double v);

}  // namespace weft
