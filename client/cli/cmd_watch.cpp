// `weft watch JOB`: follows a job with live progress (progress.h) until it ends; re-attaches by
// itself after a dropped stream or a server restart. Ctrl-C detaches (exit 130), never cancels.
#include <iostream>

#include "client/cli/progress.h"
#include "client/cli/remote.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "watch";

int Run(const Args& args) {
  if (args.positional.size() != 1) return BadInput(kName, "exactly one job is required: weft watch jobs/ID");
  auto client = MakeClient(kName, args);
  if (!client) return kExitBadInput;
  const std::string name = JobName(args.positional[0]);
  const std::string addr = client->options().address;
  ProgressPrinter progress(args.Has("quiet") ? ProgressPrinter::Mode::kQuiet : ProgressPrinter::DefaultMode());
  WatchOptions wo;
  wo.stop = InstallInterruptFlag();
  auto last = client->Watch(name, [&](const v1::JobEvent& ev) {
    progress.Update(ev.job());
    return true;
  }, wo);
  RemoveInterruptFlag();
  progress.Finish();
  if (!last.ok()) return ReportError(kName, last.status(), addr);
  if (args.Has("json")) std::cout << ToJson(*last);
  if (!IsTerminal(*last)) {
    std::cerr << "weft watch: detached from " << name << "; it keeps running. Re-attach: weft watch " << name << "\n";
    return kExitInterrupted;
  }
  if (!args.Has("json")) std::cout << JobSummaryLine(*last) << "\n";
  return ExitForJob(*last);
}

Command MakeWatchCommand() {
  Command c;
  c.name = kName;
  c.summary = "follow a job's progress until it ends (exit code from its state)";
  c.usage = "weft watch JOB [--quiet] [--json]";
  c.flags = RemoteFlags({{"quiet", false, "no progress output, only the result", ""}});
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeWatchCommand);

}  // namespace weft::cli
