#include "server/service/weft_service.h"

#include <google/protobuf/util/message_differencer.h>

#include "server/service/estimate.h"
#include "server/service/grpc_status.h"

namespace weft::server {
namespace {

template <class T>
grpc::Status Reply(StatusOr<T> r, T* out) {
  if (!r.ok()) return ToGrpcStatus(r.status());
  *out = std::move(r).value();
  return grpc::Status::OK;
}

bool Terminal(weft::v1::Job::State s) {
  return s == weft::v1::Job::SUCCEEDED || s == weft::v1::Job::FAILED || s == weft::v1::Job::CANCELLED;
}

}  // namespace

grpc::Status WeftServiceImpl::SubmitJob(grpc::ServerContext*, const weft::v1::SubmitJobRequest* req,
                                        weft::v1::Job* out) {
  return Reply(manager_->Submit(*req), out);
}

grpc::Status WeftServiceImpl::GetJob(grpc::ServerContext*, const weft::v1::GetJobRequest* req, weft::v1::Job* out) {
  return Reply(manager_->Get(req->name()), out);
}

grpc::Status WeftServiceImpl::ListJobs(grpc::ServerContext*, const weft::v1::ListJobsRequest* req,
                                       weft::v1::ListJobsResponse* out) {
  return Reply(manager_->List(*req), out);
}

grpc::Status WeftServiceImpl::CancelJob(grpc::ServerContext*, const weft::v1::CancelJobRequest* req,
                                        weft::v1::Job* out) {
  return Reply(manager_->Cancel(req->name()), out);
}

grpc::Status WeftServiceImpl::WatchJob(grpc::ServerContext* ctx, const weft::v1::WatchJobRequest* req,
                                       grpc::ServerWriter<weft::v1::JobEvent>* writer) {
  if (req->heartbeat_s() < 0 || req->heartbeat_s() > 60)
    return ToGrpcStatus(InvalidArgument("heartbeat_s", "must be in [1, 60] (0: 5)"));
  const auto heartbeat = std::chrono::seconds(req->heartbeat_s() == 0 ? 5 : req->heartbeat_s());
  uint64_t seen = manager_->version();
  auto job = manager_->Get(req->name());
  if (!job.ok()) return ToGrpcStatus(job.status());
  weft::v1::JobEvent ev;
  *ev.mutable_job() = *job;
  if (!writer->Write(ev)) return grpc::Status::OK;  // the client went away; the job goes on
  auto last_sent = std::chrono::steady_clock::now();
  while (!Terminal(ev.job().state())) {
    if (ctx->IsCancelled()) return grpc::Status::OK;
    if (manager_->stopping())
      return grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down; re-attach with WatchJob");
    const uint64_t v = manager_->WaitForChange(seen, std::chrono::milliseconds(200));
    const auto now = std::chrono::steady_clock::now();
    if (v != seen) {
      seen = v;
      auto next = manager_->Get(req->name());
      if (!next.ok()) return ToGrpcStatus(next.status());
      // update_time and eta move on their own; send when state or progress counters changed.
      weft::v1::Job a = *next, b = ev.job();
      a.mutable_progress()->set_eta_s(0);
      b.mutable_progress()->set_eta_s(0);
      if (!google::protobuf::util::MessageDifferencer::Equals(a, b)) {
        *ev.mutable_job() = std::move(next).value();
        ev.set_heartbeat(false);
        if (!writer->Write(ev)) return grpc::Status::OK;
        last_sent = now;
        continue;
      }
    }
    if (now - last_sent >= heartbeat) {
      ev.set_heartbeat(true);
      if (!writer->Write(ev)) return grpc::Status::OK;
      last_sent = now;
    }
  }
  return grpc::Status::OK;
}

grpc::Status WeftServiceImpl::ReadResult(grpc::ServerContext* ctx, const weft::v1::ReadResultRequest* req,
                                         grpc::ServerWriter<weft::v1::ResultChunk>* writer) {
  auto blob = manager_->ReadResult(*req);
  if (!blob.ok()) return ToGrpcStatus(blob.status());
  const int64_t size = static_cast<int64_t>(blob->bytes.size());
  int64_t off = req->offset();
  do {
    if (ctx->IsCancelled()) return grpc::Status::OK;
    const int64_t n = std::min<int64_t>(kResultChunkBytes, size - off);
    weft::v1::ResultChunk c;
    c.set_offset(off);
    c.set_data(blob->bytes.substr(static_cast<size_t>(off), static_cast<size_t>(n)));
    c.set_total_size(size);
    c.set_digest(blob->digest);
    if (!writer->Write(c)) return grpc::Status::OK;
    off += n;
  } while (off < size);
  return grpc::Status::OK;
}

grpc::Status WeftServiceImpl::GetCacheStats(grpc::ServerContext*, const weft::v1::GetCacheStatsRequest*,
                                            weft::v1::CacheStats* out) {
  *out = manager_->CacheStats();
  return grpc::Status::OK;
}

grpc::Status WeftServiceImpl::Estimate(grpc::ServerContext*, const weft::v1::EstimateRequest* req,
                                       weft::v1::EstimateResponse* out) {
  if (manager_->stopping())
    return grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down");
  return Reply(EstimateJob(*req, manager_->workers(), manager_->photons_per_task()), out);
}

}  // namespace weft::server
