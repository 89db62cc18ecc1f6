// `weft submit SPEC.json [--wait | --follow]`: sends a job spec (weft.v1.JobSpec in Protobuf's
// JSON mapping, or a bare FabricJobSpec: the same files `weft run` reads) to weftd. Without --wait/--follow it prints the job
// name and returns at once; --wait blocks quietly until the job ends; --follow shows live progress
// (progress.h). Ctrl-C during --wait/--follow detaches (exit 130) and says how to re-attach: it
// never cancels the job (that is `weft cancel`).
#include <cstdint>
#include <fstream>
#include <iostream>
#include <sstream>

#include "client/cli/progress.h"
#include "client/cli/remote.h"
#include "proto/convert/job_convert.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "submit";

int Run(const Args& args) {
  if (args.positional.size() != 1) return BadInput(kName, "exactly one job file is required: weft submit SPEC.json");
  if (args.Has("wait") && args.Has("follow")) return BadInput(kName, "--wait and --follow: choose one");
  const std::string path = args.positional[0];
  std::ifstream in(path);
  if (!in) return BadInput(kName, path + ": cannot read the job file (check the path)");
  std::stringstream buf;
  buf << in.rdbuf();
  // A JobSpec of either kind, or a bare FabricJobSpec (examples/fabric-*.json), sent as JobSpec.fabric.
  auto spec = convert::ParseAnyJobSpecJson(buf.str());
  if (!spec.ok()) return BadInput(kName, path + ": " + spec.status().message());

  v1::SubmitJobRequest req;
  *req.mutable_spec() = *spec;
  const bool fabric = spec->has_fabric();
  if (args.Has("photons")) {
    auto n = args.GetInt("photons");
    if (!n) return kExitBadInput;
    if (*n < 1) return BadInput(kName, "--photons: must be >= 1, got " + args.Get("photons"));
    if (fabric) req.mutable_spec()->mutable_fabric()->mutable_thread_accuracy()->set_photons(static_cast<uint64_t>(*n));
    else req.mutable_spec()->mutable_accuracy()->set_photons(static_cast<uint64_t>(*n));
  }
  if (args.Has("rays")) {
    auto n = args.GetInt("rays");
    if (!n) return kExitBadInput;
    if (!fabric) return BadInput(kName, "--rays: only for fabric jobs (rays per incident cell)");
    if (*n < 16) return BadInput(kName, "--rays: must be >= 16, got " + args.Get("rays"));
    req.mutable_spec()->mutable_fabric()->set_rays_per_cell(static_cast<uint64_t>(*n));
  }
  if (args.Has("priority")) {
    auto p = args.GetInt("priority");
    if (!p) return kExitBadInput;
    if (*p < INT32_MIN || *p > INT32_MAX) return BadInput(kName, "--priority: must fit in 32 bits");
    req.set_priority(static_cast<int32_t>(*p));
  }
  req.set_display_name(args.Has("display-name") ? args.Get("display-name") : path);
  req.set_request_id(args.Get("request-id"));
  if (args.Has("label")) {
    std::stringstream ls(args.Get("label"));
    std::string kv;
    while (std::getline(ls, kv, ',')) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) return BadInput(kName, "--label: expected KEY=VALUE[,KEY=VALUE], got '" + kv + "'");
      (*req.mutable_labels())[kv.substr(0, eq)] = kv.substr(eq + 1);
    }
  }

  auto client = MakeClient(kName, args);
  if (!client) return kExitBadInput;
  const std::string addr = client->options().address;
  auto job = client->Submit(req);
  if (!job.ok()) return ReportError(kName, job.status(), addr);
  const bool json = args.Has("json");
  const bool follow = args.Has("follow"), wait = args.Has("wait");
  if (!follow && !wait) {
    if (json) std::cout << ToJson(*job);
    else {
      std::cout << job->name() << "\n";
      std::cerr << JobSummaryLine(*job) << "\n";
      if (!IsTerminal(*job)) std::cerr << "follow it: weft watch " << job->name() << "\n";
      else if (job->state() == v1::Job::SUCCEEDED) std::cerr << "result: weft get " << job->name() << " -o brdf.exr\n";
    }
    return IsTerminal(*job) ? ExitForJob(*job) : kExitOk;
  }

  ProgressPrinter progress(follow ? ProgressPrinter::DefaultMode() : ProgressPrinter::Mode::kQuiet);
  if (follow) std::cerr << job->name() << (job->cache_hit() ? " (from the cache)" : "") << "\n";
  WatchOptions wo;
  wo.stop = InstallInterruptFlag();
  auto last = client->Watch(job->name(), [&](const v1::JobEvent& ev) {
    progress.Update(ev.job());
    return true;
  }, wo);
  RemoveInterruptFlag();
  progress.Finish();
  if (!last.ok()) return ReportError(kName, last.status(), addr);
  if (!IsTerminal(*last)) {
    std::cerr << "weft submit: detached from " << job->name() << "; it keeps running on the server. Re-attach: weft watch "
              << job->name() << "  (stop it: weft cancel " << job->name() << ")\n";
    if (json) std::cout << ToJson(*last);
    return kExitInterrupted;
  }
  if (json) std::cout << ToJson(*last);
  else std::cout << JobSummaryLine(*last) << "\n";
  return ExitForJob(*last);
}

Command MakeSubmitCommand() {
  Command c;
  c.name = kName;
  c.summary = "submit a job spec to weftd (--wait: block, --follow: live progress)";
  c.usage = "weft submit SPEC.json [--wait | --follow] [--photons N] [--rays N] [--priority N] [--label K=V,...] [--json]";
  c.flags = RemoteFlags({
      {"wait", false, "block until the job ends; exit code from its state", ""},
      {"follow", false, "like --wait with live progress on stderr (Ctrl-C detaches, the job goes on)", ""},
      {"photons", true, "override accuracy.photons of the spec (fabric: thread_accuracy.photons)", ""},
      {"rays", true, "fabric jobs: override rays_per_cell", ""},
      {"priority", true, "scheduling priority, larger runs sooner", "0"},
      {"label", true, "labels KEY=VALUE[,KEY=VALUE] for `weft ls --label`", ""},
      {"display-name", true, "free text shown by `weft ls` (default: the spec's path)", ""},
      {"request-id", true, "idempotency key: resubmitting with it returns the same job (default: random)", ""},
  });
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeSubmitCommand);

}  // namespace weft::cli
