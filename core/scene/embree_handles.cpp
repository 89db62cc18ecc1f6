#include "core/scene/embree_handles.h"

namespace weft {

StatusOr<std::shared_ptr<EmbreeDevice>> EmbreeDevice::Create(const std::string& config) {
  std::shared_ptr<EmbreeDevice> d(new EmbreeDevice());
  d->device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!d->device_) {
    return Status(StatusCode::kInternal, "embree: rtcNewDevice failed (error " +
                                             std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  }
  rtcSetDeviceErrorFunction(d->device_, &EmbreeDevice::OnError, d.get());
  return d;
}

EmbreeDevice::~EmbreeDevice() {
  if (device_) rtcReleaseDevice(device_);
}

void EmbreeDevice::OnError(void* user, RTCError code, const char* message) {
  auto* self = static_cast<EmbreeDevice*>(user);
  self->errors_.fetch_add(1);
  std::lock_guard<std::mutex> lock(self->mu_);
  self->last_error_ = "embree error " + std::to_string(static_cast<int>(code)) + ": " +
                      (message ? message : "(no message)");
}

std::string EmbreeDevice::TakeError() {
  std::lock_guard<std::mutex> lock(mu_);
  std::string e;
  e.swap(last_error_);
  return e;
}

}  // namespace weft
