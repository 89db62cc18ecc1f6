#include "core/fabric/thread_cache.h"

namespace weft::fabric {

StatusOr<std::shared_ptr<const thread::ThreadResult>> ThreadResultCache::GetOrCompute(const std::string& key,
                                                                                      const Compute& compute) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(key);
    if (it != entries_.end()) return it->second;
    ++misses_;
  }
  auto r = compute();
  if (!r.ok()) return r.status();
  auto value = std::make_shared<const thread::ThreadResult>(std::move(r).value());
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, inserted] = entries_.emplace(key, value);
  return it->second;
}

size_t ThreadResultCache::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return entries_.size();
}

int ThreadResultCache::misses() const {
  std::lock_guard<std::mutex> lock(mu_);
  return misses_;
}

}  // namespace weft::fabric
