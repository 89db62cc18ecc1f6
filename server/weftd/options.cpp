#include "server/weftd/options.h"

#include <charconv>
#include <fstream>
#include <map>
#include <sstream>

namespace weft::server {
namespace {

Status SetOne(WeftdOptions& o, const std::string& key, const std::string& value, const std::string& where) {
  const std::string field = where + key;
  auto to_i64 = [&](int64_t* out, int64_t lo) -> Status {
    int64_t v = 0;
    auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || p != value.data() + value.size() || v < lo)
      return InvalidArgument(field, "must be an integer >= " + std::to_string(lo) + ", got '" + value + "'");
    *out = v;
    return Status::Ok();
  };
  int64_t v = 0;
  if (key == "listen") {
    if (value.find(':') == std::string::npos) return InvalidArgument(field, "must be host:port, got '" + value + "'");
    o.listen = value;
  } else if (key == "port-file") {
    o.port_file = value;
  } else if (key == "data-dir") {
    if (value.empty()) return InvalidArgument(field, "must not be empty");
    o.data_dir = value;
  } else if (key == "workers") {
    WEFT_RETURN_IF_ERROR(to_i64(&v, 0));
    if (v > 1024) return InvalidArgument(field, "must be <= 1024");
    o.workers = static_cast<int>(v);
  } else if (key == "cache-max-bytes") {
    WEFT_RETURN_IF_ERROR(to_i64(&o.cache_max_bytes, 0));
  } else if (key == "max-request-bytes") {
    WEFT_RETURN_IF_ERROR(to_i64(&o.max_request_bytes, 1024));
  } else if (key == "max-photons-per-job") {
    WEFT_RETURN_IF_ERROR(to_i64(&v, 16));
    o.max_photons_per_job = static_cast<uint64_t>(v);
  } else if (key == "max-queued-jobs") {
    WEFT_RETURN_IF_ERROR(to_i64(&o.max_queued_jobs, 1));
  } else if (key == "photons-per-task") {
    WEFT_RETURN_IF_ERROR(to_i64(&v, 16));
    o.photons_per_task = static_cast<uint64_t>(v);
  } else if (key == "checkpoint-ms") {
    WEFT_RETURN_IF_ERROR(to_i64(&o.checkpoint_ms, 50));
    if (o.checkpoint_ms > 3'600'000) return InvalidArgument(field, "must be <= 3600000 (an hour)");
  } else if (key == "log-level") {
    static const char* kLevels[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};
    bool ok = false;
    for (const char* l : kLevels) ok = ok || value == l;
    if (!ok) return InvalidArgument(field, "must be one of trace, debug, info, warn, error, critical, off");
    o.log_level = value;
  } else {
    return InvalidArgument(where + key, "unknown option (weftd --help lists them)");
  }
  return Status::Ok();
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

}  // namespace

std::string WeftdUsage() {
  return "usage: weftd [--listen HOST:PORT] [--data-dir DIR] [--workers N] [--cache-max-bytes B]\n"
         "             [--max-request-bytes B] [--max-photons-per-job N] [--max-queued-jobs N]\n"
         "             [--photons-per-task N] [--checkpoint-ms MS] [--port-file PATH] [--log-level L]\n"
         "             [--config FILE]\n"
         "  --listen               address to serve on (default 127.0.0.1:50051; port 0: any free port,\n"
         "                         printed as 'listening on HOST:PORT')\n"
         "  --data-dir             jobs.sqlite, blobs/, cache/ live here (default ./weftd-data)\n"
         "  --workers              worker threads (default 0 = all cores)\n"
         "  --cache-max-bytes      cap of stored result blobs, LRU eviction (default 0 = unlimited)\n"
         "  --max-request-bytes    largest accepted request (default 4194304)\n"
         "  --max-photons-per-job  larger photon budgets are refused (default 1e10)\n"
         "  --max-queued-jobs      queued + running jobs accepted (default 10000)\n"
         "  --photons-per-task     task size: progress step, cancel and crash granularity (default 262144)\n"
         "  --checkpoint-ms        a running thread task saves its state this often: at most this much\n"
         "                         work per worker is redone after a crash (default 2000, >= 50)\n"
         "  --port-file            write the bound port to this file once listening\n"
         "  --log-level            trace|debug|info|warn|error|critical|off (default info)\n"
         "  --config               file of 'name = value' lines with the names above; flags win\n";
}

StatusOr<WeftdOptions> ParseWeftdOptions(const std::vector<std::string>& args) {
  std::vector<std::pair<std::string, std::string>> flags;
  std::string config;
  for (size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    if (a == "--help" || a == "-h") return Status(StatusCode::kOutOfRange, WeftdUsage());
    if (a.rfind("--", 0) != 0) return InvalidArgument(a, "unexpected argument (weftd takes only --flags)");
    a = a.substr(2);
    std::string value;
    const size_t eq = a.find('=');
    if (eq != std::string::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
    } else {
      if (i + 1 >= args.size()) return InvalidArgument("--" + a, "needs a value");
      value = args[++i];
    }
    if (a == "config") config = value;
    else flags.emplace_back(a, value);
  }
  WeftdOptions o;
  o.config = config;
  if (!config.empty()) {
    std::ifstream in(config);
    if (!in) return InvalidArgument("--config", "cannot read '" + config + "'");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line = line.substr(0, hash);
      line = Trim(line);
      if (line.empty()) continue;
      const size_t eq = line.find('=');
      if (eq == std::string::npos)
        return InvalidArgument(config + ":" + std::to_string(n), "expected 'name = value'");
      WEFT_RETURN_IF_ERROR(SetOne(o, Trim(line.substr(0, eq)), Trim(line.substr(eq + 1)), config + ": "));
    }
  }
  for (const auto& [k, v] : flags) WEFT_RETURN_IF_ERROR(SetOne(o, k, v, "--"));
  return o;
}

}  // namespace weft::server
