// WeftServiceImpl: the gRPC face of JobManager (style.md item 1: validate -> call -> map once with
// ToGrpcStatus). Streams: WatchJob polls JobManager::WaitForChange and sends a snapshot when the
// job's state or progress changed, or a heartbeat; ReadResult sends chunks of at most 1 MiB.
// Thread safety: gRPC calls the methods concurrently; all state is in JobManager (thread-safe).
#pragma once

#include <chrono>

#include "server/service/job_manager.h"
#include "weft/v1/service.grpc.pb.h"

namespace weft::server {

inline constexpr int64_t kResultChunkBytes = 1 << 20;

class WeftServiceImpl final : public weft::v1::Weft::Service {
 public:
  explicit WeftServiceImpl(JobManager* manager) : manager_(manager) {}  // not owned

  grpc::Status SubmitJob(grpc::ServerContext*, const weft::v1::SubmitJobRequest*, weft::v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const weft::v1::GetJobRequest*, weft::v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const weft::v1::ListJobsRequest*, weft::v1::ListJobsResponse*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const weft::v1::CancelJobRequest*, weft::v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const weft::v1::WatchJobRequest*,
                        grpc::ServerWriter<weft::v1::JobEvent>*) override;
  grpc::Status ReadResult(grpc::ServerContext*, const weft::v1::ReadResultRequest*,
                          grpc::ServerWriter<weft::v1::ResultChunk>*) override;
  grpc::Status GetCacheStats(grpc::ServerContext*, const weft::v1::GetCacheStatsRequest*,
                             weft::v1::CacheStats*) override;
  // Runs the pilot on the calling gRPC thread (seconds; server/service/estimate.h).
  grpc::Status Estimate(grpc::ServerContext*, const weft::v1::EstimateRequest*, weft::v1::EstimateResponse*) override;

 private:
  JobManager* const manager_;
};

}  // namespace weft::server
