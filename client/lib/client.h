// weft::Client: the C++ client of weftd (proto/weft/v1/service.proto, docs/client.md).
//
// Every call has a deadline (ClientOptions::call_timeout for unary calls; streams are bounded per
// attempt and re-opened). UNAVAILABLE (server down, restarting, storage busy) is retried with
// exponential backoff and full jitter, bounded by ClientOptions::retry_budget. Other errors are
// returned at once. Submit always carries a request_id (a random one if the caller gave none), so
// a retried submit never creates a second job.
//
// Watch follows a job to its end and re-attaches by name after a dropped stream, a stalled stream
// (no event for 3 heartbeats + 2 s) or a server restart, for up to ClientOptions::reattach_budget
// of continuous failure: the callback sees a pause, not an error. Closing a watch (the callback
// returns false, or WatchOptions::stop becomes true) never cancels the job.
//
// Errors: weft::Status; gRPC codes are mapped once (FromGrpcStatus). Messages name what failed.
// Thread safety: a Client may be shared by threads; calls are independent (one gRPC channel).
// Ownership: the Client owns its channel; callbacks run on the calling thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/base/status.h"
#include "core/brdf/tabulated_brdf.h"
#include "weft/v1/service.grpc.pb.h"

namespace grpc {
class Status;
}

namespace weft {

struct ClientOptions {
  std::string address = "127.0.0.1:50051";  // host:port of weftd
  // Deadline of each unary call attempt.
  std::chrono::milliseconds call_timeout{30000};
  // UNAVAILABLE retries: backoff starts at initial_backoff, multiplies by 2 per attempt up to
  // max_backoff, each wait uniform in [0, backoff] (full jitter); retrying stops once the
  // total time spent on one call exceeds retry_budget.
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{2000};
  std::chrono::milliseconds retry_budget{10000};
  // Watch: continuous time without a working stream before Watch gives up (UNAVAILABLE).
  std::chrono::milliseconds reattach_budget{120000};
  // Watch: heartbeat period asked of the server, seconds in [1, 60].
  int heartbeat_s = 2;
};

// gRPC status -> weft::Status (the one mapping; UNAVAILABLE stays UNAVAILABLE etc.).
Status FromGrpcStatus(const grpc::Status& status, const std::string& what);

struct WatchOptions {
  // Polled every 50 ms; when it becomes true Watch returns the last job seen with ok status
  // (detach). nullptr: never.
  const std::atomic<bool>* stop = nullptr;
  // Overall limit; 0: none. Exceeding it returns DEADLINE_EXCEEDED.
  std::chrono::milliseconds timeout{0};
  // Diagnostics: if set, incremented for every WatchJob stream opened (1 + re-attaches).
  std::atomic<int>* streams_opened = nullptr;
};

class Client {
 public:
  explicit Client(ClientOptions options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const ClientOptions& options() const { return options_; }

  // SubmitJob. An empty request_id is replaced by a random one (idempotent retries).
  StatusOr<v1::Job> Submit(v1::SubmitJobRequest request);
  StatusOr<v1::Job> Submit(const v1::JobSpec& spec);
  StatusOr<v1::Job> Get(const std::string& name);
  StatusOr<v1::ListJobsResponse> List(const v1::ListJobsRequest& request);
  StatusOr<v1::Job> Cancel(const std::string& name);
  StatusOr<v1::CacheStats> CacheStats();
  // Estimate: the server runs a pilot of the job and predicts photons and wall time for the target
  // on its workers (docs/accuracy.md). The deadline is call_timeout plus the pilot's seconds
  // (unset: 5) plus 120 s for the job's preparation (Mie tables).
  StatusOr<v1::EstimateResponse> Estimate(const v1::EstimateRequest& request);

  // Follows `name` until it is terminal; calls on_event for every event (snapshots, changes and
  // heartbeats; after a re-attach the first event is a fresh snapshot). on_event returning false
  // detaches. Returns the last job seen: terminal unless detached (stop / false).
  StatusOr<v1::Job> Watch(const std::string& name, const std::function<bool(const v1::JobEvent&)>& on_event,
                          const WatchOptions& options = {});
  // Watch without a callback: the terminal job, or DEADLINE_EXCEEDED after `timeout` (0: none).
  StatusOr<v1::Job> Wait(const std::string& name, std::chrono::milliseconds timeout = std::chrono::milliseconds(0));

  // Reads one blob (by job name + blob kind, or by digest if `digest` is non-empty) into memory,
  // resuming from the bytes already received after a dropped stream; checks size and SHA-256.
  StatusOr<std::string> ReadBlob(const std::string& name, v1::ResultBlob blob, const std::string& digest = "");
  // The same into `path`: bytes go to `path.part`, which is resumed if it exists (a previous
  // interrupted download of the same blob), then verified against the digest and renamed to
  // `path`. A failed digest check deletes the partial file and returns DATA_LOSS.
  Status Download(const std::string& name, v1::ResultBlob blob, const std::string& path);
  // The job's EXR, read straight into a TabulatedBrdf (core/io, from memory).
  StatusOr<TabulatedBrdf> FetchBrdf(const std::string& name);

 private:
  template <typename Fn>
  Status Retry(const std::string& what, Fn&& attempt);
  // One ReadResult stream from `offset`; appends to `sink`; sets total/digest.
  Status ReadFrom(const v1::ReadResultRequest& base, int64_t offset,
                  const std::function<Status(const std::string&)>& sink, int64_t* total, std::string* digest);

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Weft::Stub> stub_;
};

// Lowercase hex SHA-256 of `data` (OpenSSL).
std::string Sha256Hex(const std::string& data);

}  // namespace weft
