#include "client/lib/client.h"

#include <grpcpp/grpcpp.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "core/io/exr_brdf.h"

namespace weft {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::unique_ptr<grpc::ClientContext> Context(milliseconds timeout) {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + timeout);
  return c;
}

bool Terminal(const v1::Job& j) {
  return j.state() == v1::Job::SUCCEEDED || j.state() == v1::Job::FAILED || j.state() == v1::Job::CANCELLED;
}

std::string RandomRequestId() {
  std::random_device rd;
  std::mt19937_64 g((static_cast<uint64_t>(rd()) << 32) ^ rd() ^
                    static_cast<uint64_t>(Clock::now().time_since_epoch().count()));
  char buf[40];
  std::snprintf(buf, sizeof buf, "weft-client-%016llx%08llx", static_cast<unsigned long long>(g()),
                static_cast<unsigned long long>(g() & 0xffffffffu));
  return buf;
}

// Sleeps a full-jitter backoff for attempt `n` (0-based) unless that would pass `end`.
bool Backoff(const ClientOptions& o, int n, Clock::time_point end, std::mt19937_64& g) {
  const double cap = std::min<double>(static_cast<double>(o.max_backoff.count()),
                                      static_cast<double>(o.initial_backoff.count()) * std::pow(2.0, n));
  const auto wait = milliseconds(static_cast<int64_t>(std::uniform_real_distribution<double>(0.0, cap)(g)));
  if (Clock::now() + wait > end) return false;
  std::this_thread::sleep_for(wait);
  return true;
}

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new()) { EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr); }
  ~Sha256() { EVP_MD_CTX_free(ctx_); }
  void Update(const char* p, size_t n) { EVP_DigestUpdate(ctx_, p, n); }
  std::string Hex() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    EVP_DigestFinal_ex(ctx_, md, &len);
    static const char* kHex = "0123456789abcdef";
    std::string s;
    for (unsigned i = 0; i < len; ++i) s += kHex[md[i] >> 4], s += kHex[md[i] & 15];
    return s;
  }

 private:
  EVP_MD_CTX* ctx_;
};

}  // namespace

std::string Sha256Hex(const std::string& data) {
  Sha256 h;
  h.Update(data.data(), data.size());
  return h.Hex();
}

Status FromGrpcStatus(const grpc::Status& s, const std::string& what) {
  if (s.ok()) return Status::Ok();
  StatusCode c = StatusCode::kInternal;
  switch (s.error_code()) {
    case grpc::StatusCode::INVALID_ARGUMENT: c = StatusCode::kInvalidArgument; break;
    case grpc::StatusCode::FAILED_PRECONDITION: c = StatusCode::kFailedPrecondition; break;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: c = StatusCode::kResourceExhausted; break;
    case grpc::StatusCode::NOT_FOUND: c = StatusCode::kNotFound; break;
    case grpc::StatusCode::ALREADY_EXISTS: c = StatusCode::kAlreadyExists; break;
    case grpc::StatusCode::CANCELLED: c = StatusCode::kCancelled; break;
    case grpc::StatusCode::DEADLINE_EXCEEDED: c = StatusCode::kDeadlineExceeded; break;
    case grpc::StatusCode::UNAVAILABLE: c = StatusCode::kUnavailable; break;
    case grpc::StatusCode::DATA_LOSS: c = StatusCode::kDataLoss; break;
    case grpc::StatusCode::OUT_OF_RANGE: c = StatusCode::kOutOfRange; break;
    default: c = StatusCode::kInternal; break;
  }
  return Status(c, what + ": " + s.error_message());
}

Client::Client(ClientOptions options) : options_(std::move(options)) {
  grpc::ChannelArguments args;
  // Reconnect quickly after a server restart (gRPC's default backoff grows to 120 s).
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetMaxReceiveMessageSize(8 << 20);
  channel_ = grpc::CreateCustomChannel(options_.address, grpc::InsecureChannelCredentials(), args);
  stub_ = v1::Weft::NewStub(channel_);
}

Client::~Client() = default;

