// weftd's options: command-line flags and an optional config file with the same names
// ("key = value" per line, '#' comments; flags given on the command line win).
// Thread safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft::server {

struct WeftdOptions {
  std::string listen = "127.0.0.1:50051";  // host:port; port 0 picks a free port (printed)
  std::string port_file;                   // if set, the bound port is written there (tests)
  std::string data_dir = "weftd-data";
  int workers = 0;                         // 0 = all cores
  int64_t cache_max_bytes = 0;             // 0 = unlimited
  int64_t max_request_bytes = 4 << 20;     // gRPC max receive message size
  uint64_t max_photons_per_job = 10'000'000'000ull;
  int64_t max_queued_jobs = 10000;
  uint64_t photons_per_task = 262144;
  int64_t checkpoint_ms = 2000;            // in-task checkpoint interval (thread jobs)
  std::string log_level = "info";          // spdlog level name
  std::string config;                      // config file path (read first)
};

// Parses argv (argv[0] skipped). InvalidArgument("--flag", why) on a bad flag or value;
// a --help request gives OutOfRange with the usage text as message.
StatusOr<WeftdOptions> ParseWeftdOptions(const std::vector<std::string>& args);
std::string WeftdUsage();

}  // namespace weft::server
