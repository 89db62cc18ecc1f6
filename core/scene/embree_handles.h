// Move-only RAII owners of Embree 3 objects and the one device error callback.
//
// EmbreeDevice owns an RTCDevice and installs the error callback, which records the last error
// message (guarded by a mutex) and counts errors; callers check `error_count()` / `TakeError()` after
// building. EmbreeSceneHandle / EmbreeGeometryHandle own an RTCScene / RTCGeometry reference and
// release it on destruction. Copying is disabled (a second owner would double-release); moves
// transfer ownership and leave the source empty.
//
// Thread safety: the handles are not synchronised for mutation; a committed scene may be queried
// from any number of threads concurrently (Embree's rtcIntersect1 is thread-safe on committed
// scenes when each call has its own RTCIntersectContext). The error record is thread-safe.
#pragma once

#include <embree3/rtcore.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "core/base/status.h"

namespace weft {

class EmbreeDevice {
 public:
  // config: Embree's device configuration string (e.g. "threads=1"); empty = defaults.
  static StatusOr<std::shared_ptr<EmbreeDevice>> Create(const std::string& config = "");
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }
  int error_count() const { return errors_.load(); }
  // The last error message ("" if none) and resets it.
  std::string TakeError();

 private:
  EmbreeDevice() = default;
  static void OnError(void* user, RTCError code, const char* message);
  RTCDevice device_ = nullptr;
  std::atomic<int> errors_{0};
  std::mutex mu_;
  std::string last_error_;  // guarded by mu_
};

// Generic move-only owner; Release is rtcReleaseScene or rtcReleaseGeometry.
template <typename H, void (*Release)(H)>
class EmbreeHandle {
 public:
  EmbreeHandle() = default;
  explicit EmbreeHandle(H h) : h_(h) {}
  ~EmbreeHandle() { reset(); }
  EmbreeHandle(const EmbreeHandle&) = delete;
  EmbreeHandle& operator=(const EmbreeHandle&) = delete;
  EmbreeHandle(EmbreeHandle&& o) noexcept : h_(o.h_) { o.h_ = nullptr; }
  EmbreeHandle& operator=(EmbreeHandle&& o) noexcept {
    if (this != &o) {
      reset();
      h_ = o.h_;
      o.h_ = nullptr;
    }
    return *this;
  }
  H get() const { return h_; }
  explicit operator bool() const { return h_ != nullptr; }
  void reset() {
    if (h_) Release(h_);
    h_ = nullptr;
  }

 private:
  H h_ = nullptr;
};

using EmbreeSceneHandle = EmbreeHandle<RTCScene, rtcReleaseScene>;
using EmbreeGeometryHandle = EmbreeHandle<RTCGeometry, rtcReleaseGeometry>;

}  // namespace weft