template <typename Fn>
Status Client::Retry(const std::string& what, Fn&& attempt) {
  const auto end = Clock::now() + options_.retry_budget;
  std::mt19937_64 g(std::random_device{}());
  for (int n = 0;; ++n) {
    auto ctx = Context(options_.call_timeout);
    Status s = FromGrpcStatus(attempt(ctx.get()), what);
    if (s.code() != StatusCode::kUnavailable) return s;
    if (!Backoff(options_, n, end, g)) return s;
  }
}

StatusOr<v1::Job> Client::Submit(v1::SubmitJobRequest request) {
  if (request.request_id().empty()) request.set_request_id(RandomRequestId());
  v1::Job job;
  Status s = Retry("SubmitJob", [&](grpc::ClientContext* c) { return stub_->SubmitJob(c, request, &job); });
  if (!s.ok()) return s;
  return job;
}

StatusOr<v1::Job> Client::Submit(const v1::JobSpec& spec) {
  v1::SubmitJobRequest r;
  *r.mutable_spec() = spec;
  return Submit(std::move(r));
}

StatusOr<v1::Job> Client::Get(const std::string& name) {
  v1::GetJobRequest r;
  r.set_name(name);
  v1::Job job;
  Status s = Retry("GetJob " + name, [&](grpc::ClientContext* c) { return stub_->GetJob(c, r, &job); });
  if (!s.ok()) return s;
  return job;
}

StatusOr<v1::ListJobsResponse> Client::List(const v1::ListJobsRequest& request) {
  v1::ListJobsResponse out;
  Status s = Retry("ListJobs", [&](grpc::ClientContext* c) { return stub_->ListJobs(c, request, &out); });
  if (!s.ok()) return s;
  return out;
}

StatusOr<v1::Job> Client::Cancel(const std::string& name) {
  v1::CancelJobRequest r;
  r.set_name(name);
  v1::Job job;
  Status s = Retry("CancelJob " + name, [&](grpc::ClientContext* c) { return stub_->CancelJob(c, r, &job); });
  if (!s.ok()) return s;
  return job;
}

StatusOr<v1::CacheStats> Client::CacheStats() {
  v1::GetCacheStatsRequest r;
  v1::CacheStats out;
  Status s = Retry("GetCacheStats", [&](grpc::ClientContext* c) { return stub_->GetCacheStats(c, r, &out); });
  if (!s.ok()) return s;
  return out;
}

StatusOr<v1::EstimateResponse> Client::Estimate(const v1::EstimateRequest& r) {
  v1::EstimateResponse out;
  const double pilot_s = r.pilot_seconds() > 0 ? r.pilot_seconds() : 5.0;
  const auto extra = milliseconds(static_cast<int64_t>(1000 * (pilot_s + 120)));
  Status s = Retry("Estimate", [&](grpc::ClientContext* c) {
    c->set_deadline(std::chrono::system_clock::now() + options_.call_timeout + extra);
    return stub_->Estimate(c, r, &out);
  });
  if (!s.ok()) return s;
  return out;
}

