#include "client/cli/remote.h"

#include <google/protobuf/util/json_util.h>
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace weft::cli {
namespace {

std::atomic<bool> g_interrupted{false};

void OnSigint(int) {
  g_interrupted.store(true);
  signal(SIGINT, SIG_DFL);  // a second Ctrl-C kills
}

std::string Percent(double rel) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g %%", 100.0 * rel);
  return b;
}

}  // namespace

std::vector<FlagSpec> RemoteFlags(std::vector<FlagSpec> own) {
  own.push_back({"server", true, "weftd address HOST:PORT (else $WEFT_SERVER, else 127.0.0.1:50051)", ""});
  own.push_back({"json", false, "print the result as JSON (Protobuf JSON mapping, snake_case) on stdout", ""});
  own.push_back({"retry-s", true, "keep retrying an unreachable server for this many seconds", "5"});
  return own;
}

std::string ServerAddress(const Args& args) {
  if (args.Has("server") && !args.Get("server").empty()) return args.Get("server");
  const char* env = std::getenv("WEFT_SERVER");
  if (env && *env) return env;
  return kDefaultServer;
}

std::unique_ptr<Client> MakeClient(const std::string& command, const Args& args) {
  auto retry = args.GetDouble("retry-s");
  if (!retry) return nullptr;
  if (*retry < 0 || *retry > 3600) {
    BadInput(command, "--retry-s: must be in [0, 3600] seconds, got " + args.Get("retry-s"));
    return nullptr;
  }
  ClientOptions o;
  o.address = ServerAddress(args);
  o.retry_budget = std::chrono::milliseconds(static_cast<int64_t>(*retry * 1000));
  o.reattach_budget = std::max(o.reattach_budget, o.retry_budget);
  return std::make_unique<Client>(o);
}

std::string JobName(const std::string& arg) { return arg.rfind("jobs/", 0) == 0 ? arg : "jobs/" + arg; }

int ReportError(const std::string& command, const Status& s, const std::string& address) {
  std::string hint;
  int code = kExitFailed;
  switch (s.code()) {
    case StatusCode::kUnavailable:
    case StatusCode::kDeadlineExceeded:
      code = kExitUnreachable;
      hint = "cannot reach weftd at " + address + " (" + s.message() +
             "); start it (weftd --listen " + address + ") or point --server / WEFT_SERVER at it";
      break;
    case StatusCode::kInvalidArgument:
    case StatusCode::kAlreadyExists:
    case StatusCode::kResourceExhausted:
      code = kExitBadInput;
      hint = s.message() + "; fix the request and retry";
      break;
    case StatusCode::kNotFound:
      code = kExitBadInput;
      hint = s.message() + "; `weft ls` lists the jobs this server knows";
      break;
    case StatusCode::kDataLoss:
      code = kExitIo;
      hint = s.message() + "; retry (a corrupt cached result is recomputed on the next submit)";
      break;
    case StatusCode::kOutOfRange:
      code = kExitIo;
      hint = s.message();
      break;
    default:
      hint = s.message();
  }
  std::cerr << "weft " << command << ": " << hint << "\n";
  return code;
}

bool IsTerminal(const v1::Job& j) {
  return j.state() == v1::Job::SUCCEEDED || j.state() == v1::Job::FAILED || j.state() == v1::Job::CANCELLED;
}

int ExitForJob(const v1::Job& j) {
  switch (j.state()) {
    case v1::Job::SUCCEEDED: return kExitOk;
    case v1::Job::CANCELLED: return kExitCancelled;
    default: return kExitFailed;
  }
}

std::string ToJson(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  o.add_whitespace = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out, o);
  return out;
}

std::string StateName(v1::Job::State s) {
  switch (s) {
    case v1::Job::QUEUED: return "queued";
    case v1::Job::RUNNING: return "running";
    case v1::Job::SUCCEEDED: return "succeeded";
    case v1::Job::FAILED: return "failed";
    case v1::Job::CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

std::string JobSummaryLine(const v1::Job& j) {
  std::ostringstream s;
  s << j.name() << " " << StateName(j.state());
  if (j.state() == v1::Job::SUCCEEDED) {
    s << ": " << j.result().photons() << " photons, error " << Percent(j.result().error_estimate());
    if (j.cache_hit()) s << ", from the cache";
  } else if (!j.error().empty()) {
    s << ": " << j.error();
  } else {
    const auto& p = j.progress();
    s << ": " << p.photons_traced() << " of " << p.photons_planned() << " photons, tasks " << p.tasks_done()
      << "/" << p.tasks_total();
  }
  return s.str();
}

const std::atomic<bool>* InstallInterruptFlag() {
  g_interrupted.store(false);
  struct sigaction sa {};
  sa.sa_handler = OnSigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  return &g_interrupted;
}

void RemoveInterruptFlag() { signal(SIGINT, SIG_DFL); }

}  // namespace weft::cli
