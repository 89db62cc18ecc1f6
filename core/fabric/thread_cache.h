// In-process cache of thread results for fabric jobs: a fabric names its warp and weft thread specs;
// each distinct spec is computed once and shared (the server's persistent cache comes later).
//
// Key: any string that identifies the computation completely (the caller uses the canonical JSON of
// the thread spec together with the spectral grid, angular grid, accuracy and seed). Values are
// immutable and shared (no copies). Capacity: unbounded (a fabric job holds at most two entries).
// Thread safety: all methods may be called concurrently; a key being computed by one caller is
// computed again by a concurrent caller of the same key only if both miss at the same time (the
// first result inserted wins; both are valid).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "core/base/status.h"
#include "core/thread/thread_job.h"

namespace weft::fabric {

class ThreadResultCache {
 public:
  using Compute = std::function<StatusOr<thread::ThreadResult>()>;
  // The cached result for `key`, computing it with `compute` on a miss. Errors are not cached.
  StatusOr<std::shared_ptr<const thread::ThreadResult>> GetOrCompute(const std::string& key, const Compute& compute);
  size_t size() const;
  int misses() const;

 private:
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const thread::ThreadResult>> entries_;  // guarded by mu_
  int misses_ = 0;                                                               // guarded by mu_
};

}  // namespace weft::fabric