StatusOr<v1::Job> Client::Watch(const std::string& name, const std::function<bool(const v1::JobEvent&)>& on_event,
                                const WatchOptions& wo) {
  const auto start = Clock::now();
  const bool has_limit = wo.timeout.count() > 0;
  const auto limit = start + wo.timeout;
  const int hb = std::clamp(options_.heartbeat_s, 1, 60);
  const milliseconds stall(3000 * hb + 2000);
  std::mt19937_64 g(std::random_device{}());
  v1::Job last;
  bool have_last = false;
  auto failing_since = Clock::now();
  int failures = 0;
  Status last_error;
  while (true) {
    if (wo.stop && wo.stop->load()) break;
    if (has_limit && Clock::now() >= limit) {
      return Status(StatusCode::kDeadlineExceeded, "WatchJob " + name + ": not finished within the timeout");
    }
    // One stream attempt. A helper thread cancels it on stop, stall or the overall limit.
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(10));
    v1::WatchJobRequest req;
    req.set_name(name);
    req.set_heartbeat_s(hb);
    std::mutex mu;
    auto last_event = Clock::now();
    std::atomic<bool> done{false}, stalled{false};
    std::thread guard([&] {
      while (!done.load()) {
        std::this_thread::sleep_for(milliseconds(50));
        bool cancel = (wo.stop && wo.stop->load()) || (has_limit && Clock::now() >= limit);
        {
          std::lock_guard<std::mutex> l(mu);
          if (Clock::now() - last_event > stall) stalled = true, cancel = true;
        }
        if (cancel) {
          ctx.TryCancel();
          return;
        }
      }
    });
    if (wo.streams_opened) ++*wo.streams_opened;
    auto reader = stub_->WatchJob(&ctx, req);
    v1::JobEvent ev;
    bool detached = false, got_any = false;
    while (reader->Read(&ev)) {
      {
        std::lock_guard<std::mutex> l(mu);
        last_event = Clock::now();
      }
      got_any = true;
      last = ev.job();
      have_last = true;
      if (on_event && !on_event(ev)) {
        detached = true;
        ctx.TryCancel();
        break;
      }
      if (Terminal(last)) break;
    }
    if (!detached && have_last && Terminal(last)) ctx.TryCancel();
    grpc::Status gs = reader->Finish();
    done = true;
    guard.join();
    if (detached) return last;
    if (have_last && Terminal(last)) return last;
    if (wo.stop && wo.stop->load()) break;
    Status s = FromGrpcStatus(gs, "WatchJob " + name);
    // A stream that ended cleanly before the terminal state, stalled, was cut or hit its own
    // deadline: re-attach. Errors that a retry cannot fix are returned.
    const bool retryable = gs.ok() || stalled || s.code() == StatusCode::kUnavailable ||
                           s.code() == StatusCode::kDeadlineExceeded || s.code() == StatusCode::kCancelled ||
                           s.code() == StatusCode::kInternal;
    if (!retryable) return s;
    if (got_any) failing_since = Clock::now(), failures = 0;
    last_error = s.ok() ? Status(StatusCode::kUnavailable, "WatchJob " + name + ": stream ended early") : s;
    if (Clock::now() - failing_since > options_.reattach_budget) {
      return Status(StatusCode::kUnavailable, last_error.message() + " (gave up re-attaching)");
    }
    // Wait a jittered backoff, in 50 ms slices so stop stays responsive.
    const double cap = std::min<double>(static_cast<double>(options_.max_backoff.count()),
                                        static_cast<double>(options_.initial_backoff.count()) *
                                            std::pow(2.0, std::min(failures, 16)));
    ++failures;
    const auto until = Clock::now() + milliseconds(static_cast<int64_t>(
                                          std::uniform_real_distribution<double>(0.0, cap)(g)));
    while (Clock::now() < until && !(wo.stop && wo.stop->load())) std::this_thread::sleep_for(milliseconds(10));
  }
  // Detached by stop.
  if (!have_last) {
    auto j = Get(name);
    if (!j.ok()) return j.status();
    return *j;
  }
  return last;
}

StatusOr<v1::Job> Client::Wait(const std::string& name, std::chrono::milliseconds timeout) {
  WatchOptions o;
  o.timeout = timeout;
  return Watch(name, nullptr, o);
}

Status Client::ReadFrom(const v1::ReadResultRequest& base, int64_t offset,
                        const std::function<Status(const std::string&)>& sink, int64_t* total, std::string* digest) {
  v1::ReadResultRequest req = base;
  req.set_offset(offset);
  auto ctx = Context(std::max(options_.call_timeout, milliseconds(120000)));
  auto reader = stub_->ReadResult(ctx.get(), req);
  v1::ResultChunk ch;
  int64_t at = offset;
  while (reader->Read(&ch)) {
    if (ch.offset() != at) {
      ctx->TryCancel();
      reader->Finish();
      return DataLoss("ReadResult: chunk at offset " + std::to_string(ch.offset()) + ", expected " +
                      std::to_string(at));
    }
    if ((*total >= 0 && ch.total_size() != *total) || (!digest->empty() && ch.digest() != *digest)) {
      ctx->TryCancel();
      reader->Finish();
      return DataLoss("ReadResult: the blob changed while it was being read (size or digest differs)");
    }
    *total = ch.total_size();
    *digest = ch.digest();
    WEFT_RETURN_IF_ERROR(sink(ch.data()));
    at += static_cast<int64_t>(ch.data().size());
  }
  return FromGrpcStatus(reader->Finish(), "ReadResult");
}

