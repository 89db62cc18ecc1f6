// The one mapping from weft::Status to grpc::Status (style.md item 1; after tensorflow/serving
// grpc_status_util). Codes map one to one by name; the message is kept as it is, so a client sees
// the field path and the reason ("spec.thread.radius_um: must be > 0, got -1").
// Thread safety: pure function.
#pragma once

#include <grpcpp/grpcpp.h>

#include "core/base/status.h"

namespace weft::server {

grpc::Status ToGrpcStatus(const Status& status);
grpc::StatusCode ToGrpcCode(StatusCode code);

}  // namespace weft::server
