// `weft get JOB -o FILE`: downloads a finished job's EXR (or --blob summary: summary.json). The
// download is resumable (FILE.part is continued) and SHA-256 checked before FILE appears.
#include <iostream>
#include <vector>

#include "client/cli/remote.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "get";

int Run(const Args& args) {
  // The parser knows only --flags: pick the short -o FILE out of the positional arguments.
  std::vector<std::string> pos;
  std::string out = args.Get("out");
  for (size_t i = 0; i < args.positional.size(); ++i) {
    if (args.positional[i] == "-o") {
      if (i + 1 >= args.positional.size()) return BadInput(kName, "-o needs a value (the output file)");
      out = args.positional[++i];
    } else {
      pos.push_back(args.positional[i]);
    }
  }
  if (pos.size() != 1) return BadInput(kName, "exactly one job is required: weft get jobs/ID -o FILE");
  if (out.empty()) return BadInput(kName, "-o: an output file is required (e.g. -o brdf.exr)");
  const std::string which = args.Get("blob");
  v1::ResultBlob blob;
  if (which == "exr") blob = v1::EXR;
  else if (which == "summary") blob = v1::SUMMARY;
  else return BadInput(kName, "--blob: must be exr or summary, got '" + which + "'");
  auto client = MakeClient(kName, args);
  if (!client) return kExitBadInput;
  const std::string addr = client->options().address;
  const std::string name = JobName(pos[0]);
  auto job = client->Get(name);
  if (!job.ok()) return ReportError(kName, job.status(), addr);
  if (job->state() != v1::Job::SUCCEEDED) {
    std::cerr << "weft get: " << name << " is " << StateName(job->state()) << ", not succeeded; "
              << (IsTerminal(*job) ? "it has no result (resubmit the spec)" : "wait for it: weft watch " + name)
              << "\n";
    return IsTerminal(*job) ? ExitForJob(*job) : kExitFailed;
  }
  Status s = client->Download(name, blob, out);
  if (!s.ok()) return ReportError(kName, s, addr);
  const auto size = blob == v1::SUMMARY ? job->result().summary_size() : job->result().exr_size();
  const auto& digest = blob == v1::SUMMARY ? job->result().summary_digest() : job->result().exr_digest();
  if (args.Has("json")) {
    std::cout << "{\"job\": \"" << name << "\", \"file\": \"" << out << "\", \"bytes\": " << size
              << ", \"sha256\": \"" << digest << "\"}\n";
  } else {
    std::cout << "wrote " << out << " (" << size << " bytes, sha256 " << digest << ")\n";
  }
  return kExitOk;
}

Command MakeGetCommand() {
  Command c;
  c.name = kName;
  c.summary = "download a finished job's result (EXR or summary.json)";
  c.usage = "weft get JOB -o FILE [--blob exr|summary] [--json]";
  c.flags = RemoteFlags({{"out", true, "output file (same as -o FILE)", ""},
                         {"blob", true, "exr (the BRDF table) or summary (summary.json)", "exr"}});
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeGetCommand);

}  // namespace weft::cli
