// `weft ls`: the server's jobs, newest first, one line each (or --json: the ListJobsResponse).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <iostream>

#include "client/cli/remote.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "ls";

int Run(const Args& args) {
  if (!args.positional.empty()) return BadInput(kName, "takes no arguments (filters are --state and --label)");
  v1::ListJobsRequest req;
  const std::string state = args.Get("state");
  if (!state.empty()) {
    v1::Job::State s;
    std::string upper;
    for (char ch : state) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    if (!v1::Job::State_Parse(upper, &s) || s == v1::Job::STATE_UNSPECIFIED) {
      return BadInput(kName, "--state: must be queued, running, succeeded, failed or cancelled, got '" + state + "'");
    }
    req.set_state(s);
  }
  const std::string label = args.Get("label");
  if (!label.empty()) {
    const auto eq = label.find('=');
    req.set_label_key(label.substr(0, eq));
    if (eq != std::string::npos) req.set_label_value(label.substr(eq + 1));
  }
  auto limit = args.GetInt("limit");
  if (!limit) return kExitBadInput;
  if (*limit < 1 || *limit > 100000) return BadInput(kName, "--limit: must be in [1, 100000], got " + args.Get("limit"));
  auto client = MakeClient(kName, args);
  if (!client) return kExitBadInput;
  v1::ListJobsResponse all;
  // Page through until `limit` jobs or the last page.
  while (all.jobs_size() < *limit) {
    req.set_page_size(static_cast<int32_t>(std::min<long long>(1000, *limit - all.jobs_size())));
    auto page = client->List(req);
    if (!page.ok()) return ReportError(kName, page.status(), client->options().address);
    for (auto& j : *page->mutable_jobs()) *all.add_jobs() = std::move(j);
    if (page->next_page_token().empty()) break;
    req.set_page_token(page->next_page_token());
    all.set_next_page_token(page->next_page_token());
  }
  if (all.jobs_size() >= *limit && req.page_token().empty()) all.clear_next_page_token();
  if (args.Has("json")) {
    std::cout << ToJson(all);
    return kExitOk;
  }
  std::printf("%-39s %-10s %6s %14s %-6s %s\n", "NAME", "STATE", "DONE", "PHOTONS", "CACHE", "DISPLAY NAME");
  for (const auto& j : all.jobs()) {
    const auto& p = j.progress();
    const double frac = j.state() == v1::Job::SUCCEEDED ? 1.0
                        : p.photons_planned() ? double(p.photons_traced()) / double(p.photons_planned())
                                              : 0.0;
    const unsigned long long photons = j.state() == v1::Job::SUCCEEDED ? j.result().photons() : p.photons_traced();
    std::printf("%-39s %-10s %5.0f%% %14llu %-6s %s\n", j.name().c_str(), StateName(j.state()).c_str(), 100 * frac,
                photons, j.cache_hit() ? "hit" : "-", j.display_name().c_str());
  }
  if (all.jobs().empty()) std::printf("(no jobs)\n");
  return kExitOk;
}

Command MakeLsCommand() {
  Command c;
  c.name = kName;
  c.summary = "list the server's jobs, newest first";
  c.usage = "weft ls [--state STATE] [--label KEY[=VALUE]] [--limit N] [--json]";
  c.flags = RemoteFlags({{"state", true, "only jobs in this state (queued|running|succeeded|failed|cancelled)", ""},
                         {"label", true, "only jobs with this label KEY, or KEY=VALUE", ""},
                         {"limit", true, "at most this many jobs", "50"}});
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeLsCommand);

}  // namespace weft::cli
