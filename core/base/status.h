// Status and StatusOr: how core/ reports errors. No exceptions cross a core/ API; the server maps
// StatusCode to gRPC codes in one place, and the CLI to exit codes.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace weft {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // the input is wrong; the message names the field and says why
  kFailedPrecondition,  // the input is valid but the system is not in a state to act on it
  kResourceExhausted,   // a limit (size, photon budget, queue length) was hit
  kNotFound,
  kAlreadyExists,
  kCancelled,
  kDeadlineExceeded,
  kUnavailable,
  kDataLoss,            // stored data failed its integrity check
  kOutOfRange,
  kInternal,            // a bug: an invariant was broken
};

const char* StatusCodeName(StatusCode code);

class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "INVALID_ARGUMENT: medium.particles[0].radius_um: must be > 0, got -1".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// Field-naming constructors: `field` is the path of the offending input (a JSON path or a flag),
// `why` says what is wrong with it.
Status InvalidArgument(const std::string& field, const std::string& why);
Status FailedPrecondition(const std::string& why);
Status ResourceExhausted(const std::string& why);
Status NotFound(const std::string& why);
Status Internal(const std::string& why);
Status DataLoss(const std::string& why);
Status Cancelled(const std::string& why);

template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  StatusOr(Status status) : v_(std::move(status)) { assert(!std::get<Status>(v_).ok()); }  // NOLINT

  bool ok() const { return std::holds_alternative<T>(v_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace weft

#define WEFT_RETURN_IF_ERROR(expr)             \
  do {                                         \
    ::weft::Status weft_status_ = (expr);      \
    if (!weft_status_.ok()) return weft_status_; \
  } while (0)
