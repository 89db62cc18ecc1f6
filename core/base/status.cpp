#include "core/base/status.h"

namespace weft {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "OK";
    case StatusCode::kInvalidArgument: return "INVALID_ARGUMENT";
    case StatusCode::kFailedPrecondition: return "FAILED_PRECONDITION";
    case StatusCode::kResourceExhausted: return "RESOURCE_EXHAUSTED";
    case StatusCode::kNotFound: return "NOT_FOUND";
    case StatusCode::kAlreadyExists: return "ALREADY_EXISTS";
    case StatusCode::kCancelled: return "CANCELLED";
    case StatusCode::kDeadlineExceeded: return "DEADLINE_EXCEEDED";
    case StatusCode::kUnavailable: return "UNAVAILABLE";
    case StatusCode::kDataLoss: return "DATA_LOSS";
    case StatusCode::kOutOfRange: return "OUT_OF_RANGE";
    case StatusCode::kInternal: return "INTERNAL";
  }
  return "UNKNOWN";
}

std::string Status::ToString() const {
  if (ok()) return "OK";
  return std::string(StatusCodeName(code_)) + ": " + message_;
}

Status InvalidArgument(const std::string& field, const std::string& why) {
  return Status(StatusCode::kInvalidArgument, field + ": " + why);
}
Status FailedPrecondition(const std::string& why) { return Status(StatusCode::kFailedPrecondition, why); }
Status ResourceExhausted(const std::string& why) { return Status(StatusCode::kResourceExhausted, why); }
Status NotFound(const std::string& why) { return Status(StatusCode::kNotFound, why); }
Status Internal(const std::string& why) { return Status(StatusCode::kInternal, why); }
Status DataLoss(const std::string& why) { return Status(StatusCode::kDataLoss, why); }
Status Cancelled(const std::string& why) { return Status(StatusCode::kCancelled, why); }

}  // namespace weft