namespace {

// Reads a whole blob through `sink`, starting at `offset`, re-opening the stream on UNAVAILABLE
// or a cut stream from the bytes already received (`*received` is kept up to date by the sink).
template <typename ReadFn>
Status ResumableRead(const ClientOptions& o, int64_t* received, int64_t* total, ReadFn&& read_from) {
  std::mt19937_64 g(std::random_device{}());
  auto end = Clock::now() + o.retry_budget;
  for (int n = 0;; ++n) {
    const int64_t before = *received;
    Status s = read_from(*received);
    if (s.ok() && *total >= 0 && *received == *total) return s;
    if (s.ok()) s = Status(StatusCode::kUnavailable, "ReadResult: stream ended before the whole blob");
    if (s.code() != StatusCode::kUnavailable && s.code() != StatusCode::kCancelled &&
        s.code() != StatusCode::kDeadlineExceeded) {
      return s;
    }
    if (*received > before) end = Clock::now() + o.retry_budget, n = 0;  // progress: fresh budget
    if (!Backoff(o, n, end, g)) return s;
  }
}

v1::ReadResultRequest BlobRequest(const std::string& name, v1::ResultBlob blob, const std::string& digest) {
  v1::ReadResultRequest r;
  if (!digest.empty()) r.set_digest(digest);
  else r.set_name(name), r.set_blob(blob);
  return r;
}

}  // namespace

StatusOr<std::string> Client::ReadBlob(const std::string& name, v1::ResultBlob blob, const std::string& digest) {
  const auto base = BlobRequest(name, blob, digest);
  std::string data;
  int64_t received = 0, total = -1;
  std::string dig;
  Status s = ResumableRead(options_, &received, &total, [&](int64_t off) {
    return ReadFrom(base, off,
                    [&](const std::string& d) {
                      data += d;
                      received += static_cast<int64_t>(d.size());
                      return Status::Ok();
                    },
                    &total, &dig);
  });
  if (!s.ok()) return s;
  const std::string got = Sha256Hex(data);
  if (got != dig) return DataLoss("ReadResult: SHA-256 " + got + " differs from the server's " + dig);
  return data;
}

Status Client::Download(const std::string& name, v1::ResultBlob blob, const std::string& path) {
  namespace fs = std::filesystem;
  const std::string part = path + ".part";
  std::error_code ec;
  int64_t received = fs::exists(part, ec) ? static_cast<int64_t>(fs::file_size(part, ec)) : 0;
  if (ec) received = 0;
  const auto base = BlobRequest(name, blob, "");
  int64_t total = -1;
  std::string dig;
  {
    std::ofstream out(part, std::ios::binary | std::ios::app);
    if (!out) return Status(StatusCode::kUnavailable, part + ": cannot open for writing");
    Status s = ResumableRead(options_, &received, &total, [&](int64_t off) {
      return ReadFrom(base, off,
                      [&](const std::string& d) -> Status {
                        out.write(d.data(), static_cast<std::streamsize>(d.size()));
                        out.flush();
                        if (!out) return Status(StatusCode::kOutOfRange, part + ": write failed");
                        received += static_cast<int64_t>(d.size());
                        return Status::Ok();
                      },
                      &total, &dig);
    });
    if (!s.ok()) {
      // A resume offset past the end (a stale partial file) is not worth keeping.
      if (s.code() == StatusCode::kInvalidArgument || s.code() == StatusCode::kOutOfRange) fs::remove(part, ec);
      return s;
    }
  }
  // Verify the whole file (including a resumed prefix).
  Sha256 h;
  {
    std::ifstream in(part, std::ios::binary);
    std::vector<char> buf(1 << 16);
    while (in) {
      in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      h.Update(buf.data(), static_cast<size_t>(in.gcount()));
    }
  }
  const std::string got = h.Hex();
  if (got != dig) {
    fs::remove(part, ec);
    return DataLoss(path + ": SHA-256 " + got + " differs from the server's " + dig + " (partial file removed)");
  }
  fs::rename(part, path, ec);
  if (ec) return Status(StatusCode::kOutOfRange, path + ": cannot rename into place: " + ec.message());
  return Status::Ok();
}

StatusOr<TabulatedBrdf> Client::FetchBrdf(const std::string& name) {
  auto bytes = ReadBlob(name, v1::EXR);
  if (!bytes.ok()) return bytes.status();
  return ReadBrdfExrFromMemory(*bytes, name + " (EXR)");
}

}  // namespace weft
