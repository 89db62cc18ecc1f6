// `weft cache stats`: the server's result cache (entries, bytes against the cap, hits, misses,
// joins, evictions, corrupt blobs dropped).
#include <cstdio>
#include <iostream>

#include "client/cli/remote.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "cache stats";

int Run(const Args& args) {
  if (!args.positional.empty()) return BadInput(kName, "takes no arguments");
  auto client = MakeClient(kName, args);
  if (!client) return kExitBadInput;
  auto st = client->CacheStats();
  if (!st.ok()) return ReportError(kName, st.status(), client->options().address);
  if (args.Has("json")) {
    std::cout << ToJson(*st);
    return kExitOk;
  }
  const auto total = st->hits() + st->misses() + st->joins();
  std::printf("entries        %lld\n", static_cast<long long>(st->entries()));
  std::printf("bytes          %lld of %s\n", static_cast<long long>(st->bytes()),
              st->capacity_bytes() ? std::to_string(st->capacity_bytes()).c_str() : "unlimited");
  std::printf("hits           %lld%s\n", static_cast<long long>(st->hits()),
              total ? (" (" + std::to_string(100 * st->hits() / total) + " % of submits)").c_str() : "");
  std::printf("misses         %lld\n", static_cast<long long>(st->misses()));
  std::printf("joins          %lld\n", static_cast<long long>(st->joins()));
  std::printf("evictions      %lld\n", static_cast<long long>(st->evictions()));
  std::printf("corrupt drops  %lld\n", static_cast<long long>(st->corrupt_drops()));
  return kExitOk;
}

Command MakeCacheStatsCommand() {
  Command c;
  c.name = kName;
  c.summary = "the server's result cache statistics";
  c.usage = "weft cache stats [--json]";
  c.flags = RemoteFlags({});
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeCacheStatsCommand);

}  // namespace weft::cli
