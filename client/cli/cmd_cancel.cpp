// `weft cancel JOB`: cancels a queued or running job (its tasks stop within about a second). A job
// that already ended is left as it is and reported.
#include <iostream>

#include "client/cli/remote.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "cancel";

int Run(const Args& args) {
  if (args.positional.size() != 1) return BadInput(kName, "exactly one job is required: weft cancel jobs/ID");
  auto client = MakeClient(kName, args);
  if (!client) return kExitBadInput;
  auto job = client->Cancel(JobName(args.positional[0]));
  if (!job.ok()) return ReportError(kName, job.status(), client->options().address);
  if (args.Has("json")) std::cout << ToJson(*job);
  else if (job->state() == v1::Job::CANCELLED) std::cout << job->name() << " cancelled\n";
  else std::cout << job->name() << " had already ended: " << JobSummaryLine(*job) << "\n";
  return kExitOk;
}

Command MakeCancelCommand() {
  Command c;
  c.name = kName;
  c.summary = "cancel a queued or running job";
  c.usage = "weft cancel JOB [--json]";
  c.flags = RemoteFlags({});
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeCancelCommand);

}  // namespace weft::cli
